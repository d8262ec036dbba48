//! Exact circle geometry of deposition: the site of a disc resting on two discs, the SPEC's
//! two-contact stability rule, and where an arc of a dilated circle first enters another
//! dilated circle or the floor.
//!
//! A placed disc of radius `r_l` "dilated by r" is the circle of radius `r_l + r` around its
//! centre: the centre of a new disc of radius `r` touches the disc exactly on that circle.
//! Angles are measured counter-clockwise from +x, in radians; the engines compare directions by
//! their [`diamond`] angles instead, which need no trigonometric function.

use crate::geometry::Disc;
use std::f64::consts::TAU;

/// The centre of a disc of radius `r` touching both `a` and `b` from above: the intersection of
/// their circles dilated by `r` on the upper side of the line from the left centre to the right
/// one. `None` when the dilated circles do not cross or the centres are vertically aligned (no
/// stable site). Symmetric in `a`, `b` bit for bit.
pub fn pair_site(a: Disc, b: Disc, r: f64) -> Option<[f64; 2]> {
    PairFrame::new(a, b)?.site(r)
}

/// What [`pair_site`] computes once for a pair, whatever the radius: the left disc and the unit
/// vector to the right one. Sites from it are bit for bit those of [`pair_site`].
#[derive(Clone, Copy, Debug)]
pub struct PairFrame {
    left: Disc,
    right_r: f64,
    d2: f64,
    axis: PairAxis,
}

/// The part of a [`PairFrame`] that costs a square root and two divisions: the distance
/// between the two centres and the unit vector from the left one to the right one. A pair
/// whose frame is needed at every test keeps it ([`PairFrame::with_axis`]).
#[derive(Clone, Copy, Debug)]
pub struct PairAxis {
    d: f64,
    u: [f64; 2],
}

/// Discs `a`, `b`, the left one first, and the vector from its centre to the other's.
fn left_first(a: Disc, b: Disc) -> (Disc, Disc, [f64; 2]) {
    // Which disc of a pair lies left is not predictable: a conditional move, not a branch.
    let swap = b.x < a.x;
    let (a, b) = (
        std::hint::select_unpredictable(swap, b, a),
        std::hint::select_unpredictable(swap, a, b),
    );
    (a, b, [b.x - a.x, b.y - a.y])
}

impl PairAxis {
    /// The axis of discs `a`, `b`; `None` when their centres are vertically aligned.
    pub fn new(a: Disc, b: Disc) -> Option<Self> {
        let (_, _, [ex, ey]) = left_first(a, b);
        if ex <= 0.0 {
            return None;
        }
        let d = (ex * ex + ey * ey).sqrt();
        Some(Self {
            d,
            u: [ex / d, ey / d],
        })
    }
}

impl PairFrame {
    /// The frame of discs `a`, `b`; `None` when their centres are vertically aligned.
    pub fn new(a: Disc, b: Disc) -> Option<Self> {
        Some(Self::with_axis(a, b, PairAxis::new(a, b)?))
    }

    /// The frame of discs `a`, `b` from their axis (`PairAxis::new(a, b)`): bit for bit
    /// [`PairFrame::new`].
    pub fn with_axis(a: Disc, b: Disc, axis: PairAxis) -> Self {
        let (left, right, [ex, ey]) = left_first(a, b);
        Self {
            left,
            right_r: right.r,
            d2: ex * ex + ey * ey,
            axis,
        }
    }

    /// The smallest radius with a site: a disc of this radius would touch both discs on the
    /// line between their centres (negative when they overlap).
    pub fn existence_radius(&self) -> f64 {
        0.5 * (self.axis.d - self.left.r - self.right_r)
    }

    /// The site for a disc of radius `r`, as [`pair_site`].
    pub fn site(&self, r: f64) -> Option<[f64; 2]> {
        let a = self.left;
        let (ra, rb) = (a.r + r, self.right_r + r);
        let t = (self.d2 + ra * ra - rb * rb) / (2.0 * self.axis.d);
        let h2 = ra * ra - t * t;
        if h2.is_nan() || h2 <= 0.0 {
            return None;
        }
        let h = h2.sqrt();
        let [ux, uy] = self.axis.u;
        Some([a.x + t * ux - h * uy, a.y + t * uy + h * ux])
    }
}

