//! Exact solid area inside a horizontal band, and the solid fraction ρ of the bulk window.
//!
//! The box is periodic in x, so the area a disc puts inside the band `y0 ≤ y ≤ y1` (over the
//! whole period) does not depend on its abscissa: it is the area of the disc between two
//! horizontal chords, a difference of two circular segments. Discs are assumed not to
//! overlap (as in any deposited packing); overlapping parts would be counted twice.

use super::reduce;
use crate::geometry::Particle;

/// Area of the part of a disc of radius `r` centred at height `cy` lying below height `t`
/// (0 below the disc, `π r²` above it).
pub fn disc_area_below(cy: f64, r: f64, t: f64) -> f64 {
    let h = (t - (cy - r)).clamp(0.0, 2.0 * r);
    // Circular segment of height h: r²·φ − (r−h)·w with half-chord w = sqrt(h(2r − h)) and
    // half-angle φ = atan2(w, r − h) (atan2 stays accurate for thin segments, acos does not).
    let c = r - h;
    let w = (h * (2.0 * r - h)).max(0.0).sqrt();
    r * r * w.atan2(c) - c * w
}

/// Area of the part of a disc (centre height `cy`, radius `r`) inside the band `[y0, y1]`.
pub fn disc_area_in_band(cy: f64, r: f64, y0: f64, y1: f64) -> f64 {
    if y1 <= y0 || cy + r <= y0 || cy - r >= y1 {
        return 0.0;
    }
    (disc_area_below(cy, r, y1) - disc_area_below(cy, r, y0)).max(0.0)
}

/// Total solid area (length²) of all disc parts inside the band `[y0, y1]`, over one period
/// (bit for bit the same on any number of threads).
pub fn solid_area_in_band(particles: &[Particle], y0: f64, y1: f64) -> f64 {
    reduce::ordered(
        particles,
        |c| {
            c.iter()
                .map(|p| disc_area_in_band(p.y, 0.5 * p.diameter, y0, y1))
                .sum::<f64>()
        },
        |a, b| a + b,
    )
}

/// Solid fraction of the band `[y0, y1]` (requires `y1 > y0`) in a box of width `width`:
/// solid area over `width·(y1 − y0)`, dimensionless in `[0, 1]` for non-overlapping discs.
pub fn solid_fraction_in_band(particles: &[Particle], width: f64, y0: f64, y1: f64) -> f64 {
    solid_area_in_band(particles, y0, y1) / (width * (y1 - y0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn segment_limits_and_half() {
        assert_eq!(disc_area_below(1.0, 0.5, 0.0), 0.0);
        assert!((disc_area_below(1.0, 0.5, 2.0) - PI * 0.25).abs() < 1e-15);
        assert!((disc_area_below(1.0, 0.5, 1.0) - PI * 0.125).abs() < 1e-15);
    }

    /// A band from the centre up by r/2 for r = 1: area = ∫₀^{1/2} 2√(1−y²) dy
    /// = [y√(1−y²) + asin y]₀^{1/2} = √3/4 + π/6.
    #[test]
    fn band_from_centre() {
        let a = disc_area_in_band(0.0, 1.0, 0.0, 0.5);
        assert!((a - (3f64.sqrt() / 4.0 + PI / 6.0)).abs() < 1e-14, "{a}");
    }

    /// Band [1, 3] in a box of width 5: a unit-radius disc wholly inside (π), a unit-radius
    /// disc centred on y = 1 (upper half, π/2) and a disc of radius ½ centred on y = 3 that
    /// straddles x = 0 / L (lower half, π/8): ρ = (13π/8)/(5·2) = 13π/80.
    #[test]
    fn hand_placed_band() {
        let d = |x: f64, y: f64, diameter: f64| Particle {
            id: 0,
            x,
            y,
            diameter,
            supports: [None, None],
        };
        let ps = [d(1.0, 2.0, 2.0), d(3.5, 1.0, 2.0), d(4.8, 3.0, 1.0)];
        let rho = solid_fraction_in_band(&ps, 5.0, 1.0, 3.0);
        assert!((rho - 13.0 * PI / 80.0).abs() < 1e-15, "{rho}");
    }

    /// A segment of height 1e−12·r: about (4√2/3)·r²·(1e−12)^{3/2}, accurate to a few ulps.
    #[test]
    fn thin_segment_accuracy() {
        let h: f64 = 1e-12;
        let a = disc_area_below(0.0, 1.0, -1.0 + h);
        let want = 4.0 * 2f64.sqrt() / 3.0 * h.powf(1.5) * (1.0 - 0.15 * h);
        assert!(((a - want) / want).abs() < 1e-3, "{a} vs {want}");
    }
}
