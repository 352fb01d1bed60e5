//! CSS (Lafaurie 1994): flat films feel no force, the pull on a sheet's edge is the film's
//! tension 2 sigma, and the force on a lattice sphere points inwards with no net force.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::model::surface_tension::lafaurie1994::Lafaurie1994;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::stage::Stage;
use splat_solver::state::ParticleSet;

const RHO: f64 = 1000.0;

/// A lattice film `layers` thick (spacing `s`), periodic in y (and in x unless `edges`,
/// where it spans |x| < `half` with free ends), and its solver.
fn film(layers: usize, s: f64, half: f64, edges: bool) -> Solver {
    let mut p = ParticleSet::default();
    let nx = (2.0 * half / s).round() as usize;
    for i in 0..nx {
        for j in 0..16 {
            for k in 0..layers {
                let x = Vec3::new(
                    (i as f64 + 0.5) * s - half,
                    (j as f64 + 0.5) * s - 8.0 * s,
                    (k as f64 + 0.5 - 0.5 * layers as f64) * s,
                );
                p.push_fluid(x, Vec3::zeros(), s * s * s, RHO, 0);
            }
        }
    }
    let wide = if edges { 2.0 * half } else { half };
    let domain = Domain {
        min: Vec3::new(-wide, -8.0 * s, -20.0 * s),
        max: Vec3::new(wide, 8.0 * s, 20.0 * s),
        periodic: [!edges, true, false],
    };
    Solver::new(
        common::params(0.5 * s, Vec3::zeros()),
        domain,
        p,
        WallParticles::default(),
    )
    .unwrap()
}

fn css(solver: &Solver, sigma: f64) -> Lafaurie1994 {
    Lafaurie1994::new(vec![sigma], vec![RHO], solver.kernel())
}

#[test]
fn flat_films_of_any_thickness_feel_no_capillary_stress() {
    let (s, sigma) = (0.001, 1.0);
    for layers in [2usize, 3, 4, 8] {
        let solver = film(layers, s, 8.0 * s, false);
        let (accel, _) = common::apply_stage(&solver, &mut css(&solver, sigma), 1e-4);
        let scale = sigma / (RHO * s * s);
        let worst = accel.iter().map(|a| a.norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9 * scale, "{layers} layers: |a| up to {worst:e}");
    }
}

/// The x force on the half x > 0 of a sheet with free ends, per unit width in y, over 2 sigma.
fn edge_pull(stage: &mut dyn Stage, solver: &Solver, s: f64, sigma: f64) -> f64 {
    let (accel, _) = common::apply_stage(solver, stage, 1e-4);
    let p = &solver.particles;
    let fx: f64 = (0..p.len())
        .filter(|&i| p.x[i].x > 0.0)
        .map(|i| p.mass[i] * accel[i].x)
        .sum();
    -fx / (16.0 * s) / (2.0 * sigma)
}

/// The pull on the free ends of a lattice sheet (square edges, at rest) is the film's
/// tension 2 sigma per unit width, short by what the normal projection drops at the corners:
/// measured 0.811, 0.857 and 0.857 of 2 sigma for 4, 6 and 8 layers, 0.426 for 2 (the CSF,
/// whose force follows its curvature estimate, pulls with 1.634, 1.669 and 1.670).
#[test]
fn sheet_edges_pull_with_the_film_tension() {
    let sigma = 0.7;
    for s in [0.001, 0.0002] {
        let pull = |layers| {
            let solver = film(layers, s, 16.0 * s, true);
            edge_pull(&mut css(&solver, sigma), &solver, s, sigma)
        };
        for layers in [4usize, 6, 8] {
            let a = pull(layers);
            assert!((0.7..1.05).contains(&a), "{layers} layers: {a} of 2 sigma");
        }
        assert!(pull(2) < pull(4), "thinner sheets pull less");
    }
}

/// On a lattice sphere the force points inwards (the staircase's concave steps aside: 1.4 %
/// outward at R = 20 spacings) with no net force, and the downward force on the upper half
/// is the Laplace pressure's, 2 pi sigma R: measured 0.791 at R = 10 spacings and 0.888 at
/// 20 (the CSF: 2.3 at 10).
#[test]
fn capillary_stress_on_a_sphere_points_inwards_with_no_net_force() {
    let mut ratios = Vec::new();
    for (radius, s) in [(0.01, 0.001), (0.005, 0.0005), (0.01, 0.0005)] {
        let sigma = 0.7;
        let solver = common::lattice_sphere(radius, s, RHO);
        let (accel, _) = common::apply_stage(&solver, &mut css(&solver, sigma), 1e-4);
        let (upper, total, outward, net) = common::sphere_forces(&solver, &accel);
        let laplace = -2.0 * std::f64::consts::PI * sigma * radius;
        let ratio = upper / laplace;
        ratios.push(ratio);
        assert!((0.7..1.1).contains(&ratio), "R/s {}: {ratio}", radius / s);
        assert!(outward < 0.02 * total, "outward part {outward} of {total}");
        assert!(net.norm() < 1e-12 * total, "net {net:?}");
    }
    // The same sphere in other units reads the same; finer, it comes closer to Laplace.
    assert!((ratios[0] - ratios[1]).abs() < 1e-9, "{ratios:?}");
    assert!(
        (1.0 - ratios[2]).abs() < (1.0 - ratios[0]).abs(),
        "{ratios:?}"
    );
}
