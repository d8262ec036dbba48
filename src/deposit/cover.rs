//! A cover grid: one uniform grid over the periodic box in which every disc is listed in each
//! cell its bounding square overlaps. Built for the random protocol, whose queries are thin
//! regions (a vertical strip as wide as the falling disc, the band swept by a disc rolling on an
//! arc): a region meets a disc exactly when it meets one of the disc's cells, whatever the
//! disc's size, so a query near a small disc never wades through cells at the reach of the
//! largest one. Memory is compact: 4 bytes per cell, 12 per (disc, cell) listing, the discs
//! themselves.
//!
//! Queries return periodic *images* (as [`super::grid::Grid`] does): a disc is reported once per
//! image that meets the queried region, its x shifted by a multiple of the box width, so
//! callers work in one continuous frame whatever the query's x.

use super::grid::{self, floor, Entry};
use crate::geometry::Disc;

/// End of a cell's list.
const NIL: u32 = u32::MAX;

/// Listing flags: the disc's first column, its first (lowest) row, its top row.
const FIRST_COL: u8 = 1;
const FIRST_ROW: u8 = 2;
const TOP_ROW: u8 = 4;
/// Listing flags: the listed column lies one box width left (right) of the disc's canonical
/// columns, i.e. its bounding square crosses x = 0 (x = L).
const WRAP_LEFT: u8 = 8;
const WRAP_RIGHT: u8 = 16;

/// One listing of a disc in a cell.
#[derive(Clone, Copy, Debug)]
struct Link {
    /// The disc's id.
    id: u32,
    /// The next listing of the same cell (`NIL` at the end).
    next: u32,
    /// `FIRST_COL | FIRST_ROW | TOP_ROW | WRAP_*`.
    flags: u8,
}

/// The grid: cells `cw` wide, `ncols` across the box, rows added as the bed grows.
#[derive(Debug)]
pub struct CoverGrid {
    width: f64,
    ncols: i64,
    cw: f64,
    inv_cw: f64,
    /// Stored discs, by id (canonical x in `[0, L)`).
    discs: Vec<Disc>,
    /// First listing of each cell (row-major), `NIL` when empty.
    head: Vec<u32>,
    /// Rows of `head`.
    rows: i64,
    /// Listings, chained per cell.
    links: Vec<Link>,
    /// Per column, the highest disc top (`y + r`) listed there (−∞ when none).
    col_top: Vec<f64>,
}

impl CoverGrid {
    /// An empty grid over a box of width `width` with cells about `cell` wide (at most half
    /// the box), with room reserved for the discs of `diameters` (same unit).
    pub fn new(width: f64, cell: f64, diameters: &[f64]) -> Self {
        let ncols = ((width / cell).floor() as i64).max(2);
        let cw = width / ncols as f64;
        let listings = diameters
            .iter()
            .map(|d| ((d / cw).floor() as usize + 2).pow(2))
            .sum();
        Self {
            width,
            ncols,
            cw,
            inv_cw: 1.0 / cw,
            discs: Vec::with_capacity(diameters.len()),
            head: Vec::new(),
            rows: 0,
            links: Vec::with_capacity(listings),
            col_top: vec![f64::NEG_INFINITY; ncols as usize],
        }
    }

    /// Width of a cell (the box width over the number of columns).
    pub fn cell_width(&self) -> f64 {
        self.cw
    }

    /// Number of discs stored.
    pub fn len(&self) -> usize {
        self.discs.len()
    }

    /// Whether no disc is stored.
    pub fn is_empty(&self) -> bool {
        self.discs.is_empty()
    }

    fn row(&self, y: f64) -> i64 {
        floor(y * self.inv_cw).max(0)
    }

    fn col(&self, x: f64) -> i64 {
        floor(x * self.inv_cw)
    }

    /// Store a disc (centre x in `[0, L)`) under the next id, `len()`.
    pub fn insert(&mut self, disc: Disc) {
        let id = u32::try_from(self.discs.len()).expect("cover grid: more than 2^32 discs");
        self.discs.push(disc);
        let (a0, a1) = (self.col(disc.x - disc.r), self.col(disc.x + disc.r));
        let (b0, b1) = (self.row(disc.y - disc.r), self.row(disc.y + disc.r));
        if self.rows <= b1 {
            self.rows = b1 + 1;
            self.head.resize((self.rows * self.ncols) as usize, NIL);
        }
        let top = disc.y + disc.r;
        for kc in a0..=a1 {
            let col = kc.rem_euclid(self.ncols);
            let t = &mut self.col_top[col as usize];
            *t = t.max(top);
            let wrap = if kc < 0 {
                WRAP_LEFT
            } else if kc >= self.ncols {
                WRAP_RIGHT
            } else {
                0
            };
            let first_col = if kc == a0 { FIRST_COL } else { 0 };
            for row in b0..=b1 {
                let cell = (row * self.ncols + col) as usize;
                let flags = wrap
                    | first_col
                    | if row == b0 { FIRST_ROW } else { 0 }
                    | if row == b1 { TOP_ROW } else { 0 };
                let link = u32::try_from(self.links.len())
                    .ok()
                    .filter(|&l| l != NIL)
                    .expect("cover grid: more than 2^32 - 1 listings");
                self.links.push(Link {
                    id,
                    next: self.head[cell],
                    flags,
                });
                self.head[cell] = link;
            }
        }
    }

