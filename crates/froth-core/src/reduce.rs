//! Reductions whose result does not depend on the thread count.
//!
//! Floating-point addition is not associative, so a parallel sum that splits work by thread
//! differs between runs with 1 and 2 threads. These sum fixed-size chunks in parallel and then
//! add the chunk sums in order: the same answer for any number of threads.

use rayon::prelude::*;

pub const CHUNK: usize = 4096;

/// Sum of `f(i)` for `i` in `0..n`, deterministic.
pub fn sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    let partial: Vec<f64> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut s = 0.0;
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                s += f(i);
            }
            s
        })
        .collect();
    partial.iter().sum()
}

/// Maximum of `f(i)` (max is exact in any order), `init` if `n == 0`.
pub fn max(n: usize, init: f64, f: impl Fn(usize) -> f64 + Sync + Send) -> f64 {
    (0..n).into_par_iter().map(f).reduce(|| init, f64::max)
}

/// (minimum, maximum) of `f(i)` in one pass (exact in any order); (inf, -inf) if `n == 0`.
pub fn range(n: usize, f: impl Fn(usize) -> f64 + Sync + Send) -> (f64, f64) {
    (0..n)
        .into_par_iter()
        .map(|i| {
            let y = f(i);
            (y, y)
        })
        .reduce(
            || (f64::INFINITY, f64::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        )
}

#[cfg(test)]
mod tests {
    #[test]
    fn sum_same_for_any_thread_count() {
        let f = |i: usize| ((i as f64) * 0.1).sin() * 1e-3 + 1.0 / (i as f64 + 1.0);
        let s1 = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| super::sum(100_000, f));
        let s3 = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap()
            .install(|| super::sum(100_000, f));
        assert_eq!(s1.to_bits(), s3.to_bits());
        let direct: f64 = (0..100_000).map(f).sum();
        assert!((s1 - direct).abs() < 1e-9 * direct.abs());
    }

    #[test]
    fn range_is_the_smallest_and_the_largest() {
        let f = |i: usize| ((i as f64) * 0.37).sin() * (i as f64);
        let (lo, hi) = super::range(50_000, f);
        let direct = (0..50_000).map(f);
        assert_eq!(lo, direct.clone().fold(f64::INFINITY, f64::min));
        assert_eq!(hi, direct.fold(f64::NEG_INFINITY, f64::max));
        assert_eq!(super::range(0, f), (f64::INFINITY, f64::NEG_INFINITY));
    }
}
