//! Candidate pairs of the potential-based protocol and the radii for which they cannot hold a
//! disc.
//!
//! The site of a disc of radius `r` on discs `a`, `b` moves along a hyperbola branch as `r`
//! grows. For each pair we keep a set of *excluded* radii: where the site does not exist, is
//! not stable, or overlaps a known blocker. Each excluded interval is computed from its exact
//! boundary radii (closed-form solutions: the site vertically above a centre, level with a
//! centre, or tangent to a third disc — the Apollonius problem) and shrunk by a relative margin,
//! so exclusion only ever prunes radii that the exact test would reject (but for a single
//! radius between two excluded stretches that alone is allowed: see `exclude_where`): every
//! radius near an end of an excluded interval is still tested exactly.

use super::circle::PairFrame;
use crate::geometry::Disc;
use smallvec::SmallVec;

/// Relative margin by which excluded radius intervals are shrunk at each finite end.
const MARGIN: f64 = 1e-9;

/// A range of radii `[r_lo, r_hi]` cut at the split radii of one exclusion (at most seven:
/// existence, four stability changes and two floor contacts): the ends and the splits strictly
/// between them, sorted, each once. Kept inline, as pairs and blockers are tested many times
/// per placement.
struct Radii {
    at: [f64; 9],
    n: usize,
}

impl Radii {
    /// The range `[r_lo, r_hi]`, not yet cut.
    fn new(r_lo: f64, r_hi: f64) -> Self {
        let mut at = [0.0; 9];
        (at[0], at[1]) = (r_lo, r_hi);
        Self { at, n: 2 }
    }

    /// Cut at `s` if it lies strictly inside the range (a NaN never does) and is not a cut yet.
    /// Always inlined: it ran 3.6·10^6 times at 3·10^4 discs (four to six cuts per pair made or
    /// turned away, up to three per blocker), and as a call it cost 2 % of the potential
    /// engine's instructions more (s = 0.97).
    #[inline(always)]
    fn push(&mut self, s: f64) {
        if !(s > self.at[0] && s < self.at[self.n - 1]) {
            return;
        }
        // From the top down, move each cut above `s` up one place (a few moves, where a
        // `copy_within` calls `memmove`), then put `s` under them unless it is a cut already.
        let n = self.n;
        let mut i = n;
        while self.at[i - 1] > s {
            self.at[i] = self.at[i - 1];
            i -= 1;
        }
        if self.at[i - 1] == s {
            self.at.copy_within(i + 1..=n, i);
            return;
        }
        self.at[i] = s;
        self.n += 1;
    }

    /// The stretches between consecutive cuts.
    fn stretches(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.at[..self.n].windows(2).map(|w| (w[0], w[1]))
    }
}

/// A set of excluded radii: disjoint open intervals, sorted (the first two kept inline, so a
/// pair with no more allocates nothing; pairs come and go at every placement, and of the pairs
/// that die in a deposition of 10^5 discs, s = 0.97, 93.3 % hold one interval, 6.6 % two, 0.03 %
/// none, none more; one in 7·10^5 holds three in a box 200 d_max wide), and a version that
/// every non-empty [`Excluded::add`] bumps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Excluded {
    spans: SmallVec<[(f64, f64); 2]>,
    version: u8,
}

impl Excluded {
    /// The version: the same version means the same set (up to its wrap-round after 256
    /// additions, when an old version passes for current).
    pub fn version(&self) -> u8 {
        self.version
    }

    /// Whether radius `r` is excluded.
    pub fn contains(&self, r: f64) -> bool {
        self.spans.iter().any(|&(a, b)| a < r && r < b)
    }

    /// The smallest and the largest radius of `[lo, hi]` that are not excluded, found in one
    /// pass up to the first interval starting at or above `hi` (the intervals are sorted,
    /// disjoint and apart, so at most one holds each end); `None` when all of `[lo, hi]` is.
    pub fn allowed_range(&self, lo: f64, hi: f64) -> Option<(f64, f64)> {
        let (mut first, mut last) = (lo, hi);
        for &(a, b) in &self.spans {
            if a >= hi {
                break;
            }
            if a < lo && lo < b {
                first = b;
            }
            if hi < b {
                last = a;
            }
        }
        (first <= hi).then_some((first, last))
    }

