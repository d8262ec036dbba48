//! Descriptors of a deposited packing (SPEC §4, paper Sec. IV–V): solid fraction of the bulk
//! window, contacts and connectivity, contact-normal fabric and bond order, g(r), ρ(r) and the
//! contact distance ratio ℓ/⟨d⟩.
//!
//! The packing is a slice of [`Particle`]s in a box periodic in x (width `L`) with a floor at
//! `y = 0`. [`describe`] computes everything in near-linear time (cell lists, rayon).
//!
//! Choices the spec leaves open, written down here:
//! - Contact statistics are over the discs centred in the window `y0 ≤ y ≤ y1`. Coordination
//!   and `P_k` count, for each of them, all its disc contacts (with discs inside or outside
//!   the window). The normals (P(θ), anisotropies, ψ_k) and ℓ/⟨d⟩ average over the same
//!   disc–contact incidences: a contact weighs 1 when both centres are in the window and ½
//!   when only one is (so a lattice cut by the window stays isotropic, and
//!   `z = 2·Σ weights / N_window`). `n_contacts` is the number of contacts with at least one
//!   centre in the window.
//! - ⟨d⟩ is the number-mean diameter of the discs centred in the window.
//! - `P(θ)` is the fraction of window contacts per angle bin (it sums to 1).
//! - g(r) and ρ(r) share bins (`radial_bin·⟨d⟩` up to `radial_max·⟨d⟩`) and references: discs
//!   centred in `[y0 + R, y1 − R]` (R the outer radius), so that the whole shell is inside the
//!   window (with R cut short, to a whole number of bins — possibly none — when the window is
//!   too thin for the shell around its most central disc). When there are more of them than
//!   `g_r_references` (resp. `rho_r_references`), that many are taken evenly spaced in
//!   deposition order (deterministic): ρ(r) needs about twenty lens areas per neighbour, so
//!   averaging it over every disc of a 10^6 packing would cost minutes for no visible gain.

pub mod cells;
pub mod contacts;
pub mod orientation;
pub mod radial;
mod reduce;
pub mod solid_fraction;
pub mod window;

use crate::geometry::{Particle, PeriodicBox};
use crate::validate::ParamError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub use contacts::{contact_counts, find_contacts, Contact};
pub use orientation::AngleHistogram;

/// Why descriptors could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A parameter, the box width or a particle is invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The bulk window is empty or inverted: the packing is too thin for its margins.
    #[error(
        "empty bulk window [{y0}, {y1}]: the free surface's lowest point is at {h_min}, \
         too low for the margins; deposit more discs or lower the margins"
    )]
    EmptyWindow {
        /// Bottom of the window (length).
        y0: f64,
        /// Top of the window (length), ≤ `y0`.
        y1: f64,
        /// Minimum of the free-surface height H(x) (length).
        h_min: f64,
    },
    /// A statistic has nothing to average over.
    #[error("{quantity} is undefined: {reason}")]
    Undefined {
        /// Which descriptor.
        quantity: &'static str,
        /// What is missing.
        reason: String,
    },
}

/// Settings of [`describe`]; `Default` gives the SPEC values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DescribeParams {
    /// Window bottom `y0` in units of d_max (≥ 0; default 2).
    pub bottom_margin: f64,
    /// Distance from the lowest point of the free surface down to the window top `y1`, in units
    /// of d_max (≥ 0; default 2).
    pub top_margin: f64,
    /// Contact gap tolerance relative to the smaller diameter (in [0, 1); default 1e−6).
    pub contact_tolerance: f64,
    /// Number of bins of P(θ) over [0°, 180°) (≥ 1; default 36).
    pub theta_bins: usize,
    /// Radial bin width of g(r) and ρ(r) in units of ⟨d⟩ (> 0; default 1/20).
    pub radial_bin: f64,
    /// Outer radius of g(r) and ρ(r) in units of ⟨d⟩ (a whole number of bins; default 10).
    /// In a window too thin for it, g(r) and ρ(r) stop at the last whole bin whose shell fits
    /// around the most central disc (possibly none); the other descriptors are unaffected.
    pub radial_max: f64,
    /// Most reference discs averaged over for g(r) (≥ 1; default 100 000).
    pub g_r_references: usize,
    /// Most reference discs averaged over for ρ(r) (≥ 1; default 2 000).
    pub rho_r_references: usize,
}

impl Default for DescribeParams {
    fn default() -> Self {
        Self {
            bottom_margin: 2.0,
            top_margin: 2.0,
            contact_tolerance: 1e-6,
            theta_bins: 36,
            radial_bin: 0.05,
            radial_max: 10.0,
            g_r_references: 100_000,
            rho_r_references: 2_000,
        }
    }
}

/// g(r): the pair correlation of centres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairCorrelation {
    /// Bin centres in units of ⟨d⟩.
    pub r: Vec<f64>,
    /// g in each bin (1 for an uncorrelated bulk).
    pub g: Vec<f64>,
}

