//! Reachability from above (SPEC §3, rule 3) by walking the boundary of free space.
//!
//! For a disc of radius `r`, the obstacles are the placed discs dilated by `r` and the floor
//! half-plane `y < r`. A point on the boundary of free space belongs to exactly one face; the
//! walk follows that face's boundary keeping the free side on its left (clockwise over
//! circles, `+x` along the floor). The face is the unbounded one exactly when its boundary holds
//! a point with a free vertical ray upward — the top of the highest dilated circle is such a
//! point, and the unbounded face's boundary is one curve — so the walk answers:
//! - [`Reach::Outer`] as soon as it passes a circle top (or a floor stretch) whose upward ray
//!   meets no obstacle, or when it starts on the upper half of a circle with a free upward ray
//!   (leaving that circle upward, the ray is free of it too);
//! - [`Reach::Pocket`] when it comes back to its start (a bounded face);
//! - [`Reach::Tunnel`] when it has gone once around the periodic box without such a point (a
//!   face that wraps around the box under a roof);
//! - [`Reach::Known`] when it passes a point known to lie on a bounded face at the smallest
//!   radius (see [`Walker::with_bounded`]).
//!
//! Only the discs in the grid are obstacles. With the grid holding every disc that borders the
//! unbounded face (at the smallest radius), the answer is exact: discs that border only bounded
//! faces cannot change the unbounded face.

use super::circle::{self, Turn};
use super::grid::{Entry, Grid};
use crate::geometry::Disc;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

/// Which face of free space a boundary point belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// The unbounded face: reachable from above.
    Outer,
    /// A bounded face.
    Pocket,
    /// A face that wraps around the periodic box below a roof.
    Tunnel,
    /// A face with a point known to lie on a bounded face at the smallest radius: not the
    /// unbounded one.
    Known,
}

/// Diamond angles ([`circle::diamond`]) on discs' dilated circles at the smallest radius, by
/// disc id, known to lie on bounded faces (a fast non-cryptographic hash of the id: looked up
/// at every walk step; two angles kept inline, as most discs have no more).
pub type Bounded = FxHashMap<u32, SmallVec<[f64; 2]>>;

/// A point on the boundary of free space where a walk starts.
#[derive(Clone, Copy, Debug)]
pub enum Start {
    /// On the dilated circle of disc `id` (image centre `disc`), in direction `dir` from its
    /// centre.
    Circle {
        /// Disc id.
        id: u32,
        /// The disc's image in the walk's frame.
        disc: Disc,
        /// Direction from the centre (any length but zero).
        dir: [f64; 2],
    },
    /// On the floor line `y = r` at abscissa `x`.
    Floor {
        /// Abscissa in the walk's frame.
        x: f64,
    },
}

/// The next obstacle a boundary walk enters (`None`: the floor) and the direction, from the
/// centre of the circle it walks on, of the point where it enters.
type Ahead = (Option<Entry>, [f64; 2]);

/// Boundary walker for one disc radius over one set of obstacles.
pub struct Walker<'a> {
    grid: &'a Grid,
    width: f64,
    r: f64,
    reach: f64,
    bounded: Option<&'a Bounded>,
}

impl<'a> Walker<'a> {
    /// A walker for a disc of radius `r` among the discs of `grid` (box width `width`, largest
    /// disc radius `r_max`).
    pub fn new(grid: &'a Grid, width: f64, r: f64, r_max: f64) -> Self {
        Self {
            grid,
            width,
            r,
            reach: r_max + r,
            bounded: None,
        }
    }

    /// This walker, also answering [`Reach::Known`] as soon as it passes one of the points of
    /// `bounded`. Sound for any radius `r ≥ r_min`: a free point in direction θ on a disc's
    /// dilated circle at `r` reaches the point in direction θ at `r_min` by a radial segment
    /// that a disc of radius `r_min` sweeps inside the disc of radius `r`, so if the first were
    /// reachable from above at `r`, the second would be at `r_min`; and a bounded face only
    /// ever shrinks or splits into bounded faces, so a point once on one never borders the
    /// unbounded face again.
    pub fn with_bounded(self, bounded: &'a Bounded) -> Self {
        Self {
            bounded: Some(bounded),
            ..self
        }
    }

