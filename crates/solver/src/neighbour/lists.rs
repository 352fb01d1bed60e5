//! Compact neighbour lists: per particle, the neighbour indices and the kernel gradient
//! factor (dW/dr)/r of each pair, stored in fixed chunks of particles so that chunks are
//! filled in parallel without a counting pass and without reallocating between steps.

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::par::CHUNK;

/// One chunk's lists in CSR form.
#[derive(Default, Debug, Clone)]
pub struct ChunkLists {
    /// Start of each particle's run (len = particles in chunk + 1).
    pub offsets: Vec<u32>,
    /// Neighbour indices.
    pub index: Vec<u32>,
    /// (dW/dr)/r [m^-5] of each pair. W_ij is not kept (8 B a pair, a quarter of the
    /// fluid particles' memory): the few stages that read it recompute it
    /// ([`NeighbourLists::each_kernel`]).
    pub grad_factor: Vec<f64>,
}

impl ChunkLists {
    /// Empties the chunk, keeping its capacity.
    pub fn clear(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        self.index.clear();
        self.grad_factor.clear();
    }

    /// Reserves room for `extra` more pairs.
    pub fn reserve_exact(&mut self, extra: usize) {
        self.index.reserve_exact(extra);
        self.grad_factor.reserve_exact(extra);
    }

    /// Releases capacity beyond `n` pairs.
    pub fn shrink_to(&mut self, n: usize) {
        self.index.shrink_to(n);
        self.grad_factor.shrink_to(n);
    }

    /// Closes the current particle's run.
    #[inline]
    pub fn finish_particle(&mut self) {
        self.offsets.push(self.index.len() as u32);
    }
}

/// The most neighbours [`NeighbourLists::kernel_blocks`] passes at once.
pub const KERNEL_BLOCK: usize = 64;

/// |xi - xj|^2 as the search computes it, (dx^2 + dy^2) + dz^2.
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "avx2"))))]
#[inline(always)]
fn square(xi: &Vec3, xj: &Vec3) -> f64 {
    let (dx, dy, dz) = (xi.x - xj.x, xi.y - xj.y, xi.z - xj.z);
    dx * dx + dy * dy + dz * dz
}

/// The squared distances from `xi` of the neighbours `js` (non-periodic).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
use super::squares_avx2::squares;

/// The squared distances from `xi` of the neighbours `js` (non-periodic), one by one, and
/// the last one's up to the next multiple of four (as the AVX2 loop).
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
#[inline]
fn squares(xi: &Vec3, x: &[Vec3], js: &[u32], r2: &mut [f64]) {
    let Some(&last) = js.last() else { return };
    let r2 = &mut r2[..js.len().next_multiple_of(4)];
    for (k, r2) in r2.iter_mut().enumerate() {
        *r2 = square(xi, &x[js.get(k).copied().unwrap_or(last) as usize]);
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

    /// Calls `f(j, W_ij)` for every neighbour j of particle `i` at positions `x` (those the
    /// lists were built for), in list order: [`NeighbourLists::kernel_blocks`] pair by pair.
    #[inline]
    pub fn each_kernel(
        &self,
        i: usize,
        x: &[Vec3],
        domain: &Domain,
        kernel: &Kernel,
        mut f: impl FnMut(usize, f64),
    ) {
        self.kernel_blocks(i, x, domain, kernel, |js, ws| {
            for (&j, &w) in js.iter().zip(ws) {
                f(j as usize, w);
            }
        });
    }

    /// Calls `f(js, ws)` for consecutive blocks of up to [`KERNEL_BLOCK`] neighbours js of
    /// particle `i` at positions `x` (those the lists were built for), in list order, with
    /// their W_ij in `ws` (as long as `js`). W_ij is bitwise the value the search computed
    /// (the same r^2 = (dx^2 + dy^2) + dz^2 and [`Kernel::w_of_squares`]); by blocks so
    /// that the square roots, and what the caller computes per pair, vectorise.
    #[inline]
    pub fn kernel_blocks(
        &self,
        i: usize,
        x: &[Vec3],
        domain: &Domain,
        kernel: &Kernel,
        mut f: impl FnMut(&[u32], &[f64]),
    ) {
        let js = self.of(i).0;
        let xi = x[i];
        let periodic = domain.any_periodic();
        let (mut r2, mut w) = ([0.0; KERNEL_BLOCK], [0.0; KERNEL_BLOCK]);
        for block in js.chunks(KERNEL_BLOCK) {
            // Whole vectors: past the block's end the lanes hold values whose W is not
            // passed on (the last neighbour's again, or zeros where periodic).
            let m = block.len().next_multiple_of(4);
            let (r2, w) = (&mut r2[..m], &mut w[..m]);
            if periodic {
                for (r2, &j) in r2.iter_mut().zip(block) {
                    *r2 = domain.delta(&xi, &x[j as usize]).norm_squared();
                }
            } else {
                squares(&xi, x, block, r2);
            }
            kernel.w_of_squares(r2, w);
            f(block, &w[..block.len()]);
        }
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
                c.offsets.capacity() * 4 + c.index.capacity() * 4 + c.grad_factor.capacity() * 8
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// `each_kernel` passes every listed neighbour once, in list order, with W bitwise
    /// `kernel.w(r)` (r^2 as the search computes it), for runs of every length around the
    /// vector width and the block of 64, in open and periodic domains.
    #[test]
    fn recomputed_kernel_values_are_the_searchs() {
        let mut rng = crate::rng::SplitMix64(11);
        let x: Vec<Vec3> = (0..400)
            .map(|_| Vec3::new(rng.unit(), rng.unit(), rng.unit()) * 0.3)
            .collect();
        let kernel = Kernel::new(KernelKind::CubicSpline, 0.2);
        for periodic in [[false; 3], [true, false, true]] {
            let domain = Domain {
                min: Vec3::zeros(),
                max: Vec3::repeat(0.3),
                periodic,
            };
            for len in [0, 1, 3, 4, 5, 63, 64, 65, 67, 130, 399] {
                // Particle 0 lists particles len, len - 1, ..., 1.
                let index: Vec<u32> = (1..=len as u32).rev().collect();
                let lists = NeighbourLists {
                    chunks: vec![ChunkLists {
                        offsets: vec![0, len as u32],
                        grad_factor: vec![0.0; len],
                        index: index.clone(),
                    }],
                };
                let mut seen = Vec::new();
                lists.each_kernel(0, &x, &domain, &kernel, |j, w| seen.push((j as u32, w)));
                let js: Vec<u32> = seen.iter().map(|s| s.0).collect();
                assert_eq!(js, index);
                for &(j, w) in &seen {
                    let d = domain.delta(&x[0], &x[j as usize]);
                    let r2 = if domain.any_periodic() {
                        d.norm_squared()
                    } else {
                        square(&x[0], &x[j as usize])
                    };
                    let want = kernel.w(r2.sqrt());
                    assert_eq!(w.to_bits(), want.to_bits(), "len {len}, pair (0, {j})");
                }
            }
        }
    }
}
