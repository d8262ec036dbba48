//! The floor rule of the potential-based protocol: every free, reachable floor position is
//! equally low, and the disc goes to one drawn uniformly over their total length.

/// The gaps left on a circle of circumference `period` by the arcs `(start, length)` in
/// `covered` (split at the period and sorted in place): `(from, to)` with `from < to`, `from`
/// in `[0, period)`, sorted by `from`; a gap across the periodic edge has `to > period`. One gap
/// `(0, period)` when nothing is covered.
pub fn circle_gaps(covered: &mut Vec<(f64, f64)>, period: f64) -> Vec<(f64, f64)> {
    let mut gaps = Vec::with_capacity(covered.len() + 1);
    circle_gaps_into(covered, period, &mut gaps);
    gaps
}

/// [`circle_gaps`] into `gaps` (cleared first), so that a caller can keep one list for many
/// circles.
pub fn circle_gaps_into(covered: &mut Vec<(f64, f64)>, period: f64, gaps: &mut Vec<(f64, f64)>) {
    gaps.clear();
    let n = covered.len();
    for i in 0..n {
        let (s, l) = covered[i];
        if l >= period {
            return;
        }
        let s = crate::geometry::rem_period(s, period);
        covered[i] = (s, l);
        if s + l > period {
            covered[i] = (s, period - s);
            covered.push((0.0, s + l - period));
        }
    }
    sort_by_start(covered, period);
    let mut end = 0.0;
    for &(s, l) in covered.iter() {
        if s > end {
            gaps.push((end, s));
        }
        end = f64::max(end, s + l);
    }
    if end < period {
        gaps.push((end, period));
    }
    // Join the stretch ending at L with the one starting at 0 across the periodic edge.
    if gaps.len() > 1 && gaps[0].0 == 0.0 && gaps[gaps.len() - 1].1 == period {
        let first = gaps.remove(0);
        let last = gaps.len() - 1;
        gaps[last].1 = period + first.1;
    }
}

/// Fewest arcs for which [`sort_by_start`] buckets them (below, one comparison sort is cheaper).
const BUCKET_MIN: usize = 32;

/// The order key of an arc start in `[0, period)`: the bits of `s + 0.0` (no −0) order as the
/// values do.
fn start_key(a: &(f64, f64)) -> u64 {
    (a.0 + 0.0).to_bits()
}

/// Sort arcs `(start, length)`, starts in `[0, period)`, by start, equal starts in any order
/// (the gaps do not depend on it). Many arcs (the floor under the whole front) go first into
/// about one bucket each by `⌊start · n / period⌋`, which rounding keeps monotone in the
/// start, and then each bucket is sorted on its own: linear time for spread starts, not
/// `n log n`.
fn sort_by_start(arcs: &mut Vec<(f64, f64)>, period: f64) {
    let n = arcs.len();
    if n < BUCKET_MIN {
        arcs.sort_unstable_by_key(start_key);
        return;
    }
    let scale = n as f64 / period;
    let buckets: Vec<u32> = arcs
        .iter()
        .map(|a| ((a.0 * scale) as u32).min(n as u32 - 1))
        .collect();
    // Bucket b's arcs go to `at[b]..at[b + 1]`: counts, their running sums (the ends), then
    // filled from the back (the starts).
    let mut at = vec![0u32; n + 1];
    for &b in &buckets {
        at[b as usize] += 1;
    }
    for b in 1..n {
        at[b] += at[b - 1];
    }
    at[n] = n as u32;
    let mut sorted = vec![(0.0, 0.0); n];
    for (&a, &b) in arcs.iter().zip(&buckets).rev() {
        at[b as usize] -= 1;
        sorted[at[b as usize] as usize] = a;
    }
    for b in at.windows(2) {
        let (from, to) = (b[0] as usize, b[1] as usize);
        if to - from > 1 {
            sorted[from..to].sort_unstable_by_key(start_key);
        }
    }
    *arcs = sorted;
}