    /// The end of the first excluded interval beginning above radius `r` (`r` itself
    /// allowed), infinite when none does: excluding `(r, end)` excludes the rest of `r`'s
    /// allowed stretch and joins it to that interval, leaving no sliver between them.
    pub fn through_next_excluded(&self, r: f64) -> f64 {
        self.spans
            .iter()
            .find(|&&(a, _)| a > r)
            .map_or(f64::INFINITY, |&(_, b)| b)
    }

    /// Starts of the allowed stretches of a range whose smallest and largest allowed radii
    /// are `first` and `last` ([`Excluded::allowed_range`]), in increasing order.
    pub fn allowed_starts(&self, (first, last): (f64, f64)) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(first).chain(
            self.spans
                .iter()
                .map(|&(_, b)| b)
                .filter(move |&b| b > first && b <= last),
        )
    }

    /// Exclude the open interval `(a, b)` shrunk by the margin (infinite ends stay infinite).
    pub fn add(&mut self, a: f64, b: f64) {
        let a = if a.is_finite() {
            a + MARGIN * a.abs().max(1e-300)
        } else {
            a
        };
        let b = if b.is_finite() {
            b - MARGIN * b.abs()
        } else {
            b
        };
        if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
            return;
        }
        self.version = self.version.wrapping_add(1);
        // Most intervals come in increasing order (the stretches of one exclusion do).
        if self.spans.last().is_none_or(|&(_, y)| y < a) {
            self.spans.push((a, b));
            return;
        }
        let (mut lo, mut hi) = (a, b);
        self.spans.retain(|&mut (x, y)| {
            if y < lo || x > hi {
                true
            } else {
                lo = lo.min(x);
                hi = hi.max(y);
                false
            }
        });
        let at = self.spans.partition_point(|&(x, _)| x < lo);
        self.spans.insert(at, (lo, hi));
    }
}

/// Radii at which a pair's site on `(a, b)` may start or stop being stable: the site directly
/// above either centre or level with either centre (each a linear equation in r). Always
/// inlined into [`initial_exclusion`], as [`floor_splits`] is (0.6 % and 0.4 % fewer
/// instructions).
#[inline(always)]
fn stability_splits(a: Disc, b: Disc, out: &mut Radii) {
    let (a, b) = if a.x <= b.x { (a, b) } else { (b, a) };
    let mut push = |num: f64, den: f64| {
        let r = num / den;
        if r.is_finite() {
            out.push(r);
        }
    };
    let (x, d) = (a.x - b.x, a.y + a.r - b.y);
    push(b.r * b.r - x * x - d * d, 2.0 * (d - b.r));
    let (x, d) = (b.x - a.x, b.y + b.r - a.y);
    push(a.r * a.r - x * x - d * d, 2.0 * (d - a.r));
    let (e, y) = (a.x + a.r - b.x, a.y - b.y);
    push(b.r * b.r - e * e - y * y, 2.0 * (e - b.r));
    let (e, y) = (b.x - b.r - a.x, b.y - a.y);
    push(e * e + y * y - a.r * a.r, 2.0 * (e + a.r));
}

/// Radii at which the site on `(a, b)` lies at height `r − depth`: a disc of radius r there
/// reaches `depth` below the floor (`y = 0`). With heights `A = a.y + depth`, `B = b.y + depth`
/// above the line `y = −depth`, the site's abscissa satisfies `(x − a.x)² = a.r² − A² +
/// 2r(a.r + A)` and the same for `b`; their difference is linear in x and r, which gives x as
/// a linear function of r, and then a quadratic in r.
#[inline(always)]
fn floor_splits(a: Disc, b: Disc, depth: f64, out: &mut Radii) {
    let e = b.x - a.x;
    if e == 0.0 {
        return;
    }
    let (ha, hb) = (a.y + depth, b.y + depth);
    let c0 = a.r * a.r - ha * ha - b.r * b.r + hb * hb;
    let c1 = a.r + ha - b.r - hb;
    // x − a.x = p + q r
    let (p, q) = (0.5 * e + c0 / (2.0 * e), c1 / e);
    let q2 = q * q;
    let q1 = 2.0 * p * q - 2.0 * (a.r + ha);
    let q0 = p * p - a.r * a.r + ha * ha;
    push_roots(q2, q1, q0, out);
}