/// ρ(r): the solid fraction of annuli around reference centres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RadialSolidFraction {
    /// Bin centres in units of ⟨d⟩.
    pub r: Vec<f64>,
    /// Solid fraction of each annulus, in [0, 1]; 1 for r < d_min/2.
    pub rho: Vec<f64>,
}

/// Every descriptor of SPEC §4; serialises to the fields of `descriptors.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Descriptors {
    /// Bulk window `[y0, y1]` (length).
    pub window: [f64; 2],
    /// Solid fraction ρ of the window, in [0, 1].
    pub solid_fraction: f64,
    /// Coordination z: mean number of disc contacts of the discs centred in the window.
    pub coordination: f64,
    /// Connectivity P_k: fraction of the window's discs with exactly k contacts (keys are k;
    /// JSON object keys are k as strings).
    pub p_k: BTreeMap<u32, f64>,
    /// Fabric anisotropy a_c = 2(F1 − F2) over [0, π), in [0, 2].
    pub anisotropy: f64,
    /// Half-interval anisotropy (see [`orientation`]), in [0, 2].
    pub anisotropy_half: f64,
    /// Bond order ψ4 in [0, 1].
    pub psi4: f64,
    /// Bond order ψ6 in [0, 1].
    pub psi6: f64,
    /// ℓ/⟨d⟩: mean centre distance of window contacts (weighted, module docs) over ⟨d⟩.
    pub contact_distance_ratio: f64,
    /// Number of contacts with at least one disc centred in the window.
    pub n_contacts: usize,
    /// Analytic coefficient of uniformity d60/d10 of the distribution (filled by the caller,
    /// who knows the PSD; `None` until then).
    pub c_u_analytic: Option<f64>,
    /// Empirical coefficient of uniformity of the drawn sample (filled by the caller).
    pub c_u_sample: Option<f64>,
    /// g(r).
    pub g_r: PairCorrelation,
    /// ρ(r).
    pub rho_r: RadialSolidFraction,
    /// P(θ).
    pub p_theta: AngleHistogram,
    /// Number of disc contacts of every disc of the input, in input order (not only the
    /// window's; for colouring snapshots). Not serialised.
    #[serde(skip)]
    pub contact_counts: Vec<u32>,
}

/// Check the parameters, the box and every particle.
fn validate(particles: &[Particle], box_width: f64, p: &DescribeParams) -> Result<(), ParamError> {
    use crate::validate::check_range;
    check_range("box_width", box_width, 0.0, true, f64::INFINITY, true)?;
    check_range(
        "bottom_margin",
        p.bottom_margin,
        0.0,
        false,
        f64::INFINITY,
        true,
    )?;
    check_range("top_margin", p.top_margin, 0.0, false, f64::INFINITY, true)?;
    check_range(
        "contact_tolerance",
        p.contact_tolerance,
        0.0,
        false,
        1.0,
        true,
    )?;
    check_range("radial_bin", p.radial_bin, 0.0, true, f64::INFINITY, true)?;
    check_range(
        "radial_max",
        p.radial_max,
        p.radial_bin,
        false,
        f64::INFINITY,
        true,
    )?;
    let bins = p.radial_max / p.radial_bin;
    if (bins - bins.round()).abs() > 1e-9 * bins {
        return Err(ParamError::new(
            "radial_max",
            p.radial_max,
            format!("a whole multiple of radial_bin = {}", p.radial_bin),
        ));
    }
    for (name, v) in [
        ("theta_bins", p.theta_bins),
        ("g_r_references", p.g_r_references),
        ("rho_r_references", p.rho_r_references),
    ] {
        if v == 0 {
            return Err(ParamError::new(name, v, "at least 1"));
        }
    }
    for (k, q) in particles.iter().enumerate() {
        for (axis, v) in [("x", q.x), ("y", q.y)] {
            if !v.is_finite() {
                return Err(ParamError::new(
                    format!("particles[{k}].{axis}"),
                    v,
                    "a finite number",
                ));
            }
        }
        check_range(
            &format!("particles[{k}].diameter"),
            q.diameter,
            0.0,
            true,
            box_width,
            true,
        )?;
    }
    Ok(())
}

/// At most `max` of `eligible`, evenly spaced (all of them when there are few enough).
fn evenly(eligible: &[u32], max: usize) -> Vec<u32> {
    if eligible.len() <= max {
        return eligible.to_vec();
    }
    (0..max)
        .map(|k| eligible[k * eligible.len() / max])
        .collect()
}

