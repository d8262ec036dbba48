//! A uniform grid of disc centres over the periodic box, growing upward with the bed: the
//! front of the potential-based protocol (one surface layer of discs, sparse at every radius).
//!
//! Cells are one largest diameter wide; every query says how far beyond a disc's own radius it
//! reaches (`extra`) and is widened by the largest radius. Rows are scanned only up to the
//! highest occupied row of the queried columns, so a vertical query above a valley costs the
//! local height of the bed, not that of its highest peak.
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

impl Entry {
    /// Whether this is disc `id` in the image at `at` (its x within 1e-9; another periodic
    /// image lies a box width away).
    pub fn is_image(&self, id: u32, at: &Disc) -> bool {
        self.id == id && (self.disc.x - at.x).abs() < 1e-9
    }

    /// Whether this and `other` are the same image of the same disc.
    pub fn same_image(&self, other: &Entry) -> bool {
        self.is_image(other.id, &other.disc)
    }
}

/// `⌊v⌋` as an integer (for |v| < 2^63).
#[inline]
pub(super) fn floor(v: f64) -> i64 {
    v.floor() as i64
}

/// The unwrapped columns `q0..=q1` of a periodic grid `ncols` wide as (column in
/// `[0, ncols)`, lap: how many box widths to add to x), without a division per column (clone
/// it to walk them again).
#[inline]
pub(super) fn columns(q0: i64, q1: i64, ncols: i64) -> impl Iterator<Item = (i64, i64)> + Clone {
    let (mut col, mut lap) = (q0.rem_euclid(ncols), q0.div_euclid(ncols));
    (q0..q1 + 1).map(move |_| {
        let here = (col, lap);
        col += 1;
        if col == ncols {
            (col, lap) = (0, lap + 1);
        }
        here
    })
}

/// Discs with radii up to `r_max` in cells `cw` wide, `ncols` across the box.
#[derive(Debug)]
pub struct Grid {
    r_max: f64,
    width: f64,
    ncols: i64,
    cw: f64,
    cells: Vec<Vec<Entry>>,
    top_row: i64,
    /// Highest row ever occupied in each column (−1: none).
    col_top: Vec<i64>,
    len: usize,
}

impl Grid {
    /// An empty grid over a box of width `width` for discs with radii up to `r_max`.
    pub fn new(width: f64, r_max: f64) -> Self {
        let ncols = ((width / (2.0 * r_max)).floor() as i64).max(1);
        Self {
            r_max,
            width,
            ncols,
            cw: width / ncols as f64,
            cells: Vec::new(),
            top_row: -1,
            col_top: vec![-1; ncols as usize],
            len: 0,
        }
    }

    /// The row of height `y` (0 below the floor). Truncation is the floor wherever it is
    /// not clamped to 0.
    fn row(&self, y: f64) -> i64 {
        ((y / self.cw) as i64).max(0)
    }

    /// The stored column of abscissa `x` in `[0, L)` (clamped to the box).
    fn col(&self, x: f64) -> i64 {
        ((x / self.cw) as i64).clamp(0, self.ncols - 1)
    }

    /// The unwrapped column of abscissa `x` (any sign).
    fn unwrapped_col(&self, x: f64) -> i64 {
        floor(x / self.cw)
    }

