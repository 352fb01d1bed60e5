//! A fluid lattice at rest against lattice-volume walls has rest density everywhere at the
//! walls (floor, side, corner); Akinci 2012 volumes over-estimate it on such a lattice.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::state::ParticleSet;

fn densities(layers: usize, akinci: bool) -> (f64, f64, f64) {
    let r = 0.005;
    let s = 2.0 * r;
    let mut p = ParticleSet::default();
    for x in sampling::block(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    let mut walls = WallParticles::default();
    walls.push(
        0,
        sampling::box_walls(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.2), s, layers, false),
        akinci,
    );
    let domain = Domain {
        min: Vec3::repeat(-0.1),
        max: Vec3::repeat(0.3),
        periodic: [false; 3],
    };
    let solver = Solver::new(common::params(r, Vec3::zeros()), domain, p, walls).unwrap();
    let p = &solver.particles;
    let (mut floor, mut corner, mut mid) = (0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let x = p.x[i];
        let near = |v: f64, t: f64| (v - t).abs() < 1e-9;
        if near(x.z, r) && near(x.x, 0.045) && near(x.y, 0.045) {
            floor = p.density[i];
        }
        if near(x.z, r) && near(x.x, r) && near(x.y, r) {
            corner = p.density[i];
        }
        if near(x.z, 0.045) && near(x.x, 0.045) && near(x.y, 0.045) {
            mid = p.density[i];
        }
    }
    (floor, corner, mid)
}

#[test]
fn lattice_walls_give_rest_density() {
    for layers in [1, 2, 3] {
        let (floor, corner, mid) = densities(layers, false);
        for d in [floor, corner, mid] {
            assert!(
                (d / 1000.0 - 1.0).abs() < 1e-3,
                "layers {layers}: {floor} {corner} {mid}"
            );
        }
    }
}

#[test]
fn akinci_volumes_overestimate_on_a_lattice() {
    let (floor1, corner1, _) = densities(1, true);
    assert!(floor1 > 1050.0 && corner1 > floor1, "{floor1} {corner1}");
    let (floor2, _, mid) = densities(2, true);
    assert!(floor2 > 1010.0 && floor2 < floor1 && (mid / 1000.0 - 1.0).abs() < 1e-3);
}
