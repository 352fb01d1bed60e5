//! Case analyses: pure functions of the particle state that give series columns and metrics.

use splat_solver::pipeline::Solver;
use splat_solver::state::Phase;

/// Hydrostatic column: relative L2 error of pressure against rho0 g (H - z) over fluid
/// particles below the top two layers, with H = fluid volume / base area of the column's
/// bounding box and z measured from the floor (the lowest fluid z minus one particle radius).
pub fn hydrostatic_pressure_error(solver: &Solver, gravity: f64) -> f64 {
    let p = &solver.particles;
    let r = solver.params().particle_radius;
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .collect();
    if fluid.is_empty() {
        return 0.0;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut volume = 0.0;
    for &i in &fluid {
        for k in 0..3 {
            lo[k] = lo[k].min(p.x[i][k]);
            hi[k] = hi[k].max(p.x[i][k]);
        }
        volume += p.rest_volume[i];
    }
    let floor = lo[2] - r;
    let area = (hi[0] - lo[0] + 2.0 * r) * (hi[1] - lo[1] + 2.0 * r);
    let height = volume / area;
    let (mut num, mut den) = (0.0, 0.0);
    for &i in &fluid {
        let depth = floor + height - p.x[i][2];
        if depth > 4.0 * r {
            let exact = p.rest_density[i] * gravity * depth;
            num += (p.pressure[i] - exact).powi(2);
            den += exact * exact;
        }
    }
    if den > 0.0 { (num / den).sqrt() } else { 0.0 }
}

/// Largest fluid speed [m/s].
pub fn max_speed(solver: &Solver) -> f64 {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.v[i].norm())
        .fold(0.0, f64::max)
}

/// Dam-break surge front: the largest x of a fluid particle plus its radius [m].
pub fn front_x(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let r = solver.params().particle_radius;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.x[i].x + r)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Largest compression max(rho / rho0 - 1, 0) of a fluid particle [-].
pub fn max_compression(solver: &Solver) -> f64 {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| (p.density[i] / p.rest_density[i] - 1.0).max(0.0))
        .fold(0.0, f64::max)
}
