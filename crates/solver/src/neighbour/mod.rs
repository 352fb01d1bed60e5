//! Fixed-radius neighbour search on a uniform cell grid (cell edge = support radius).
//!
//! Dynamic particles are re-binned every step; the static boundary grid is built once and
//! only queried from the cells that hold dynamic particles. Rigid particles list only their
//! fluid partners (they are static among themselves). Escaped particles are parked: never
//! searched, never found. Dynamic particles are reordered along the Z-order curve of their
//! cells for memory locality (parked ones last).

mod candidates;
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
use candidates::CANDIDATES;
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
}

impl Neighbours {
    /// The grid of the dynamic particles (valid after [`Neighbours::search`]).
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Rebuilds all lists for positions `x` (phases `phase`, kernel-sum weights `w`) against
    /// the static `boundary_grid` over `bx` (weights `bw`).
    #[allow(clippy::too_many_arguments)]
    pub fn search(
        &mut self,
        spec: &GridSpec,
        domain: &Domain,
        kernel: &Kernel,
        x: &[Vec3],
        phase: &[Phase],
        w: &[f64],
        bw: &[f64],
        boundary_grid: &CellGrid,
    ) {
        // Escaped particles are out of every model: parked, neither searched nor found.
        self.grid
            .build_parked(spec, x, |i| phase[i] == Phase::Escaped);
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
        let grid = &self.grid;
        let periodic = domain.any_periodic();
        let fill = |lists: &mut NeighbourLists,
                    sums: &mut [f64],
                    traces: &mut [f64],
                    other: &CellGrid,
                    wt: &[f64],
                    skip_self: bool| {
            // The fluid lists keep W_ij too (XSPH, CSF normals); the boundary lists do not.
            let keep_w = skip_self;
            // Rigid particles list their fluid neighbours (heat, and the pairs' symmetry)
            // but never other rigid or boundary particles: static among themselves.
            let listed = |i: usize| match phase[i] {
                Phase::Fluid => true,
                Phase::Rigid => skip_self,
                Phase::Escaped => false,
            };
            lists
                .chunks
                .par_iter_mut()
                .zip(sums.par_chunks_mut(CHUNK))
                .zip(traces.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, ((out, sum), trace))| {
                    // Reserve last step's size plus 10 % so that the lists do not double.
                    let (len, cap) = (out.index.len(), out.index.capacity());
                    out.clear();
                    if cap < len + len / 10 {
                        out.reserve_exact(len + len / 10, keep_w);
                    }
                    // Consecutive particles mostly share a cell (Z-order): gather its
                    // neighbour cells' points once per run.
                    let skip = |i: usize| if skip_self { i as u32 } else { u32::MAX };
                    let pd = if periodic { Some(domain) } else { None };
                    let end = ((c + 1) * CHUNK).min(x.len());
                    // Bounding box of the listed particles that will reuse the gather made
                    // for particle i: those up to the next listed particle of another cell
                    // (unlisted particles are skipped and do not end the run).
                    let run_box = |i: usize, end: usize, cell: u32| {
                        let (mut lo, mut hi) = (x[i], x[i]);
                        for (j, xj) in x.iter().enumerate().take(end).skip(i + 1) {
                            if !listed(j) {
                                continue;
                            }
                            if grid.cell_of(j) != cell {
                                break;
                            }
                            lo = lo.inf(xj);
                            hi = hi.sup(xj);
                        }
                        (lo, hi)
                    };
                    CANDIDATES.with_borrow_mut(|cand| {
                        let mut cell = u32::MAX;
                        // The last row looked up, and the cell coordinates it is around.
                        let mut last_row: Option<([i64; 3], [u32; 27])> = None;
                        for i in c * CHUNK..end {
                            if listed(i) {
                                // Grow by an eighth rather than doubling when the lists
                                // outgrow their reserve (compression at impact).
                                if out.index.capacity() - out.index.len() < 512 {
                                    let extra = (out.index.capacity() / 8).max(1024);
                                    out.reserve_exact(extra, keep_w);
                                }
                                if grid.cell_of(i) != cell {
                                    cell = grid.cell_of(i);
                                    let coord = grid.cell_coord(cell);
                                    if other.may_neighbour(coord) {
                                        let row = match &last_row {
                                            Some((pc, prow)) => {
                                                other.neighbour_row_after(spec, coord, *pc, prow)
                                            }
                                            None => other.neighbour_row(spec, coord),
                                        };
                                        last_row = Some((coord, row));
                                        let run_box = (!periodic).then(|| run_box(i, end, cell));
                                        cand.gather(other, &row, wt, run_box, h2);
                                    } else {
                                        cand.clear();
                                    }
                                }
                                let start = out.index.len();
                                let (s, t) = cand.scan(&x[i], skip(i), h2, pd, kernel, keep_w, out);
                                sum[i - c * CHUNK] += s;
                                trace[i - c * CHUNK] += t;
                                if phase[i] != Phase::Fluid {
                                    out.retain_from(start, |j| phase[j as usize] == Phase::Fluid);
                                }
                            }
                            out.finish_particle();
                        }
                    });
                });
        };
        fill(
            &mut self.fluid,
            &mut self.kernel_sum,
            &mut self.gradient_trace,
            grid,
            w,
            true,
        );
        fill(
            &mut self.boundary,
            &mut self.kernel_sum,
            &mut self.gradient_trace,
            boundary_grid,
            bw,
            false,
        );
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
