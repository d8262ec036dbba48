//! Exact solid area inside a horizontal band, and the solid fraction ρ of the bulk window.
//!
//! The box is periodic in x, so the area a disc puts inside the band `y0 ≤ y ≤ y1` (over the
//! whole period) does not depend on its abscissa: it is the area of the disc between two
//! horizontal chords, a difference of two circular segments. Discs are assumed not to
//! overlap (as in any deposited packing); overlapping parts would be counted twice.

use crate::geometry::Particle;

/// Area of the part of a disc of radius `r` centred at height `cy` lying below height `t`
/// (0 below the disc, `π r²` above it).
pub fn disc_area_below(cy: f64, r: f64, t: f64) -> f64 {
    let h = (t - (cy - r)).clamp(0.0, 2.0 * r);
    // Circular segment of height h: r² acos((r−h)/r) − (r−h)·sqrt(2rh − h²).
    let c = r - h;
    let cos = (c / r).clamp(-1.0, 1.0);
    r * r * cos.acos() - c * (h * (2.0 * r - h)).max(0.0).sqrt()
}

/// Area of the part of a disc (centre height `cy`, radius `r`) inside the band `[y0, y1]`.
pub fn disc_area_in_band(cy: f64, r: f64, y0: f64, y1: f64) -> f64 {
    if y1 <= y0 || cy + r <= y0 || cy - r >= y1 {
        return 0.0;
    }
    (disc_area_below(cy, r, y1) - disc_area_below(cy, r, y0)).max(0.0)
}

/// Total solid area (length²) of all disc parts inside the band `[y0, y1]`, over one period.
pub fn solid_area_in_band(particles: &[Particle], y0: f64, y1: f64) -> f64 {
    particles
        .iter()
        .map(|p| disc_area_in_band(p.y, 0.5 * p.diameter, y0, y1))
        .sum()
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
}