    /// The unwrapped columns `q0..=q1` as (column, lap): [`grid::columns`] of this grid.
    fn columns(&self, q0: i64, q1: i64) -> impl Iterator<Item = (i64, i64)> + Clone {
        grid::columns(q0, q1, self.ncols)
    }

    /// The listings of cell `(row, col)`, newest first, as (disc id, flags).
    fn listings(&self, row: i64, col: i64) -> impl Iterator<Item = (u32, u8)> + '_ {
        let mut link = self.head[(row * self.ncols + col) as usize];
        std::iter::from_fn(move || {
            (link != NIL).then(|| {
                let Link { id, next, flags } = self.links[link as usize];
                link = next;
                (id, flags)
            })
        })
    }

    /// Call `f` for every image listed in cell `(row, col)`, seen from lap `lap`, whose
    /// listing flags include all of `need`.
    fn visit(&self, row: i64, (col, lap): (i64, i64), need: u8, f: &mut impl FnMut(Entry)) {
        for (id, flags) in self.listings(row, col) {
            if flags & need == need {
                f(Entry {
                    id,
                    disc: self.image(id, lap, flags),
                });
            }
        }
    }

    /// The image of disc `id` listed with `flags` in a column seen from lap `lap`.
    fn image(&self, id: u32, lap: i64, flags: u8) -> Disc {
        // The listing's unwrapped column is col − L, col or col + L (never both flags).
        let lap = lap + i64::from(flags & WRAP_LEFT != 0) - i64::from(flags & WRAP_RIGHT != 0);
        let disc = self.discs[id as usize];
        Disc {
            x: disc.x + lap as f64 * self.width,
            ..disc
        }
    }

    /// Replace the contents of `out` with every image whose bounding square meets the
    /// rectangle `x × y` (edges included, up to rounding), each once: row by row from the
    /// bottom, cells left to right, newest listing first. Branch-free per listing (whether it
    /// is kept is not predictable): each is written to the end of `out`, and the tests decide
    /// only whether that slot stays.
    pub fn images_in_rect(&self, x: [f64; 2], y: [f64; 2], out: &mut Vec<Entry>) {
        out.clear();
        let p1 = self.row(y[1]).min(self.rows - 1);
        if y[1] < 0.0 || p1 < 0 {
            return;
        }
        let p0 = self.row(y[0]);
        let mid = [0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1])];
        let half = [0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])];
        let columns = self.columns(self.col(x[0]), self.col(x[1]));
        for row in p0..p1 + 1 {
            // Report each image in the first cell of the query that lists it.
            let need_row = if row == p0 { 0 } else { FIRST_ROW };
            for (i, (col, lap)) in columns.clone().enumerate() {
                let need = need_row | if i == 0 { 0 } else { FIRST_COL };
                for (id, flags) in self.listings(row, col) {
                    let disc = self.image(id, lap, flags);
                    let keep = (flags & need == need)
                        & ((disc.x - mid[0]).abs() <= disc.r + half[0])
                        & ((disc.y - mid[1]).abs() <= disc.r + half[1]);
                    let n = out.len();
                    out.push(Entry { id, disc });
                    out.truncate(n + usize::from(keep));
                }
            }
        }
    }

    /// Visit, row by row from the one holding height `y_hi` (lowered to the highest disc top
    /// over the strip) down to the floor, the images whose bounding squares meet the vertical
    /// strip `x[0] ≤ x ≤ x[1]`: `f(None, bound)` at the start of each row, where `bound` is a
    /// height that no disc top not yet reported reaches (∞ in the first row; return `true` to
    /// stop), then `f(Some(image), bound)` for each image first met in that row.
    pub fn scan_down(&self, x: [f64; 2], y_hi: f64, mut f: impl FnMut(Option<Entry>, f64) -> bool) {
        let columns = self.columns(self.col(x[0]), self.col(x[1]));
        let top = columns
            .clone()
            .map(|(col, _)| self.col_top[col as usize])
            .fold(f64::NEG_INFINITY, f64::max);
        let y_hi = y_hi.min(top);
        if y_hi < 0.0 {
            return;
        }
        let p1 = self.row(y_hi).min(self.rows - 1);
        for row in (0..p1 + 1).rev() {
            let bound = if row == p1 {
                f64::INFINITY
            } else {
                (row + 1) as f64 * self.cw * (1.0 + 1e-12)
            };
            if f(None, bound) {
                return;
            }
            let need_row = if row == p1 { 0 } else { TOP_ROW };
            for (i, c) in columns.clone().enumerate() {
                let need = need_row | if i == 0 { 0 } else { FIRST_COL };
                self.visit(row, c, need, &mut |e| {
                    f(Some(e), bound);
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn disc(x: f64, y: f64, r: f64) -> Disc {
        Disc { x, y, r }
    }

    fn ids_in(g: &CoverGrid, x: [f64; 2], y: [f64; 2]) -> Vec<(u32, f64)> {
        let mut found = Vec::new();
        g.images_in_rect(x, y, &mut found);
        let mut v: Vec<(u32, f64)> = found.iter().map(|e| (e.id, e.disc.x)).collect();
        v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    #[test]
    fn a_large_disc_is_reported_once_from_every_side() {
        let mut g = CoverGrid::new(10.0, 0.1, &[]);
        g.insert(disc(5.0, 0.5, 0.5));
        g.insert(disc(5.6, 0.05, 0.05));
        assert_eq!(ids_in(&g, [4.4, 5.7], [0.0, 2.0]), vec![(0, 5.0), (1, 5.6)]);
        assert_eq!(ids_in(&g, [5.45, 5.47], [0.4, 0.41]), vec![(0, 5.0)]);
        assert!(ids_in(&g, [6.0, 7.0], [0.0, 1.0]).is_empty());
    }

    #[test]
    fn images_across_the_periodic_edge() {
        let mut g = CoverGrid::new(10.0, 0.25, &[]);
        g.insert(disc(0.2, 0.5, 0.5));
        g.insert(disc(9.9, 0.5, 0.5));
        assert_eq!(
            ids_in(&g, [9.8, 10.1], [0.5, 0.5]),
            vec![(0, 10.2), (1, 9.9)]
        );
        assert_eq!(
            ids_in(&g, [-0.1, 0.1], [0.5, 0.5]),
            vec![(0, 0.2), (1, 9.9 - 10.0)]
        );
    }

    #[test]
    fn narrow_box_reports_every_image() {
        let mut g = CoverGrid::new(2.0, 0.5, &[]);
        g.insert(disc(0.5, 0.5, 0.5));
        let xs: Vec<f64> = ids_in(&g, [-1.1, 2.9], [0.5, 0.5])
            .into_iter()
            .map(|e| e.1)
            .collect();
        assert_eq!(xs, vec![-1.5, 0.5, 2.5]);
    }

    proptest! {
        /// `images_in_rect` reports exactly the images, each once, whose bounding squares meet
        /// the rectangle, as a scan of every image of every disc finds them, in boxes from
        /// under two cells wide (the columns wrap) to many.
        #[test]
        fn images_in_rect_are_every_image_meeting_the_rectangle(
            width in 1.5f64..12.0,
            cell in 0.1f64..1.0,
            discs in proptest::collection::vec((0.0f64..1.0, 0.0f64..6.0, 0.02f64..0.6), 1..40),
            (x0, w, y0, h) in (-3.0f64..15.0, 0.0f64..3.0, -1.0f64..7.0, 0.0f64..3.0),
        ) {
            let mut g = CoverGrid::new(width, cell, &[]);
            // Discs rest on or above the floor (centre at least a radius up).
            for &(u, y, r) in &discs {
                g.insert(disc(u * width, r + y, r));
            }
            let (x, y) = ([x0, x0 + w], [y0, y0 + h]);
            let (mid, half) = ([x0 + 0.5 * w, y0 + 0.5 * h], [0.5 * w, 0.5 * h]);
            let mut want = Vec::new();
            for (id, d) in g.discs.iter().enumerate() {
                for lap in -20..=20 {
                    let xi = d.x + lap as f64 * width;
                    // Away from the edges by more than rounding, so both tests agree.
                    let gap_x = (xi - mid[0]).abs() - (d.r + half[0]);
                    let gap_y = (d.y - mid[1]).abs() - (d.r + half[1]);
                    prop_assume!(gap_x.abs() > 1e-9 && gap_y.abs() > 1e-9);
                    if gap_x < 0.0 && gap_y < 0.0 {
                        want.push((id as u32, xi));
                    }
                }
            }
            want.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            prop_assert_eq!(ids_in(&g, x, y), want);
        }
    }

    #[test]
    fn scan_down_meets_each_disc_once_at_its_top_row() {
        let mut g = CoverGrid::new(10.0, 0.1, &[]);
        g.insert(disc(5.0, 0.5, 0.5));
        g.insert(disc(5.0, 1.2, 0.2));
        g.insert(disc(8.0, 0.2, 0.2));
        let mut seen = Vec::new();
        g.scan_down([4.95, 5.05], f64::INFINITY, |e, bound| {
            if let Some(e) = e {
                seen.push((e.id, bound));
            }
            false
        });
        assert_eq!(seen.len(), 2);
        assert_eq!(seen[0], (1, f64::INFINITY));
        assert_eq!(seen[1].0, 0);
        assert!((seen[1].1 - 1.1).abs() < 1e-9);
    }
}
