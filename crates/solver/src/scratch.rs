//! Per-particle vector buffers that stages borrow for one `apply` and give back, so that
//! the stages of a step share them instead of each holding its own between steps: the peak
//! is the largest set one stage uses at once (Weiler 2018's CG, four), not the sum over
//! stages (seven with CSF and XSPH: 72 B a particle less). Buffers keep their capacity, so
//! after the first step no take allocates.

use crate::Vec3;

/// The shared pool of `Vec<Vec3>` buffers.
#[derive(Default, Debug)]
pub struct Vec3Pool {
    free: Vec<Vec<Vec3>>,
}

impl Vec3Pool {
    /// A buffer of length `n` whose contents are unspecified (stale values of an earlier
    /// user, or zeros where it grew): the taker writes every entry before reading it.
    pub fn take(&mut self, n: usize) -> Vec<Vec3> {
        let mut v = self.free.pop().unwrap_or_default();
        if v.len() >= n {
            v.truncate(n);
        } else {
            crate::buffer::reserve_for(&mut v, n);
            v.resize(n, Vec3::zeros());
        }
        v
    }

    /// Returns a buffer taken with [`Vec3Pool::take`].
    pub fn give(&mut self, v: Vec<Vec3>) {
        self.free.push(v);
    }

    /// Bytes held by the buffers in the pool.
    pub fn heap_bytes(&self) -> usize {
        self.free.iter().map(crate::buffer::bytes).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_are_reused_with_their_capacity() {
        let mut pool = Vec3Pool::default();
        let (a, b) = (pool.take(100), pool.take(10));
        assert_eq!((a.len(), b.len()), (100, 10));
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        pool.give(a);
        pool.give(b);
        // Last given, first taken; shorter takes keep the capacity, longer ones grow it.
        let c = pool.take(5);
        assert_eq!((c.len(), c.as_ptr()), (5, pb));
        let d = pool.take(50);
        assert_eq!((d.len(), d.as_ptr()), (50, pa));
        assert!(pool.take(7).len() == 7, "an empty pool makes a new buffer");
        pool.give(c);
        assert!(pool.heap_bytes() >= 10 * size_of::<Vec3>());
    }
}
