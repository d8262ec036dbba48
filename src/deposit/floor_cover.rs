//! Floor cells that some placed disc covers for the smallest disc of the sample: a floor draw
//! of the potential-based protocol that lands in one is not free, whatever its radius and
//! whatever is placed later, so it is turned down without a look at the front.
//!
//! A disc `l` covers, for a disc of radius `r` on the floor, the floor positions within
//! `w(r) = √((l.r + r)² − (l.y − r)²)` of `l.x` ([`circle::floor_exclusion`]), and
//! `w(r)² = 2r(l.r + l.y) + l.r² − l.y²` grows with `r`: what it covers at the smallest radius
//! `r_min` it covers at every radius of the sample. It covers it for ever too. While `l` is in
//! the front, the engine finds it there. Once `l` has left the front, such a floor position
//! lies inside `l`'s dilated circle, which borders only bounded faces of free space, so the
//! position is unreachable (and is never a valid site, as it overlaps `l`).
//!
//! The floor line `[0, L)` is cut into cells; a cell is marked once it lies wholly inside one
//! disc's exclusion at `r_min`, shrunk by a margin far above rounding (so that the engine's own
//! test, on periodic images and at a larger radius, would find the disc covering every point of
//! it). A cell only partly covered by each of several discs is not marked: a draw there takes
//! the full test, which gives the same answer.

use super::circle;
use crate::geometry::Disc;

/// Cell width in smallest radii: a disc on the floor covers at least `4 r_min` of it at `r_min`,
/// so most of its exclusion falls in whole cells.
const CELLS_PER_RMIN: f64 = 4.0;
/// Most cells (a bit each).
const MAX_CELLS: f64 = (1u64 << 24) as f64;

/// The marked cells of one bed (box width `width`) for the smallest radius `r_min`.
#[derive(Debug)]
pub struct FloorCover {
    r_min: f64,
    width: f64,
    /// Number of cells and cell width (`width / n`).
    n: usize,
    cell: f64,
    /// One bit per cell, set when the cell is covered.
    bits: Vec<u64>,
}

impl FloorCover {
    /// Nothing covered: a box `width` wide (> 0), smallest radius `r_min` (> 0).
    pub fn new(width: f64, r_min: f64) -> Self {
        let n = (width * CELLS_PER_RMIN / r_min)
            .ceil()
            .clamp(1.0, MAX_CELLS) as usize;
        Self {
            r_min,
            width,
            n,
            cell: width / n as f64,
            bits: vec![0; n.div_ceil(64)],
        }
    }

    /// Mark the cells that the new disc `disc` (centre x in `[0, L)`) covers.
    pub fn disc_added(&mut self, disc: Disc) {
        if self.bits.is_empty() {
            return;
        }
        let Some(w) = circle::floor_exclusion(disc, self.r_min) else {
            return;
        };
        let margin = 1e-9 * (w + self.r_min) + 1e-12 * self.width;
        let (lo, hi) = (disc.x - w + margin, disc.x + w - margin);
        // Cells k with [k·cell, (k+1)·cell] inside [lo, hi], in the unwrapped frame.
        let k0 = (lo / self.cell).ceil() as i64;
        let k1 = (hi / self.cell).floor() as i64 - 1;
        let n = self.n as i64;
        for k in k0..=k1.min(k0 + n - 1) {
            let c = k.rem_euclid(n) as usize;
            self.bits[c / 64] |= 1 << (c % 64);
        }
    }

    /// Whether the floor point `x` (in `[0, L]`) lies in a marked cell.
    pub fn covered(&self, x: f64) -> bool {
        if self.bits.is_empty() {
            return false;
        }
        let c = ((x / self.cell) as usize).min(self.n - 1);
        self.bits[c / 64] & (1 << (c % 64)) != 0
    }

    /// Forget every cell and free the memory (the floor is shut for good).
    pub fn clear(&mut self) {
        self.bits = Vec::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn disc(x: f64, y: f64, r: f64) -> Disc {
        Disc { x, y, r }
    }

    #[test]
    fn a_floor_disc_covers_the_middle_of_its_exclusion() {
        // w(0.1) = √(0.6² − 0.4²) = √0.2 ≈ 0.4472 around x = 5.
        let mut f = FloorCover::new(10.0, 0.1);
        f.disc_added(disc(5.0, 0.5, 0.5));
        assert!(f.covered(5.0));
        assert!(f.covered(4.58) && f.covered(5.42));
        assert!(!f.covered(4.54) && !f.covered(5.46));
        assert!(!f.covered(0.0) && !f.covered(9.99));
    }

    #[test]
    fn a_high_disc_covers_nothing_and_the_cover_wraps() {
        let mut f = FloorCover::new(10.0, 0.1);
        f.disc_added(disc(5.0, 0.75, 0.5));
        assert!(!f.covered(5.0));
        f.disc_added(disc(0.1, 0.5, 0.5));
        assert!(f.covered(9.8) && f.covered(0.1) && f.covered(0.4));
        f.clear();
        assert!(!f.covered(0.1));
    }

    proptest! {
        /// A marked point is covered, at every radius from r_min up, by the exclusion of a disc
        /// added (ends included, on one of its periodic images), as the engine tests it.
        #[test]
        fn marked_means_excluded_at_every_larger_radius(
            discs in proptest::collection::vec((0.0..10.0f64, 0.0..1.5f64, 0.02..0.5f64), 1..30),
            r_min in 0.005..0.1f64,
            grow in 1.0..20.0f64,
            xs in proptest::collection::vec(0.0..10.0f64, 64),
        ) {
            let width = 10.0;
            let mut f = FloorCover::new(width, r_min);
            let discs: Vec<Disc> = discs.into_iter().map(|(x, y, r)| disc(x, y.max(r), r)).collect();
            for &d in &discs {
                f.disc_added(d);
            }
            for &r in &[r_min, r_min * (1.0 + 1e-15), r_min * grow] {
                for &x in &xs {
                    if !f.covered(x) {
                        continue;
                    }
                    let hit = discs.iter().any(|&d| {
                        circle::floor_exclusion(d, r).is_some_and(|w| {
                            [-width, 0.0, width]
                                .iter()
                                .any(|s| d.x + s - w <= x && x <= d.x + s + w)
                        })
                    });
                    prop_assert!(hit, "x = {x} marked but not covered at r = {r}");
                }
            }
        }
    }
}
