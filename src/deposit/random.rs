//! The random protocol (SPEC §3): a disc dropped at a uniform x falls vertically, rolls
//! downhill on what it hits, and stops on the floor, on the floor plus one disc, or on two discs
//! by the two-contact stability rule.
//!
//! Where the SPEC's rule has no move — the pivot's downhill direction runs straight into the
//! other support, whose contact lies above the centre (a disc wedged under an overhang) — the
//! disc stays there: it cannot move without overlap. Such placements are counted
//! ([`RandomFall::wedged`]).
//!
//! Search: discs live in a [`CoverGrid`]; a fall scans the strip under the disc from the local
//! top down, a roll searches its arc chunk by chunk in travel order and stops at the first
//! chunk holding the best contact, whose listing also gives every disc touching the
//! rolling disc where it stops. Travel along a roll is measured in diamond angles
//! ([`circle::diamond`]), so the protocol calls no trigonometric function. Exact ties: a fall
//! takes the higher centre, then the left one; a roll the smaller id, a disc before the floor.

use super::circle::{self, Turn};
use super::cover::CoverGrid;
use super::grid::Entry;
use super::potential::Placement;
use crate::geometry::{Disc, PeriodicBox, Support};
use crate::rng::{self, PackRng};
use circle::{behind_start, diamond, SAME_POINT};
use std::f64::consts::FRAC_PI_8;

/// Most fall/roll steps for one disc before it is left where it is.
const MAX_STEPS: usize = 10_000;

/// Cell width of the cover grid in root-mean-square diameters. Wider cells mean fewer cells
/// per query (each cell's chain end is a mispredicted branch) but more listings to test;
/// 1.4–1.7 was the flat optimum of both counts (s = 0.97 and 0.5, 10^5 discs), 1.0 cost 2.5 %
/// more instructions and 13 % more mispredicted branches.
const CELL_PER_RMS_DIAMETER: f64 = 1.5;

/// Arc length, in cells, of each chunk of a roll searched at once.
const CHUNK_CELLS: f64 = 2.0;

/// Longest arc, as a diamond angle of travel (see [`diamond`]), screened by its chord: well
/// under a half turn, so the chord's normal stays long.
const CHORD_MAX_PSEUDO: f64 = 1.5;

/// Slack of the chord screen in radii of the rolled-on circle (times the normal's length): far
/// above rounding and above the [`SAME_POINT`] of entries just behind the start.
const CHORD_TOL: f64 = 1e-7;

/// Where a disc comes to rest: its centre and supports.
type Rest = ([f64; 2], [Option<Support>; 2]);

/// State of a random-protocol deposition.
#[derive(Debug)]
pub struct RandomFall {
    bx: PeriodicBox,
    grid: CoverGrid,
    /// Slack added to every query region (a length far below any disc, above rounding).
    margin: f64,
    /// Scratch list of the discs touching a resting position, with their distance from it
    /// when known.
    touching: Vec<(Entry, Option<f64>)>,
    /// Scratch list of the contact points of `touching`.
    contacts: Vec<[f64; 2]>,
    /// The images the last chunk query of a roll reported whose bounding squares meet its
    /// rectangle. That rectangle holds the chunk's arc widened by the rolling disc's radius
    /// plus `margin`, so these are a superset of the discs touching the rolling disc anywhere
    /// on that arc, hence at the contact the roll ends on.
    seen: Vec<Entry>,
    wedged: u64,
}

#[derive(Clone, Copy)]
enum Motion {
    Fall {
        x: f64,
        from_y: f64,
        skip: Option<Entry>,
    },
    Roll {
        on: Entry,
        /// Centre of the rolling disc, on `on`'s dilated circle.
        from: [f64; 2],
        turn: Turn,
    },
}

/// Chord screen of the arc of the circle `(0, big)` from direction `a` to direction `b` (unit
/// vectors, up to rounding, at most a half turn apart): `[nx, ny, |n|, t]` such that a circle
/// of radius `rho` around `o` (relative to the centre) with `n·o + rho |n| < t` lies wholly on
/// the centre's side of the chord, so it meets no point of the arc (nor any point just beyond
/// its ends).
fn chord(big: f64, a: [f64; 2], b: [f64; 2]) -> [f64; 4] {
    let n = [a[0] + b[0], a[1] + b[1]];
    let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
    let t = big * (1.0 + a[0] * b[0] + a[1] * b[1] - CHORD_TOL * len);
    [n[0], n[1], len, t]
}

