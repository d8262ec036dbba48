//! Plane geometry of discs in a box that is periodic in x, with a flat floor at y = 0.
//!
//! Lengths are in the same unit as the diameters (by convention d_max = 1). Every distance
//! between two discs uses the minimum image in x; where a box is narrow enough that two images
//! of one disc matter (L < 4·d_max), [`PeriodicBox::images`] lists each of them.

/// A rigid disc: centre `(x, y)` and radius `r` (all > 0 except `x` in `[0, L)` and `y ≥ r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre abscissa, wrapped into `[0, L)`.
    pub x: f64,
    /// Centre height above the floor.
    pub y: f64,
    /// Radius.
    pub r: f64,
}

/// What a placed disc rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Support {
    /// The flat floor `y = 0`.
    Floor,
    /// An earlier disc, by its id (index in deposition order).
    Disc(u32),
}

/// One deposited disc as the engine streams it: its id is its index in deposition order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Index in deposition order (0-based).
    pub id: u32,
    /// Centre abscissa in `[0, L)`.
    pub x: f64,
    /// Centre height above the floor.
    pub y: f64,
    /// Diameter (same unit as `x`, `y`).
    pub diameter: f64,
    /// The one or two supports it rests on, in the order found (`None` when only one).
    pub supports: [Option<Support>; 2],
}

impl Particle {
    /// The particle as a bare disc.
    pub fn disc(&self) -> Disc {
        Disc {
            x: self.x,
            y: self.y,
            r: 0.5 * self.diameter,
        }
    }
}

/// `x.rem_euclid(period)` (`period` > 0), bit for bit, without libm's `fmod` where that is
/// the identity: for |x| < period `fmod` is exact, so `x` or `x + period` is its result.
#[inline]
pub fn rem_period(x: f64, period: f64) -> f64 {
    if (0.0..period).contains(&x) {
        x
    } else if x > -period && x < 0.0 {
        x + period
    } else {
        x.rem_euclid(period)
    }
}

/// The periodic box: width `L` in x, floor at `y = 0`, open top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    /// Period in x (box width), > 0.
    pub width: f64,
}

impl PeriodicBox {
    /// A box of the given width.
    pub fn new(width: f64) -> Self {
        Self { width }
    }

    /// `x` wrapped into `[0, L)`.
    #[inline]
    pub fn wrap(&self, x: f64) -> f64 {
        let w = rem_period(x, self.width);
        // rem_euclid can round up to exactly L for tiny negative x.
        if w >= self.width {
            0.0
        } else {
            w
        }
    }

    /// Minimum-image separation `b − a` in x, in `[−L/2, L/2]`.
    #[inline]
    pub fn dx(&self, a: f64, b: f64) -> f64 {
        let mut d = b - a;
        let h = 0.5 * self.width;
        if d > h {
            d -= self.width;
        } else if d < -h {
            d += self.width;
        }
        d
    }

    /// Every image separation `b − a + k·L` (k integer) whose magnitude is below `reach`,
    /// nearest first. For `reach ≤ L/2` this is at most the minimum image alone.
    pub fn images(&self, a: f64, b: f64, reach: f64) -> impl Iterator<Item = f64> {
        let d0 = self.dx(a, b);
        let w = self.width;
        let alt = if d0 >= 0.0 { d0 - w } else { d0 + w };
        [d0, alt].into_iter().filter(move |d| d.abs() < reach)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `rem_period` is `rem_euclid` bit for bit, at the edges of its shortcuts too.
    #[test]
    fn rem_period_edges() {
        for p in [1.0, std::f64::consts::TAU, 100.0, 0.3] {
            for x in [
                0.0,
                -0.0,
                p,
                -p,
                p - 1e-12,
                -1e-300,
                -p + 1e-12,
                2.5 * p,
                -7.25 * p,
                f64::MIN_POSITIVE,
            ] {
                assert_eq!(
                    rem_period(x, p).to_bits(),
                    x.rem_euclid(p).to_bits(),
                    "{x} mod {p}"
                );
            }
        }
    }

    proptest! {
        #[test]
        fn rem_period_is_rem_euclid(x in -1e4f64..1e4, p in 1e-3f64..1e3) {
            prop_assert_eq!(rem_period(x, p).to_bits(), x.rem_euclid(p).to_bits());
        }
    }
}
