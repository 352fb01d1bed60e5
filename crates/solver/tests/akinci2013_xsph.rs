//! Akinci 2013 cohesion and adhesion, and XSPH: conservation and direction.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::model::surface_tension::akinci2013::{
    Akinci2013, adhesion_kernel, cohesion_kernel,
};
use splat_solver::model::xsph_monaghan1989::Xsph;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::stage::Stage;
use splat_solver::state::ParticleSet;

const R: f64 = 0.005;

fn open_domain() -> Domain {
    Domain {
        min: Vec3::repeat(-0.2),
        max: Vec3::repeat(0.2),
        periodic: [false; 3],
    }
}

/// A jittered blob with random velocities (two materials), and its solver.
fn blob(walls: WallParticles) -> Solver {
    let s = 2.0 * R;
    let mut p = ParticleSet::default();
    let mut seed = 5u64;
    for x in sampling::sphere(Vec3::zeros(), 0.1, s) {
        let j = common::lcg_vec(&mut seed);
        let v = common::lcg_vec(&mut seed);
        let m = (common::lcg(&mut seed) > 0.0) as u16;
        let rho = if m == 0 { 1000.0 } else { 3950.0 };
        p.push_fluid(x + j * (0.3 * s), v, s * s * s, rho, m);
    }
    Solver::new(common::params(R, Vec3::zeros()), open_domain(), p, walls).unwrap()
}

/// Runs `stage` once on the solver's state; returns (accelerations, velocities after).
fn apply(solver: &Solver, stage: &mut dyn Stage) -> (Vec<Vec3>, Vec<Vec3>) {
    let (accel, particles) = common::apply_stage(solver, stage, 1e-4);
    (accel, particles.v)
}

#[test]
fn kernels_attract_beyond_half_support_and_cohesion_repels_closer() {
    let h = 4.0 * R;
    assert!(cohesion_kernel(0.75 * h, h) > 0.0);
    assert!(cohesion_kernel(0.1 * h, h) < 0.0);
    assert_eq!(cohesion_kernel(1.01 * h, h), 0.0);
    assert!(adhesion_kernel(0.75 * h, h) > 0.0);
    assert_eq!(adhesion_kernel(0.4 * h, h), 0.0);
    assert_eq!(adhesion_kernel(1.01 * h, h), 0.0);
}

#[test]
fn cohesion_conserves_linear_and_angular_momentum() {
    let solver = blob(WallParticles::default());
    let mut st = Akinci2013 {
        cohesion: vec![2.0, 0.5],
        adhesion: vec![0.0, 0.0],
    };
    let (a, _) = apply(&solver, &mut st);
    let p = &solver.particles;
    let (mut f, mut torque, mut scale) = (Vec3::zeros(), Vec3::zeros(), 0.0);
    for (i, ai) in a.iter().enumerate() {
        f += ai * p.mass[i];
        torque += p.x[i].cross(&(ai * p.mass[i]));
        scale += (ai * p.mass[i]).norm();
    }
    assert!(scale > 0.0);
    assert!(f.norm() < 1e-12 * scale, "net force {f:?} of {scale}");
    assert!(
        torque.norm() < 1e-12 * scale * 0.05,
        "net torque {torque:?}"
    );
}

#[test]
fn adhesion_pulls_fluid_towards_the_wall() {
    let s = 2.0 * R;
    let mut walls = WallParticles::default();
    walls.push(
        0,
        sampling::plane(Vec3::new(0.0, 0.0, -0.06), Vec3::z(), [0.2, 0.2], s, 2),
        false,
    );
    let solver = blob(walls);
    let mut st = Akinci2013 {
        cohesion: vec![0.0, 0.0],
        adhesion: vec![1.0, 1.0],
    };
    let (a, _) = apply(&solver, &mut st);
    let p = &solver.particles;
    let (mut pulled, mut pushed) = (0, 0);
    for (i, ai) in a.iter().enumerate() {
        if solver.neighbours().boundary.count(i) > 0 && ai.norm() > 0.0 {
            if ai.z < 0.0 { pulled += 1 } else { pushed += 1 }
        } else {
            assert_eq!(
                *ai,
                Vec3::zeros(),
                "particle {i} at {:?} away from the wall",
                p.x[i]
            );
        }
    }
    assert!(
        pulled > 0 && pushed == 0,
        "pulled {pulled}, pushed {pushed}"
    );
}

#[test]
fn xsph_conserves_linear_momentum_and_smooths() {
    let solver = blob(WallParticles::default());
    let p = &solver.particles;
    let mut st = Xsph::new(0.5);
    let (_, v) = apply(&solver, &mut st);
    let (mut before, mut after, mut scale) = (Vec3::zeros(), Vec3::zeros(), 0.0);
    let (mut var0, mut var1) = (0.0, 0.0);
    for (i, vi) in v.iter().enumerate() {
        before += p.v[i] * p.mass[i];
        after += vi * p.mass[i];
        scale += (p.v[i] * p.mass[i]).norm();
        var0 += p.v[i].norm_squared();
        var1 += vi.norm_squared();
    }
    assert!(
        (after - before).norm() < 1e-12 * scale,
        "{before:?} -> {after:?}"
    );
    // Smoothing takes kinetic energy out of a random field.
    assert!(var1 < 0.9 * var0, "{var0} -> {var1}");
}
