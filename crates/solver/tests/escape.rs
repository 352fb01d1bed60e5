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
    // Past the first reordering (every 16 steps) it is last, out of the live particles the
    // lists and every per-particle buffer cover.
    let n = solver.particles.len();
    assert_eq!(solver.particles.live(), n);
    for _ in 0..11 {
        solver.step().unwrap();
    }
    let p = &solver.particles;
    assert_eq!(p.phase[n - 1], Phase::Escaped);
    assert_eq!(p.live(), n - 1);
    assert_eq!(solver.neighbours().searched(), n - 1);
    assert_eq!(solver.neighbours().kernel_sum.len(), n - 1);
}

/// An escaped particle parked right beside a blob is no obstacle: the blob's densities and
/// velocities are those of the blob alone, and the parked particle keeps its state.
#[test]
fn escaped_particles_are_out_of_every_model() {
    let r = 0.005;
    let s = 2.0 * r;
    let run = |parked: bool| {
        let mut p = ParticleSet::default();
        for x in sampling::block(Vec3::repeat(0.1), Vec3::repeat(0.2), s) {
            p.push_fluid(x, Vec3::new(0.0, 0.0, -0.1), s * s * s, 1000.0, 0);
        }
        if parked {
            // Half a spacing off the blob's top face, well within the support.
            p.push_fluid(
                Vec3::new(0.15, 0.15, 0.2 + 0.5 * s),
                Vec3::zeros(),
                s * s * s,
                1000.0,
                0,
            );
            let k = p.len() - 1;
            p.phase[k] = Phase::Escaped;
            p.density[k] = 1234.0;
        }
        let domain = Domain {
            min: Vec3::zeros(),
            max: Vec3::repeat(0.5),
            periodic: [false; 3],
        };
        let mut solver = Solver::new(
            common::params(r, Vec3::new(0.0, 0.0, -9.81)),
            domain,
            p,
            WallParticles::default(),
        )
        .unwrap();
        // Past the first reordering (every 16 steps by default).
        for _ in 0..17 {
            solver.step().unwrap();
        }
        solver
    };
    let alone = run(false);
    let beside = run(true);
    let by_id = |sv: &Solver, id: u32| {
        (0..sv.particles.len())
            .find(|&i| sv.particles.id[i] == id)
            .unwrap()
    };
    let blob = alone.particles.len();
    // Bitwise: the parked particle is past the live particles, so the blob's lists, sums and
    // reductions are those of the blob alone, chunk for chunk.
    assert_eq!(beside.particles.live(), blob);
    for id in 0..blob as u32 {
        let (a, b) = (by_id(&alone, id), by_id(&beside, id));
        let (pa, pb) = (&alone.particles, &beside.particles);
        assert_eq!(a, b, "index of {id}");
        assert_eq!(pa.density[a], pb.density[b], "density of {id}");
        assert_eq!(pa.v[a], pb.v[b], "velocity of {id}");
        assert_eq!(pa.x[a], pb.x[b], "position of {id}");
    }
    let k = by_id(&beside, blob as u32);
    let pb = &beside.particles;
    assert_eq!(pb.phase[k], Phase::Escaped);
    assert_eq!(
        pb.density[k], 1234.0,
        "an escaped particle keeps its density"
    );
    assert_eq!(pb.x[k], Vec3::new(0.15, 0.15, 0.2 + 0.5 * s));
    // The parked particle sorts after every other (reordered last).
    assert_eq!(k, blob);
}
