//! Reachability from above (SPEC §3, rule 3) by walking the boundary of free space.
//!
//! For a disc of radius `r`, the obstacles are the placed discs dilated by `r` and the floor
//! half-plane `y < r`. A point on the boundary of free space belongs to exactly one face; the
//! walk follows that face's boundary keeping the free side on its left (clockwise over
//! circles, `+x` along the floor). The face is the unbounded one exactly when its boundary holds
//! a point with a free vertical ray upward — the top of the highest dilated circle is such a
//! point, and the unbounded face's boundary is one curve — so the walk answers:
//! - [`Reach::Outer`] as soon as it passes a circle top (or a floor stretch) whose upward ray
//!   meets no obstacle;
//! - [`Reach::Pocket`] when it comes back to its start (a bounded face);
//! - [`Reach::Tunnel`] when it has gone once around the periodic box without such a point (a
//!   face that wraps around the box under a roof).
//!
//! Only the discs in the grid are obstacles. With the grid holding every disc that borders the
//! unbounded face (at the smallest radius), the answer is exact: discs that border only bounded
//! faces cannot change the unbounded face.

use super::circle::{self, Turn, TOP};
use super::grid::{Entry, Grid};
use crate::geometry::Disc;

/// Which face of free space a boundary point belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// The unbounded face: reachable from above.
    Outer,
    /// A bounded face.
    Pocket,
    /// A face that wraps around the periodic box below a roof.
    Tunnel,
}

/// A point on the boundary of free space where a walk starts.
#[derive(Clone, Copy, Debug)]
pub enum Start {
    /// On the dilated circle of disc `id` (image centre `disc`), at angle `theta`.
    Circle {
        /// Disc id.
        id: u32,
        /// The disc's image in the walk's frame.
        disc: Disc,
        /// Angle on the dilated circle.
        theta: f64,
    },
    /// On the floor line `y = r` at abscissa `x`.
    Floor {
        /// Abscissa in the walk's frame.
        x: f64,
    },
}

/// Boundary walker for one disc radius over one set of obstacles.
pub struct Walker<'a> {
    grid: &'a Grid,
    width: f64,
    r: f64,
    reach: f64,
}

