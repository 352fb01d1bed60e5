//! Fixed-radius neighbour search on a uniform cell grid (cell edge = support radius).
//!
//! Dynamic particles are re-binned every step; the static boundary grid is built once and
//! only queried from the cells that hold dynamic particles. Rigid particles list only their
//! fluid partners (they are static among themselves) and scan only the fluid points around
//! them: their rigid partners' share of the kernel sums is cached between searches and
//! recomputed only around particles that froze since the last one. Escaped particles are parked: never
//! searched, never found. Dynamic particles are reordered along the Z-order curve of their
//! cells for memory locality (parked ones last).

mod candidates;
mod fill;
pub mod grid;
mod lists;
pub mod zorder;

pub use grid::{CellGrid, GridSpec};
pub use lists::{ChunkLists, NeighbourLists};

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::par::CHUNK;
use crate::state::Phase;
use fill::{ChunkOut, Fill};
use rayon::prelude::*;

/// Neighbour lists of the dynamic particles, against themselves and against the boundary.
#[derive(Default, Debug)]
pub struct Neighbours {
    /// Dynamic-dynamic pairs (self excluded).
    pub fluid: NeighbourLists,
    /// Dynamic-boundary pairs.
    pub boundary: NeighbourLists,
    /// Per dynamic particle: sum_j w_j W_ij over both lists (self excluded), with the
    /// weights passed to [`Neighbours::search`] (the density sum, computed during the search).
    pub kernel_sum: Vec<f64>,
    /// Per dynamic particle: sum_j w_j |x_ij|^2 (dW/dr)/r over both lists, i.e. the trace of
    /// sum_j w_j x_ij (x) grad W_ij (-3 for an exact gradient), from the search; after
    /// [`crate::model::gradient_correction_bonet1999::renormalise`] (`gamma_ready`), the
    /// pressure-gradient factor gamma_i instead.
    pub gradient_trace: Vec<f64>,
    /// Per fluid particle: sum_j V_j grad W_ij over both lists with rest and boundary volumes
    /// [1/m] (the CSF colour gradient), set with the DFSPH factor
    /// ([`crate::model::pressure::dfsph_bender2015::compute_factor`]); zero elsewhere.
    pub volume_gradient: Vec<Vec3>,
    /// Whether `gradient_trace` holds gamma_i (set by the renormalisation, cleared by a
    /// search).
    pub gamma_ready: bool,
    grid: CellGrid,
    /// Per particle: a rigid particle's rigid partners' share of `kernel_sum` and of
    /// `gradient_trace`, summed in the order of the partners' ids (so a share cached for
    /// many steps equals one recomputed after a restore, bitwise); NaN where not known.
    /// Static until a partner freezes.
    rigid_share: [Vec<f64>; 2],
    /// Reordering buffer for the shares (their own: a buffer shared with the particles'
    /// reordering, sized to every particle, would be shrunk and regrown each step).
    share_scratch: Vec<f64>,
    /// Per cell of `grid`: whether it holds a rigid particle whose share is not known (the
    /// shares of the rigid particles around it are recomputed).
    dirty: Vec<bool>,
    /// Whether `dirty` marks any cell, and whether any particle was rigid at the last
    /// search (else the shares are all unknown and reordering them is skipped).
    any_dirty: bool,
    any_rigid: bool,
}

impl Neighbours {
    /// How many particles the last search covered (the lists' and sums' length: the live
    /// particles, [`crate::state::ParticleSet::live`]).
    pub fn searched(&self) -> usize {
        self.kernel_sum.len()
    }

