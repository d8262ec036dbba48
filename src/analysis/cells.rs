//! A uniform cell list over disc centres in the periodic box, shared by contact detection and
//! the radial functions.
//!
//! Cells are at least `cell_size` wide and tall. A query visits every cell within `reach` of a
//! point, walking columns *without* folding them back into one period, so that in a narrow box
//! (reach > L/2) every periodic image of a disc within `reach` is reported, each once, with its
//! own x shift. Cost of a query is proportional to the number of discs in the visited cells.

use crate::geometry::{Particle, PeriodicBox};

/// One stored centre: wrapped abscissa, height, radius and index in the input slice.
#[derive(Clone, Copy, Debug)]
struct Entry {
    x: f64,
    y: f64,
    r: f64,
    index: u32,
}

/// A neighbour found by [`CellList::for_each_within`]: index in the input slice, separation
/// `(dx, dy)` from the query point to this image of its centre, and its radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Index of the disc in the slice the cell list was built from.
    pub index: u32,
    /// x separation from the query point to this image of the centre (any magnitude).
    pub dx: f64,
    /// y separation from the query point to the centre.
    pub dy: f64,
    /// Radius of the disc.
    pub r: f64,
    /// Which period the image lies in: the image is the stored centre shifted by `shift·L`.
    pub shift: i64,
    /// Squared distance `dx² + dy²` (length²).
    pub dist2: f64,
}

impl Neighbour {
    /// Distance from the query point to this image of the centre.
    #[inline]
    pub fn dist(&self) -> f64 {
        self.dist2.sqrt()
    }
}

/// Discs binned by centre into a uniform grid, periodic in x, bounded in y by the centres.
#[derive(Clone, Debug)]
pub struct CellList {
    width: f64,
    nx: usize,
    ny: usize,
    cell_w: f64,
    cell_h: f64,
    y_min: f64,
    /// `start[c]..start[c + 1]` are the entries of cell `c = iy·nx + ix`.
    start: Vec<usize>,
    entries: Vec<Entry>,
}

impl CellList {
    /// Bin the centres of `particles` (finite coordinates; x is wrapped into `[0, L)`) into
    /// cells at least `cell_size` (same length unit) on a side. The grid never has more cells
    /// than about four per disc: `cell_size` is enlarged if needed so memory stays O(N).
    pub fn new(particles: &[Particle], bx: PeriodicBox, cell_size: f64) -> Self {
        let (y_min, y_max) = particles
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        let (y_min, y_max) = if particles.is_empty() {
            (0.0, 0.0)
        } else {
            (y_min, y_max)
        };
        let height = y_max - y_min;
        let max_cells = 4 * particles.len().max(1);
        // Never below L / max_cells, so a zero or NaN request cannot stall the loop.
        let mut size = cell_size.max(bx.width / max_cells as f64);
        while ((bx.width / size).floor().max(1.0) * ((height / size).floor() + 1.0))
            > max_cells as f64
        {
            size *= 2.0;
        }
        let nx = ((bx.width / size).floor() as usize).max(1);
        let ny = (height / size).floor() as usize + 1;
        let cell_w = bx.width / nx as f64;
        let mut list = Self {
            width: bx.width,
            nx,
            ny,
            cell_w,
            cell_h: size,
            y_min,
            start: vec![0; nx * ny + 1],
            entries: Vec::new(),
        };
        let cells: Vec<usize> = particles
            .iter()
            .map(|p| list.row(p.y) * nx + list.column(bx.wrap(p.x)))
            .collect();
        for &c in &cells {
            list.start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            list.start[c + 1] += list.start[c];
        }
        let mut fill = list.start.clone();
        let placeholder = Entry {
            x: 0.0,
            y: 0.0,
            r: 0.0,
            index: 0,
        };
        list.entries = vec![placeholder; particles.len()];
        for (i, (&c, p)) in cells.iter().zip(particles).enumerate() {
            list.entries[fill[c]] = Entry {
                x: bx.wrap(p.x),
                y: p.y,
                r: 0.5 * p.diameter,
                index: i as u32,
            };
            fill[c] += 1;
        }
        list
    }

    /// The cell list used for a whole packing: cells as wide as the number-mean diameter,
    /// so that a disc of mean size has about one neighbour per cell.
    pub fn for_packing(particles: &[Particle], bx: PeriodicBox) -> Self {
        let n = particles.len().max(1) as f64;
        let mean_d = particles.iter().map(|p| p.diameter).sum::<f64>() / n;
        Self::new(particles, bx, mean_d)
    }

    fn column(&self, x: f64) -> usize {
        ((x / self.cell_w).floor().max(0.0) as usize).min(self.nx - 1)
    }

    fn row(&self, y: f64) -> usize {
        (((y - self.y_min) / self.cell_h).floor().max(0.0) as usize).min(self.ny - 1)
    }

    /// Call `f` for every image of every stored disc whose centre lies within distance
    /// `reach` (inclusive) of the point `(x, y)`, `x` in `[0, L)`. The query point's own disc
    /// is reported too (with `shift = 0` and zero separation); callers skip it as they need.
    pub fn for_each_within(&self, x: f64, y: f64, reach: f64, mut f: impl FnMut(Neighbour)) {
        let reach2 = reach * reach;
        let ix = self.column(x) as i64;
        let kx = (reach / self.cell_w).ceil() as i64;
        let y_lo = y - reach - self.y_min;
        let y_hi = y + reach - self.y_min;
        if y_hi < 0.0 {
            return;
        }
        let iy_lo = (y_lo / self.cell_h).floor().max(0.0) as usize;
        let iy_hi = ((y_hi / self.cell_h).floor() as usize).min(self.ny - 1);
        if iy_lo > iy_hi {
            return;
        }
        let nx = self.nx as i64;
        for c in (ix - kx)..=(ix + kx) {
            let col = c.rem_euclid(nx) as usize;
            let shift = c.div_euclid(nx);
            let offset = shift as f64 * self.width;
            for iy in iy_lo..=iy_hi {
                let cell = iy * self.nx + col;
                for e in &self.entries[self.start[cell]..self.start[cell + 1]] {
                    let dx = e.x + offset - x;
                    let dy = e.y - y;
                    let dist2 = dx * dx + dy * dy;
                    if dist2 <= reach2 {
                        f(Neighbour {
                            index: e.index,
                            dx,
                            dy,
                            r: e.r,
                            shift,
                            dist2,
                        });
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over explicit images must agree with the cell list, including in a box
    /// narrower than the reach (several images of one disc).
    #[test]
    fn matches_brute_force_with_images() {
        let bx = PeriodicBox::new(3.0);
        let discs: Vec<Particle> = (0..40)
            .map(|k| Particle {
                id: k,
                x: (k as f64 * 0.737) % 3.0,
                y: (k as f64 * 0.413) % 5.0,
                diameter: 0.2,
                supports: [None, None],
            })
            .collect();
        let cl = CellList::new(&discs, bx, 0.5);
        for &Particle { x, y, .. } in &discs {
            let reach = 4.2;
            let mut got = Vec::new();
            cl.for_each_within(x, y, reach, |n| got.push((n.index, n.shift)));
            got.sort();
            let mut want = Vec::new();
            for (j, pj) in discs.iter().enumerate() {
                for s in -3i64..=3 {
                    let dx = pj.x + s as f64 * 3.0 - x;
                    let dy = pj.y - y;
                    if dx * dx + dy * dy <= reach * reach {
                        want.push((j as u32, s));
                    }
                }
            }
            want.sort();
            assert_eq!(got, want);
        }
    }
}
