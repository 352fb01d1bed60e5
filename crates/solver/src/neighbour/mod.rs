//! Fixed-radius neighbour search on a uniform cell grid (cell edge = support radius).
//!
//! Dynamic particles are re-binned every step; the static boundary grid is built once and
//! only queried from the cells that hold dynamic particles. Rigid particles list only their
//! fluid partners (they are static among themselves) and scan only the fluid points around
//! them: their rigid partners' share of the kernel sums is cached between searches and
//! recomputed only around particles that froze since the last one; cells of rigid particles
//! with neither fluid nor a newly frozen particle near them are skipped whole (no row
//! lookup, no gather), where they outnumber the cells that mark. Escaped particles are parked: never
//! searched, never found. Dynamic particles are reordered along the Z-order curve of their
//! cells for memory locality (parked ones last).

mod candidates;
mod fill;
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
mod gather_avx2;
pub mod grid;
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
mod hits_avx2;
mod lists;
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
mod squares_avx2;
pub mod zorder;

pub use grid::{CellGrid, GridSpec};
pub use lists::{ChunkLists, KERNEL_BLOCK, NeighbourLists};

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
    /// Per cell of `grid`, when any particle is rigid: [`cell_flags`] bits (whether it holds
    /// a rigid particle whose share is not known, whose neighbours recompute theirs; whether
    /// it holds fluid; whether either is among its 27 cells).
    flags: Vec<u8>,
    /// Whether any cell is DIRTY, and whether any particle was rigid at the last
    /// search (else the shares are all unknown and reordering them is skipped).
    any_dirty: bool,
    any_rigid: bool,
    /// Whether the last search skipped the rigid cells far from fluid (see `cell_flags`).
    skipped_far_rigid: bool,
}

impl Neighbours {
    /// How many particles the last search covered (the lists' and sums' length: the live
    /// particles, [`crate::state::ParticleSet::live`]).
    pub fn searched(&self) -> usize {
        self.kernel_sum.len()
    }

    /// Whether the last search marked the cells near fluid and skipped the rigid cells far
    /// from it (done only where those outnumber the cells that mark; a diagnostic).
    pub fn skipped_far_rigid(&self) -> bool {
        self.skipped_far_rigid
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
        self.grid.build_dense(spec);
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
        self.flags.clear();
        let (mut any_dirty, mut any_rigid) = (false, false);
        if self.any_rigid || phase.contains(&Phase::Rigid) {
            crate::buffer::resize_exact(&mut self.flags, self.grid.cells(), 0);
            for (i, &ph) in phase.iter().enumerate() {
                let cell = &mut self.flags[self.grid.cell_of(i) as usize];
                match ph {
                    Phase::Rigid => {
                        *cell |= cell_flags::RIGID;
                        any_rigid = true;
                        if self.rigid_share[0][i].is_nan() {
                            *cell |= cell_flags::DIRTY;
                            any_dirty = true;
                        }
                    }
                    Phase::Fluid => *cell |= cell_flags::FLUID,
                    Phase::Escaped => {}
                }
                if ph != Phase::Rigid {
                    self.rigid_share[0][i] = f64::NAN;
                }
            }
            self.skipped_far_rigid = cell_flags::mark_near(&self.grid, spec, &mut self.flags);
        } else {
            self.skipped_far_rigid = false;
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
            flags: &self.flags,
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
            + self.flags.capacity()
            + self.volume_gradient.capacity() * 24
    }
}

/// Per-cell bits of a search with rigid particles. A rigid particle lists only fluid
/// partners and recomputes its cached share only beside a DIRTY cell: in a cell with neither
/// near it, it does no per-cell work at all (no row lookup, no gather).
pub(super) mod cell_flags {
    use super::CellGrid;
    use super::GridSpec;

    /// Holds a rigid particle whose share is not known.
    pub const DIRTY: u8 = 1;
    /// Holds a fluid particle.
    pub const FLUID: u8 = 2;
    /// A DIRTY cell is among its 27.
    pub const NEAR_DIRTY: u8 = 4;
    /// A FLUID cell is among its 27.
    pub const NEAR_FLUID: u8 = 8;
    /// Holds a rigid particle.
    pub const RIGID: u8 = 16;

    /// Sets the NEAR bits: each DIRTY or FLUID cell marks the cells of its row (the
    /// neighbour relation is symmetric away from the key range's edge, where the fill looks
    /// the row up anyway). Marking costs a row per marking cell and saves at most one per
    /// rigid cell without fluid: where those are not the more numerous, every cell is marked
    /// near instead (the fill then looks every row up, as without the flags).
    /// Returns whether it marked selectively.
    pub fn mark_near(grid: &CellGrid, spec: &GridSpec, flags: &mut [u8]) -> bool {
        let marking = flags.iter().filter(|&&f| f & (DIRTY | FLUID) != 0).count();
        let rigid_only = flags
            .iter()
            .filter(|&&f| f & (RIGID | FLUID) == RIGID)
            .count();
        if rigid_only <= marking {
            flags.iter_mut().for_each(|f| *f |= NEAR_DIRTY | NEAR_FLUID);
            return false;
        }
        // Cells come in Z-order: each row mostly follows from the last one looked up.
        let mut last: Option<([i64; 3], [u32; 27])> = None;
        for c in 0..flags.len() {
            let f = flags[c];
            let near = if f & DIRTY != 0 { NEAR_DIRTY } else { 0 }
                | if f & FLUID != 0 { NEAR_FLUID } else { 0 };
            if near == 0 {
                continue;
            }
            let coord = grid.cell_coord(c as u32);
            let row = match &last {
                Some((pc, prow)) => grid.neighbour_row_after(spec, coord, *pc, prow),
                None => grid.neighbour_row(spec, coord),
            };
            for &r in &row {
                if r != u32::MAX {
                    flags[r as usize] |= near;
                }
            }
            last = Some((coord, row));
        }
        true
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