/// Every descriptor of SPEC §4 for `particles` in a box periodic in x of width `box_width`
/// (same length unit as the diameters) with its floor at `y = 0`. Discs are assumed not to
/// overlap (a deposited packing). `c_u_analytic` and `c_u_sample` are left `None`.
pub fn describe(
    particles: &[Particle],
    box_width: f64,
    params: &DescribeParams,
) -> Result<Descriptors, AnalysisError> {
    validate(particles, box_width, params)?;
    let bx = PeriodicBox::new(box_width);
    let cells = cells::CellList::for_packing(particles, bx);
    let (window, contacts) = rayon::join(
        || window::bulk_window(particles, bx, params.bottom_margin, params.top_margin),
        || contacts::contacts_with(particles, bx, &cells, params.contact_tolerance),
    );
    let [y0, y1] = window?;
    let in_window = |i: usize| (y0..=y1).contains(&particles[i].y);
    let solid_fraction = solid_fraction::solid_fraction_in_band(particles, box_width, y0, y1);
    let counts = contact_counts(&contacts, particles.len());

    let members: Vec<u32> = (0..particles.len())
        .filter(|&i| in_window(i))
        .map(|i| i as u32)
        .collect();
    if members.is_empty() {
        return Err(AnalysisError::Undefined {
            quantity: "coordination",
            reason: format!("no disc centre in the window [{y0}, {y1}]"),
        });
    }
    let n_members = members.len() as f64;
    let mut histogram: BTreeMap<u32, usize> = BTreeMap::new();
    for &i in &members {
        *histogram.entry(counts[i as usize]).or_default() += 1;
    }
    let coordination = members
        .iter()
        .map(|&i| f64::from(counts[i as usize]))
        .sum::<f64>()
        / n_members;
    let p_k = histogram
        .into_iter()
        .map(|(k, c)| (k, c as f64 / n_members))
        .collect();

    // (contact, weight ½ per end centred in the window)
    let window_contacts: Vec<(&Contact, f64)> = contacts
        .iter()
        .filter_map(|c| {
            let ends = u8::from(in_window(c.i as usize)) + u8::from(in_window(c.j as usize));
            (ends > 0).then_some((c, 0.5 * f64::from(ends)))
        })
        .collect();
    let normals: Vec<(f64, f64)> = window_contacts
        .iter()
        .map(|&(c, w)| (c.angle(), w))
        .collect();
    let fabric = orientation::orientation_stats(&normals, params.theta_bins)?;
    let mean_d = members
        .iter()
        .map(|&i| particles[i as usize].diameter)
        .sum::<f64>()
        / n_members;
    let weight: f64 = window_contacts.iter().map(|c| c.1).sum();
    let contact_distance_ratio = window_contacts
        .iter()
        .map(|&(c, w)| w * c.length())
        .sum::<f64>()
        / (weight * mean_d);

    let requested = (params.radial_max / params.radial_bin).round() as usize;
    let mut bins = radial::RadialBins {
        width: params.radial_bin * mean_d,
        count: requested,
    };
    // Every reference's shell must lie in the window: at most as many bins as fit between the
    // most central disc and the nearer window edge.
    let mid = 0.5 * (y0 + y1);
    let central = members
        .iter()
        .map(|&i| (particles[i as usize].y - mid).abs())
        .fold(f64::INFINITY, f64::min);
    let fit = ((0.5 * (y1 - y0) - central) / bins.width + 1e-9)
        .floor()
        .max(0.0);
    bins.count = bins.count.min(fit as usize);
    let eligible = loop {
        let reach = bins.max();
        let eligible: Vec<u32> = members
            .iter()
            .copied()
            .filter(|&i| (y0 + reach..=y1 - reach).contains(&particles[i as usize].y))
            .collect();
        if !eligible.is_empty() || bins.count == 0 {
            break eligible;
        }
        bins.count -= 1;
    };
    if bins.count < requested {
        tracing::warn!(
            radial_max = params.radial_max,
            cut_at = bins.count as f64 * params.radial_bin,
            "g(r) and ρ(r) cut short: the window [{y0}, {y1}] is too thin for radial_max ⟨d⟩"
        );
    }
    let density = n_members / (box_width * (y1 - y0));
    let r_max = particles
        .iter()
        .map(|p| 0.5 * p.diameter)
        .fold(0.0, f64::max);
    let g_refs = evenly(&eligible, params.g_r_references);
    let rho_refs = evenly(&eligible, params.rho_r_references);
    let (g, rho) = if bins.count == 0 {
        (Vec::new(), Vec::new())
    } else {
        rayon::join(
            || radial::pair_correlation(particles, bx, &cells, &g_refs, bins, density),
            || radial::radial_solid_fraction(particles, bx, &cells, &rho_refs, bins, r_max),
        )
    };
    tracing::debug!(
        n_particles = particles.len(),
        n_window = members.len(),
        n_contacts = window_contacts.len(),
        y0,
        y1,
        "descriptors computed"
    );
    let r: Vec<f64> = (0..bins.count)
        .map(|k| (k as f64 + 0.5) * params.radial_bin)
        .collect();

    Ok(Descriptors {
        window: [y0, y1],
        solid_fraction,
        coordination,
        p_k,
        anisotropy: fabric.anisotropy,
        anisotropy_half: fabric.anisotropy_half,
        psi4: fabric.psi4,
        psi6: fabric.psi6,
        contact_distance_ratio,
        n_contacts: window_contacts.len(),
        c_u_analytic: None,
        c_u_sample: None,
        g_r: PairCorrelation { r: r.clone(), g },
        rho_r: RadialSolidFraction { r, rho },
        p_theta: fabric.p_theta,
        contact_counts: counts,
    })
}

#[cfg(test)]
mod tests;
