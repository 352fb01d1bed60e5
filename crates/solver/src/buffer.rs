//! Per-particle buffers sized to the particle count.
//!
//! The count grows in steps (each droplet released adds one droplet's particles), and
//! `Vec::resize` doubles the capacity when it grows: after the releases up to 40 % of every
//! per-particle buffer lay unused. Measured on the smoke build-up: peak heap 54.7 MB with
//! doubling, 44.9 MB with exact growth (heaptrack). The peak RSS stays as it was (capacity
//! never written is never resident): this keeps the address space and the solver's
//! `heap_bytes` true to what is used.
//!
//! The count also falls: escaped particles leave the live set, and the fluid rows of the
//! viscosity solve shrink as the coating freezes (late in the coarse build-up a sixth of the
//! particles are fluid). A buffer whose capacity exceeds its length by more than a quarter
//! is shrunk to fit, so that the peak RSS at the end of a run is not the sum of every
//! buffer's earlier peak; the quarter (and a floor of [`SHRINK_FLOOR`] entries) keeps the
//! reallocations rare.

/// Entries of spare capacity that are never worth a reallocation.
/// Bytes a vector holds (its capacity, not its length).
#[inline]
pub fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * size_of::<T>()
}

pub const SHRINK_FLOOR: usize = 4096;

/// Resizes `v` to `n` (new entries `value`), fitting the capacity to `n` ([`reserve_for`]).
#[inline]
pub fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    v.truncate(n);
    reserve_for(v, n);
    v.resize(n, value);
}

/// Fits the capacity of `v` for `n` entries: grows it to exactly `n` if smaller, shrinks
/// it to `n` (or the length, if longer) if larger by more than a quarter and
/// [`SHRINK_FLOOR`].
#[inline]
pub fn reserve_for<T>(v: &mut Vec<T>, n: usize) {
    if v.capacity() < n {
        v.reserve_exact(n - v.len());
    } else if v.capacity() > n + n / 4 + SHRINK_FLOOR {
        v.shrink_to(n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_is_exact_and_only_large_shrinking_releases() {
        let mut v = vec![1u8; 1000];
        resize_exact(&mut v, 1001, 2);
        assert_eq!((v.len(), v.capacity(), v[1000]), (1001, 1001, 2));
        resize_exact(&mut v, 10, 0);
        assert_eq!((v.len(), v.capacity()), (10, 1001));
        let mut big = vec![0.0f64; 100_000];
        resize_exact(&mut big, 90_000, 0.0);
        assert_eq!(big.capacity(), 100_000, "a tenth less: kept");
        resize_exact(&mut big, 50_000, 0.0);
        assert_eq!(
            (big.len(), big.capacity()),
            (50_000, 50_000),
            "half: released"
        );
        big.clear();
        reserve_for(&mut big, 30_000);
        assert_eq!(big.capacity(), 30_000);
        let mut w: Vec<u8> = Vec::with_capacity(4);
        reserve_for(&mut w, 3000);
        assert_eq!(w.capacity(), 3000);
    }
}
