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
    boundary_cells: Vec<[u32; 27]>,
    fluid_cells: Vec<[u32; 27]>,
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
        self.grid
            .neighbour_cells_of(spec, &self.grid, &mut self.fluid_cells);
        boundary_grid.neighbour_cells_of(spec, &self.grid, &mut self.boundary_cells);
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
                    cells: &[[u32; 27]],
                    other: &CellGrid,
                    wt: &[f64],
                    skip_self: bool| {
            lists
                .chunks
                .par_iter_mut()
                .zip(sums.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (out, sum))| {
                    out.clear();
                    for i in c * CHUNK..((c + 1) * CHUNK).min(x.len()) {
                        if phase[i] == Phase::Fluid {
                            let xi = x[i];
                            let mut s = 0.0;
                            for &nc in &cells[grid.cell_of(i) as usize] {
                                if nc == u32::MAX {
                                    continue;
                                }
                                let (xs, ids) = other.cell_points(nc);
                                for (xj, &(_, j)) in xs.iter().zip(ids) {
                                    let d = if periodic {
                                        domain.delta(&xi, xj)
                                    } else {
                                        xi - xj
                                    };
                                    let r2 = d.norm_squared();
                                    if r2 < h2 && !(skip_self && j as usize == i) {
                                        let r = r2.sqrt();
                                        out.index.push(j);
                                        out.grad_factor.push(kernel.grad_factor(r));
                                        s += wt[j as usize] * kernel.w(r);
                                    }
                                }
                            }
                            sum[i - c * CHUNK] += s;
                        }
                        out.finish_particle();
                    }
                });
        };
        fill(
            &mut self.fluid,
            &mut self.kernel_sum,
            &self.fluid_cells,
            grid,
            w,
            true,
        );
        fill(
            &mut self.boundary,
            &mut self.kernel_sum,
            &self.boundary_cells,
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
            + (self.boundary_cells.capacity() + self.fluid_cells.capacity()) * 108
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
