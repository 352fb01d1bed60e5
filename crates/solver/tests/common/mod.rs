//! Shared set-up for solver integration tests.
#![allow(dead_code)]

use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::kernel::KernelKind;
use splat_solver::model::pressure::dfsph_bender2015::DfsphParams;
use splat_solver::pipeline::{Solver, SolverParams, WallParticles};
use splat_solver::state::ParticleSet;

/// Default parameters for water tests at particle radius r.
pub fn params(r: f64, gravity: Vec3) -> SolverParams {
    SolverParams {
        kernel: KernelKind::CubicSpline,
        particle_radius: r,
        cfl_factor: 0.4,
        dt_min: 1e-9,
        dt_max: 2e-3,
        dt_initial: None,
        dt_fixed: None,
        dfsph: DfsphParams::default(),
        divergence_solver: true,
        gradient_correction: false,
        reorder_interval: 16,
        gravity,
    }
}

/// Deterministic pseudo-random numbers in [-0.5, 0.5).
pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

/// A vector of three successive [`lcg`] draws (x, y, z in that order), each in [-0.5, 0.5).
pub fn lcg_vec(seed: &mut u64) -> Vec3 {
    let x = lcg(seed);
    let y = lcg(seed);
    Vec3::new(x, y, lcg(seed))
}

/// A solver over `p` in a fully periodic cube of edge l \[m\], no walls, no gravity.
pub fn periodic_solver(r: f64, l: f64, p: ParticleSet) -> Solver {
    let domain = Domain {
        min: Vec3::zeros(),
        max: Vec3::repeat(l),
        periodic: [true; 3],
    };
    Solver::new(
        params(r, Vec3::zeros()),
        domain,
        p,
        WallParticles::default(),
    )
    .unwrap()
}

/// Runs `stage` once on `particles` (the solver's neighbour lists, walls and domain) with
/// time step `dt`, adding to `accel`.
pub fn apply_on(
    solver: &Solver,
    stage: &mut dyn splat_solver::stage::Stage,
    particles: &mut ParticleSet,
    accel: &mut [Vec3],
    dt: f64,
) {
    let mut ctx = splat_solver::stage::StageContext {
        particles,
        accel,
        boundary: &solver.boundary,
        substrate: None,
        neighbours: solver.neighbours(),
        kernel: solver.kernel(),
        domain: solver.domain(),
        scratch: &mut Default::default(),
        dt,
        time: 0.0,
    };
    stage.apply(&mut ctx).unwrap();
}

/// Runs `stage` once on a copy of the solver's state (time step `dt`); returns the
/// accelerations it added and the particles it left.
pub fn apply_stage(
    solver: &Solver,
    stage: &mut dyn splat_solver::stage::Stage,
    dt: f64,
) -> (Vec<Vec3>, ParticleSet) {
    let mut particles = solver.particles.clone();
    let mut accel = vec![Vec3::zeros(); particles.len()];
    apply_on(solver, stage, &mut particles, &mut accel, dt);
    (accel, particles)
}
