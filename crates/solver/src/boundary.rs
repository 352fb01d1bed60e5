//! Static boundary (wall) particles and their cell grid, built once.

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::model::boundary::akinci2012;
use crate::neighbour::{CellGrid, GridSpec};

/// Static wall particles: positions, Akinci volumes, and which wall each belongs to.
#[derive(Default, Debug, Clone)]
pub struct BoundarySet {
    /// Position [m].
    pub x: Vec<Vec3>,
    /// Volume [m^3]: the sampling cell's volume for lattice walls, or Akinci et al. 2012's
    /// 1 / sum_k W_ik over boundary neighbours.
    pub volume: Vec<f64>,
    /// Index of the wall (in the case file's order) each particle was sampled from.
    pub wall: Vec<u16>,
    grid: CellGrid,
}

impl BoundarySet {
    /// Boundary particles at `x` (belonging to walls `wall`) with volumes `volume`: `Some(V)`
    /// keeps V (lattice walls), `None` computes the Akinci 2012 volume.
    pub fn new(
        x: Vec<Vec3>,
        wall: Vec<u16>,
        volume: Vec<Option<f64>>,
        spec: &GridSpec,
        domain: &Domain,
        kernel: &Kernel,
    ) -> Self {
        let mut grid = CellGrid::default();
        grid.build(spec, &x);
        let akinci = if volume.iter().any(Option::is_none) {
            akinci2012::volumes(&x, &grid, spec, domain, kernel)
        } else {
            Vec::new()
        };
        let volume = volume
            .iter()
            .enumerate()
            .map(|(i, v)| v.unwrap_or_else(|| akinci[i]))
            .collect();
        Self {
            x,
            volume,
            wall,
            grid,
        }
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The static grid.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.x.capacity() * 24
            + self.volume.capacity() * 8
            + self.wall.capacity() * 2
            + self.grid.heap_bytes()
    }
}