/// The point of disc `s`'s surface that a disc centred at `p` touches.
pub fn contact_point(p: [f64; 2], s: Disc) -> [f64; 2] {
    let (dx, dy) = (p[0] - s.x, p[1] - s.y);
    contact_point_at(p, s, (dx * dx + dy * dy).sqrt())
}

/// [`contact_point`] given the distance `d` from `p` to `s`'s centre (the length of the
/// separation, to rounding).
pub fn contact_point_at(p: [f64; 2], s: Disc, d: f64) -> [f64; 2] {
    let (dx, dy) = (p[0] - s.x, p[1] - s.y);
    [s.x + dx * s.r / d, s.y + dy * s.r / d]
}

/// SPEC §3 stability on two discs: both contact points lie below the centre `p` and `p`'s x lies
/// strictly between the contact points' x.
pub fn is_stable(p: [f64; 2], a: Disc, b: Disc) -> bool {
    is_stable_on(p, contact_point(p, a), contact_point(p, b))
}

/// [`is_stable`] given the two contact points.
pub fn is_stable_on(p: [f64; 2], ca: [f64; 2], cb: [f64; 2]) -> bool {
    ca[1] < p[1] && cb[1] < p[1] && ca[0].min(cb[0]) < p[0] && p[0] < ca[0].max(cb[0])
}

/// Half-width of the interval of floor positions (centre at height `r`) that disc `l` excludes
/// for a disc of radius `r`; `None` if `l` excludes none.
pub fn floor_exclusion(l: Disc, r: f64) -> Option<f64> {
    let big = l.r + r;
    let dy = l.y - r;
    let w2 = big * big - dy * dy;
    (w2 > 0.0).then(|| w2.sqrt())
}

/// Direction of travel along a circle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Turn {
    /// Angle decreasing: over the top from left to right, exterior on the left.
    Clockwise,
    /// Angle increasing: over the top from right to left.
    CounterClockwise,
}

/// Where the circles `(c, big)` and `(o, big_o)` cross: the separation `o − c`, its length, and
/// the cosine of the angle at `c` between `o` and either crossing point; `None` if they do not
/// cross.
fn crossing(c: [f64; 2], big: f64, o: [f64; 2], big_o: f64) -> Option<([f64; 2], f64, f64)> {
    let (dx, dy) = (o[0] - c[0], o[1] - c[1]);
    let d2 = dx * dx + dy * dy;
    let reach = big + big_o;
    // Far apart beyond any rounding: no square root needed.
    if d2 > reach * reach * (1.0 + 1e-9) {
        return None;
    }
    let d = d2.sqrt();
    if d >= reach || d <= (big - big_o).abs() {
        return None;
    }
    let cos_a = ((d2 + big * big - big_o * big_o) / (2.0 * d * big)).clamp(-1.0, 1.0);
    Some(([dx, dy], d, cos_a))
}

/// Angle of the point where travel along the circle `(c, big)` in direction `turn` enters the
/// circle `(o, big_o)`, or `None` if the two circles do not cross. The engines use
/// [`entry_direction`]; this radian form is the tests' independent reference.
pub fn entry_angle(c: [f64; 2], big: f64, o: [f64; 2], big_o: f64, turn: Turn) -> Option<f64> {
    let ([dx, dy], _, cos_a) = crossing(c, big, o, big_o)?;
    let alpha = cos_a.acos();
    let phi = dy.atan2(dx);
    Some(match turn {
        Turn::Clockwise => phi + alpha,
        Turn::CounterClockwise => phi - alpha,
    })
}

/// The arc of the circle `(c, big)` inside the circle `(o, big_o)` as diamond angles (see
/// [`diamond`]): its counter-clockwise end and its length counter-clockwise to its clockwise end
/// (the [`entry_direction`]s), in `[0, 4]`; `None` if the circles do not cross. When the ends
/// coincide (the angle between each and `o` rounded to 0 or to a half turn: circles a rounding
/// error from tangency), the arc is nothing or the full turn (4) accordingly.
pub fn covered_diamond(c: [f64; 2], big: f64, o: [f64; 2], big_o: f64) -> Option<(f64, f64)> {
    let ([cw, ccw], cos_a) = crossing_directions(c, big, o, big_o)?;
    let from = diamond(ccw);
    let len = diamond_ccw(from, diamond(cw));
    Some((from, if len == 0.0 && cos_a < 0.0 { 4.0 } else { len }))
}

