//! A uniform grid of disc centres over the periodic box, growing upward with the bed.
//!
//! Queries return periodic *images*: a disc is reported once for every image whose centre lies
//! in the queried x-range, with its x shifted by a multiple of the box width, so callers work in
//! one continuous frame whatever the query's x (even outside `[0, L)`).

use crate::geometry::Disc;

/// One disc as stored in (or returned by) the grid; `x` is an image abscissa in query results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Deposition index of the disc.
    pub id: u32,
    /// The disc (centre, radius).
    pub disc: Disc,
}

/// Grid of square-ish cells, `ncols` across the box width, rows added as discs rise.
#[derive(Debug)]
pub struct Grid {
    width: f64,
    ncols: i64,
    cw: f64,
    cells: Vec<Vec<Entry>>,
    top_row: i64,
    len: usize,
}

impl Grid {
    /// An empty grid over a box of width `width` with cells about `cell` wide (at least one
    /// column).
    pub fn new(width: f64, cell: f64) -> Self {
        let ncols = ((width / cell).floor() as i64).max(1);
        Self {
            width,
            ncols,
            cw: width / ncols as f64,
            cells: Vec::new(),
            top_row: -1,
            len: 0,
        }
    }

    /// Number of discs stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no disc is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Height of the top of the highest row holding a disc centre (0 when empty).
    pub fn top(&self) -> f64 {
        (self.top_row + 1) as f64 * self.cw
    }

    fn row(&self, y: f64) -> i64 {
        ((y / self.cw).floor() as i64).max(0)
    }

    fn index(&self, row: i64, col: i64) -> usize {
        (row * self.ncols + col) as usize
    }

    /// Store disc `id` (centre x in `[0, L)`).
    pub fn insert(&mut self, id: u32, disc: Disc) {
        let row = self.row(disc.y);
        let col = ((disc.x / self.cw).floor() as i64).clamp(0, self.ncols - 1);
        let need = ((row + 1) * self.ncols) as usize;
        if self.cells.len() < need {
            self.cells.resize_with(need, Vec::new);
        }
        self.top_row = self.top_row.max(row);
        let i = self.index(row, col);
        self.cells[i].push(Entry { id, disc });
        self.len += 1;
    }

    /// Remove disc `id`, stored with centre `disc`; returns whether it was there.
    pub fn remove(&mut self, id: u32, disc: Disc) -> bool {
        let row = self.row(disc.y);
        let col = ((disc.x / self.cw).floor() as i64).clamp(0, self.ncols - 1);
        let i = self.index(row, col);
        let Some(cell) = self.cells.get_mut(i) else {
            return false;
        };
        let Some(pos) = cell.iter().position(|e| e.id == id) else {
            return false;
        };
        cell.swap_remove(pos);
        if cell.is_empty() {
            cell.shrink_to_fit();
        }
        self.len -= 1;
        true
    }