/// Radii at which the site on `(a, b)` is tangent to disc `c` (the Apollonius problem with all
/// three tangencies external); `None` when the centres are collinear.
fn tangency_splits(a: Disc, b: Disc, c: Disc, out: &mut Radii) -> Option<()> {
    let (bx, by) = (b.x - a.x, b.y - a.y);
    let (cx, cy) = (c.x - a.x, c.y - a.y);
    let det = bx * cy - by * cx;
    if det * det <= 1e-24 * (bx * bx + by * by) * (cx * cx + cy * cy) {
        return None;
    }
    let (b0, b1) = (0.5 * (bx * bx + by * by - b.r * b.r + a.r * a.r), a.r - b.r);
    let (c0, c1) = (0.5 * (cx * cx + cy * cy - c.r * c.r + a.r * a.r), a.r - c.r);
    let p0 = [(b0 * cy - c0 * by) / det, (c0 * bx - b0 * cx) / det];
    let p1 = [(b1 * cy - c1 * by) / det, (c1 * bx - b1 * cx) / det];
    let q2 = p1[0] * p1[0] + p1[1] * p1[1] - 1.0;
    let q1 = 2.0 * (p0[0] * p1[0] + p0[1] * p1[1] - a.r);
    let q0 = p0[0] * p0[0] + p0[1] * p0[1] - a.r * a.r;
    push_roots(q2, q1, q0, out);
    Some(())
}

/// Cut `out` at the real roots of `q2 r² + q1 r + q0` (a nearly vanishing `q2` taken as a
/// linear equation), computed in the form that loses no precision to cancellation. Always
/// inlined, as [`Radii::push`] is (0.3 % fewer instructions).
#[inline(always)]
fn push_roots(q2: f64, q1: f64, q0: f64, out: &mut Radii) {
    if q2.abs() < 1e-14 * (q1.abs() + q0.abs()) {
        if q1 != 0.0 {
            out.push(-q0 / q1);
        }
        return;
    }
    let disc = q1 * q1 - 4.0 * q2 * q0;
    if disc >= 0.0 {
        let s = disc.sqrt();
        let q = -0.5 * (q1 + q1.signum() * s);
        out.push(q / q2);
        if q != 0.0 {
            out.push(q0 / q);
        }
    }
}

/// Exclude from `ex` every stretch between consecutive cuts of `cuts` on which `bad(r)` holds
/// at the midpoint (beyond the range's ends, the first and last stretches extend to infinity).
/// The cuts are every radius where `bad` may change, so one probe decides a whole stretch; the
/// property tests below scan 2001 radii per case to check that no stretch is mixed.
///
/// Consecutive bad stretches are excluded as one interval, so the margin is left only where
/// `bad` changes. A cut between two bad stretches is a single radius, bad itself except where
/// it is good at that radius alone (a site exactly at the floor's depth, a blocker touching the
/// site there from inside); left to the exact test, it kept a sliver of allowed radii a few
/// 10^-9 wide alive in a pair that allows nothing else: keyed, popped, found excluded and put
/// back at search after search (17 % of the instructions at L = 100 d_max, s = 0.97, 3·10^4
/// discs; 26 % at L = 1000 together with the same fix in `Potential::exclude_unreachable`).
fn exclude_where(ex: &mut Excluded, cuts: &Radii, bad: impl Fn(f64) -> bool) {
    let mut run = None;
    for (i, (a, b)) in cuts.stretches().enumerate() {
        if bad(a + 0.5 * (b - a)) {
            run.get_or_insert(if i == 0 { f64::NEG_INFINITY } else { a });
        } else if let Some(lo) = run.take() {
            ex.add(lo, a);
        }
    }
    if let Some(lo) = run {
        ex.add(lo, f64::INFINITY);
    }
}

