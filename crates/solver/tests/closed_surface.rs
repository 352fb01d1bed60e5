//! A closed free surface exerts no net capillary force and no net capillary torque: each
//! connected set of surface particles that touches no wall loses its rigid-body
//! acceleration (mean and rotation) and keeps the rest; a set touching a wall keeps
//! everything; in a periodic domain only the mean is removed. Both surface forms apply the
//! correction.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::model::surface_tension::brackbill1992::Brackbill1992;
use splat_solver::model::surface_tension::closed_surface::ClosedSurfaces;
use splat_solver::model::surface_tension::lafaurie1994::Lafaurie1994;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::stage::Stage;
use splat_solver::state::ParticleSet;

const RHO: f64 = 1000.0;

/// Two jittered lattice spheres of radius `r` (spacing `s`) centred at x = -+1.5 r, and a
/// wall plane under the second at z = -r - `gap` (none if `gap` is None), in a domain
/// periodic along `periodic`.
fn two_spheres(r: f64, s: f64, gap: Option<f64>, periodic: [bool; 3]) -> Solver {
    let mut seed = 7;
    let mut p = ParticleSet::default();
    for cx in [-1.5 * r, 1.5 * r] {
        for x in sampling::sphere(Vec3::new(cx, 0.0, 0.0), 2.0 * r, s) {
            let x = x + common::lcg_vec(&mut seed) * (0.2 * s);
            p.push_fluid(x, Vec3::zeros(), s * s * s, RHO, 0);
        }
    }
    let mut walls = WallParticles::default();
    if let Some(gap) = gap {
        let point = Vec3::new(1.5 * r, 0.0, -r - gap);
        let sample = sampling::plane(point, Vec3::z(), [3.0 * r, 3.0 * r], s, 2);
        walls.push(0, sample, false);
    }
    let domain = Domain {
        min: Vec3::new(-4.0 * r, -2.0 * r, -2.0 * r),
        max: Vec3::new(4.0 * r, 2.0 * r, 2.0 * r),
        periodic,
    };
    Solver::new(common::params(0.5 * s, Vec3::zeros()), domain, p, walls).unwrap()
}

/// Net force [N] on the particles with x of sign `side`, and the total of the magnitudes.
fn net_on(solver: &Solver, accel: &[Vec3], side: f64) -> (Vec3, f64) {
    let p = &solver.particles;
    let (mut net, mut total) = (Vec3::zeros(), 0.0);
    for (i, a) in accel.iter().enumerate() {
        if p.x[i].x * side > 0.0 {
            net += a * p.mass[i];
            total += p.mass[i] * a.norm();
        }
    }
    (net, total)
}

/// Net torque [N m] of `accel` on the surface particles (nonzero in `mark`) with x of sign
/// `side`, about their centre of mass, and the sum of |q_i| m_i |a_i|.
fn torque_on(solver: &Solver, accel: &[Vec3], mark: &[Vec3], side: f64) -> (Vec3, f64) {
    let p = &solver.particles;
    let on: Vec<usize> = (0..p.len())
        .filter(|&i| p.x[i].x * side > 0.0 && mark[i] != Vec3::zeros())
        .collect();
    let mass: f64 = on.iter().map(|&i| p.mass[i]).sum();
    let c = on.iter().map(|&i| p.x[i] * p.mass[i]).sum::<Vec3>() / mass;
    let (mut torque, mut total) = (Vec3::zeros(), 0.0);
    for &i in &on {
        let q = p.x[i] - c;
        torque += q.cross(&(accel[i] * p.mass[i]));
        total += q.norm() * p.mass[i] * accel[i].norm();
    }
    (torque, total)
}

/// Outer particles pulled towards their sphere's centre, plus a drift and a turn about
/// their surface's centre of mass of their own sphere's; no force inside.
fn pulled_drifting_turning(solver: &Solver, r: f64, s: f64) -> (Vec<Vec3>, Vec<Vec3>) {
    let p = &solver.particles;
    let outer = |i: usize| (p.x[i] - centre(r, p.x[i].x)).norm() > r - 1.5 * s;
    let mut com = [Vec3::zeros(); 2];
    let mut mass = [0.0; 2];
    for i in (0..p.len()).filter(|&i| outer(i)) {
        let k = (p.x[i].x > 0.0) as usize;
        com[k] += p.x[i] * p.mass[i];
        mass[k] += p.mass[i];
    }
    let (mut shape, mut all) = (Vec::new(), Vec::new());
    for i in 0..p.len() {
        let sign = p.x[i].x.signum();
        let k = (sign > 0.0) as usize;
        if outer(i) {
            let pull = -(p.x[i] - centre(r, p.x[i].x)) * 1e3;
            let drift = Vec3::new(0.3, -0.2, 0.1) * sign + Vec3::z() * 0.05;
            let spin = Vec3::new(2e3, -5e2 * sign, 1e3);
            let turn = spin.cross(&(p.x[i] - com[k] / mass[k]));
            shape.push(pull);
            all.push(pull + drift + turn);
        } else {
            shape.push(Vec3::zeros());
            all.push(Vec3::zeros());
        }
    }
    (shape, all)
}

