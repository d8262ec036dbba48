//! [`describe`] on constructed packings whose descriptors are known by hand.

use super::radial::lens_area;
use super::*;
use std::f64::consts::PI;

/// A disc of diameter `d` centred at `(x, y)`, with no recorded supports (shared by the
/// analysis test modules).
pub(super) fn disc(x: f64, y: f64, d: f64) -> Particle {
    Particle {
        id: 0,
        x,
        y,
        diameter: d,
        supports: [None, None],
    }
}

/// `nx × ny` unit discs on a square lattice of spacing 1 resting on the floor, box width nx.
fn square(nx: usize, ny: usize) -> Vec<Particle> {
    (0..ny)
        .flat_map(|k| (0..nx).map(move |i| disc(i as f64 + 0.5, k as f64 + 0.5, 1.0)))
        .collect()
}

/// Row spacing of the triangular lattice of unit spacing.
const H: f64 = 0.866_025_403_784_438_6;

/// `nx × ny` unit discs on a triangular lattice of spacing 1 (odd rows shifted by ½), box nx.
fn triangular(nx: usize, ny: usize) -> Vec<Particle> {
    (0..ny)
        .flat_map(|k| {
            let shift = 0.5 * (k % 2) as f64;
            (0..nx).map(move |i| disc(i as f64 + 0.25 + shift, 0.5 + k as f64 * H, 1.0))
        })
        .collect()
}

/// Square lattice, 20 × 40: window [2, 37.5] (H_min = 39.5 between top discs), ρ = π/4 (the
/// window is whole rows plus a lower half row), every window disc (rows 2..=37) has 4
/// contacts, normals at 0 and 90° so ψ4 = 1, a_c = 0 (the vertical contacts leaving the window
/// weigh ½), and the half interval keeps θ = 0 alone: a_half = 2. Window contacts: 36 rows of
/// 20 horizontal ones plus 37 row pairs of 20 vertical ones.
#[test]
fn square_lattice() {
    let d = describe(&square(20, 40), 20.0, &DescribeParams::default()).unwrap();
    assert!((d.window[0] - 2.0).abs() < 1e-12 && (d.window[1] - 37.5).abs() < 1e-12);
    assert!(
        (d.solid_fraction - PI / 4.0).abs() < 1e-12,
        "{}",
        d.solid_fraction
    );
    assert_eq!(d.coordination, 4.0);
    assert_eq!(d.p_k, BTreeMap::from([(4, 1.0)]));
    assert!((d.psi4 - 1.0).abs() < 1e-12);
    assert!(d.anisotropy < 1e-12);
    assert!((d.anisotropy_half - 2.0).abs() < 1e-12);
    assert!((d.contact_distance_ratio - 1.0).abs() < 1e-12);
    assert_eq!(d.n_contacts, 36 * 20 + 37 * 20);
    // Floor contacts do not count; the top row has 3 contacts.
    assert_eq!(d.contact_counts[0], 3);
    assert_eq!(d.contact_counts[20 * 39], 3);
    assert_eq!(d.contact_counts[20 * 20 + 7], 4);
    assert_eq!((d.p_theta.p[0], d.p_theta.p[18]), (0.5, 0.5));
}

/// Triangular lattice, 20 × 40, margins chosen so that the window runs from the centres of
/// row 2 to row 37 (widened by 1e−10 so that rounding cannot drop either row): ρ = π/(2√3),
/// z = 6, ψ6 = 1, a_c = 0; the half interval keeps 0° and 60°, θ' = 0°, 120°:
/// a_half = 2·|1 + exp(i 4π/3)|/2 = 1.
#[test]
fn triangular_lattice() {
    let params = DescribeParams {
        bottom_margin: 0.5 + 2.0 * H - 1e-10,
        top_margin: 2.0 * H - 1e-10,
        ..DescribeParams::default()
    };
    let d = describe(&triangular(20, 40), 20.0, &params).unwrap();
    assert_eq!(
        d.contact_counts.iter().filter(|&&c| c == 6).count(),
        20 * 38
    );
    assert!((d.window[0] - (0.5 + 2.0 * H)).abs() < 1e-9);
    assert!((d.window[1] - (0.5 + 37.0 * H)).abs() < 1e-9);
    let want = PI / (2.0 * 3f64.sqrt());
    assert!(
        (d.solid_fraction - want).abs() < 1e-9,
        "{}",
        d.solid_fraction
    );
    assert_eq!(d.coordination, 6.0);
    assert_eq!(d.p_k, BTreeMap::from([(6, 1.0)]));
    assert!((d.psi6 - 1.0).abs() < 1e-9);
    assert!(d.anisotropy < 1e-9);
    assert!((d.anisotropy_half - 1.0).abs() < 1e-9);
    assert!((d.contact_distance_ratio - 1.0).abs() < 1e-9);
}