/// [`circle_gaps_into`] of arcs given as diamond angles (period 4, see
/// [`super::circle::diamond`]).
pub fn arc_gaps(covered: &mut Vec<(f64, f64)>, gaps: &mut Vec<(f64, f64)>) {
    circle_gaps_into(covered, 4.0, gaps)
}

/// The stretches `(from, to)` of `stretches` (`from` in `[0, period)`, `to ≤ from + period`,
/// sorted by `from`, as [`circle_gaps`] gives them), each widened by `margin` (≥ 0) on both
/// sides and merged where they overlap, across the periodic edge too: windows `(lo, hi)`,
/// disjoint, sorted by `lo`, the first possibly starting below 0 and the last possibly ending
/// beyond `period`. `None` when they do not leave some of the circle of circumference `period`
/// between them.
pub fn windows(stretches: &[(f64, f64)], margin: f64, period: f64) -> Option<Vec<(f64, f64)>> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(stretches.len());
    for &(a, b) in stretches {
        let (lo, hi) = (a - margin, b + margin);
        match out.last_mut() {
            Some(w) if lo <= w.1 => w.1 = w.1.max(hi),
            _ => out.push((lo, hi)),
        }
    }
    // The last window reaching the first one's image a period on: one window across the edge.
    if out.len() > 1 && out[out.len() - 1].1 >= out[0].0 + period {
        let (lo, hi) = out.pop().unwrap_or_default();
        out[0] = ((lo - period).min(out[0].0), (hi - period).max(out[0].1));
    }
    let apart = out.windows(2).all(|w| w[0].1 < w[1].0);
    let total: f64 = out.iter().map(|w| w.1 - w.0).sum();
    let closes = out.len() > 1 && out[out.len() - 1].1 >= out[0].0 + period;
    (apart && !closes && total < period).then_some(out)
}

/// Whether the stretch `(a, b)` (`a` in `[0, period)`, `a ≤ b ≤ a + period`) lies wholly in one
/// of `windows` ([`windows`]), on one of its periodic images.
pub fn in_windows(windows: &[(f64, f64)], (a, b): (f64, f64), period: f64) -> bool {
    [-period, 0.0, period].into_iter().any(|s| {
        let i = windows.partition_point(|w| w.0 <= a + s);
        i > 0 && b + s <= windows[i - 1].1
    })
}