/// Unit vector from `c` to the point of [`entry_angle`], without trigonometric calls (equal to
/// `(cos, sin)` of that angle up to rounding), or `None` exactly when [`entry_angle`] is `None`.
pub fn entry_direction(
    c: [f64; 2],
    big: f64,
    o: [f64; 2],
    big_o: f64,
    turn: Turn,
) -> Option<[f64; 2]> {
    let ([cw, ccw], _) = crossing_directions(c, big, o, big_o)?;
    Some(match turn {
        Turn::Clockwise => cw,
        Turn::CounterClockwise => ccw,
    })
}

/// The [`entry_direction`]s of both turns, clockwise first, and the cosine of the angle at `c`
/// between either and the direction to `o`.
fn crossing_directions(
    c: [f64; 2],
    big: f64,
    o: [f64; 2],
    big_o: f64,
) -> Option<([[f64; 2]; 2], f64)> {
    let ([dx, dy], d, cos_a) = crossing(c, big, o, big_o)?;
    let sin_a = ((1.0 - cos_a) * (1.0 + cos_a)).sqrt();
    let (ux, uy) = (dx / d, dy / d);
    Some((
        [
            [ux * cos_a - uy * sin_a, uy * cos_a + ux * sin_a],
            [ux * cos_a + uy * sin_a, uy * cos_a - ux * sin_a],
        ],
        cos_a,
    ))
}

/// Unit vector from `c` to the point where travel along the circle `(c, big)` in direction
/// `turn` goes below the line `y = line` (descending through it), without trigonometric calls;
/// `None` if the circle does not cross the line.
pub fn floor_entry_direction(c: [f64; 2], big: f64, line: f64, turn: Turn) -> Option<[f64; 2]> {
    let s = (line - c[1]) / big;
    if s <= -1.0 || s >= 1.0 {
        return None;
    }
    let cos = ((1.0 - s) * (1.0 + s)).sqrt();
    Some(match turn {
        Turn::Clockwise => [cos, s],
        Turn::CounterClockwise => [-cos, s],
    })
}

/// The arc of the circle `(c, big)` below the line `y = line`, as [`covered_diamond`] gives
/// an arc: from its left end counter-clockwise through the bottom to its right end (the
/// [`floor_entry_direction`]s); `None` if the circle does not cross the line.
pub fn floor_covered_diamond(c: [f64; 2], big: f64, line: f64) -> Option<(f64, f64)> {
    let left = floor_entry_direction(c, big, line, Turn::CounterClockwise)?;
    let from = diamond(left);
    Some((from, diamond_ccw(from, diamond([-left[0], left[1]]))))
}

/// How far (radians, in `[0, 2π)`) travel from `from` in direction `turn` goes to reach `to`
/// (the tests' reference for [`diamond_sweep`]).
pub fn sweep(from: f64, to: f64, turn: Turn) -> f64 {
    let d = match turn {
        Turn::Clockwise => from - to,
        Turn::CounterClockwise => to - from,
    };
    crate::geometry::rem_period(d, TAU)
}

/// Diamond angle of the direction `v` (any length but zero): a trigonometry-free stand-in for
/// its polar angle, in `[0, 4]` (0 along +x, 1 along +y, …; 4 only by rounding, just below
/// +x), increasing counter-clockwise with it; its rate is 1/2 to 1 per radian.
pub fn diamond(v: [f64; 2]) -> f64 {
    let [x, y] = v;
    if y >= 0.0 {
        if x >= 0.0 {
            y / (x + y)
        } else {
            1.0 - x / (y - x)
        }
    } else if x < 0.0 {
        2.0 - y / (-x - y)
    } else {
        3.0 + x / (x - y)
    }
}