/// g(r) of the square lattice is non-zero only in bins holding a lattice distance
/// (1, √2, 2, √5, √8, 3, …) and largest at r = 1; below 1 it is 0.
#[test]
fn lattice_g_r_peaks() {
    let d = describe(&square(20, 40), 20.0, &DescribeParams::default()).unwrap();
    let shells: Vec<f64> = (0..=10)
        .flat_map(|a| (0..=a).map(move |b| ((a * a + b * b) as f64).sqrt()))
        .filter(|&r| r > 0.0)
        .collect();
    for (r, g) in d.g_r.r.iter().zip(&d.g_r.g) {
        let near = shells.iter().any(|s| (s - r).abs() <= 0.05);
        assert!(*g == 0.0 || near, "g({r}) = {g}");
        if shells.iter().any(|s| (s - r).abs() < 0.02) {
            assert!(*g > 0.0, "no peak at {r}");
        }
    }
    let (k_max, _) = d
        .g_r
        .g
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (k, &g)| if g > b.1 { (k, g) } else { b });
    assert!((d.g_r.r[k_max] - 1.0).abs() <= 0.05);
    // Four neighbours at exactly 1, in one of the two bins around it: 4 = Σ g·n·area, with
    // the window's number density n = 720 centres / (20 × 35.5).
    let n = 720.0 / 710.0;
    let at_one: f64 = (19..=20)
        .map(|k| d.g_r.g[k] * n * PI * (2 * k + 1) as f64 * 0.0025)
        .sum();
    assert!((at_one - 4.0).abs() < 1e-9, "{at_one}");
}

/// Triangular lattice: the first three g(r) peaks at 1, √3 and 2.
#[test]
fn triangular_g_r_peaks() {
    let params = DescribeParams {
        radial_max: 5.0,
        ..DescribeParams::default()
    };
    let d = describe(&triangular(20, 40), 20.0, &params).unwrap();
    let peaks: Vec<f64> = (1..d.g_r.g.len() - 1)
        .filter(|&k| {
            d.g_r.g[k] > 0.0 && d.g_r.g[k] >= d.g_r.g[k - 1] && d.g_r.g[k] > d.g_r.g[k + 1]
        })
        .map(|k| d.g_r.r[k])
        .collect();
    for (p, want) in peaks.iter().zip([1.0, 3f64.sqrt(), 2.0]) {
        assert!((p - want).abs() <= 0.05, "peak {p}, want {want}");
    }
}

/// ρ(r) of the square lattice: 1 inside the reference (r < ½); in [0.5, 0.55) the four
/// touching neighbours alone (diagonal ones start at √2 − ½): 4·lens(0.55) over the annulus.
#[test]
fn square_rho_r() {
    let d = describe(&square(20, 40), 20.0, &DescribeParams::default()).unwrap();
    assert!(d.rho_r.rho[..10].iter().all(|&r| (r - 1.0).abs() < 1e-12));
    let want = 4.0 * lens_area(0.55, 0.5, 1.0) / (PI * (0.55 * 0.55 - 0.25));
    assert!(
        (d.rho_r.rho[10] - want).abs() < 1e-12,
        "{}",
        d.rho_r.rho[10]
    );
}

/// A big disc with 24 satellites touching it at equally spaced angles: the contact normals are
/// isotropic, a_c = 0 and a_half = 0.
#[test]
fn isotropic_contacts() {
    let (cx, cy, big) = (10.0, 10.0, 8.0);
    let mut ps = vec![disc(cx, cy, big)];
    for k in 0..24 {
        let a = k as f64 * PI / 12.0;
        let l = 0.5 * (big + 1.0);
        ps.push(disc(cx + l * a.cos(), cy + l * a.sin(), 1.0));
    }
    let contacts = find_contacts(&ps, PeriodicBox::new(30.0), 1e-6);
    assert_eq!(contacts.len(), 24);
    let normals: Vec<(f64, f64)> = contacts.iter().map(|c| (c.angle(), 1.0)).collect();
    let s = orientation::orientation_stats(&normals, 36).unwrap();
    assert!(s.anisotropy < 1e-12, "{}", s.anisotropy);
    assert!(s.anisotropy_half < 1e-12, "{}", s.anisotropy_half);
}