    /// Call `f` for every image of every disc whose centre lies in
    /// `[x − reach, x + reach] × [y_lo, y_hi]` (and possibly a little beyond: callers test
    /// exact distances), until `f` returns `true`; returns whether it did.
    pub fn any_in(
        &self,
        x: f64,
        reach: f64,
        y_lo: f64,
        y_hi: f64,
        mut f: impl FnMut(Entry) -> bool,
    ) -> bool {
        if self.top_row < 0 || y_hi < 0.0 {
            return false;
        }
        let r0 = self.row(y_lo);
        let r1 = self.row(y_hi).min(self.top_row);
        let c0 = ((x - reach) / self.cw).floor() as i64;
        let c1 = ((x + reach) / self.cw).floor() as i64;
        for kc in c0..=c1 {
            let col = kc.rem_euclid(self.ncols);
            let shift = kc.div_euclid(self.ncols) as f64 * self.width;
            for row in r0..=r1 {
                for e in &self.cells[self.index(row, col)] {
                    let mut e = *e;
                    e.disc.x += shift;
                    if f(e) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// [`Grid::any_in`] visiting every disc.
    pub fn for_each_in(&self, x: f64, reach: f64, y_lo: f64, y_hi: f64, mut f: impl FnMut(Entry)) {
        self.any_in(x, reach, y_lo, y_hi, |e| {
            f(e);
            false
        });
    }

    /// [`Grid::for_each_in`] over the square of half-side `reach` around `(x, y)`.
    pub fn for_each_near(&self, x: f64, y: f64, reach: f64, f: impl FnMut(Entry)) {
        self.for_each_in(x, reach, y - reach, y + reach, f)
    }

    /// Call `f` once for every disc (canonical x in `[0, L)`) whose centre lies in a row
    /// overlapping `[y_lo, y_hi]`.
    pub fn for_each_in_rows(&self, y_lo: f64, y_hi: f64, mut f: impl FnMut(Entry)) {
        if self.top_row < 0 || y_hi < 0.0 {
            return;
        }
        let r1 = self.row(y_hi).min(self.top_row);
        for row in self.row(y_lo)..=r1 {
            for col in 0..self.ncols {
                self.cells[self.index(row, col)].iter().for_each(|e| f(*e));
            }
        }
    }

    /// Visit rows from the one holding height `y_hi` down to the floor, over the columns
    /// covering `[x − reach, x + reach]`: `f(None, row_top)` at the start of each row (return
    /// `true` to stop), then `f(Some(image), row_top)` for each disc of that row.
    pub fn scan_down(
        &self,
        x: f64,
        reach: f64,
        y_hi: f64,
        mut f: impl FnMut(Option<Entry>, f64) -> bool,
    ) {
        if self.top_row < 0 {
            return;
        }
        let c0 = ((x - reach) / self.cw).floor() as i64;
        let c1 = ((x + reach) / self.cw).floor() as i64;
        for row in (0..=self.row(y_hi).min(self.top_row)).rev() {
            let row_top = (row + 1) as f64 * self.cw;
            if f(None, row_top) {
                return;
            }
            for kc in c0..=c1 {
                let col = kc.rem_euclid(self.ncols);
                let shift = kc.div_euclid(self.ncols) as f64 * self.width;
                for e in &self.cells[self.index(row, col)] {
                    let mut e = *e;
                    e.disc.x += shift;
                    f(Some(e), row_top);
                }
            }
        }
    }

    /// [`Grid::any_in`] over every row from height `y_lo` up.
    pub fn any_above(&self, x: f64, reach: f64, y_lo: f64, f: impl FnMut(Entry) -> bool) -> bool {
        self.any_in(x, reach, y_lo, self.top(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_across_the_periodic_edge() {
        let mut g = Grid::new(10.0, 1.0);
        g.insert(
            0,
            Disc {
                x: 0.2,
                y: 0.5,
                r: 0.5,
            },
        );
        g.insert(
            1,
            Disc {
                x: 9.9,
                y: 0.5,
                r: 0.5,
            },
        );
        let mut seen = Vec::new();
        g.for_each_near(10.0, 0.5, 0.5, |e| seen.push((e.id, e.disc.x)));
        seen.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(seen, vec![(0, 10.2), (1, 9.9)]);
        assert!(g.remove(
            1,
            Disc {
                x: 9.9,
                y: 0.5,
                r: 0.5
            }
        ));
        assert_eq!(g.len(), 1);
    }

    #[test]
    fn narrow_box_reports_every_image() {
        let mut g = Grid::new(2.0, 1.0);
        g.insert(
            0,
            Disc {
                x: 0.5,
                y: 0.5,
                r: 0.5,
            },
        );
        let mut xs = Vec::new();
        g.for_each_near(1.0, 0.5, 2.4, |e| xs.push(e.disc.x));
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs, vec![-1.5, 0.5, 2.5]);
    }
}
