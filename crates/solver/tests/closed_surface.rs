//! A closed free surface exerts no net capillary force: each connected set of surface
//! particles that touches no wall loses its mean acceleration and keeps the rest; a set
//! touching a wall keeps everything. Both surface forms apply the correction.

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
/// wall plane under the second at z = -r - `gap` (none if `gap` is None).
fn two_spheres(r: f64, s: f64, gap: Option<f64>) -> Solver {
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
        periodic: [false; 3],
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

#[test]
fn each_free_surface_loses_its_mean_acceleration_and_a_wetted_one_keeps_it() {
    let (r, s) = (0.004, 0.0005);
    for gap in [None, Some(0.5 * s)] {
        let solver = two_spheres(r, s, gap);
        let p = &solver.particles;
        // Outer particles pulled inwards plus a drift of their own sphere's; no force inside.
        let before: Vec<Vec3> = (0..p.len())
            .map(|i| {
                let c = Vec3::new(1.5 * r * p.x[i].x.signum(), 0.0, 0.0);
                let d = p.x[i] - c;
                let drift = Vec3::new(0.3, -0.2, 0.1) * p.x[i].x.signum() + Vec3::z() * 0.05;
                if d.norm() > r - 1.5 * s {
                    -d * 1e3 + drift
                } else {
                    Vec3::zeros()
                }
            })
            .collect();
        let mut after = before.clone();
        ClosedSurfaces::default().remove_net_force(p, solver.neighbours(), &mut after);
        for side in [-1.0, 1.0] {
            let (net, total) = net_on(&solver, &after, side);
            let (net0, _) = net_on(&solver, &before, side);
            let wetted = gap.is_some() && side > 0.0;
            if wetted {
                assert_eq!(net, net0, "the wetted sphere keeps its net force");
            } else {
                assert!(
                    net.norm() < 1e-12 * total,
                    "side {side}: net {net:?} of {total}"
                );
            }
            // What is removed is one acceleration for the whole surface: its mean.
            let shifts: Vec<Vec3> = (0..p.len())
                .filter(|&i| p.x[i].x * side > 0.0 && before[i] != Vec3::zeros())
                .map(|i| after[i] - before[i])
                .collect();
            let mass: f64 = (0..p.len())
                .filter(|&i| p.x[i].x * side > 0.0 && before[i] != Vec3::zeros())
                .map(|i| p.mass[i])
                .sum();
            let mean = if wetted { Vec3::zeros() } else { -net0 / mass };
            for d in &shifts {
                assert!(
                    (d - mean).norm() < 1e-9 * mean.norm().max(1.0),
                    "{d:?} vs {mean:?}"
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

/// On a jittered lattice sphere the forces are not symmetric; with the correction neither
/// form leaves a net force, and the force still points inwards.
#[test]
fn neither_surface_form_pulls_a_free_jittered_droplet_off() {
    let (r, s, sigma) = (0.004, 0.0005, 0.7);
    let solver = two_spheres(r, s, None);
    let stages: [Box<dyn Stage>; 2] = [
        Box::new(Lafaurie1994::new(vec![sigma], vec![RHO], solver.kernel())),
        Box::new(Brackbill1992::new(vec![sigma], vec![RHO], solver.kernel())),
    ];
    for mut stage in stages {
        let (accel, _) = common::apply_stage(&solver, stage.as_mut(), 1e-4);
        for side in [-1.0, 1.0] {
            let (net, total) = net_on(&solver, &accel, side);
            assert!(total > 0.0);
            assert!(
                net.norm() < 1e-12 * total,
                "{}: net {net:?} of {total}",
                stage.name()
            );
        }
    }
}