    /// Whether a known bounded point of disc `id` lies on the stretch of its dilated circle
    /// from diamond angle `from` clockwise by the diamond length `len`.
    fn passes_known(&self, id: u32, from: f64, len: f64) -> bool {
        self.bounded
            .and_then(|b| b.get(&id))
            .is_some_and(|known| known.iter().any(|&k| circle::diamond_ccw(k, from) < len))
    }

    /// Whether the vertical ray up from `p` meets no dilated obstacle (other than the circle of
    /// disc `own` at image `own_disc`, on which `p` lies).
    pub fn free_up(&self, p: [f64; 2], own: Option<(u32, Disc)>) -> bool {
        let r = self.r;
        !self
            .grid
            .any_rect([p[0], p[0]], [p[1], self.grid.top()], r, |e| {
                if let Some((id, d)) = own {
                    if e.is_image(id, &d) {
                        return false;
                    }
                }
                let big = e.disc.r + r;
                let dx = e.disc.x - p[0];
                dx.abs() < big && e.disc.y + (big * big - dx * dx).sqrt() > p[1]
            })
    }

    /// Whether some abscissa of `[xa, xb]` on the floor line has a free upward ray.
    pub fn floor_stretch_open(&self, xa: f64, xb: f64) -> bool {
        self.floor_stretch_free(xa, xb).is_some()
    }

    /// An abscissa of `[xa, xb]` on the floor line whose upward ray is free, if any.
    pub fn floor_stretch_free(&self, xa: f64, xb: f64) -> Option<f64> {
        let r = self.r;
        let mut shadows = Vec::new();
        self.grid
            .for_each_rect([xa, xb], [0.0, self.grid.top()], r, |e| {
                let big = e.disc.r + r;
                if e.disc.x + big > xa && e.disc.x - big < xb {
                    shadows.push((e.disc.x - big, e.disc.x + big));
                }
            });
        shadows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut covered = xa;
        for (lo, hi) in shadows {
            if lo >= covered {
                return Some(covered);
            }
            covered = covered.max(hi);
            if covered >= xb {
                return None;
            }
        }
        (covered < xb).then_some(covered)
    }

    /// The first obstacle whose dilated circle crosses the floor line at an abscissa `> x`:
    /// the obstacle and that abscissa. Searched in windows of growing width from `x`.
    fn next_on_floor(&self, x: f64) -> Option<(Entry, f64)> {
        let r = self.r;
        let step = 2.0 * self.reach;
        let mut best: Option<(Entry, f64)> = None;
        let mut from = x;
        while from < x + self.width + step {
            let to = from + step;
            self.grid.for_each_rect([from, to], [0.0, r], r, |e| {
                if let Some(w) = circle::floor_exclusion(e.disc, r) {
                    let xl = e.disc.x - w;
                    if xl > x && best.is_none_or(|(_, b)| xl < b) {
                        best = Some((e, xl));
                    }
                }
            });
            if best.is_some_and(|(_, b)| b <= to) {
                break;
            }
            from = to;
        }
        best
    }

    /// Where the boundary walked clockwise on the dilated circle of disc `id` (image `disc`)
    /// from diamond angle `t0` first enters another obstacle: the travel to it (a diamond
    /// angle; ∞ when nothing lies ahead) and the obstacle (`None`: the floor) with the
    /// direction of the entry point from `disc`'s centre.
    #[inline(always)]
    fn next_entry(&self, id: u32, disc: Disc, t0: f64) -> (f64, Option<Ahead>) {
        let r = self.r;
        let c = [disc.x, disc.y];
        let big = disc.r + r;
        let mut travel = f64::INFINITY;
        let mut next: Option<Ahead> = None;
        self.grid.for_each_near(c[0], c[1], big + r, |e| {
            if e.is_image(id, &disc) {
                return;
            }
            let o = [e.disc.x, e.disc.y];
            if let Some(w) = circle::entry_direction(c, big, o, e.disc.r + r, Turn::Clockwise) {
                let d = circle::diamond_sweep(t0, w, Turn::Clockwise);
                if d < travel {
                    travel = d;
                    next = Some((Some(e), w));
                }
            }
        });
        if let Some(w) = circle::floor_entry_direction(c, big, r, Turn::Clockwise) {
            let d = circle::diamond_sweep(t0, w, Turn::Clockwise);
            if d < travel {
                travel = d;
                next = Some((None, w));
            }
        }
        (travel, next)
    }

