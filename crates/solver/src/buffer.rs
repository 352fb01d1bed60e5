//! Per-particle buffers sized to the particle count.
//!
//! The count grows in steps (each droplet released adds one droplet's particles), and
//! `Vec::resize` doubles the capacity when it grows: after the releases up to 40 % of every
//! per-particle buffer lay unused. Measured on the smoke build-up: peak heap 54.7 MB with
//! doubling, 44.9 MB with exact growth (heaptrack). The peak RSS stays as it was (capacity
//! never written is never resident): this keeps the address space and the solver's
//! `heap_bytes` true to what is used.

/// Resizes `v` to `n` (new entries `value`), growing the capacity to exactly `n`.
#[inline]
pub fn resize_exact<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    reserve_for(v, n);
    v.resize(n, value);
}

/// Grows the capacity of `v` to exactly `n` if it is smaller.
#[inline]
pub fn reserve_for<T>(v: &mut Vec<T>, n: usize) {
    if v.capacity() < n {
        v.reserve_exact(n - v.len());
    }
}

/// Appends `value`, growing a full `v` by exactly `step` entries rather than doubling (for
/// many small lists that gain an entry now and then).
#[inline]
pub fn push_growing_by<T>(v: &mut Vec<T>, value: T, step: usize) {
    if v.len() == v.capacity() {
        v.reserve_exact(step);
    }
    v.push(value);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_is_exact_and_shrinking_keeps_capacity() {
        let mut v = vec![1u8; 1000];
        resize_exact(&mut v, 1001, 2);
        assert_eq!((v.len(), v.capacity(), v[1000]), (1001, 1001, 2));
        resize_exact(&mut v, 10, 0);
        assert_eq!((v.len(), v.capacity()), (10, 1001));
        let mut w: Vec<u8> = Vec::with_capacity(4);
        reserve_for(&mut w, 3000);
        assert_eq!(w.capacity(), 3000);
        let mut u: Vec<u8> = Vec::new();
        for k in 0..9 {
            push_growing_by(&mut u, k, 4);
        }
        assert_eq!((u.len(), u.capacity()), (9, 12));
    }
}
