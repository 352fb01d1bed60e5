//! Fluid that leaves the domain stops there, drops out, and is counted.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::state::{ParticleSet, Phase};

#[test]
fn particles_leaving_the_domain_escape_and_stop() {
    let r = 0.005;
    let s = 2.0 * r;
    let mut p = ParticleSet::default();
    // A small blob at rest and one particle flying out along +x.
    for x in sampling::block(Vec3::repeat(0.1), Vec3::repeat(0.2), s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    p.push_fluid(
        Vec3::new(0.485, 0.3, 0.3),
        Vec3::new(50.0, 0.0, 0.0),
        s * s * s,
        1000.0,
        0,
    );
    let domain = Domain {
        min: Vec3::zeros(),
        max: Vec3::repeat(0.5),
        periodic: [false; 3],
    };
    let mut solver = Solver::new(
        common::params(r, Vec3::zeros()),
        domain,
        p,
        WallParticles::default(),
    )
    .unwrap();
    for _ in 0..5 {
        solver.step().unwrap();
    }
    assert_eq!(solver.escaped, 1);
    let p = &solver.particles;
    let gone: Vec<usize> = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Escaped)
        .collect();
    assert_eq!(gone.len(), 1);
    let i = gone[0];
    assert!(p.x[i].x > 0.5 && p.v[i] == Vec3::zeros());
    let x = p.x[i];
    solver.step().unwrap();
    let j = (0..solver.particles.len())
        .find(|&k| solver.particles.phase[k] == Phase::Escaped)
        .unwrap();
    assert_eq!(
        solver.particles.x[j], x,
        "an escaped particle never moves again"
    );
}