/// Exact-tie order of first contacts in a fall: the higher centre, then the one further left.
fn higher_left(a: &Entry, b: &Entry) -> bool {
    a.disc.y > b.disc.y || (a.disc.y == b.disc.y && a.disc.x < b.disc.x)
}

/// Bounding box `[x0, x1, y0, y1]` of the arc of the circle `(c, big)` between the directions
/// `u` and `v` (unit vectors from `c`) that spans at most a quarter turn, either way round.
fn chunk_box(c: [f64; 2], big: f64, u: [f64; 2], v: [f64; 2]) -> [f64; 4] {
    let (p, q) = ([u[0] * big, u[1] * big], [v[0] * big, v[1] * big]);
    let mut b = [
        p[0].min(q[0]),
        p[0].max(q[0]),
        p[1].min(q[1]),
        p[1].max(q[1]),
    ];
    // A short arc reaches the circle's extreme in x (y) where it crosses the x (y) axis.
    if u[1] * v[1] <= 0.0 {
        if u[0] + v[0] > 0.0 {
            b[1] = big;
        } else {
            b[0] = -big;
        }
    }
    if u[0] * v[0] <= 0.0 {
        if u[1] + v[1] > 0.0 {
            b[3] = big;
        } else {
            b[2] = -big;
        }
    }
    [b[0] + c[0], b[1] + c[0], b[2] + c[1], b[3] + c[1]]
}

impl RandomFall {
    /// An empty bed of width `width` for the discs of `diameters` (same unit).
    pub fn new(width: f64, diameters: &[f64]) -> Self {
        let n = diameters.len();
        let d_max = diameters.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        let rms = (diameters.iter().map(|d| d * d).sum::<f64>() / n.max(1) as f64).sqrt();
        let cell = (CELL_PER_RMS_DIAMETER * rms).clamp(1e-6 * d_max, d_max);
        Self {
            bx: PeriodicBox::new(width),
            grid: CoverGrid::new(width, cell, diameters),
            margin: 1e-8 * d_max,
            touching: Vec::new(),
            contacts: Vec::new(),
            seen: Vec::new(),
            wedged: 0,
        }
    }

    /// Discs left where the stability rule had no move.
    pub fn wedged(&self) -> u64 {
        self.wedged
    }

    fn side(x: f64, cx: f64, rng: &mut PackRng) -> Turn {
        if x > cx || (x == cx && rng::uniform(rng) < 0.5) {
            Turn::Clockwise
        } else {
            Turn::CounterClockwise
        }
    }

    /// First contact of a disc of radius `r` falling at `x` from height `from_y`: the highest
    /// cap at or below `from_y` (exact ties: [`higher_left`]).
    fn fall(&self, x: f64, from_y: f64, skip: Option<Entry>, r: f64) -> Option<(Entry, f64)> {
        let mut best: Option<(Entry, f64)> = None;
        let limit = from_y + 1e-12 * (1.0 + from_y.abs().min(1e300));
        let m = self.margin;
        self.grid
            .scan_down([x - r - m, x + r + m], limit, |e, bound| {
                let Some(e) = e else {
                    return best.is_some_and(|(_, y)| y > bound + r + m);
                };
                if skip.is_some_and(|s| s.same_image(&e)) {
                    return false;
                }
                let big = e.disc.r + r;
                // No cap rises above `y + big`: one clearly below the best cannot win.
                if best.is_some_and(|(_, y)| e.disc.y + big + m < y) {
                    return false;
                }
                let dx = x - e.disc.x;
                if dx.abs() < big {
                    let cap = e.disc.y + (big * big - dx * dx).sqrt();
                    if cap <= limit
                        && best.is_none_or(|(b, y)| cap > y || (cap == y && higher_left(&e, &b)))
                    {
                        best = Some((e, cap));
                    }
                }
                false
            });
        best
    }

