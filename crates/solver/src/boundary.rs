//! Static boundary (wall) particles and their cell grid, built once.

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::model::boundary::akinci2012;
use crate::neighbour::{CellGrid, GridSpec};

/// Where a wall particle sits relative to its wall's surface (for mirrored wall values).
#[derive(Clone, Copy, Debug)]
pub struct WallPoint {
    /// Unit normal of the surface, pointing into the fluid.
    pub normal: Vec3,
    /// Depth behind the surface \[m\] (> 0).
    pub depth: f64,
}

impl WallPoint {
    /// Morris, Fox & Zhu 1997 (Eq. 30, uncapped) mirror factor for a fluid particle at
    /// offset `d` = x_fluid - x_wall: (f_i - f_k) / (f_i - f_w) = 1 + d_k / d_i when the
    /// field is extrapolated linearly through the wall value f_w, with d_k this depth and d_i
    /// the fluid particle's height above the surface, at least `min_height`.
    #[inline]
    pub fn mirror_factor(&self, d: &Vec3, min_height: f64) -> f64 {
        let di = (self.normal.dot(d) - self.depth).max(min_height);
        1.0 + self.depth / di
    }
}

/// Static wall particles: positions, volumes, and which wall each belongs to. Particles are
/// stored in the Z-order of their grid cells, so the grid's sorted positions are the
/// positions themselves and are kept once.
#[derive(Default, Debug, Clone)]
pub struct BoundarySet {
    /// Volume [m^3]: the sampling cell's volume for lattice walls, or Akinci et al. 2012's
    /// 1 / sum_k W_ik over boundary neighbours.
    pub volume: Vec<f64>,
    /// Index of the wall (in the case file's order) each particle was sampled from.
    pub wall: Vec<u16>,
    grid: CellGrid,
}

/// At most this many cells per wall particle in the dense index of the walls' grid (see
/// [`CellGrid::build_dense_within`]): 4 B per particle at most.
const STATIC_DENSE_CELLS_PER_POINT: usize = 1;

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
        // Store the particles in grid order so that index k is sorted position k. Each input
        // is freed once permuted (a 1.88M-particle substrate's are 79 MB).
        fn permuted<T: Copy>(v: Vec<T>, order: &[u32]) -> Vec<T> {
            order.iter().map(|&i| v[i as usize]).collect()
        }
        let order: Vec<u32> = grid.z_order().collect();
        let x = permuted(x, &order);
        let wall = permuted(wall, &order);
        let volume = permuted(volume, &order);
        drop(order);
        grid.build(spec, &x);
        debug_assert!(grid.z_order().enumerate().all(|(k, i)| k == i as usize));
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
        // Row lookups by loads instead of hash probes where the walls fill their box (a
        // plate, a substrate block; not a hollow box), for 4 B a cell: the probes were 6 %
        // of the smoke build-up, whose every run sits on the plate.
        grid.build_dense_within(spec, STATIC_DENSE_CELLS_PER_POINT);
        // Static: no (key, index) entries are needed (index = sorted position), and runs
        // far from every wall skip the lookups.
        grid.release_index();
        if !domain.any_periodic() {
            grid.build_near_map();
        }
        Self { volume, wall, grid }
    }

    /// Positions \[m\], in the grid's sorted order (held once, by the grid).
    pub fn x(&self) -> &[Vec3] {
        self.grid.sorted_positions()
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.volume.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.volume.is_empty()
    }

    /// The static grid.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.volume.capacity() * 8 + self.wall.capacity() * 2 + self.grid.heap_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;
    use crate::sampling;

    /// A plate (the build-up's wall, a substrate block) fills its box: its grid answers rows
    /// from the dense index. A hollow box (the benchmark's) would need 4 cells a particle:
    /// it keeps the hash table.
    #[test]
    fn plates_get_the_dense_index_hollow_boxes_do_not() {
        let (s, h) = (0.05, 0.1);
        let domain = Domain {
            min: Vec3::new(-1.0, -1.0, -1.0),
            max: Vec3::new(13.0, 13.0, 7.0),
            periodic: [false; 3],
        };
        let spec = GridSpec::new(&domain, h).unwrap();
        let kernel = Kernel::new(KernelKind::CubicSpline, h);
        let set = |x: Vec<Vec3>| {
            let n = x.len();
            BoundarySet::new(
                x,
                vec![0; n],
                vec![Some(s * s * s); n],
                &spec,
                &domain,
                &kernel,
            )
        };
        let plate = sampling::block(Vec3::zeros(), Vec3::new(3.0, 3.0, 3.0 * s), s);
        assert!(set(plate).grid().has_dense_index());
        let hollow = sampling::box_walls(Vec3::zeros(), Vec3::new(3.0, 3.0, 1.5), s, 1, false);
        assert!(!set(hollow.x).grid().has_dense_index());
    }
}