    /// The grid of the dynamic particles (valid after [`Neighbours::search`]).
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Rebuilds all lists for positions `x` (phases `phase`, stable ids `pid`, kernel-sum
    /// weights `w`) against the static `boundary_grid` over `bx` (weights `bw`).
    /// The rigid shares cached by the last search are taken to belong to the same particles,
    /// reordered through [`Neighbours::permute_rigid_shares`], with any new ones appended;
    /// after anything else (a restore, another particle set) call
    /// [`Neighbours::forget_rigid_shares`].
    #[allow(clippy::too_many_arguments)]
    pub fn search(
        &mut self,
        spec: &GridSpec,
        domain: &Domain,
        kernel: &Kernel,
        x: &[Vec3],
        phase: &[Phase],
        pid: &[u32],
        w: &[f64],
        bw: &[f64],
        boundary_grid: &CellGrid,
    ) {
        // Escaped particles are out of every model: parked, neither searched nor found.
        self.grid
            .build_parked(spec, x, |i| phase[i] == Phase::Escaped);
        // Rigid particles whose share is not known (frozen since the last search) mark their
        // cell: every rigid particle within reach of one recomputes its share. Particles
        // that are not rigid forget theirs (they may freeze later).
        let n = x.len();
        for share in &mut self.rigid_share {
            if share.len() > n {
                share.clear();
            }
            crate::buffer::resize_exact(share, n, f64::NAN);
        }
        self.dirty.clear();
        crate::buffer::resize_exact(&mut self.dirty, self.grid.cells(), false);
        let (mut any_dirty, mut any_rigid) = (false, false);
        if self.any_rigid || phase.contains(&Phase::Rigid) {
            for (i, &ph) in phase.iter().enumerate() {
                if ph != Phase::Rigid {
                    self.rigid_share[0][i] = f64::NAN;
                } else {
                    any_rigid = true;
                    if self.rigid_share[0][i].is_nan() {
                        self.dirty[self.grid.cell_of(i) as usize] = true;
                        any_dirty = true;
                    }
                }
            }
        }
        (self.any_dirty, self.any_rigid) = (any_dirty, any_rigid);
        let h2 = kernel.support_radius() * kernel.support_radius();
        let chunks = x.len().div_ceil(CHUNK);
        for lists in [&mut self.fluid, &mut self.boundary] {
            lists.chunks.resize_with(chunks, Default::default);
        }
        self.kernel_sum.clear();
        crate::buffer::resize_exact(&mut self.kernel_sum, x.len(), 0.0);
        self.gradient_trace.clear();
        crate::buffer::resize_exact(&mut self.gradient_trace, x.len(), 0.0);
        self.gamma_ready = false;
        let [share_w, share_t] = &mut self.rigid_share;
        let any_rigid = self.any_rigid;
        let mut fill = Fill {
            spec,
            domain,
            kernel,
            x,
            phase,
            pid,
            grid: &self.grid,
            other: &self.grid,
            wt: w,
            dirty: &self.dirty,
            any_dirty: self.any_dirty,
            dynamic: true,
            h2,
        };
        // Rigid particles are not listed against the boundary: their shares stay as they are.
        for (lists, boundary) in [(&mut self.fluid, false), (&mut self.boundary, true)] {
            if boundary {
                (fill.other, fill.wt, fill.dynamic) = (boundary_grid, bw, false);
            }
            let fill = &fill;
            lists
                .chunks
                .par_iter_mut()
                .zip(self.kernel_sum.par_chunks_mut(CHUNK))
                .zip(self.gradient_trace.par_chunks_mut(CHUNK))
                .zip(share_w.par_chunks_mut(CHUNK))
                .zip(share_t.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, ((((lists, sum), trace), share_w), share_t))| {
                    let o = ChunkOut {
                        lists,
                        sum,
                        trace,
                        share_w,
                        share_t,
                    };
                    if any_rigid {
                        fill.chunk::<true>(c, o);
                    } else {
                        fill.chunk::<false>(c, o);
                    }
                });
        }
    }

    /// Reorders the cached rigid shares with the particles (new index k: old particle
    /// `perm[k]`; particles beyond the cache's end are new, their shares unknown).
    pub fn permute_rigid_shares(&mut self, perm: &[u32]) {
        if !self.any_rigid {
            // All unknown: nothing to move.
            return;
        }
        let scratch = &mut self.share_scratch;
        for share in &mut self.rigid_share {
            scratch.clear();
            crate::buffer::reserve_for(scratch, perm.len());
            scratch.extend(
                perm.iter()
                    .map(|&k| share.get(k as usize).copied().unwrap_or(f64::NAN)),
            );
            std::mem::swap(share, scratch);
        }
    }

    /// Drops the cached rigid shares: the next search recomputes every one.
    pub fn forget_rigid_shares(&mut self) {
        self.any_rigid = false;
        for share in &mut self.rigid_share {
            share.clear();
        }
    }

    /// The pressure-gradient factor gamma_i, if the renormalisation ran (else None: 1).
    #[inline(always)]
    pub fn gamma(&self) -> Option<&[f64]> {
        self.gamma_ready.then_some(&self.gradient_trace[..])
    }

    /// Bytes held by lists and grids.
    pub fn heap_bytes(&self) -> usize {
        self.fluid.heap_bytes()
            + self.boundary.heap_bytes()
            + self.grid.heap_bytes()
            + (self.kernel_sum.capacity() + self.gradient_trace.capacity()) * 8
            + (self.rigid_share.iter().map(Vec::capacity).sum::<usize>()
                + self.share_scratch.capacity())
                * 8
            + self.dirty.capacity()
            + self.volume_gradient.capacity() * 24
    }
}

/// Brute-force O(n m) neighbour indices of `xi` among `other` within the support radius
/// (test oracle).
pub fn brute_force(
    domain: &Domain,
    h: f64,
    xi: &Vec3,
    other: &[Vec3],
    skip: Option<usize>,
) -> Vec<u32> {
    (0..other.len())
        .filter(|&j| Some(j) != skip && domain.delta(xi, &other[j]).norm_squared() < h * h)
        .map(|j| j as u32)
        .collect()
}
