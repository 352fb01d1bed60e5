//! Compact neighbour lists: per particle, the neighbour indices and the kernel gradient
//! factor (dW/dr)/r of each pair, stored in fixed chunks of particles so that chunks are
//! filled in parallel without a counting pass and without reallocating between steps.

use crate::par::CHUNK;

/// One chunk's lists in CSR form.
#[derive(Default, Debug, Clone)]
pub struct ChunkLists {
    /// Start of each particle's run (len = particles in chunk + 1).
    pub offsets: Vec<u32>,
    /// Neighbour indices.
    pub index: Vec<u32>,
    /// (dW/dr)/r [m^-5] of each pair.
    pub grad_factor: Vec<f64>,
    /// W_ij [m^-3] of each pair, where the lists keep it (the fluid lists: XSPH and the CSF
    /// normals' smoothing read it); empty otherwise.
    pub kernel: Vec<f64>,
}

impl ChunkLists {
    /// Empties the chunk, keeping its capacity.
    pub fn clear(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        self.index.clear();
        self.grad_factor.clear();
        self.kernel.clear();
    }

    /// Reserves room for `extra` more pairs (and their kernel values if `keep_w`).
    pub fn reserve_exact(&mut self, extra: usize, keep_w: bool) {
        self.index.reserve_exact(extra);
        self.grad_factor.reserve_exact(extra);
        if keep_w {
            self.kernel.reserve_exact(extra);
        }
    }

    /// Releases capacity beyond `n` pairs.
    pub fn shrink_to(&mut self, n: usize) {
        self.index.shrink_to(n);
        self.grad_factor.shrink_to(n);
        self.kernel.shrink_to(n);
    }

    /// Closes the current particle's run.
    #[inline]
    pub fn finish_particle(&mut self) {
        self.offsets.push(self.index.len() as u32);
    }
}

/// Neighbour lists of every particle of a set (against some other, or the same, set).
#[derive(Default, Debug, Clone)]
pub struct NeighbourLists {
    pub(crate) chunks: Vec<ChunkLists>,
}

impl NeighbourLists {
    /// Neighbours of particle `i`: (indices, gradient factors).
    #[inline(always)]
    pub fn of(&self, i: usize) -> (&[u32], &[f64]) {
        let (c, r) = self.run(i);
        (&c.index[r.clone()], &c.grad_factor[r])
    }

    /// The chunk holding particle `i` and the range of its run in it.
    #[inline(always)]
    fn run(&self, i: usize) -> (&ChunkLists, std::ops::Range<usize>) {
        let c = &self.chunks[i / CHUNK];
        let l = i % CHUNK;
        (c, c.offsets[l] as usize..c.offsets[l + 1] as usize)
    }

    /// Neighbours of particle `i` with their kernel values: (indices, W_ij). Only for lists
    /// that keep them (the fluid lists of [`crate::neighbour::Neighbours`]).
    #[inline(always)]
    pub fn of_kernel(&self, i: usize) -> (&[u32], &[f64]) {
        let (c, r) = self.run(i);
        (&c.index[r.clone()], &c.kernel[r])
    }

    /// Number of neighbours of particle `i`.
    #[inline]
    pub fn count(&self, i: usize) -> usize {
        self.run(i).1.len()
    }

    /// Total number of stored pairs.
    pub fn pairs(&self) -> usize {
        self.chunks.iter().map(|c| c.index.len()).sum()
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| {
                c.offsets.capacity() * 4
                    + c.index.capacity() * 4
                    + (c.grad_factor.capacity() + c.kernel.capacity()) * 8
            })
            .sum()
    }
}