    /// The point of disc `disc`'s dilated circle in direction `w` (a unit vector from its
    /// centre): where the walk leaves it for the next obstacle.
    fn point_on(&self, disc: Disc, w: [f64; 2]) -> [f64; 2] {
        let big = disc.r + self.r;
        [disc.x + big * w[0], disc.y + big * w[1]]
    }

    /// The circles of one period of the unbounded face's boundary, walked clockwise (to the
    /// right) from the top of the dilated circle of disc `id` (image `disc`), which must be the
    /// highest: `visit(id, image)` for each circle entered in turn, the last being `disc`'s
    /// image one box width to the right. Every free site reachable from above lies on this
    /// boundary, where two of its circles meet. `false` when the walk stops before: the
    /// boundary runs onto the floor, or the walk exceeds its step limit.
    pub fn outer_boundary(&self, id: u32, disc: Disc, mut visit: impl FnMut(u32, Disc)) -> bool {
        let limit = 4 * self.grid.len() + 64;
        let (mut on, mut image, mut t0) = (id, disc, circle::TOP);
        for _ in 0..limit {
            let (_, next) = self.next_entry(on, image, t0);
            let Some((Some(e), w)) = next else {
                return false;
            };
            visit(e.id, e.disc);
            if e.id == id && (e.disc.x - disc.x - self.width).abs() < 1e-9 * self.width {
                return true;
            }
            let q = self.point_on(image, w);
            (on, image, t0) = (
                e.id,
                e.disc,
                circle::diamond([q[0] - e.disc.x, q[1] - e.disc.y]),
            );
        }
        false
    }

    /// Walk the boundary from `start`; `visit(id, t)` for each circle passed, with its id and
    /// the diamond angle of the middle of the stretch walked on it.
    pub fn walk(&self, start: Start, visit: impl FnMut(u32, f64)) -> Reach {
        self.walk_in(start, visit, |_, _| {})
    }

    /// [`Walker::walk`] recording no circles, returning instead an abscissa range `[x0, x1]`
    /// (walk frame) that holds every point of the path walked.
    pub fn walk_span(&self, start: Start) -> (Reach, [f64; 2]) {
        let mut span = [f64::INFINITY, f64::NEG_INFINITY];
        let reach = self.walk_in(
            start,
            |_, _| {},
            |x0, x1| span = [span[0].min(x0), span[1].max(x1)],
        );
        (reach, span)
    }

