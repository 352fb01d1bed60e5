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
        let v = common::lcg_vec(&mut seed) * 0.02;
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
/// velocity (a fluid neighbour's kick mirrors its own stiffness at them). A compressed
/// periodic slab half rigid, half fluid.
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

/// One Jacobi step of the density solve on a fluid particle whose neighbours are all rigid
/// or wall particles (no other fluid particle moves): the predicted error after the step,
/// rho_i / rho0 + dt v_i . grad(rho^_i) - 1, returned with the error before it.
fn error_after_one_jacobi_step(xf: Vec3, rigid: &[Vec3], walls: &[Vec3], s: f64) -> (f64, f64) {
    use splat_solver::domain::Domain;
    use splat_solver::model::pressure::dfsph_bender2015 as dfsph;
    use splat_solver::pipeline::{Solver, WallParticles};
    use splat_solver::state::Phase;
    let r = 0.5 * s;
    let v0 = s * s * s;
    let mut p = ParticleSet::default();
    p.push_fluid(xf, Vec3::zeros(), v0, 1000.0, 0);
    for &x in rigid {
        p.push_fluid(x, Vec3::zeros(), v0, 1000.0, 0);
    }
    for i in 1..p.len() {
        p.phase[i] = Phase::Rigid;
    }
    let wp = WallParticles {
        x: walls.to_vec(),
        wall: vec![0; walls.len()],
        volume: vec![Some(v0); walls.len()],
    };
    let domain = Domain {
        min: Vec3::repeat(-20.0 * s),
        max: Vec3::repeat(20.0 * s),
        periodic: [false; 3],
    };
    let solver = Solver::new(common::params(r, Vec3::zeros()), domain, p, wp).unwrap();
    let p = &solver.particles;
    let i = p.phase.iter().position(|&ph| ph == Phase::Fluid).unwrap();
    let view = dfsph::View {
        x: &p.x,
        rest_volume: &p.rest_volume,
        phase: &p.phase,
        nb: solver.neighbours(),
        bx: solver.boundary.x(),
        bvol: &solver.boundary.volume,
        domain: solver.domain(),
        kernel: solver.kernel(),
    };
    let mut scratch = dfsph::Scratch::default();
    scratch.resize(p.len());
    let mut gradient = vec![Vec3::zeros(); p.len()];
    dfsph::compute_factor(&view, &mut scratch.alpha, &mut gradient);
    assert!(scratch.alpha[i] > 0.0, "the particle has a pressure factor");
    let params = dfsph::DfsphParams {
        min_density_iterations: 1,
        max_iterations: 1,
        ..Default::default()
    };
    let (mut v, mut kappa) = (vec![Vec3::zeros(); p.len()], vec![0.0; p.len()]);
    let dt = 1e-4;
    let before = p.density[i] / p.rest_density[i] - 1.0;
    dfsph::density_solve(
        &view,
        &params,
        dt,
        1.0,
        &p.density,
        &p.rest_density,
        &mut v,
        &mut kappa,
        &mut scratch,
    );
    let after = before + dt * v[i].dot(&gradient[i]);
    (before, after)
}

/// The factor alpha_i and the pressure kick agree on how rigid and wall neighbours take the
/// pressure (both mirror p_i): one Jacobi step then removes the error of a fluid particle
/// that only rigid or wall particles surround, exactly (the problem is linear in kappa_i).
/// Until 2026-12-17 the kick gave rigid neighbours no pressure while alpha_i assumed the
/// mirror: the step removed half the error above a rigid slab, and between rigid particles
/// and a wall it could grow the error instead (the coarse build-up's Jacobi iteration
/// diverged there and shot a particle out at 7.5e6 m/s).
#[test]
fn one_jacobi_step_removes_an_isolated_particles_error() {
    let s = 1e-6;
    let lattice = |lo: Vec3, hi: Vec3| sampling::block(lo, hi, s);
    // A slab below (top layer at z = -s/2) and one to the side (x <= -s/2), the particle
    // pressed into the slab's top layer, about 0.5 s from its nearest points.
    let slab = lattice(
        Vec3::new(-4.0, -4.0, -4.0) * s,
        Vec3::new(4.0, 4.0, 0.0) * s,
    );
    let side = lattice(Vec3::new(-4.0, -4.0, 0.0) * s, Vec3::new(0.0, 4.0, 4.0) * s);
    let xf = Vec3::new(0.13, 0.21, -0.35) * s;
    for (name, rigid, walls) in [
        ("rigid slab", &slab[..], &[][..]),
        ("wall slab", &[][..], &slab[..]),
        ("rigid slab and side wall", &slab[..], &side[..]),
        ("wall slab and rigid side", &side[..], &slab[..]),
    ] {
        let (before, after) = error_after_one_jacobi_step(xf, rigid, walls, s);
        assert!(
            before > 0.01,
            "{name}: the particle starts compressed ({before})"
        );
        assert!(after.abs() < 1e-9 * before, "{name}: {before} -> {after}");
    }
}