    /// The stored columns of the unwrapped columns `c0..=c1`, in order, each with its
    /// periodic shift of x (a multiple of the box width); clone it to walk them again.
    fn columns(&self, c0: i64, c1: i64) -> impl Iterator<Item = (usize, f64)> + Clone + '_ {
        columns(c0, c1, self.ncols).map(|(col, lap)| (col as usize, lap as f64 * self.width))
    }

    fn index(&self, row: i64, col: i64) -> usize {
        (row * self.ncols + col) as usize
    }

    /// Number of discs stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no disc is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// A height above every stored disc centre (0 when empty).
    pub fn top(&self) -> f64 {
        (self.top_row + 1) as f64 * self.cw
    }

    /// Store disc `id` (centre x in `[0, L)`).
    pub fn insert(&mut self, id: u32, disc: Disc) {
        let (row, col) = (self.row(disc.y), self.col(disc.x));
        let need = ((row + 1) * self.ncols) as usize;
        if self.cells.len() < need {
            self.cells.resize_with(need, Vec::new);
        }
        self.top_row = self.top_row.max(row);
        self.col_top[col as usize] = self.col_top[col as usize].max(row);
        let i = self.index(row, col);
        self.cells[i].push(Entry { id, disc });
        self.len += 1;
    }

    /// Remove disc `id`, stored with centre `disc`; returns whether it was there.
    pub fn remove(&mut self, id: u32, disc: Disc) -> bool {
        let i = self.index(self.row(disc.y), self.col(disc.x));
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

    /// Highest row occupied in the columns `cols` (`n` of them, as [`Grid::columns`] gives).
    fn top_in(&self, cols: impl Iterator<Item = (usize, f64)>, n: i64) -> i64 {
        if n >= self.ncols {
            return self.top_row;
        }
        cols.map(|(col, _)| self.col_top[col]).max().unwrap_or(-1)
    }

    fn scan(
        &self,
        row: i64,
        cols: impl Iterator<Item = (usize, f64)>,
        f: &mut impl FnMut(Entry) -> bool,
    ) -> bool {
        for (col, shift) in cols {
            for e in &self.cells[self.index(row, col as i64)] {
                let mut e = *e;
                e.disc.x += shift;
                if f(e) {
                    return true;
                }
            }
        }
        false
    }

    /// The cells that [`Grid::any_rect`] scans for the rectangle `x × y` widened by `extra`
    /// and the largest radius: the first unwrapped column `c0` with the columns from it (as
    /// [`Grid::columns`] gives them) and the rows `r0..=r1`; `None` when no stored disc can be
    /// there. Always inlined: left to the compiler, the queries that share it ran 1.7 % more
    /// instructions in all.
    #[inline(always)]
    fn cells_of(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        extra: f64,
    ) -> Option<(
        i64,
        impl Iterator<Item = (usize, f64)> + Clone + '_,
        [i64; 2],
    )> {
        let m = extra + self.r_max;
        if self.top_row < 0 || y[1] + m < 0.0 {
            return None;
        }
        let (c0, c1) = (self.unwrapped_col(x[0] - m), self.unwrapped_col(x[1] + m));
        let cols = self.columns(c0, c1);
        let r1 = self
            .row(y[1] + m)
            .min(self.top_in(cols.clone(), c1 - c0 + 1));
        Some((c0, cols, [self.row(y[0] - m), r1]))
    }

    /// Call `f` for every image of every disc whose centre lies within `extra` plus its own
    /// radius of the rectangle `x × y` (and possibly a little beyond: callers test exact
    /// distances), until `f` returns `true`; returns whether it did.
    pub fn any_rect(
        &self,
        x: [f64; 2],
        y: [f64; 2],
        extra: f64,
        mut f: impl FnMut(Entry) -> bool,
    ) -> bool {
        let Some((_, cols, [r0, r1])) = self.cells_of(x, y, extra) else {
            return false;
        };
        (r0..=r1).any(|row| self.scan(row, cols.clone(), &mut f))
    }

    /// [`Grid::any_rect`] visiting every disc.
    pub fn for_each_rect(&self, x: [f64; 2], y: [f64; 2], extra: f64, mut f: impl FnMut(Entry)) {
        self.any_rect(x, y, extra, |e| {
            f(e);
            false
        });
    }

    /// [`Grid::for_each_rect`] around the point `(x, y)`.
    pub fn for_each_near(&self, x: f64, y: f64, extra: f64, f: impl FnMut(Entry)) {
        self.for_each_rect([x, x], [y, y], extra, f)
    }

    /// [`Grid::any_rect`] around the point `(x, y)`, scanning the point's own cell first: a
    /// search that stops at its first hit (a blocker of a site) finds it there most often
    /// (1.6 % fewer instructions in all at L = 100 d_max, s = 0.97, 3·10^4 discs).
    pub fn any_near(&self, x: f64, y: f64, extra: f64, mut f: impl FnMut(Entry) -> bool) -> bool {
        let Some((c0, cols, [r0, r1])) = self.cells_of([x, x], [y, y], extra) else {
            return false;
        };
        let (row, col) = (self.row(y), self.unwrapped_col(x));
        let own = (r0..=r1).contains(&row);
        if own && self.scan(row, self.columns(col, col), &mut f) {
            return true;
        }
        (r0..=r1).any(|r| {
            let skip = if own && r == row { col - c0 } else { -1 };
            let others = cols.clone().enumerate().filter(|&(i, _)| i as i64 != skip);
            self.scan(r, others.map(|(_, c)| c), &mut f)
        })
    }

    /// Call `f` once for every disc (canonical x in `[0, L)`) whose centre lies within `extra`
    /// plus its radius of the band `y0 ≤ y ≤ y1`.
    pub fn for_each_in_band(&self, y0: f64, y1: f64, extra: f64, mut f: impl FnMut(Entry)) {
        if self.top_row < 0 {
            return;
        }
        let m = extra + self.r_max;
        let cols = self.columns(0, self.ncols - 1);
        for row in self.row(y0 - m)..=self.row(y1 + m).min(self.top_row) {
            self.scan(row, cols.clone(), &mut |e| {
                f(e);
                false
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Rows, columns and unwrapped columns are the floors of `y / cw` and `x / cw` (rows
        /// and columns clamped), on cell edges too.
        #[test]
        fn cells_are_floors(v in -300.0f64..300.0, on_edge in any::<bool>(), r_max in 0.01f64..2.0) {
            let g = Grid::new(100.0, r_max);
            let x = if on_edge { v.round() * g.cw } else { v * g.cw };
            let floor = (x / g.cw).floor() as i64;
            prop_assert_eq!(g.unwrapped_col(x), floor);
            prop_assert_eq!(g.row(x), floor.max(0));
            prop_assert_eq!(g.col(x), floor.clamp(0, g.ncols - 1));
        }
    }

    proptest! {
        /// `any_near`, which scans the point's own cell first, visits the images `any_rect`
        /// visits, each once, in boxes from under two cells wide (the columns wrap) to many.
        #[test]
        fn any_near_visits_what_any_rect_visits(
            width in 1.5f64..12.0,
            discs in proptest::collection::vec((0.0f64..1.0, 0.0f64..6.0, 0.05f64..0.5), 1..40),
            (qx, qy, extra) in (-3.0f64..15.0, -1.0f64..8.0, 0.0f64..2.0),
        ) {
            let mut g = Grid::new(width, 0.5);
            for (id, &(u, y, r)) in discs.iter().enumerate() {
                g.insert(id as u32, Disc { x: u * width, y, r });
            }
            let key = |e: Entry| (e.id, e.disc.x.to_bits());
            let (mut near, mut rect) = (Vec::new(), Vec::new());
            g.any_near(qx, qy, extra, |e| {
                near.push(key(e));
                false
            });
            g.for_each_rect([qx, qx], [qy, qy], extra, |e| rect.push(key(e)));
            near.sort_unstable();
            rect.sort_unstable();
            prop_assert_eq!(near, rect);
        }
    }

    #[test]
    fn images_across_the_periodic_edge() {
        let mut g = Grid::new(10.0, 0.5);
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
        g.for_each_near(10.0, 0.5, 0.0, |e| {
            if (e.disc.x - 10.0).abs() <= 0.5 {
                seen.push((e.id, e.disc.x));
            }
        });
        seen.sort_by_key(|a| a.0);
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
        let mut g = Grid::new(2.0, 0.5);
        g.insert(
            0,
            Disc {
                x: 0.5,
                y: 0.5,
                r: 0.5,
            },
        );
        let mut xs = Vec::new();
        g.for_each_near(1.0, 0.5, 1.9, |e| xs.push(e.disc.x));
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs, vec![-1.5, 0.5, 2.5]);
    }

    #[test]
    fn small_and_large_discs_are_found_and_removed() {
        let mut g = Grid::new(100.0, 0.5);
        g.insert(
            0,
            Disc {
                x: 50.0,
                y: 0.5,
                r: 0.5,
            },
        );
        g.insert(
            1,
            Disc {
                x: 50.6,
                y: 0.02,
                r: 0.02,
            },
        );
        g.insert(
            2,
            Disc {
                x: 53.0,
                y: 0.02,
                r: 0.02,
            },
        );
        let mut near = Vec::new();
        g.for_each_near(50.6, 0.02, 0.05, |e| near.push(e.id));
        near.sort_unstable();
        assert!(near.contains(&0) && near.contains(&1) && !near.contains(&2));
        assert!(g.remove(
            2,
            Disc {
                x: 53.0,
                y: 0.02,
                r: 0.02
            }
        ));
        assert!(!g.remove(
            2,
            Disc {
                x: 53.0,
                y: 0.02,
                r: 0.02
            }
        ));
    }

    /// Rows are cut at the highest occupied row of the queried columns, never below a disc.
    #[test]
    fn vertical_query_sees_the_highest_disc_of_its_columns() {
        let mut g = Grid::new(20.0, 0.5);
        let disc = |x, y| Disc { x, y, r: 0.5 };
        g.insert(0, disc(3.0, 0.5));
        g.insert(1, disc(3.2, 9.5));
        g.insert(2, disc(15.0, 30.5));
        let mut seen = Vec::new();
        g.for_each_rect([3.1, 3.1], [0.0, g.top()], 0.0, |e| seen.push(e.id));
        seen.sort_unstable();
        assert_eq!(seen, vec![0, 1]);
        assert!(!g.any_rect([19.9, 19.9], [0.0, g.top()], 0.0, |e| e.id == 2));
        assert!(g.any_rect([16.0, 16.0], [20.0, g.top()], 0.0, |e| e.id == 2));
    }
}