/// The shape forces, the forces with drift and turn, and those corrected.
fn corrected(solver: &Solver, r: f64, s: f64) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let (shape, before) = pulled_drifting_turning(solver, r, s);
    let mut after = before.clone();
    let (p, nb, d) = (&solver.particles, solver.neighbours(), solver.domain());
    ClosedSurfaces::default().remove_net_force_and_torque(p, nb, d, &mut after);
    (shape, before, after)
}

/// The centre of the sphere at the side of `x`.
fn centre(r: f64, x: f64) -> Vec3 {
    Vec3::new(1.5 * r * x.signum(), 0.0, 0.0)
}

#[test]
fn each_free_surface_loses_its_rigid_motion_and_a_wetted_one_keeps_it() {
    let (r, s) = (0.004, 0.0005);
    for gap in [None, Some(0.5 * s)] {
        let solver = two_spheres(r, s, gap, [false; 3]);
        let p = &solver.particles;
        let (shape, before, after) = corrected(&solver, r, s);
        for side in [-1.0, 1.0] {
            let (net, total) = net_on(&solver, &after, side);
            let (torque, moment) = torque_on(&solver, &after, &before, side);
            let wetted = gap.is_some() && side > 0.0;
            if wetted {
                for i in (0..p.len()).filter(|&i| p.x[i].x > 0.0) {
                    assert_eq!(after[i], before[i], "the wetted sphere keeps its forces");
                }
                continue;
            }
            assert!(
                net.norm() < 1e-12 * total,
                "side {side}: net {net:?} of {total}"
            );
            assert!(
                torque.norm() < 1e-12 * moment,
                "side {side}: torque {torque:?} of {moment}"
            );
            // What is removed is the rigid motion: the pull stays, less its own mean (the
            // pull is radial about the sphere's centre: no torque about any point of the
            // centre's line to the surface's centre of mass).
            let on: Vec<usize> = (0..p.len())
                .filter(|&i| p.x[i].x * side > 0.0 && before[i] != Vec3::zeros())
                .collect();
            let mass: f64 = on.iter().map(|&i| p.mass[i]).sum();
            let mean = on.iter().map(|&i| shape[i] * p.mass[i]).sum::<Vec3>() / mass;
            for &i in &on {
                let want = shape[i] - mean;
                assert!(
                    (after[i] - want).norm() < 1e-9 * shape[i].norm(),
                    "{:?} vs {want:?}",
                    after[i]
                );
            }
        }
        // The interior gets nothing.
        for i in 0..p.len() {
            if before[i] == Vec3::zeros() {
                assert_eq!(after[i], Vec3::zeros());
            }
        }
    }
}

/// Without the rotation removed, the same test fails by far: the turn is most of the
/// torque. In a periodic domain the turn stays (a surface may wrap around an axis, where
/// its moment has no meaning) and only the mean goes.
#[test]
fn a_periodic_domain_keeps_the_torque_and_loses_the_mean() {
    let (r, s) = (0.004, 0.0005);
    let solver = two_spheres(r, s, None, [false, true, false]);
    let (_, before, after) = corrected(&solver, r, s);
    for side in [-1.0, 1.0] {
        let (net, total) = net_on(&solver, &after, side);
        let (torque, moment) = torque_on(&solver, &after, &before, side);
        let (torque0, _) = torque_on(&solver, &before, &before, side);
        assert!(net.norm() < 1e-12 * total, "side {side}: net {net:?}");
        assert!(
            torque.norm() > 0.1 * moment,
            "the turn is most of the moment"
        );
        assert!((torque - torque0).norm() < 1e-9 * torque0.norm());
    }
}

/// On a jittered lattice sphere the forces are not symmetric; with the correction neither
/// form leaves a net force or torque, and the force still points inwards.
#[test]
fn neither_surface_form_pulls_a_free_jittered_droplet_off() {
    let (r, s, sigma) = (0.004, 0.0005, 0.7);
    let solver = two_spheres(r, s, None, [false; 3]);
    let stages: [Box<dyn Stage>; 2] = [
        Box::new(Lafaurie1994::new(vec![sigma], vec![RHO], solver.kernel())),
        Box::new(Brackbill1992::new(vec![sigma], vec![RHO], solver.kernel())),
    ];
    for mut stage in stages {
        let (accel, _) = common::apply_stage(&solver, stage.as_mut(), 1e-4);
        for side in [-1.0, 1.0] {
            let (net, total) = net_on(&solver, &accel, side);
            let (torque, moment) = torque_on(&solver, &accel, &accel, side);
            assert!(total > 0.0);
            assert!(
                net.norm() < 1e-12 * total,
                "{}: net {net:?} of {total}",
                stage.name()
            );
            assert!(
                torque.norm() < 1e-12 * moment,
                "{}: torque {torque:?} of {moment}",
                stage.name()
            );
        }
    }
}
