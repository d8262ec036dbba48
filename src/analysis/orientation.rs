//! Statistics of contact-normal orientations θ in `[0, π)` (SPEC §4): the histogram P(θ),
//! the fabric anisotropy, and the bond-orientational order ψ_k. Every normal carries a weight
//! (all averages ⟨·⟩ are weighted), so that a contact can count for the window by halves.
//!
//! With `n = (cos θ, sin θ)` the fabric tensor `F = ⟨n ⊗ n⟩` has trace 1 and principal values
//! `F1,2 = ½ ± ½·|⟨exp(2iθ)⟩|`, so the anisotropy is `a_c = 2 (F1 − F2) = 2 |⟨exp(2iθ)⟩|`: 0 for
//! isotropic normals, 2 when they are all parallel.
//!
//! The half-interval anisotropy (paper Fig. 21) is our reading of the paper: only the
//! normals with θ in `[0, π/2)` are kept, their angle is doubled (θ' = 2θ, now in `[0, π)`) and
//! the same formula is applied, `a_half = 2 |⟨exp(2iθ')⟩| = 2 |⟨exp(4iθ)⟩|` over that subset.
//! A uniform distribution gives 0; normals all at 0 (or all at 45°) give 2.

use super::AnalysisError;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// The histogram P(θ) of contact-normal orientations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleHistogram {
    /// Bin centres in degrees, in `(0, 180)`; bins of equal width cover `[0°, 180°)`.
    pub theta_deg: Vec<f64>,
    /// (Weighted) fraction of the contacts whose orientation falls in each bin (sums to 1).
    pub p: Vec<f64>,
}

/// Orientation statistics of a set of contact normals.
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationStats {
    /// Fabric anisotropy `a_c = 2 (F1 − F2)` over `[0, π)`, in `[0, 2]`.
    pub anisotropy: f64,
    /// Half-interval anisotropy (module docs), in `[0, 2]`.
    pub anisotropy_half: f64,
    /// Square bond order `ψ4 = |⟨exp(4iθ)⟩|`, in `[0, 1]`.
    pub psi4: f64,
    /// Hexagonal bond order `ψ6 = |⟨exp(6iθ)⟩|`, in `[0, 1]`.
    pub psi6: f64,
    /// Histogram of θ.
    pub p_theta: AngleHistogram,
}

/// `|⟨exp(i k θ)⟩|` over weighted `normals` `(θ, w)` of total weight `total` > 0.
fn order(normals: &[(f64, f64)], total: f64, k: f64) -> f64 {
    let (c, s) = normals.iter().fold((0.0, 0.0), |(c, s), &(t, w)| {
        let (sin, cos) = (k * t).sin_cos();
        (c + w * cos, s + w * sin)
    });
    c.hypot(s) / total
}

/// Orientation statistics of contact normals `(θ, w)`: angle θ in `[0, π)` radians and
/// weight `w > 0`, with a histogram of `bins` (≥ 1) equal bins. Errors when there is no
/// normal, or none in `[0, π/2)` for the half-interval anisotropy.
pub fn orientation_stats(
    normals: &[(f64, f64)],
    bins: usize,
) -> Result<OrientationStats, AnalysisError> {
    if normals.is_empty() {
        return Err(AnalysisError::Undefined {
            quantity: "contact orientations",
            reason: "no contact in the window".into(),
        });
    }
    let half: Vec<(f64, f64)> = normals
        .iter()
        .filter(|n| n.0 < FRAC_PI_2)
        .map(|&(t, w)| (2.0 * t, w))
        .collect();
    if half.is_empty() {
        return Err(AnalysisError::Undefined {
            quantity: "anisotropy_half",
            reason: "no contact normal with θ in [0, π/2)".into(),
        });
    }
    let width = PI / bins as f64;
    let mut weights = vec![0.0; bins];
    for &(t, w) in normals {
        weights[((t / width) as usize).min(bins - 1)] += w;
    }
    let total: f64 = normals.iter().map(|n| n.1).sum();
    let total_half: f64 = half.iter().map(|n| n.1).sum();
    Ok(OrientationStats {
        anisotropy: 2.0 * order(normals, total, 2.0),
        anisotropy_half: 2.0 * order(&half, total_half, 2.0),
        psi4: order(normals, total, 4.0),
        psi6: order(normals, total, 6.0),
        p_theta: AngleHistogram {
            theta_deg: (0..bins)
                .map(|k| (k as f64 + 0.5) * 180.0 / bins as f64)
                .collect(),
            p: weights.iter().map(|&w| w / total).collect(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equally spaced normals over [0, π) are isotropic: a_c = 0 and, doubled over the first
    /// half, a_half = 0; the histogram is flat.
    #[test]
    fn uniform_angles_are_isotropic() {
        let normals: Vec<(f64, f64)> = (0..720)
            .map(|k| ((k as f64 + 0.5) * PI / 720.0, 1.0))
            .collect();
        let s = orientation_stats(&normals, 36).unwrap();
        assert!(s.anisotropy < 1e-12, "{}", s.anisotropy);
        assert!(s.anisotropy_half < 1e-12, "{}", s.anisotropy_half);
        assert!(s.psi4 < 1e-12 && s.psi6 < 1e-12);
        assert!(s.p_theta.p.iter().all(|&p| (p - 1.0 / 36.0).abs() < 1e-15));
        assert!((s.p_theta.theta_deg[0] - 2.5).abs() < 1e-12);
    }

    /// Normals at 45° and 135° only (the paper's monodisperse peaks): F = I/2 so a_c = 0, but
    /// the half interval keeps 45° alone, θ' = 90°, a_half = 2; ψ4 = 1.
    #[test]
    fn diagonal_pair() {
        let s = orientation_stats(&[(PI / 4.0, 0.5), (3.0 * PI / 4.0, 0.5)], 4).unwrap();
        assert!(s.anisotropy < 1e-15);
        assert!((s.anisotropy_half - 2.0).abs() < 1e-15);
        assert!((s.psi4 - 1.0).abs() < 1e-15);
        assert_eq!(s.p_theta.p, vec![0.0, 0.5, 0.0, 0.5]);
    }

    /// Weights count like repetitions: (0°, 1) and (90°, ½) twice equal (0°), (90°).
    #[test]
    fn weights_act_as_multiplicity() {
        let a = orientation_stats(&[(0.0, 1.0), (FRAC_PI_2, 0.5), (FRAC_PI_2, 0.5)], 2).unwrap();
        let b = orientation_stats(&[(0.0, 1.0), (FRAC_PI_2, 1.0)], 2).unwrap();
        assert_eq!(a, b);
        assert!(a.anisotropy < 1e-15 && (a.psi4 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn empty_sets_are_errors() {
        assert!(orientation_stats(&[], 36).is_err());
        assert!(orientation_stats(&[(FRAC_PI_2, 1.0)], 36).is_err());
    }
}