/// How far travel in direction `turn` from the direction of diamond angle `from` goes to reach
/// the direction `to`, as a diamond angle in `[0, 4]` (4 only by rounding): increasing with
/// the sweep in radians (a full turn is 4).
pub fn diamond_sweep(from: f64, to: [f64; 2], turn: Turn) -> f64 {
    let d = match turn {
        Turn::Clockwise => from - diamond(to),
        Turn::CounterClockwise => diamond(to) - from,
    };
    if d < 0.0 {
        d + 4.0
    } else {
        d
    }
}

/// Directions whose [`diamond`] angles are closer than this (1 to 2 nanoradians apart) are the
/// same point: a sweep this close to nothing or to a full turn ([`behind_start`]) is a rounding
/// error from the start.
pub const SAME_POINT: f64 = 1e-9;

/// Whether travel `p` (a [`diamond_sweep`] from the start) falls a rounding error short of a
/// full turn: the point lies just behind the start, so it is met at once.
pub fn behind_start(p: f64) -> bool {
    p > 4.0 - SAME_POINT
}

/// The diamond angle of the top of a circle.
pub const TOP: f64 = 1.0;

/// The top of the circle `(c, big)`.
pub fn top(c: [f64; 2], big: f64) -> [f64; 2] {
    [c[0], c[1] + big]
}

/// A direction (not of unit length) whose [`diamond`] angle is `t` (taken modulo 4).
pub fn undiamond(t: f64) -> [f64; 2] {
    let t = t.rem_euclid(4.0);
    let q = t.floor();
    let f = t - q;
    match q as u8 {
        0 | 4 => [1.0 - f, f],
        1 => [-f, 1.0 - f],
        2 => [f - 1.0, -f],
        _ => [f, f - 1.0],
    }
}

