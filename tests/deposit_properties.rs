//! Property tests of both deposition protocols over random spans, shapes, widths and seeds:
//! no overlap (periodic in x), nothing below the floor, every disc stable on earlier supports by
//! the SPEC's rule, recorded supports touching, and the same seed giving bit-identical output.

mod sample;

use polypack::deposit::circle::{contact_point, entry_angle, is_stable, sweep, Turn};
use polypack::deposit::{DepositError, Deposition, Protocol};
use polypack::geometry::{Disc, Particle, PeriodicBox, Support};
use polypack::psd::Spacing;
use proptest::prelude::*;

fn run(
    protocol: Protocol,
    span: f64,
    a: f64,
    b: f64,
    n: usize,
    width: f64,
    seed: u64,
) -> Result<Vec<Particle>, DepositError> {
    let (d, rng) = sample::diameters(span, a, b, Spacing::Geometric, n, seed)?;
    let mut placed = Vec::new();
    for p in Deposition::with_diameters(protocol, width, d, rng) {
        match p {
            Ok(p) => placed.push(p),
            // The SPEC's strict stability rule can leave a disc with no site at all (README,
            // "No site"; `potential_reference` checks such a case against the brute force): the
            // packing up to it must still have every property.
            Err(DepositError::NoSite { .. }) => break,
            Err(e) => return Err(e),
        }
    }
    Ok(placed)
}

/// The image of `s` nearest to `p` in x.
fn image(bx: PeriodicBox, p: &Particle, s: &Particle) -> Disc {
    let mut d = s.disc();
    d.x = p.x + bx.dx(p.x, s.x);
    d
}

/// A disc at `p` wedged between `a` and `b`: the SPEC's pivot (the support whose contact is
/// nearest below the centre) cannot roll downhill without entering the other support at once.
fn wedged(p: [f64; 2], r: f64, a: Disc, b: Disc) -> bool {
    let below = |s: Disc| {
        let cp = contact_point(p, s);
        (cp[1] < p[1]).then(|| (cp[0] - p[0]).abs())
    };
    let (pivot, other) = match (below(a), below(b)) {
        (Some(x), Some(y)) if y < x => (b, a),
        (Some(_), _) => (a, b),
        (None, Some(_)) => (b, a),
        (None, None) => return false,
    };
    let turn = if p[0] > pivot.x {
        Turn::Clockwise
    } else {
        Turn::CounterClockwise
    };
    let theta = (p[1] - pivot.y).atan2(p[0] - pivot.x);
    entry_angle(
        [pivot.x, pivot.y],
        pivot.r + r,
        [other.x, other.y],
        other.r + r,
        turn,
    )
    .is_some_and(|e| {
        let d = sweep(theta, e, turn);
        !(1e-9..=std::f64::consts::TAU - 1e-9).contains(&d)
    })
}

fn check(particles: &[Particle], width: f64, allow_wedged: bool) -> Result<(), TestCaseError> {
    let bx = PeriodicBox::new(width);
    let d_min = particles
        .iter()
        .map(|p| p.diameter)
        .fold(f64::INFINITY, f64::min);
    let tol = 1e-9 * d_min;
    for (i, p) in particles.iter().enumerate() {
        let r = 0.5 * p.diameter;
        prop_assert!(p.y >= r - tol, "disc {i} below the floor");
        prop_assert!((0.0..width).contains(&p.x), "disc {i} x outside [0, L)");
        for q in &particles[..i] {
            let rq = 0.5 * q.diameter;
            for dx in bx.images(p.x, q.x, r + rq + 1.0) {
                let gap = dx.hypot(q.y - p.y) - r - rq;
                prop_assert!(gap >= -tol, "discs {i} and {} overlap by {}", q.id, -gap);
            }
        }
        let touching = |s: &Particle| {
            let d = image(bx, p, s);
            ((d.x - p.x).hypot(d.y - p.y) - r - d.r).abs() <= 1e-9 * (r + d.r)
        };
        match p.supports {
            [Some(Support::Floor), None] => {
                prop_assert!(p.y == r, "disc {i} on the floor at y = {}", p.y)
            }
            [Some(Support::Disc(j)), Some(Support::Floor)] => {
                let s = &particles[j as usize];
                prop_assert!(
                    j < i as u32 && p.y == r && touching(s),
                    "disc {i} on floor and {j}"
                );
            }
            [Some(Support::Disc(j)), Some(Support::Disc(k))] => {
                prop_assert!(
                    j < i as u32 && k < i as u32,
                    "disc {i} supported by later discs"
                );
                let (sj, sk) = (&particles[j as usize], &particles[k as usize]);
                prop_assert!(
                    touching(sj) && touching(sk),
                    "disc {i}: supports {j}, {k} not touching"
                );
                let (a, b) = (image(bx, p, sj), image(bx, p, sk));
                let ok =
                    is_stable([p.x, p.y], a, b) || (allow_wedged && wedged([p.x, p.y], r, a, b));
                prop_assert!(ok, "disc {i} unstable on {j}, {k}");
            }
            other => prop_assert!(false, "disc {i}: unexpected supports {other:?}"),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn potential_packings_are_valid(
        span in 0.0f64..0.97, a in 0.5f64..4.0, b in 0.5f64..4.0,
        n in 20usize..300, width in 4.0f64..14.0, seed in any::<u64>(),
    ) {
        let p = run(Protocol::Potential, span, a, b, n, width, seed).unwrap();
        check(&p, width, false)?;
        let again = run(Protocol::Potential, span, a, b, n, width, seed).unwrap();
        prop_assert_eq!(p, again);
    }

    #[test]
    fn random_packings_are_valid(
        span in 0.0f64..0.97, a in 0.5f64..4.0, b in 0.5f64..4.0,
        n in 20usize..400, width in 2.0f64..14.0, seed in any::<u64>(),
    ) {
        let p = run(Protocol::Random, span, a, b, n, width, seed).unwrap();
        check(&p, width, true)?;
        let again = run(Protocol::Random, span, a, b, n, width, seed).unwrap();
        prop_assert_eq!(p, again);
    }
}