fn same(e: &Entry, id: u32, d: &Disc) -> bool {
    e.id == id && (e.disc.x - d.x).abs() < 1e-9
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
        }
    }

    /// Whether the vertical ray up from `p` meets no dilated obstacle (other than the circle of
    /// disc `own` at image `own_disc`, on which `p` lies).
    pub fn free_up(&self, p: [f64; 2], own: Option<(u32, Disc)>) -> bool {
        let r = self.r;
        !self
            .grid
            .any_above(p[0], self.reach, p[1] - self.reach, |e| {
                if let Some((id, d)) = own {
                    if same(&e, id, &d) {
                        return false;
                    }
                }
                let big = e.disc.r + r;
                let dx = e.disc.x - p[0];
                dx.abs() < big && e.disc.y + (big * big - dx * dx).sqrt() > p[1]
            })
    }

    /// Whether some abscissa of `[xa, xb]` on the floor line has a free upward ray.
    fn floor_stretch_open(&self, xa: f64, xb: f64) -> bool {
        let r = self.r;
        let mut shadows = Vec::new();
        let half = 0.5 * (xb - xa);
        self.grid
            .for_each_in(xa + half, half + self.reach, 0.0, self.grid.top(), |e| {
                let big = e.disc.r + r;
                if e.disc.x + big > xa && e.disc.x - big < xb {
                    shadows.push((e.disc.x - big, e.disc.x + big));
                }
            });
        shadows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut covered = xa;
        for (lo, hi) in shadows {
            if lo >= covered {
                return true;
            }
            covered = covered.max(hi);
            if covered >= xb {
                return false;
            }
        }
        covered < xb
    }

    /// The first obstacle whose dilated circle crosses the floor line at an abscissa `> x`:
    /// the obstacle and that abscissa.
    fn next_on_floor(&self, x: f64) -> Option<(Entry, f64)> {
        let r = self.r;
        let span = self.width + 2.0 * self.reach;
        let mut best: Option<(Entry, f64)> = None;
        self.grid
            .for_each_in(x + 0.5 * span, 0.5 * span, 0.0, 2.0 * self.reach, |e| {
                if let Some(w) = circle::floor_exclusion(e.disc, r) {
                    let xl = e.disc.x - w;
                    if xl > x && best.is_none_or(|(_, b)| xl < b) {
                        best = Some((e, xl));
                    }
                }
            });
        best
    }

    /// Walk the boundary from `start`; the ids of the circles passed are appended to `visited`.
    pub fn walk(&self, start: Start, visited: &mut Vec<u32>) -> Reach {
        let r = self.r;
        let limit = 4 * self.grid.len() + 64;
        let x0 = match start {
            Start::Circle { disc, theta, .. } => circle::at([disc.x, disc.y], disc.r + r, theta)[0],
            Start::Floor { x } => x,
        };
        let mut pos = start;
        for step in 0..limit {
            match pos {
                Start::Circle { id, disc, theta } => {
                    visited.push(id);
                    let c = [disc.x, disc.y];
                    let big = disc.r + r;
                    let mut best = f64::INFINITY;
                    let mut next: Option<(Option<Entry>, f64)> = None;
                    self.grid.for_each_near(c[0], c[1], big + self.reach, |e| {
                        if same(&e, id, &disc) {
                            return;
                        }
                        let o = [e.disc.x, e.disc.y];
                        if let Some(a) =
                            circle::entry_angle(c, big, o, e.disc.r + r, Turn::Clockwise)
                        {
                            let d = circle::sweep(theta, a, Turn::Clockwise);
                            if d < best {
                                best = d;
                                next = Some((Some(e), a));
                            }
                        }
                    });
                    if let Some(a) = circle::floor_entry_angle(c, big, r, Turn::Clockwise) {
                        let d = circle::sweep(theta, a, Turn::Clockwise);
                        if d < best {
                            best = d;
                            next = Some((None, a));
                        }
                    }
                    let to_top = circle::sweep(theta, TOP, Turn::Clockwise);
                    let to_start = match start {
                        Start::Circle {
                            id: sid,
                            disc: sd,
                            theta: st,
                        } if step > 0 && sid == id && (sd.x - disc.x).abs() < 1e-9 => {
                            circle::sweep(theta, st, Turn::Clockwise)
                        }
                        _ => f64::INFINITY,
                    };
                    if to_top <= best
                        && to_top < to_start
                        && self.free_up(circle::at(c, big, TOP), Some((id, disc)))
                    {
                        return Reach::Outer;
                    }
                    if to_start <= best {
                        return Reach::Pocket;
                    }
                    let Some((obstacle, a)) = next else {
                        return Reach::Pocket;
                    };
                    let q = circle::at(c, big, a);
                    pos = match obstacle {
                        Some(e) => Start::Circle {
                            id: e.id,
                            disc: e.disc,
                            theta: (q[1] - e.disc.y).atan2(q[0] - e.disc.x),
                        },
                        None => Start::Floor { x: q[0] },
                    };
                }
                Start::Floor { x } => {
                    let next = self.next_on_floor(x);
                    let xb = next.map_or(x + self.width, |(_, xl)| xl);
                    if matches!(start, Start::Floor { .. }) && step > 0 && x <= x0 && x0 <= xb {
                        return Reach::Pocket;
                    }
                    if self.floor_stretch_open(x, xb) {
                        return Reach::Outer;
                    }
                    let Some((e, _)) = next else {
                        return Reach::Tunnel;
                    };
                    let s = (r - e.disc.y) / (e.disc.r + r);
                    pos = Start::Circle {
                        id: e.id,
                        disc: e.disc,
                        theta: std::f64::consts::PI - s.clamp(-1.0, 1.0).asin(),
                    };
                }
            }
            let x = match pos {
                Start::Circle { disc, theta, .. } => {
                    circle::at([disc.x, disc.y], disc.r + r, theta)[0]
                }
                Start::Floor { x } => x,
            };
            if (x - x0).abs() > self.width + 2.0 * self.reach {
                return Reach::Tunnel;
            }
        }
        Reach::Tunnel
    }
}