/// Excluded radii of a new pair within `[r_lo, r_hi]`: where no stable site exists, or where
/// the disc would reach more than `depth` (the overlap tolerance, ≥ 0) below the floor;
/// `frame` is `PairFrame::new(a, b)` (centres one above the other, which have none, have no
/// site at any radius and make no pair). Always inlined into its one caller, the making of a
/// pair (0.3 % fewer instructions; `exclude_blocker`, with two callers, ran 0.7 % more so).
#[inline(always)]
pub fn initial_exclusion(
    (a, b, frame): (Disc, Disc, &PairFrame),
    r_lo: f64,
    r_hi: f64,
    depth: f64,
) -> Excluded {
    let mut ex = Excluded::default();
    let mut splits = Radii::new(r_lo, r_hi);
    splits.push(frame.existence_radius());
    stability_splits(a, b, &mut splits);
    // A stable site lies above both centres; with one at r_hi or higher, a disc of radius up
    // to r_hi there cannot reach below the floor, so the floor changes nothing.
    if a.y.max(b.y) < r_hi {
        floor_splits(a, b, depth, &mut splits);
    }
    // A contact point lies between the site and the support's centre, so it is below the site
    // exactly when that centre is, and on the same side in x. The probe therefore tests the
    // centres instead of the contact points: a probe lies inside a stretch of constant
    // stability, away from its ends, where the two tests agree.
    let (x_lo, x_hi) = (a.x.min(b.x), a.x.max(b.x));
    exclude_where(&mut ex, &splits, |r| {
        frame.site(r).is_none_or(|p| {
            // `&`, `|`: one branch on the result, not one per test (none is predictable).
            !((a.y < p[1]) & (b.y < p[1]) & (x_lo < p[0]) & (p[0] < x_hi)) | (p[1] < r - depth)
        })
    });
    ex
}

/// Add to `ex` the radii of `[r_lo, r_hi]` for which disc `c` overlaps the site on `(a, b)`;
/// `frame` is `PairFrame::new(a, b)` (the caller has it from testing the site).
pub fn exclude_blocker(
    ex: &mut Excluded,
    (a, b, frame): (Disc, Disc, &PairFrame),
    c: Disc,
    r_lo: f64,
    r_hi: f64,
) {
    // Below the existence radius there is no site, which counts as blocked: with that radius
    // among the splits, every stretch above it has a site throughout, and the overlap does not
    // change between tangencies, so the probe decides the whole stretch (without it, a stretch
    // across it is never excluded, and the same blocker is found again at every search).
    let mut splits = Radii::new(r_lo, r_hi);
    splits.push(frame.existence_radius());
    if tangency_splits(a, b, c, &mut splits).is_none() {
        return;
    }
    exclude_where(ex, &splits, |r| {
        frame.site(r).is_none_or(|p| {
            let big = c.r + r;
            (p[0] - c.x).powi(2) + (p[1] - c.y).powi(2) < big * big
        })
    });
}

#[cfg(test)]
mod tests {
    use super::super::circle;
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn excluded_merge_and_allowed_range() {
        let mut e = Excluded::default();
        e.add(1.0, 2.0);
        e.add(1.5, 3.0);
        e.add(f64::NEG_INFINITY, 0.5);
        assert_eq!(e.spans.len(), 2);
        assert!(e.contains(2.5));
        assert!(!e.contains(0.75));
        assert!(e.contains(-1.0));
        let range = |lo, hi| e.allowed_range(lo, hi);
        let near = |a: f64, b: f64| (a - b).abs() < 1e-6;
        let (first, last) = range(0.0, 10.0).unwrap();
        assert!(near(first, 0.5) && last == 10.0);
        assert!(range(1.2, 10.0).is_some_and(|(f, l)| near(f, 3.0) && l == 10.0));
        assert_eq!(range(1.2, 2.5), None);
        assert!(range(0.0, 2.5).is_some_and(|(f, l)| near(f, 0.5) && near(l, 1.0)));
        assert_eq!(range(-2.0, 0.2), None);
        let starts: Vec<f64> = e.allowed_starts(range(0.0, 10.0).unwrap()).collect();
        assert!(starts.len() == 2 && near(starts[0], 0.5) && near(starts[1], 3.0));
        assert!((e.through_next_excluded(0.75) - 3.0).abs() < 1e-6);
        assert_eq!(e.through_next_excluded(3.5), f64::INFINITY);
        let mut joined = e.clone();
        joined.add(0.75, e.through_next_excluded(0.75));
        assert_eq!(joined.allowed_range(0.6, 10.0).map(|(f, _)| f), Some(0.6));
        assert!(joined.contains(1.0 - 1e-10) && joined.spans.len() == 2);
        e.add(4.0, f64::INFINITY);
        assert!(e
            .allowed_range(0.0, 10.0)
            .is_some_and(|(_, l)| (l - 4.0).abs() < 1e-6));
    }