/// How far travel counter-clockwise from diamond angle `from` goes to reach diamond angle `to`,
/// in `[0, 4)` (a full turn is 4).
pub fn diamond_ccw(from: f64, to: f64) -> f64 {
    crate::geometry::rem_period(to - from, 4.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn disc(x: f64, y: f64, r: f64) -> Disc {
        Disc { x, y, r }
    }

    #[test]
    fn site_on_two_touching_unit_discs_is_the_triangle_apex() {
        let a = disc(0.0, 0.5, 0.5);
        let b = disc(1.0, 0.5, 0.5);
        let p = pair_site(a, b, 0.5).unwrap();
        assert!((p[0] - 0.5).abs() < 1e-15);
        assert!((p[1] - (0.5 + 3f64.sqrt() / 2.0)).abs() < 1e-15);
        assert!(is_stable(p, a, b));
        assert_eq!(pair_site(a, b, 0.5), pair_site(b, a, 0.5));
    }

    #[test]
    fn site_beside_a_disc_on_top_is_unstable() {
        let low = disc(0.0, 0.5, 0.5);
        let high = disc(0.2, 1.48, 0.5);
        let p = pair_site(low, high, 0.5).unwrap();
        assert!(!is_stable(p, low, high));
    }

    #[test]
    fn far_discs_have_no_site() {
        assert!(pair_site(disc(0.0, 0.5, 0.5), disc(3.0, 0.5, 0.5), 0.5).is_none());
        assert!(pair_site(disc(0.0, 0.5, 0.5), disc(0.0, 1.5, 0.5), 0.5).is_none());
    }

    #[test]
    fn entry_angles_on_symmetric_circles() {
        let c = [0.0, 0.0];
        let o = [1.0, 0.0];
        let cw = entry_angle(c, 1.0, o, 1.0, Turn::Clockwise).unwrap();
        let ccw = entry_angle(c, 1.0, o, 1.0, Turn::CounterClockwise).unwrap();
        assert!((cw - PI / 3.0).abs() < 1e-15);
        assert!((ccw + PI / 3.0).abs() < 1e-15);
        for turn in [Turn::Clockwise, Turn::CounterClockwise] {
            let a = entry_angle(c, 1.0, [0.3, 0.8], 0.7, turn).unwrap();
            let u = entry_direction(c, 1.0, [0.3, 0.8], 0.7, turn).unwrap();
            assert!((u[0] - a.cos()).abs() < 1e-15 && (u[1] - a.sin()).abs() < 1e-15);
        }
        assert!(entry_direction(c, 1.0, [3.0, 0.0], 1.0, Turn::Clockwise).is_none());
        let f = floor_entry_direction([0.0, 0.5], 1.0, 0.0, Turn::Clockwise).unwrap();
        assert!((f[0] - 0.75f64.sqrt()).abs() < 1e-15 && f[1] == -0.5);
        assert_eq!(diamond([0.0, 2.0]), TOP);
        assert_eq!(top([1.0, 2.0], 0.5), [1.0, 2.5]);
    }

    /// Whether angle `th` (radians) lies on the arc from `lo` counter-clockwise by `len`
    /// radians: the reference for the diamond arcs.
    fn in_radian_arc(th: f64, lo: f64, len: f64) -> bool {
        sweep(lo, th, Turn::CounterClockwise) < len
    }

    /// Whether the direction of angle `th` lies on the diamond arc `(lo, len)`.
    fn in_diamond_arc(th: f64, (lo, len): (f64, f64)) -> bool {
        diamond_ccw(lo, diamond([th.cos(), th.sin()])) < len
    }

    /// Arcs next to nothing and next to the full turn come out on the right side of it.
    #[test]
    fn covered_arcs_near_nothing_and_near_everything() {
        let c = [0.0, 0.0];
        let (_, len) = covered_diamond(c, 1.0, [1.999_999_999_9, 0.0], 1.0).unwrap();
        assert!(len < 1e-4, "{len}");
        let (_, len) = covered_diamond(c, 1.0, [1.0 + 1e-9, 0.0], 2.0).unwrap();
        assert!(len > 3.99, "{len}");
        // Inside a larger circle a rounding error from tangency, the cosine rounds to −1 and
        // both ends are one direction: the whole circle is covered.
        let (big, big_o) = (1.759876031166646, 2.9762424003759875);
        let (_, len) = covered_diamond(c, big, [1.2163663692093418, 0.0], big_o).unwrap();
        assert_eq!(len, 4.0);
        let (lo, len) = floor_covered_diamond([0.0, 0.5], 1.0, 0.0).unwrap();
        assert!((lo + len - (4.0 - diamond([0.75f64.sqrt(), 0.5]))).abs() < 1e-15);
        assert!(len < 2.0);
        let (_, len) = floor_covered_diamond([0.0, -0.5], 1.0, 0.0).unwrap();
        assert!(len > 2.0);
    }

    proptest! {
        /// Diamond angles order directions as their polar angles do, at any length.
        #[test]
        fn diamond_is_monotone_in_the_angle(a in 0.0f64..TAU, b in 0.0f64..TAU, len in 1e-3f64..1e3) {
            let at = |t: f64| diamond([len * t.cos(), len * t.sin()]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!((0.0..=4.0).contains(&at(lo)));
            if hi - lo > 1e-12 {
                prop_assert!(at(lo) < at(hi), "{lo} {hi}: {} {}", at(lo), at(hi));
            }
        }

        /// Seen from any start, either way round, diamond sweeps order targets as sweeps in
        /// radians do.
        #[test]
        fn diamond_sweep_orders_as_the_sweep(
            th in 0.0f64..TAU, a in 0.0f64..TAU, b in 0.0f64..TAU, cw in any::<bool>(),
        ) {
            let turn = if cw { Turn::Clockwise } else { Turn::CounterClockwise };
            let from = diamond([th.cos(), th.sin()]);
            let ds = |t: f64| diamond_sweep(from, [t.cos(), t.sin()], turn);
            let (sa, sb) = (sweep(th, a, turn), sweep(th, b, turn));
            if (sa - sb).abs() > 1e-9 && sa.min(sb) > 1e-9 && sa.max(sb) < TAU - 1e-9 {
                prop_assert_eq!(sa < sb, ds(a) < ds(b));
            }
        }

        /// The trigonometry-free entry direction is the direction of the entry angle (to 1e-7:
        /// near tangency `acos` loses half the digits of its argument).
        #[test]
        fn entry_direction_is_the_entry_angle(
            big in 0.1f64..2.0, ox in -3.0f64..3.0, oy in -3.0f64..3.0, big_o in 0.1f64..2.0,
            cw in any::<bool>(),
        ) {
            let turn = if cw { Turn::Clockwise } else { Turn::CounterClockwise };
            let (c, o) = ([0.3, -0.2], [0.3 + ox, -0.2 + oy]);
            let a = entry_angle(c, big, o, big_o, turn);
            let u = entry_direction(c, big, o, big_o, turn);
            prop_assert_eq!(a.is_some(), u.is_some());
            if let (Some(a), Some(u)) = (a, u) {
                prop_assert!((u[0] - a.cos()).abs() < 1e-7 && (u[1] - a.sin()).abs() < 1e-7);
            }
        }

        /// The trigonometry-free floor entry direction is the direction of the floor entry
        /// angle (`asin`; to 1e-7, for the same reason near tangency).
        #[test]
        fn floor_entry_direction_is_the_floor_entry_angle(
            cy in -3.0f64..3.0, big in 0.1f64..2.0, cw in any::<bool>(),
        ) {
            let turn = if cw { Turn::Clockwise } else { Turn::CounterClockwise };
            let s = (0.25 - cy) / big;
            let a = (s > -1.0 && s < 1.0).then(|| if cw { s.asin() } else { PI - s.asin() });
            let u = floor_entry_direction([0.7, cy], big, 0.25, turn);
            prop_assert_eq!(a.is_some(), u.is_some());
            if let (Some(a), Some(u)) = (a, u) {
                prop_assert!((u[0] - a.cos()).abs() < 1e-7 && (u[1] - a.sin()).abs() < 1e-7);
            }
        }

        /// A direction from [`undiamond`] has the diamond angle asked for.
        #[test]
        fn undiamond_inverts_diamond(t in -8.0f64..8.0) {
            let back = diamond(undiamond(t));
            prop_assert!(diamond_ccw(t, back).min(diamond_ccw(back, t)) < 1e-12, "{t} {back}");
        }

        /// The diamond arc covered by a circle holds exactly the directions the radian arc
        /// (from the entry angles) holds, away from its ends (fails if the ends are swapped or
        /// an arc comes out on the wrong side of a half turn).
        #[test]
        fn covered_diamond_is_the_covered_arc(
            big in 0.1f64..2.0, ox in -3.0f64..3.0, oy in -3.0f64..3.0, big_o in 0.1f64..2.0,
            th in -4.0f64..4.0,
        ) {
            let (c, o) = ([0.3, -0.2], [0.3 + ox, -0.2 + oy]);
            let lo = entry_angle(c, big, o, big_o, Turn::CounterClockwise);
            let hi = entry_angle(c, big, o, big_o, Turn::Clockwise);
            let arc = covered_diamond(c, big, o, big_o);
            prop_assert_eq!(lo.is_some(), arc.is_some());
            if let (Some(lo), Some(hi), Some(arc)) = (lo, hi, arc) {
                let near_end = [lo, hi].iter().any(|&e| {
                    let d = sweep(e, th, Turn::CounterClockwise);
                    !(1e-6..=TAU - 1e-6).contains(&d)
                });
                prop_assume!(!near_end);
                prop_assert_eq!(in_radian_arc(th, lo, hi - lo), in_diamond_arc(th, arc));
            }
        }

        /// The same for the arc below the floor line.
        #[test]
        fn floor_covered_diamond_is_the_arc_below_the_line(
            cy in -3.0f64..3.0, big in 0.1f64..2.0, th in -4.0f64..4.0,
        ) {
            let arc = floor_covered_diamond([0.7, cy], big, 0.25);
            let s = (0.25 - cy) / big;
            prop_assert_eq!(s > -1.0 && s < 1.0, arc.is_some());
            if let Some(arc) = arc {
                let y = th.sin();
                prop_assume!((y - s).abs() > 1e-6);
                prop_assert_eq!(y < s, in_diamond_arc(th, arc));
            }
        }
    }

    #[test]
    fn floor_exclusion_of_a_floor_disc() {
        let w = floor_exclusion(disc(0.0, 0.5, 0.5), 0.5).unwrap();
        assert!((w - 1.0).abs() < 1e-15);
        assert!(floor_exclusion(disc(0.0, 3.0, 0.5), 0.5).is_none());
    }
}
