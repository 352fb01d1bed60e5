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

/// Rigid particles take part as walls only: the solves give them no stiffness and no
/// velocity, and the pressure kick relies on that (it reads their increment, 0, instead of
/// testing each partner's phase). A compressed periodic slab half rigid, half fluid.
#[test]
fn rigid_particles_take_no_pressure_increment() {
    use splat_solver::state::Phase;
    let r = 0.005;
    let s = 2.0 * r;
    let l = 0.12;
    let mut p = ParticleSet::default();
    for x in sampling::block(Vec3::zeros(), Vec3::new(l, l, 8.0 * s), 0.95 * s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    for i in 0..p.len() {
        if p.x[i].z < 4.0 * s {
            p.phase[i] = Phase::Rigid;
        }
    }
    let mut solver = common::periodic_solver(r, l, p);
    let x0 = solver.particles.x.clone();
    let id0 = solver.particles.id.clone();
    solver.step().unwrap();
    let p = &solver.particles;
    let fluid_kappa = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.kappa[i])
        .fold(0.0, f64::max);
    assert!(fluid_kappa > 0.0, "the compressed fluid is pushed apart");
    for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Rigid) {
        assert_eq!((p.kappa[i], p.kappa_v[i]), (0.0, 0.0), "rigid particle {i}");
        assert_eq!(p.v[i], Vec3::zeros(), "rigid particle {i}");
        let k = id0.iter().position(|&d| d == p.id[i]).unwrap();
        assert_eq!(p.x[i], x0[k], "rigid particle {i} moved");
    }
}