    /// A disc sitting in the slot between two others blocks their site at every radius for
    /// which it exists: the whole range is excluded, although no site exists below the
    /// existence radius (0.5 here), where the probe of the lowest stretch also falls.
    #[test]
    fn blocker_in_the_slot_excludes_across_the_existence_radius() {
        let disc = |x, y, r| Disc { x, y, r };
        let (a, b) = (disc(0.0, 0.0, 0.5), disc(2.0, 0.0, 0.5));
        let c = disc(1.0, 0.3, 0.2);
        let frame = PairFrame::new(a, b).unwrap();
        let mut ex = Excluded::default();
        exclude_blocker(&mut ex, (a, b, &frame), c, 0.1, 2.0);
        for r in [0.3, 0.51, 1.0, 1.99] {
            assert!(ex.contains(r), "r = {r} not excluded: {ex:?}");
        }
        // Nothing is left allowed, not even at the existence radius between the two stretches.
        assert_eq!(ex.allowed_range(0.1, 2.0), None, "{ex:?}");
        assert_eq!(ex.spans.len(), 1);
    }

    fn disc() -> impl Strategy<Value = Disc> {
        (-1.5f64..1.5, 0.0f64..1.5, 0.02f64..0.5).prop_map(|(x, y, r)| Disc { x, y, r })
    }

    /// Whether radius `r` lies within the margin of an excluded stretch's end at a cut of
    /// `splits` (where the exclusion, shrunk by the margin, leaves it to the exact test).
    fn near_split(splits: &Radii, r: f64) -> bool {
        splits.at[..splits.n]
            .iter()
            .any(|&s| (r - s).abs() <= 2.0 * MARGIN * s.abs().max(r))
    }

    proptest! {
        /// Cuts pushed in any order, repeats and radii outside the range among them, come out
        /// as the sorted distinct radii strictly inside the range, between its ends.
        #[test]
        fn cuts_are_the_sorted_distinct_radii_inside_the_range(
            picks in proptest::collection::vec((0usize..4, 0.0f64..1.0), 0..8),
        ) {
            let (lo, hi) = (0.2, 0.8);
            let mut cuts = Radii::new(lo, hi);
            let mut pushed: Vec<f64> = Vec::new();
            for (kind, v) in picks {
                let s = match kind {
                    // A repeat of an earlier cut or of an end.
                    0 => pushed.last().copied().unwrap_or(lo),
                    1 => [lo, hi][usize::from(v > 0.5)],
                    2 => f64::NAN,
                    _ => v,
                };
                cuts.push(s);
                pushed.push(s);
            }
            let mut want: Vec<f64> = pushed.into_iter().filter(|&s| s > lo && s < hi).collect();
            want.sort_by(f64::total_cmp);
            want.dedup();
            want.insert(0, lo);
            want.push(hi);
            prop_assert_eq!(&cuts.at[..cuts.n], &want[..]);
        }
    }

    fn separate(a: Disc, b: Disc) -> bool {
        (a.x - b.x).hypot(a.y - b.y) > a.r + b.r
    }

    proptest! {
        /// The one-pass range of allowed radii is the smallest and largest allowed point
        /// among the range's ends and the intervals' ends inside it (where the extremes of a
        /// union of closed stretches lie), and the starts are exactly the allowed points of
        /// the range just above an excluded one, each once, in order.
        #[test]
        fn allowed_range_and_starts_match_brute_force(
            spans in proptest::collection::vec((0.0f64..10.0, 0.0f64..3.0), 0..6),
            (lo, len) in (-1.0f64..11.0, 0.0f64..6.0),
        ) {
            let mut e = Excluded::default();
            for &(a, w) in &spans {
                e.add(a, a + w);
            }
            let hi = lo + len;
            let ends = e.spans.iter().flat_map(|&(a, b)| [a, b]);
            let mut points: Vec<f64> = [lo, hi]
                .into_iter()
                .chain(ends)
                .filter(|&x| x >= lo && x <= hi && !e.contains(x))
                .collect();
            points.sort_by(f64::total_cmp);
            let brute = points.first().map(|&f| (f, *points.last().unwrap()));
            prop_assert_eq!(e.allowed_range(lo, hi), brute);
            if let Some((first, last)) = brute {
                let starts: Vec<f64> = e.allowed_starts((first, last)).collect();
                let expected: Vec<f64> = std::iter::once(first)
                    .chain(points.iter().copied().filter(|&x| {
                        x > first && e.spans.iter().any(|&(_, b)| b == x)
                    }))
                    .collect();
                prop_assert_eq!(starts, expected);
            }
        }
    }