    /// The walk: `visit(id, t)` for each circle passed (its id and the diamond angle of the
    /// middle of the stretch walked on it), `widen(x0, x1)` for abscissa ranges that together
    /// hold every point of the path walked.
    fn walk_in(
        &self,
        start: Start,
        mut visit: impl FnMut(u32, f64),
        mut widen: impl FnMut(f64, f64),
    ) -> Reach {
        let r = self.r;
        let limit = 4 * self.grid.len() + 64;
        let x0 = match start {
            Start::Circle { id, disc, dir } => {
                let scale = (disc.r + r) / (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
                let p = [disc.x + scale * dir[0], disc.y + scale * dir[1]];
                if dir[1] > 0.0 {
                    widen(p[0], p[0]);
                    if self.free_up(p, Some((id, disc))) {
                        return Reach::Outer;
                    }
                }
                p[0]
            }
            Start::Floor { x } => x,
        };
        let mut pos = start;
        for step in 0..limit {
            let x = match pos {
                Start::Circle { id, disc, dir } => {
                    let c = [disc.x, disc.y];
                    let big = disc.r + r;
                    widen(c[0] - big, c[0] + big);
                    // Travel along the circle is measured in diamond angles, so a step calls no
                    // trigonometric function.
                    let t0 = circle::diamond(dir);
                    let (travel, next) = self.next_entry(id, disc, t0);
                    let len = travel.min(4.0);
                    visit(id, t0 - 0.5 * len);
                    let to_top = circle::diamond_ccw(circle::TOP, t0);
                    let to_start = match start {
                        Start::Circle {
                            id: sid,
                            disc: sd,
                            dir: start_dir,
                        } if step > 0 && sid == id && (sd.x - disc.x).abs() < 1e-9 => {
                            // Arriving a rounding error past the start is arriving at it.
                            match circle::diamond_sweep(t0, start_dir, Turn::Clockwise) {
                                d if circle::behind_start(d) => 0.0,
                                d => d,
                            }
                        }
                        _ => f64::INFINITY,
                    };
                    if to_top <= travel
                        && to_top < to_start
                        && self.free_up(circle::top(c, big), Some((id, disc)))
                    {
                        return Reach::Outer;
                    }
                    if to_start <= travel {
                        return Reach::Pocket;
                    }
                    if self.passes_known(id, t0, len) {
                        return Reach::Known;
                    }
                    let Some((obstacle, w)) = next else {
                        return Reach::Pocket;
                    };
                    let q = self.point_on(disc, w);
                    pos = match obstacle {
                        Some(e) => Start::Circle {
                            id: e.id,
                            disc: e.disc,
                            dir: [q[0] - e.disc.x, q[1] - e.disc.y],
                        },
                        None => Start::Floor { x: q[0] },
                    };
                    q[0]
                }
                Start::Floor { x } => {
                    let next = self.next_on_floor(x);
                    let xb = next.map_or(x + self.width, |(_, xl)| xl);
                    widen(x, xb);
                    let slack = 1e-9 * self.width;
                    if matches!(start, Start::Floor { .. })
                        && step > 0
                        && x <= x0 + slack
                        && x0 <= xb
                    {
                        return Reach::Pocket;
                    }
                    if self.floor_stretch_open(x, xb) {
                        return Reach::Outer;
                    }
                    let Some((e, xl)) = next else {
                        return Reach::Tunnel;
                    };
                    // Onto the obstacle's circle where it crosses the floor line on its left
                    // side (where travel along it counter-clockwise would go below the line),
                    // or at its bottom or top when rounding put it a hair off the line.
                    let c = [e.disc.x, e.disc.y];
                    let dir =
                        circle::floor_entry_direction(c, e.disc.r + r, r, Turn::CounterClockwise)
                            .unwrap_or([0.0, (r - e.disc.y).signum()]);
                    pos = Start::Circle {
                        id: e.id,
                        disc: e.disc,
                        dir,
                    };
                    xl
                }
            };
            if (x - x0).abs() > self.width + 2.0 * self.reach {
                return Reach::Tunnel;
            }
        }
        Reach::Tunnel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(discs: &[Disc], width: f64) -> Grid {
        let mut g = Grid::new(width, 0.5);
        for (i, d) in discs.iter().enumerate() {
            g.insert(i as u32, *d);
        }
        g
    }

    #[test]
    fn open_floor_and_exposed_tops_are_outer() {
        let discs = [
            Disc {
                x: 50.0,
                y: 0.5,
                r: 0.5,
            },
            Disc {
                x: 50.9,
                y: 0.02,
                r: 0.02,
            },
        ];
        let g = grid(&discs, 100.0);
        let w = Walker::new(&g, 100.0, 0.01, 0.5);
        assert_eq!(w.walk(Start::Floor { x: 10.0 }, |_, _| {}), Reach::Outer);
        let start = Start::Circle {
            id: 0,
            disc: discs[0],
            dir: [-1.0, 1.0],
        };
        assert_eq!(w.walk(start, |_, _| {}), Reach::Outer);
        assert!(w.free_up([50.0, 1.01], Some((0, discs[0]))));
        assert!(!w.free_up([50.0, 0.2], None));
    }

    /// A floor pocket closed by a small disc against the bulge of a large one (seen in a
    /// s = 0.97 bed): the walk must come back to its start and say so in a few steps.
    #[test]
    fn floor_pocket_is_closed_quickly() {
        let discs = [
            Disc {
                x: 6.877726307954101,
                y: 0.00962642096410215,
                r: 0.00962642096410215,
            },
            Disc {
                x: 6.955662642933457,
                y: 0.05069299036429161,
                r: 0.05069299036429161,
            },
        ];
        let r = 0.014274235145575392;
        let g = grid(&discs, 100.0);
        let w = Walker::new(&g, 100.0, r, 0.5);
        let x0 = discs[0].x + circle::floor_exclusion(discs[0], r).unwrap();
        let mut visited = Vec::new();
        assert_eq!(
            w.walk(Start::Floor { x: x0 }, |id, t| visited.push((id, t))),
            Reach::Pocket
        );
        assert!(visited.len() <= 4, "{visited:?}");
    }

    /// A row of four touching discs across a periodic box 4 wide: one period of the boundary
    /// from the top of disc 0 meets discs 1, 2, 3 and disc 0's image one width to the right.
    /// With a gap between two of them wide enough for the disc, the boundary runs onto the
    /// floor and the walk says so.
    #[test]
    fn the_outer_boundary_is_one_period_of_circles() {
        let row =
            |xs: &[f64]| -> Vec<Disc> { xs.iter().map(|&x| Disc { x, y: 0.5, r: 0.5 }).collect() };
        let discs = row(&[0.5, 1.5, 2.5, 3.5]);
        let g = grid(&discs, 4.0);
        let w = Walker::new(&g, 4.0, 0.1, 0.5);
        let mut met = Vec::new();
        assert!(w.outer_boundary(0, discs[0], |id, d| met.push((id, d.x))));
        assert_eq!(met, vec![(1, 1.5), (2, 2.5), (3, 3.5), (0, 4.5)]);
        let discs = row(&[0.5, 2.5]);
        let g = grid(&discs, 4.0);
        let w = Walker::new(&g, 4.0, 0.1, 0.5);
        assert!(!w.outer_boundary(0, discs[0], |_, _| {}));
    }

    /// A ring of eight discs whose gaps a disc of radius 0.05 cannot pass: its inside is a
    /// pocket. Once one point of it is known, a walk from elsewhere inside stops there; walks
    /// outside are not affected.
    #[test]
    fn a_known_bounded_point_ends_the_walk() {
        let (cx, cy, ring) = (50.0, 3.0, 1.35);
        let discs: Vec<Disc> = (0..8)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 8.0;
                Disc {
                    x: cx + ring * a.cos(),
                    y: cy + ring * a.sin(),
                    r: 0.5,
                }
            })
            .collect();
        let g = grid(&discs, 100.0);
        let w = Walker::new(&g, 100.0, 0.05, 0.5);
        let inside = |i: usize| Start::Circle {
            id: i as u32,
            disc: discs[i],
            dir: [cx - discs[i].x, cy - discs[i].y],
        };
        let mut visited = Vec::new();
        assert_eq!(
            w.walk(inside(0), |id, t| visited.push((id, t))),
            Reach::Pocket
        );
        // Every disc of the ring once, then the start's own disc again.
        assert_eq!(visited.len(), 9, "{visited:?}");
        let mut bounded = Bounded::default();
        let (id, th) = visited.iter().copied().find(|&(id, _)| id == 4).unwrap();
        bounded.insert(id, smallvec::smallvec![th]);
        let w = w.with_bounded(&bounded);
        let mut again = Vec::new();
        assert_eq!(w.walk(inside(2), |id, t| again.push((id, t))), Reach::Known);
        assert!(again.len() <= 3, "{again:?}");
        assert_eq!(again.last().map(|v| v.0), Some(4));
        let top = Start::Circle {
            id: 2,
            disc: discs[2],
            dir: [0.0, 1.0],
        };
        assert_eq!(w.walk(top, |_, _| {}), Reach::Outer);
        let outside = Start::Circle {
            id: 4,
            disc: discs[4],
            dir: [-1.0, 0.0],
        };
        assert_eq!(w.walk(outside, |_, _| {}), Reach::Outer);
    }
}