/// descriptors.json carries exactly the field names of the spec, p_k keyed by k as a string.
#[test]
fn json_field_names() {
    let d = describe(&square(20, 40), 20.0, &DescribeParams::default()).unwrap();
    let v = serde_json::to_value(&d).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut want = vec![
        "window",
        "solid_fraction",
        "coordination",
        "p_k",
        "anisotropy",
        "anisotropy_half",
        "psi4",
        "psi6",
        "contact_distance_ratio",
        "n_contacts",
        "c_u_analytic",
        "c_u_sample",
        "g_r",
        "rho_r",
        "p_theta",
    ];
    want.sort();
    assert_eq!(keys, want);
    assert_eq!(v["p_k"]["4"], 1.0);
    assert!(v["c_u_analytic"].is_null());
    assert_eq!(v["g_r"].as_object().unwrap().len(), 2);
    assert!(v["g_r"]["g"].is_array() && v["rho_r"]["rho"].is_array());
    assert!(v["p_theta"]["theta_deg"].is_array() && v["p_theta"]["p"].is_array());
}

#[test]
fn errors_not_numbers() {
    let p = DescribeParams::default();
    // Three rows: H_min = 2.5 < 2 + 2.
    assert!(matches!(
        describe(&square(10, 3), 10.0, &p),
        Err(AnalysisError::EmptyWindow { .. })
    ));
    assert!(matches!(
        describe(&[], 10.0, &p),
        Err(AnalysisError::EmptyWindow { .. })
    ));
    let mut bad = square(10, 40);
    bad[3].y = f64::NAN;
    let e = describe(&bad, 10.0, &p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid particles[3].y = NaN: allowed a finite number"
    );
    let e = describe(&square(10, 40), 0.0, &p).unwrap_err();
    assert!(e.to_string().starts_with("invalid box_width = 0"), "{e}");
    let q = DescribeParams {
        radial_bin: 0.3,
        ..p
    };
    assert!(describe(&square(10, 40), 10.0, &q).is_err());
}

/// Square lattice 10 × 20: the window [2, 17.5] is thinner than the 2·10⟨d⟩ shell; its most
/// central discs (y = 9.5) leave room for R = 7.5 = 150 bins. The other descriptors are those
/// of the lattice.
#[test]
fn thin_window_cuts_g_and_rho_short() {
    let d = describe(&square(10, 20), 10.0, &DescribeParams::default()).unwrap();
    assert_eq!(d.window, [2.0, 17.5]);
    assert_eq!(d.g_r.r.len(), 150);
    assert_eq!((d.g_r.g.len(), d.rho_r.rho.len()), (150, 150));
    assert!((d.g_r.r[149] - 7.475).abs() < 1e-12);
    assert!(d.g_r.g[..19].iter().all(|&g| g == 0.0));
    assert!(d.g_r.g[19..21].iter().any(|&g| g > 1.0));
    assert!((d.coordination - 4.0).abs() < 1e-12);
    assert!((d.psi4 - 1.0).abs() < 1e-12);
    assert!((d.solid_fraction - PI / 4.0).abs() < 1e-12);
}

/// Square lattice 10 × 5: the window [2, 2.5] holds one row (y = 2.5) on its top edge, so no
/// shell fits: g(r) and ρ(r) are empty, the rest is defined.
#[test]
fn window_without_room_for_a_shell_gives_empty_curves() {
    let d = describe(&square(10, 5), 10.0, &DescribeParams::default()).unwrap();
    assert_eq!(d.window, [2.0, 2.5]);
    assert!(d.g_r.r.is_empty() && d.g_r.g.is_empty());
    assert!(d.rho_r.r.is_empty() && d.rho_r.rho.is_empty());
    assert!((d.coordination - 4.0).abs() < 1e-12);
}

/// The descriptors of one packing are bit for bit the same on pools of 1, 2 and 3 threads
/// (floating-point sums are reduced in a fixed order, see `reduce`).
#[test]
fn descriptors_do_not_depend_on_the_thread_pool() {
    use crate::deposit::{Deposition, PackSpec, Protocol};
    use crate::psd::PsdParams;
    let spec = PackSpec {
        psd: PsdParams {
            span: 0.5,
            n_min: 6000,
            ..PsdParams::default()
        },
        protocol: Protocol::Random,
        width: 30.0,
        seed: 4,
    };
    let discs: Vec<Particle> = Deposition::new(&spec)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    let on = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| describe(&discs, spec.width, &DescribeParams::default()).unwrap())
    };
    let one = serde_json::to_string(&on(1)).unwrap();
    for n in [2, 3] {
        assert!(serde_json::to_string(&on(n)).unwrap() == one, "{n} threads");
    }
}