    proptest! {
        // One probe per stretch stands on these two tests: more cases than the default.
        #![proptest_config(ProptestConfig {
            cases: 4096,
            max_global_rejects: 1 << 16,
            ..ProptestConfig::default()
        })]

        /// Every change of stability along r, and every crossing of the floor's depth
        /// tolerance, happens next to a computed split radius, so the initial exclusion never
        /// removes a stable radius whose site is deep enough, and removes every radius whose
        /// site clearly reaches below the floor (away from a split, by the margin of each
        /// excluded stretch). Discs above the floor, as in a bed, with depths 0 to 1e−3.
        #[test]
        fn exclusion_never_hides_a_stable_site(
            a in disc(),
            b in disc(),
            depth in prop_oneof![Just(0.0), Just(2e-11), 0.0f64..1e-3],
        ) {
            prop_assume!(separate(a, b) && a.y >= a.r && b.y >= b.r);
            let Some(frame) = PairFrame::new(a, b) else {
                return Ok(());
            };
            let ex = initial_exclusion((a, b, &frame), 0.01, 0.5, depth);
            let mut splits = Radii::new(0.01, 0.5);
            floor_splits(a, b, depth, &mut splits);
            for i in 0..=2000 {
                let r = 0.01 + 0.49 * i as f64 / 2000.0;
                let Some(p) = circle::pair_site(a, b, r) else {
                    continue;
                };
                if circle::is_stable(p, a, b) && p[1] >= r - depth {
                    prop_assert!(!ex.contains(r), "stable at r = {r} but excluded: {ex:?}");
                }
                if p[1] < r - depth - 1e-9 && !near_split(&splits, r) {
                    prop_assert!(ex.contains(r), "below the floor at r = {r} but allowed");
                }
            }
        }

        /// A blocker's exclusion removes exactly the radii at which it overlaps the site.
        #[test]
        fn blocker_exclusion_is_exact(a in disc(), b in disc(), c in disc()) {
            prop_assume!(separate(a, b) && separate(a, c) && separate(b, c));
            // Centres with equal x (no frame) have no site at all.
            let Some(frame) = PairFrame::new(a, b) else {
                return Ok(());
            };
            let mut ex = Excluded::default();
            exclude_blocker(&mut ex, (a, b, &frame), c, 0.01, 0.5);
            let mut splits = Radii::new(0.01, 0.5);
            splits.push(frame.existence_radius());
            let tangent = tangency_splits(a, b, c, &mut splits).is_some();
            for i in 0..=2000 {
                let r = 0.01 + 0.49 * i as f64 / 2000.0;
                if let Some(p) = circle::pair_site(a, b, r) {
                    let gap = (p[0] - c.x).hypot(p[1] - c.y) - (c.r + r);
                    if gap >= 0.0 {
                        prop_assert!(!ex.contains(r), "free at r = {r} but excluded");
                    }
                    // A clear overlap is excluded (the stretches between tangency radii are
                    // whole), unless the centres are collinear (no tangency is computed), or
                    // r lies within the margin of a split radius: each excluded stretch is
                    // shrunk by it, so two excluded stretches either side of a split leave
                    // the split itself allowed (a case proptest drew: r on the grid within
                    // 1e-9 of a split that is no tangency, overlap on both sides).
                    if gap < -1e-6 && tangent && !near_split(&splits, r) {
                        prop_assert!(ex.contains(r), "blocked at r = {r} but not excluded");
                    }
                }
            }
        }
    }
}
