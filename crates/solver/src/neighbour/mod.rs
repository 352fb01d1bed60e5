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
    grid: CellGrid,
    boundary_cells: Vec<[u32; 27]>,
    fluid_cells: Vec<[u32; 27]>,
}

impl Neighbours {
    /// The grid of the dynamic particles (valid after [`Neighbours::search`]).
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Rebuilds all lists for positions `x` (phases `phase`) against the static
    /// `boundary_grid` over `bx`.
    #[allow(clippy::too_many_arguments)]
    pub fn search(
        &mut self,
        spec: &GridSpec,
        domain: &Domain,
        kernel: &Kernel,
        x: &[Vec3],
        phase: &[Phase],
        bx: &[Vec3],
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
        let grid = &self.grid;
        let fill = |lists: &mut NeighbourLists,
                    cells: &[[u32; 27]],
                    other: &CellGrid,
                    ox: &[Vec3],
                    skip_self: bool| {
            lists
                .chunks
                .par_iter_mut()
                .enumerate()
                .for_each(|(c, out)| {
                    out.clear();
                    for i in c * CHUNK..((c + 1) * CHUNK).min(x.len()) {
                        if phase[i] == Phase::Fluid {
                            let xi = x[i];
                            for &nc in &cells[grid.cell_of(i) as usize] {
                                if nc == u32::MAX {
                                    continue;
                                }
                                for &(_, j) in other.points_in(nc) {
                                    if skip_self && j as usize == i {
                                        continue;
                                    }
                                    let d = domain.delta(&xi, &ox[j as usize]);
                                    let r2 = d.norm_squared();
                                    if r2 < h2 {
                                        out.index.push(j);
                                        out.grad_factor.push(kernel.grad_factor(r2.sqrt()));
                                    }
                                }
                            }
                        }
                        out.finish_particle();
                    }
                });
        };
        fill(&mut self.fluid, &self.fluid_cells, grid, x, true);
        fill(
            &mut self.boundary,
            &self.boundary_cells,
            boundary_grid,
            bx,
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