    /// Place a disc of radius `r`.
    pub fn place(&mut self, r: f64, rng: &mut PackRng) -> Placement {
        let x0 = rng::uniform(rng) * self.bx.width;
        let mut motion = Motion::Fall {
            x: x0,
            from_y: f64::INFINITY,
            skip: None,
        };
        let mut done = None;
        for _ in 0..MAX_STEPS {
            match motion {
                Motion::Fall { x, from_y, skip } => match self.fall(x, from_y, skip, r) {
                    Some((e, y)) if y > r => {
                        let turn = Self::side(x, e.disc.x, rng);
                        motion = Motion::Roll {
                            on: e,
                            from: [x, y],
                            turn,
                        };
                    }
                    _ => {
                        done = Some(([x, r], [Some(Support::Floor), None]));
                        break;
                    }
                },
                Motion::Roll { on, from, turn } => match self.roll(on, from, turn, r, rng) {
                    Ok(m) => motion = m,
                    Err(rest) => {
                        done = Some(rest);
                        break;
                    }
                },
            }
        }
        let (p, supports) = done.unwrap_or_else(|| {
            self.wedged += 1;
            match motion {
                Motion::Roll { on, from, .. } => (from, [Some(Support::Disc(on.id)), None]),
                Motion::Fall { x, .. } => ([x, r], [Some(Support::Floor), None]),
            }
        });
        let disc = Disc {
            x: self.bx.wrap(p[0]),
            y: p[1],
            r,
        };
        self.grid.insert(disc);
        Placement { disc, supports }
    }

    /// One roll on `on` from `from` (a point of its dilated circle above its equator): the next
    /// motion, or the resting position. The first contact along the way wins (exact ties:
    /// smallest id; a disc before the floor). Travel is measured in [`diamond`] angles from the
    /// start, without trigonometric calls.
    fn roll(
        &mut self,
        on: Entry,
        from: [f64; 2],
        turn: Turn,
        r: f64,
        rng: &mut PackRng,
    ) -> Result<Motion, Rest> {
        let c = [on.disc.x, on.disc.y];
        let big = on.disc.r + r;
        let ahead = match turn {
            Turn::Clockwise => -1.0,
            Turn::CounterClockwise => 1.0,
        };
        let at = |w: [f64; 2]| [c[0] + big * w[0], c[1] + big * w[1]];
        // Directions from `c` (unit vectors, up to rounding): the start, the equator on the side
        // of travel, and the point where the disc would meet the floor line.
        let start = [(from[0] - c[0]) / big, (from[1] - c[1]) / big];
        let equator = [-ahead, 0.0];
        let floor = circle::floor_entry_direction(c, big, r, turn);
        let t0 = diamond(start);
        let travel = |u: [f64; 2]| circle::diamond_sweep(t0, u, turn);
        // Travel to an end of reach: one a rounding error behind the start (the start a hair
        // below the floor line or the equator) is reached at once.
        let to_end = |u: [f64; 2]| match travel(u) {
            p if behind_start(p) => 0.0,
            p => p,
        };
        // The end of reach: the floor when the disc meets it before the equator, else the
        // equator.
        let to_equator = to_end(equator);
        let floor = floor
            .map(|f| (f, to_end(f)))
            .filter(|&(_, t)| t < to_equator);
        let (end, reach) = floor.unwrap_or((equator, to_equator));
        let m = r + self.margin;
        // The first contact found so far: its travel from the start (the end of reach while
        // there is none: nothing entered beyond it can come first), its direction, its disc.
        let (mut best, mut best_dir) = (reach, end);
        let mut hit: Option<Entry> = None;
        // Cheaper screen first: a disc wholly on the near side of the chord from the start to
        // the best cannot be entered before the best.
        let chord_to =
            |b: [f64; 2], best: f64| (best <= CHORD_MAX_PSEUDO).then(|| chord(big, start, b));
        let mut plane = chord_to(end, best);
        // Search the arc chunk by chunk in travel order, each chunk's band of reach `r`: a disc
        // entered within a chunk touches the rolling disc there, so once the best contact lies
        // in the chunks searched, no later chunk can beat it. A chunk turns by about
        // `CHUNK_CELLS` cells of arc (at most π/4): the rotation whose half-angle has tangent
        // `t`, in rational form.
        let t = (0.5 * CHUNK_CELLS * self.grid.cell_width() / big).min(FRAC_PI_8);
        let rot = [
            (1.0 - t * t) / (1.0 + t * t),
            ahead * 2.0 * t / (1.0 + t * t),
        ];
        let (mut u, mut s0) = (start, 0.0);
        loop {
            let v = [u[0] * rot[0] - u[1] * rot[1], u[0] * rot[1] + u[1] * rot[0]];
            // A chunk end that went past a full turn (travel wrapped) is past the end too.
            let (v, s1) = match travel(v) {
                p if p < reach && p > s0 => (v, p),
                _ => (end, reach),
            };
            let b = chunk_box(c, big, u, v);
            let (xs, ys) = ([b[0] - m, b[1] + m], [b[2] - m, b[3] + m]);
            // A disc whose bounding square misses the rectangle touches no point of the arc.
            self.grid.images_in_rect(xs, ys, &mut self.seen);
            for &e in &self.seen {
                let (o, big_o) = ([e.disc.x, e.disc.y], e.disc.r + r);
                // The disc rolled on (in every chunk's list), and the discs the chord screens
                // off: one branch for both tests (`|`), neither being predictable.
                let own = e.same_image(&on);
                let screened = plane.is_some_and(|[nx, ny, len, t]| {
                    nx * (o[0] - c[0]) + ny * (o[1] - c[1]) + big_o * len < t
                });
                if own | screened {
                    continue;
                }
                let Some(w) = circle::entry_direction(c, big, o, big_o, turn) else {
                    continue;
                };
                // An entry just behind the start is one the disc already touches (exact
                // contacts of equal discs land on such ties): it blocks the roll at once.
                let (ps, w) = match travel(w) {
                    p if behind_start(p) => (0.0, start),
                    p => (p, w),
                };
                if ps < best || (ps == best && hit.is_none_or(|h| e.id < h.id)) {
                    (best, best_dir, hit) = (ps, w, Some(e));
                    plane = chord_to(w, ps);
                }
            }
            if s1 >= reach || (hit.is_some() && best <= s1) {
                break;
            }
            (u, s0) = (v, s1);
        }
        let on_id = Some(Support::Disc(on.id));
        match (hit, floor) {
            (Some(k), _) => self.settle(at(best_dir), on, k, r, rng),
            (None, Some((f, _))) => Err(([at(f)[0], r], [on_id, Some(Support::Floor)])),
            (None, None) => {
                let q = at(end);
                Ok(Motion::Fall {
                    x: q[0],
                    from_y: q[1],
                    skip: Some(on),
                })
            }
        }
    }

