//! Volume-corrected boundary particles.
//!
//! N. Akinci, M. Ihmsen, G. Akinci, B. Solenthaler, M. Teschner, "Versatile rigid-fluid
//! coupling for incompressible SPH", ACM Transactions on Graphics 31(4), 62 (SIGGRAPH 2012),
//! doi:10.1145/2185520.2185558.
//!
//! Eq. 4: each boundary particle k gets the volume V_k = 1 / sum_l W_kl over the boundary
//! particles l of its neighbourhood (itself included), so irregular or multi-layer samplings
//! contribute rho0 V_k W_ik to a fluid particle's density (Eq. 6: psi_k = rho0 V_k) and push
//! with the fluid particle's own pressure (Eq. 10).

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::neighbour::{CellGrid, GridSpec};
use rayon::prelude::*;

/// Akinci volumes of boundary particles `x` binned in `grid`.
pub fn volumes(
    x: &[Vec3],
    grid: &CellGrid,
    spec: &GridSpec,
    domain: &Domain,
    kernel: &Kernel,
) -> Vec<f64> {
    let h2 = kernel.support_radius().powi(2);
    let mut cells = Vec::new();
    grid.neighbour_cells_of(spec, grid, &mut cells);
    (0..x.len())
        .into_par_iter()
        .map(|i| {
            let mut sum = 0.0;
            for &c in &cells[grid.cell_of(i) as usize] {
                if c == u32::MAX {
                    continue;
                }
                for &(_, j) in grid.points_in(c) {
                    let r2 = domain.delta(&x[i], &x[j as usize]).norm_squared();
                    if r2 < h2 {
                        sum += kernel.w(r2.sqrt());
                    }
                }
            }
            1.0 / sum
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// In the middle of a thick lattice block V_k = s^3 (partition of unity to 1 %); a single
    /// plane layer sees fewer neighbours, so V_k is larger by the ratio of kernel sums.
    #[test]
    fn volume_of_interior_lattice_is_cell_volume() {
        let s = 0.1;
        let h = 2.0 * s;
        let kernel = Kernel::new(KernelKind::CubicSpline, h);
        let domain = Domain {
            min: Vec3::repeat(-1.0),
            max: Vec3::repeat(2.0),
            periodic: [false; 3],
        };
        let spec = GridSpec::new(&domain, h).unwrap();
        let mut x = Vec::new();
        for i in 0..9 {
            for j in 0..9 {
                for k in 0..9 {
                    x.push(Vec3::new(i as f64, j as f64, k as f64) * s);
                }
            }
        }
        let mut grid = CellGrid::default();
        grid.build(&spec, &x);
        let v = volumes(&x, &grid, &spec, &domain, &kernel);
        let centre = 4 * 81 + 4 * 9 + 4;
        assert!(
            (v[centre] / s.powi(3) - 1.0).abs() < 0.01,
            "{}",
            v[centre] / s.powi(3)
        );
        let plane: Vec<Vec3> = x.iter().copied().filter(|p| p.z == 0.0).collect();
        let mut pg = CellGrid::default();
        pg.build(&spec, &plane);
        let vp = volumes(&plane, &pg, &spec, &domain, &kernel);
        // One plane layer: V = pi s^3 / (1 + 4 * 0.25 + 4 * 2 (1 - 1/sqrt 2)^3) = 1.4274 s^3.
        let expect = std::f64::consts::PI / (2.0 + 8.0 * (1.0 - 0.5f64.sqrt()).powi(3));
        assert!(
            (vp[4 * 9 + 4] / s.powi(3) - expect).abs() < 1e-3,
            "{}",
            vp[4 * 9 + 4] / s.powi(3)
        );
    }
}
