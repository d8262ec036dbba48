//! Parallel reductions whose result does not depend on the thread pool.
//!
//! rayon splits work as idle threads steal it, so a floating-point sum over `par_iter` can
//! differ in its last bits from one run to the next. Here the input is cut into chunks of a
//! fixed length, each chunk is folded on its own (in parallel), and the chunks' results are
//! combined in input order: the same input gives bit-identical results on any number of
//! threads.

use rayon::prelude::*;

/// Items per chunk: a task worth scheduling, and enough chunks to share 10^4 items between
/// cores.
const CHUNK: usize = 1024;

/// Fold every chunk of `items` with `fold` (in parallel), then combine the chunks' results in
/// input order with `combine`; `fold(&[])` when `items` is empty.
pub(crate) fn ordered<T: Sync, A: Send>(
    items: &[T],
    fold: impl Fn(&[T]) -> A + Sync + Send,
    combine: impl Fn(A, A) -> A,
) -> A {
    let parts: Vec<A> = items.par_chunks(CHUNK).map(&fold).collect();
    parts
        .into_iter()
        .reduce(combine)
        .unwrap_or_else(|| fold(&[]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same sum on pools of 1, 2 and 3 threads, bit for bit, where plain `par_iter` sums
    /// may differ in their last bits.
    #[test]
    fn sum_does_not_depend_on_the_pool() {
        let v: Vec<f64> = (0..100_000u32)
            .map(|i| 1.0 / (1.0 + f64::from(i)).powf(1.3))
            .collect();
        let sum = || ordered(&v, |c| c.iter().sum::<f64>(), |a, b| a + b);
        let on = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(sum)
        };
        let one = on(1);
        assert_eq!(one.to_bits(), on(2).to_bits());
        assert_eq!(one.to_bits(), on(3).to_bits());
        let seq: f64 = v.chunks(CHUNK).map(|c| c.iter().sum::<f64>()).sum();
        assert_eq!(one.to_bits(), seq.to_bits());
        assert_eq!(ordered(&[] as &[f64], |c| c.len(), |a, b| a + b), 0);
    }
}