    /// The disc touches `on` and `k` at `q` (and possibly more discs there, all among the
    /// images in `seen`: q lies on the arc of the roll's last chunk query): rest on a stable
    /// pair of its contacts, or pivot by the SPEC's rule and keep rolling.
    fn settle(
        &mut self,
        q: [f64; 2],
        on: Entry,
        k: Entry,
        r: f64,
        rng: &mut PackRng,
    ) -> Result<Motion, Rest> {
        let touching = &mut self.touching;
        touching.clear();
        touching.extend([(on, None), (k, None)]);
        for &e in &self.seen {
            let big = e.disc.r + r;
            let (dx, dy) = (e.disc.x - q[0], e.disc.y - q[1]);
            // Far from touching (beyond rounding): skip the exact test.
            let d2 = dx * dx + dy * dy;
            if !(d2 < (big * (1.0 + 2e-9)).powi(2) && d2 > (big * (1.0 - 2e-9)).powi(2)) {
                continue;
            }
            let d = d2.sqrt();
            if (d - big).abs() <= 1e-9 * big {
                match touching.iter_mut().find(|t| t.0.same_image(&e)) {
                    Some(t) => t.1 = Some(d),
                    None => touching.push((e, Some(d))),
                }
            }
        }
        // Images of one disc (a box narrower than a few discs) in x order, whatever order the
        // query reported them in.
        touching[2..].sort_by(|a, b| a.0.id.cmp(&b.0.id).then(a.0.disc.x.total_cmp(&b.0.disc.x)));
        let touching = &self.touching;
        self.contacts.clear();
        self.contacts.extend(touching.iter().map(|&(e, d)| match d {
            Some(d) => circle::contact_point_at(q, e.disc, d),
            None => circle::contact_point(q, e.disc),
        }));
        let contacts = &self.contacts;
        let support = |e: &Entry| Some(Support::Disc(e.id));
        for (i, ((a, _), ca)) in touching.iter().zip(contacts).enumerate() {
            for ((b, _), cb) in touching[i + 1..].iter().zip(&contacts[i + 1..]) {
                if circle::is_stable_on(q, *ca, *cb) {
                    return Err((q, [support(a), support(b)]));
                }
            }
        }
        let pivot = touching
            .iter()
            .zip(contacts)
            .filter(|(_, cp)| cp[1] < q[1])
            .map(|((e, _), cp)| ((cp[0] - q[0]).abs(), *e))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((_, pivot)) = pivot else {
            return Ok(Motion::Fall {
                x: q[0],
                from_y: q[1],
                skip: Some(on),
            });
        };
        let turn = Self::side(q[0], pivot.disc.x, rng);
        let pc = [pivot.disc.x, pivot.disc.y];
        let pbig = pivot.disc.r + r;
        // The pivot's roll is blocked at once by a disc it enters at the start.
        let t0 = diamond([(q[0] - pc[0]) / pbig, (q[1] - pc[1]) / pbig]);
        let blocker = touching.iter().map(|t| &t.0).find(|o| {
            let (oc, big_o) = ([o.disc.x, o.disc.y], o.disc.r + r);
            !o.same_image(&pivot)
                && circle::entry_direction(pc, pbig, oc, big_o, turn).is_some_and(|w| {
                    let p = circle::diamond_sweep(t0, w, turn);
                    p < SAME_POINT || behind_start(p)
                })
        });
        if let Some(o) = blocker {
            self.wedged += 1;
            return Err((q, [support(&pivot), support(o)]));
        }
        Ok(Motion::Roll {
            on: pivot,
            from: q,
            turn,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(x: f64, y: f64, r: f64) -> Disc {
        Disc { x, y, r }
    }

    /// One clockwise roll of a disc of radius `r` from `from` on `discs[0]`, among `discs`.
    fn roll_on_first(discs: &[Disc], from: [f64; 2], r: f64) -> Result<Motion, Rest> {
        let diameters: Vec<f64> = discs.iter().map(|d| 2.0 * d.r).chain([2.0 * r]).collect();
        let mut fall = RandomFall::new(10.0, &diameters);
        for &d in discs {
            fall.grid.insert(d);
        }
        let on = Entry {
            id: 0,
            disc: discs[0],
        };
        fall.roll(on, from, Turn::Clockwise, r, &mut rng::from_seed(1))
    }

    /// A roll that starts a rounding error below the equator of the disc it rolls on (the end
    /// of its reach just behind the start) leaves it at once, instead of going round the disc
    /// into the one on top of it.
    #[test]
    fn a_start_just_below_the_equator_falls_at_once() {
        let (r, low) = (0.5, disc(5.0, 0.5, 0.5));
        let from = [low.x + (low.r + r), low.y - 1e-13];
        match roll_on_first(&[low, disc(5.0, 1.5, 0.5)], from, r) {
            Ok(Motion::Fall { x, from_y, skip }) => {
                assert_eq!((x, from_y), (6.0, 0.5));
                assert!(skip.is_some_and(|s| s.id == 0));
            }
            Ok(Motion::Roll { on, .. }) => panic!("rolls on to disc {}", on.id),
            Err((p, supports)) => panic!("rests at {p:?} on {supports:?}"),
        }
    }

    /// A roll that starts a rounding error past the point where it meets the floor line rests
    /// on the floor there, instead of going round under the small disc it rolls on into the
    /// disc on its left.
    #[test]
    fn a_start_just_below_the_floor_line_rests_at_once() {
        let (r, small) = (0.5, disc(5.0, 0.1, 0.1));
        let big = small.r + r;
        let s = (r - small.y) / big - 1e-13;
        let from = [small.x + big * (1.0 - s * s).sqrt(), small.y + big * s];
        match roll_on_first(&[small, disc(4.5, 0.3, 0.3)], from, r) {
            Err((p, supports)) => {
                assert!((p[0] - from[0]).abs() < 1e-9 && p[1] == r, "{p:?}");
                assert_eq!(supports, [Some(Support::Disc(0)), Some(Support::Floor)]);
            }
            Ok(Motion::Roll { on, .. }) => panic!("rolls on to disc {}", on.id),
            Ok(Motion::Fall { x, from_y, .. }) => panic!("falls from ({x}, {from_y})"),
        }
    }
}