/// Canonical pieces of floor stretches `(from, to)` (from in `[0, L)`): stretches crossing `L`
/// are split at it, and the pieces are sorted by start.
pub fn canonical_pieces(stretches: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(stretches.len() + 1);
    for &(a, b) in stretches {
        if b > width {
            out.push((a, width));
            out.push((0.0, b - width));
        } else {
            out.push((a, b));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The abscissa at fraction `u` in `[0, 1)` of the total length of `pieces` (canonical order),
/// or `None` when their total length is 0.
pub fn pick(pieces: &[(f64, f64)], u: f64) -> Option<f64> {
    let total: f64 = pieces.iter().map(|p| p.1 - p.0).sum();
    if total <= 0.0 {
        return None;
    }
    let mut t = u * total;
    for &(a, b) in pieces {
        let len = b - a;
        if t < len {
            return Some(a + t);
        }
        t -= len;
    }
    pieces.iter().rev().find(|p| p.1 > p.0).map(|p| p.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn gaps_with_wrap() {
        let mut c = vec![(9.0, 2.0), (4.0, 1.0)];
        assert_eq!(circle_gaps(&mut c, 10.0), vec![(1.0, 4.0), (5.0, 9.0)]);
        let mut none: Vec<(f64, f64)> = vec![];
        assert_eq!(circle_gaps(&mut none, 10.0), vec![(0.0, 10.0)]);
        let mut full = vec![(0.0, 6.0), (5.0, 6.0)];
        assert!(circle_gaps(&mut full, 10.0).is_empty());
        let mut wrap_covers_start = vec![(-1.0, 3.0), (5.0, 1.0)];
        assert_eq!(
            circle_gaps(&mut wrap_covers_start, 10.0),
            vec![(2.0, 5.0), (6.0, 9.0)]
        );
        let mut across = vec![(2.0, 1.0), (5.0, 1.0)];
        assert_eq!(
            circle_gaps(&mut across, 10.0),
            vec![(3.0, 5.0), (6.0, 12.0)]
        );
        // A list kept from an earlier circle is cleared, also when nothing is left free.
        let mut kept = vec![(7.0, 8.0)];
        circle_gaps_into(&mut vec![(4.0, 1.0)], 10.0, &mut kept);
        assert_eq!(kept, vec![(5.0, 14.0)]);
        circle_gaps_into(&mut vec![(0.0, 10.0)], 10.0, &mut kept);
        assert!(kept.is_empty());
    }

    proptest! {
        /// Bucketed or not, arcs come out a permutation of the input sorted by start, however
        /// the starts cluster (tied, at 0, next to the period, −0).
        #[test]
        fn sort_by_start_sorts(
            starts in proptest::collection::vec((0usize..4, 0.0f64..1.0), 0..300),
            period in 0.5f64..200.0,
        ) {
            let mut arcs: Vec<(f64, f64)> = starts
                .iter()
                .enumerate()
                .map(|(i, &(kind, u))| {
                    let s = match kind {
                        0 => u * period,
                        1 => (u * 4.0).floor() * 0.25 * period,
                        2 => -0.0,
                        _ => period * (1.0 - f64::EPSILON),
                    };
                    (s, i as f64)
                })
                .collect();
            let mut want = arcs.clone();
            sort_by_start(&mut arcs, period);
            prop_assert!(arcs.windows(2).all(|w| w[0].0 <= w[1].0));
            let mut got = arcs.clone();
            got.sort_by(|a, b| a.1.total_cmp(&b.1));
            want.sort_by(|a, b| a.1.total_cmp(&b.1));
            prop_assert_eq!(
                got.iter().map(|a| a.0.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|a| a.0.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn windows_merge_across_the_edge_and_hold_what_they_cover() {
        let w = windows(&[(1.0, 2.0), (2.05, 3.0), (6.0, 7.0)], 0.1, 10.0).unwrap();
        assert_eq!(w, vec![(0.9, 3.1), (5.9, 7.1)]);
        assert!(in_windows(&w, (0.95, 3.05), 10.0));
        assert!(!in_windows(&w, (0.85, 1.5), 10.0));
        assert!(!in_windows(&w, (2.0, 6.5), 10.0));
        assert!(in_windows(&w, (6.5, 6.6), 10.0));
        // A stretch across the edge, and one just left of it that joins it there.
        let w = windows(&[(0.5, 1.0), (9.0, 10.5)], 0.1, 10.0).unwrap();
        assert_eq!(w.len(), 1);
        assert!((w[0].0 + 1.1).abs() < 1e-12 && (w[0].1 - 1.1).abs() < 1e-12);
        assert!(in_windows(&w, (9.5, 10.9), 10.0));
        assert!(in_windows(&w, (0.2, 0.9), 10.0));
        assert!(!in_windows(&w, (0.2, 1.3), 10.0));
        // Windows that close the circle, or cover it, leave nothing out.
        assert!(windows(&[(0.0, 5.0), (5.1, 9.95)], 0.1, 10.0).is_none());
        assert!(windows(&[(3.0, 13.0)], 0.0, 10.0).is_none());
        assert_eq!(windows(&[], 0.1, 10.0), Some(vec![]));
        assert!(!in_windows(&[], (1.0, 2.0), 10.0));
    }

    #[test]
    fn pick_is_uniform_over_pieces() {
        let pieces = canonical_pieces(&[(8.0, 11.0), (4.0, 5.0)], 10.0);
        assert_eq!(pieces, vec![(0.0, 1.0), (4.0, 5.0), (8.0, 10.0)]);
        assert_eq!(pick(&pieces, 0.0), Some(0.0));
        assert_eq!(
            pick(&pieces, 0.25 + 1e-9).map(|x| (x - 4.0).abs() < 1e-8),
            Some(true)
        );
        assert_eq!(pick(&pieces, 0.5), Some(8.0));
        assert_eq!(pick(&pieces, 0.75), Some(9.0));
        assert_eq!(pick(&[], 0.3), None);
    }
}
