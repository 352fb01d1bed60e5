//! The DFSPH pressure solves exchange momentum in equal and opposite pairs: a fully periodic
//! block with random velocities keeps its total linear momentum to round-off, and the
//! divergence-free solve removes most of the random field's divergence.

mod common;
use splat_solver::Vec3;
use splat_solver::sampling;
use splat_solver::state::ParticleSet;

fn momentum(p: &ParticleSet) -> (Vec3, f64) {
    let mut m = Vec3::zeros();
    let mut scale = 0.0;
    for i in 0..p.len() {
        m += p.v[i] * p.mass[i];
        scale += p.v[i].norm() * p.mass[i];
    }
    (m, scale)
}

#[test]
fn periodic_block_conserves_momentum() {
    let r = 0.005;
    let s = 2.0 * r;
    let l = 0.12;
    let mut p = ParticleSet::default();
    let mut seed = 7u64;
    for x in sampling::block(Vec3::zeros(), Vec3::repeat(l), s) {
        let v = Vec3::new(
            common::lcg(&mut seed),
            common::lcg(&mut seed),
            common::lcg(&mut seed),
        ) * 0.02;
        p.push_fluid(x, v + Vec3::new(0.01, 0.0, 0.0), s * s * s, 1000.0, 0);
    }
    let (m0, scale) = momentum(&p);
    let mut solver = common::periodic_solver(r, l, p);
    let mut first = None;
    for _ in 0..50 {
        let info = solver.step().unwrap();
        first.get_or_insert(info.divergence);
    }
    let (m1, _) = momentum(&solver.particles);
    assert!((m1 - m0).norm() <= 1e-10 * scale, "{m0:?} -> {m1:?}");
    let d = first.unwrap();
    assert!(d.iterations >= 1 && d.avg_error < 1e-3, "{d:?}");
}
