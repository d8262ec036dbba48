//! Floor points known to be reachable from above, remembered between placements of the
//! potential-based protocol's floor phase.
//!
//! A floor point `x` found reachable for a disc of radius `r` stays reachable for every radius
//! `r' ≤ r` (free space only grows as `r` shrinks, and `x` stays on the free floor) until a new
//! disc comes close to the path that proved it: a free vertical ray above `x`, or a boundary walk
//! from `x` to such a ray. Each proof is kept with the abscissa range `[x0, x1]` of its path; a
//! new disc of radius `r_n` voids it when its centre lies within `r_n + r` of that range (the
//! region is taken to extend from the floor to `y → +∞`, so the test is on x only). Removing
//! discs from the front never voids one: it does not change the unbounded face.

use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug)]
struct Proof {
    /// Largest radius the point is known reachable for.
    r: f64,
    /// Abscissa range of the proof's path (unwrapped frame, `x0 ≤ x1`).
    x0: f64,
    x1: f64,
}

/// The remembered reachable floor points of one bed (box width `width`).
#[derive(Debug)]
pub struct FloorReach {
    width: f64,
    /// Keyed by the bits of the canonical abscissa in `[0, L)` (order-preserving for x ≥ 0).
    points: BTreeMap<u64, Proof>,
}

impl FloorReach {
    /// Nothing known, box width `width` (> 0).
    pub fn new(width: f64) -> Self {
        Self {
            width,
            points: BTreeMap::new(),
        }
    }

    /// Whether some point of the floor stretch `[a, b]` (`a` in `[0, L)`, `b ≤ a + L`) is known
    /// reachable for radius `r`.
    pub fn known(&self, a: f64, b: f64, r: f64) -> bool {
        let hit = |lo: f64, hi: f64| {
            self.points
                .range(lo.max(0.0).to_bits()..=hi.to_bits())
                .any(|(_, p)| p.r >= r)
        };
        if b <= self.width {
            hit(a, b)
        } else {
            hit(a, self.width) || hit(0.0, b - self.width)
        }
    }

    /// Remember that the floor point `x` is reachable for radius `r`, proved by a path spanning
    /// abscissae `[x0, x1]` (same frame as `x`).
    pub fn insert(&mut self, x: f64, r: f64, x0: f64, x1: f64) {
        let x = crate::geometry::rem_period(x, self.width);
        let p = Proof { r, x0, x1 };
        let e = self.points.entry(x.to_bits()).or_insert(p);
        if r > e.r {
            *e = p;
        }
    }

    /// A disc of radius `r_n` was placed at abscissa `x_n`: forget every proof it may void.
    pub fn disc_added(&mut self, x_n: f64, r_n: f64) {
        let w = self.width;
        self.points.retain(|_, p| {
            let m = r_n + p.r;
            let lo = p.x0 - m;
            let image = lo + crate::geometry::rem_period(x_n - lo, w);
            image > p.x1 + m
        });
    }

    /// Forget everything (the floor phase is over).
    pub fn clear(&mut self) {
        self.points.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_for_smaller_radii_inside_the_stretch() {
        let mut f = FloorReach::new(10.0);
        f.insert(4.0, 0.2, 4.0, 4.0);
        assert!(f.known(3.5, 4.5, 0.2));
        assert!(f.known(3.5, 4.5, 0.1));
        assert!(!f.known(3.5, 4.5, 0.3));
        assert!(!f.known(4.1, 4.5, 0.1));
    }

    #[test]
    fn stretches_across_the_periodic_edge() {
        let mut f = FloorReach::new(10.0);
        f.insert(10.3, 0.2, 10.3, 10.3);
        assert!(f.known(9.5, 10.5, 0.2));
        assert!(!f.known(9.5, 10.2, 0.2));
    }

    #[test]
    fn a_disc_near_the_path_voids_the_proof() {
        let mut f = FloorReach::new(10.0);
        f.insert(4.0, 0.2, 3.0, 5.0);
        f.disc_added(8.0, 0.5);
        assert!(f.known(3.9, 4.1, 0.1));
        f.disc_added(5.6, 0.5);
        assert!(!f.known(3.9, 4.1, 0.1));
        f.insert(0.1, 0.2, -0.5, 0.1);
        f.disc_added(9.4, 0.1);
        assert!(!f.known(0.0, 0.2, 0.1));
    }
}
