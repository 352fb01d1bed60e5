//! Fixed-radius neighbour search on a uniform cell grid (cell edge = support radius).
//!
//! Dynamic particles are re-binned every step; the static boundary grid is built once and
//! only queried from the cells that hold dynamic particles. Rigid particles get no lists of
//! their own (they are not re-searched among themselves). Dynamic particles are reordered
//! along the Z-order curve of their cells every few steps for memory locality.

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
        self.grid.build(spec, x);
        let h2 = kernel.support_radius() * kernel.support_radius();
        let chunks = x.len().div_ceil(CHUNK);
        for lists in [&mut self.fluid, &mut self.boundary] {
            lists.chunks.resize_with(chunks, Default::default);
        }
        self.kernel_sum.clear();
        self.kernel_sum.resize(x.len(), 0.0);
        let grid = &self.grid;
        let periodic = domain.any_periodic();
        let fill = |lists: &mut NeighbourLists,
                    sums: &mut [f64],
                    other: &CellGrid,
                    wt: &[f64],
                    skip_self: bool| {
            lists
                .chunks
                .par_iter_mut()
                .zip(sums.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (out, sum))| {
                    // Reserve last step's size plus 10 % so that the lists do not double.
                    let (len, cap) = (out.index.len(), out.index.capacity());
                    out.clear();
                    if cap < len + len / 10 {
                        out.index.reserve_exact(len + len / 10);
                        out.grad_factor.reserve_exact(len + len / 10);
                    }
                    // Consecutive particles mostly share a cell (Z-order): look its
                    // neighbour cells up once per run.
                    let (mut cell, mut row) = (u32::MAX, [u32::MAX; 27]);
                    for i in c * CHUNK..((c + 1) * CHUNK).min(x.len()) {
                        if phase[i] == Phase::Fluid {
                            // Grow by an eighth rather than doubling when the lists outgrow
                            // their reserve (compression at impact).
                            if out.index.capacity() - out.index.len() < 128 {
                                let extra = (out.index.capacity() / 8).max(256);
                                out.index.reserve_exact(extra);
                                out.grad_factor.reserve_exact(extra);
                            }
                            let xi = x[i];
                            let mut s = 0.0;
                            if grid.cell_of(i) != cell {
                                cell = grid.cell_of(i);
                                row = other.neighbour_row(spec, grid.cell_coord(cell));
                            }
                            for &nc in &row {
                                if nc == u32::MAX {
                                    continue;
                                }
                                let (xs, start, ids) = other.cell_points(nc);
                                macro_rules! visit {
                                    ($j:expr, $xj:expr) => {{
                                        let j: u32 = $j;
                                        let d = if periodic {
                                            domain.delta(&xi, $xj)
                                        } else {
                                            xi - $xj
                                        };
                                        let r2 = d.norm_squared();
                                        if r2 < h2 && !(skip_self && j as usize == i) {
                                            let r = r2.sqrt();
                                            out.index.push(j);
                                            out.grad_factor.push(kernel.grad_factor(r));
                                            s += wt[j as usize] * kernel.w(r);
                                        }
                                    }};
                                }
                                if ids.is_empty() {
                                    for (k, xj) in xs.iter().enumerate() {
                                        visit!(start + k as u32, xj);
                                    }
                                } else {
                                    for (xj, &(_, j)) in xs.iter().zip(ids) {
                                        visit!(j, xj);
                                    }
                                }
                            }
                            sum[i - c * CHUNK] += s;
                        }
                        out.finish_particle();
                    }
                });
        };
        fill(&mut self.fluid, &mut self.kernel_sum, grid, w, true);
        fill(
            &mut self.boundary,
            &mut self.kernel_sum,
            boundary_grid,
            bw,
            false,
        );
    }

    /// Bytes held by lists and grids.
    pub fn heap_bytes(&self) -> usize {
        self.fluid.heap_bytes()
            + self.boundary.heap_bytes()
            + self.grid.heap_bytes()
            + self.kernel_sum.capacity() * 8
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
