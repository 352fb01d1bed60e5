//! Deterministic parallel loops.
//!
//! Every per-particle result goes to its own slot; every reduction is split into fixed chunks
//! of [`CHUNK`] items whose partial results are combined in chunk order, so results do not
//! depend on the number of threads or on how rayon schedules work.

use rayon::prelude::*;

/// Items per work chunk (fixed: reductions depend on it, threads do not).
pub const CHUNK: usize = 512;

/// `f(i, &mut out[i])` for every i, in parallel.
pub fn for_each<T: Send>(out: &mut [T], f: impl Fn(usize, &mut T) + Sync) {
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let base = c * CHUNK;
            for (k, o) in chunk.iter_mut().enumerate() {
                f(base + k, o);
            }
        });
}

/// `f(i, &mut a[i], &mut b[i])` for every i, in parallel (`a` and `b` of equal length).
pub fn for_each2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut A, &mut B) + Sync,
) {
    assert_eq!(a.len(), b.len(), "for_each2 over slices of unequal length");
    a.par_chunks_mut(CHUNK)
        .zip(b.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, (ca, cb))| {
            let base = c * CHUNK;
            for (k, (x, y)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
                f(base + k, x, y);
            }
        });
}

/// Like [`for_each`], and returns the sum of the values `f` returns, combined in a fixed order.
pub fn for_each_sum<T: Send>(out: &mut [T], f: impl Fn(usize, &mut T) -> f64 + Sync) -> f64 {
    let partial: Vec<f64> = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let base = c * CHUNK;
            let mut s = 0.0;
            for (k, o) in chunk.iter_mut().enumerate() {
                s += f(base + k, o);
            }
            s
        })
        .collect();
    partial.iter().sum()
}

/// Like [`for_each2`], and returns the two sums of the pairs `f` returns, each combined in
/// the fixed order of [`for_each_sum`] (bitwise two separate such sums, in one pass).
pub fn for_each2_sum2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut A, &mut B) -> (f64, f64) + Sync,
) -> (f64, f64) {
    assert_eq!(
        a.len(),
        b.len(),
        "for_each2_sum2 needs slices of one length"
    );
    let partial: Vec<(f64, f64)> = a
        .par_chunks_mut(CHUNK)
        .zip(b.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (ca, cb))| {
            let base = c * CHUNK;
            let (mut s, mut t) = (0.0, 0.0);
            for (k, (x, y)) in ca.iter_mut().zip(cb.iter_mut()).enumerate() {
                let (u, v) = f(base + k, x, y);
                s += u;
                t += v;
            }
            (s, t)
        })
        .collect();
    (
        partial.iter().map(|p| p.0).sum(),
        partial.iter().map(|p| p.1).sum(),
    )
}

/// Like [`for_each`], and returns the maximum of the values `f` returns (NaN propagates).
pub fn for_each_max<T: Send>(out: &mut [T], f: impl Fn(usize, &mut T) -> f64 + Sync) -> f64 {
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let base = c * CHUNK;
            let mut m = f64::NEG_INFINITY;
            for (k, o) in chunk.iter_mut().enumerate() {
                m = nan_max(m, f(base + k, o));
            }
            m
        })
        .reduce(|| f64::NEG_INFINITY, nan_max)
}

/// Sum of `f(i)` over `0..n`, in fixed chunks combined in order.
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

/// Maximum of `f(i)` over `0..n` (order-independent); `f64::NEG_INFINITY` when n = 0.
/// NaN values propagate (a NaN anywhere gives NaN) so that blow-ups are never hidden.
pub fn max(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks = n.div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut m = f64::NEG_INFINITY;
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                m = nan_max(m, f(i));
            }
            m
        })
        .reduce(|| f64::NEG_INFINITY, nan_max)
}

#[inline]
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// `out[k] = f(a[js[k]], b[js[k]], k)` for every k, in a loop without bounds checks so that
/// the compiler vectorises it with gathers (a per-pair coefficient from two per-particle
/// fields: XSPH's 2 m_j / (rho_i + rho_j) W_ij). Panics if an index is out of range.
#[inline]
pub fn gather_pairs(
    js: &[u32],
    a: &[f64],
    b: &[f64],
    out: &mut [f64],
    f: impl Fn(f64, f64, usize) -> f64,
) {
    let n = js.len();
    assert!(out.len() >= n);
    let len = a.len().min(b.len());
    let max = js.iter().copied().max().unwrap_or(0) as usize;
    assert!(
        n == 0 || max < len,
        "gather_pairs: index {max} out of {len}"
    );
    for k in 0..n {
        // SAFETY: k < n <= out.len(), and every js[k] <= max < a.len(), b.len() (checked).
        unsafe {
            let j = *js.get_unchecked(k) as usize;
            *out.get_unchecked_mut(k) = f(*a.get_unchecked(j), *b.get_unchecked(j), k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_do_not_depend_on_thread_count() {
        let n = 100_003;
        let f = |i: usize| ((i as f64) * 0.37).sin() * 1e-3 + 1.0 / (1.0 + i as f64);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| sum(n, f));
        let b = two.install(|| sum(n, f));
        assert_eq!(a.to_bits(), b.to_bits());
        let mut out = vec![0.0; n];
        let c = two.install(|| {
            for_each_sum(&mut out, |i, o| {
                *o = f(i);
                *o
            })
        });
        assert_eq!(a.to_bits(), c.to_bits());
    }

    #[test]
    fn max_propagates_nan() {
        assert!(max(10_000, |i| if i == 7777 { f64::NAN } else { i as f64 }).is_nan());
        assert_eq!(max(10_000, |i| i as f64), 9999.0);
    }

    #[test]
    fn gathered_pairs_are_the_indexed_ones() {
        let (a, b): (Vec<f64>, Vec<f64>) =
            (0..50).map(|i| (i as f64, 1.0 / (1.0 + i as f64))).unzip();
        let js: Vec<u32> = (0..37).map(|k| (k * 7 % 50) as u32).collect();
        let mut out = vec![0.0; 40];
        gather_pairs(&js, &a, &b, &mut out, |x, y, k| x / (1.0 + y) + k as f64);
        for (k, &j) in js.iter().enumerate() {
            let j = j as usize;
            assert_eq!(out[k], a[j] / (1.0 + b[j]) + k as f64);
        }
        assert!(out[js.len()..].iter().all(|&o| o == 0.0));
    }

    #[test]
    #[should_panic(expected = "out of")]
    fn gathered_pairs_check_their_indices() {
        let mut out = vec![0.0; 2];
        gather_pairs(&[0, 3], &[1.0; 3], &[1.0; 4], &mut out, |x, _, _| x);
    }
}
