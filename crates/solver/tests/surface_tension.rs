//! CSF (Brackbill 1992): the surface delta of the kernel, and the direction and symmetry of
//! the capillary force on a lattice sphere. (Its magnitude is checked end to end by the
//! oscillating-droplet case; on the raw lattice sphere, whose staircase surface has large
//! local curvatures, the force on the upper half is 2.3 times the Laplace force
//! 2 pi sigma R.)

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::kernel::{Kernel, KernelKind};
use splat_solver::model::surface_tension::brackbill1992::{Brackbill1992, flat_surface_delta};
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::state::ParticleSet;

#[test]
fn flat_surface_delta_of_the_cubic_spline() {
    // On the rest lattice only the top layer has a raw colour gradient (|g| h = 1.02);
    // the Shepard average spreads it over two layers (|m| h = 0.84 and 0.153), and the
    // integral is about half the unit jump: 0.4966 (an independent layer sum in Python
    // gave 0.4966; 0.5100 for the raw gradient).
    for h in [1e-6, 1.0] {
        let d = flat_surface_delta(&Kernel::new(KernelKind::CubicSpline, h));
        assert!((d - 0.4966).abs() < 1e-3, "{d}");
    }
}

#[test]
fn capillary_force_on_a_sphere_points_inwards_with_no_net_force() {
    let (r, radius, sigma, rho) = (0.0005, 0.01, 1.0, 1000.0);
    let s = 2.0 * r;
    let mut p = ParticleSet::default();
    for x in sampling::sphere(Vec3::zeros(), 2.0 * radius, s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, rho, 0);
    }
    let domain = Domain {
        min: Vec3::repeat(-0.02),
        max: Vec3::repeat(0.02),
        periodic: [false; 3],
    };
    let solver = Solver::new(
        common::params(r, Vec3::zeros()),
        domain,
        p,
        WallParticles::default(),
    )
    .unwrap();
    let mut csf = Brackbill1992::new(vec![sigma], vec![rho], solver.kernel());
    let (accel, _) = common::apply_stage(&solver, &mut csf, 1e-4);
    let p = &solver.particles;
    let (mut upper, mut total, mut outward) = (0.0, 0.0, 0.0);
    let mut net = Vec3::zeros();
    for (i, a) in accel.iter().enumerate() {
        if p.x[i].z > 0.0 {
            upper += p.mass[i] * a.z;
        }
        total += p.mass[i] * a.norm();
        outward += p.mass[i] * a.dot(&p.x[i].normalize()).max(0.0);
        net += a * p.mass[i];
    }
    let laplace = -2.0 * std::f64::consts::PI * sigma * radius;
    eprintln!("upper half: {upper:.5} N against -2 pi sigma R = {laplace:.5} N");
    // Downwards on the upper half, within a factor of three of the Laplace force.
    assert!(upper < 0.0 && upper / laplace < 3.0, "{upper} vs {laplace}");
    // Inwards but for the concave steps of the staircase (2.2 % of the total), and no net
    // force on the symmetric sphere.
    assert!(outward < 0.05 * total, "outward part {outward} of {total}");
    assert!(net.norm() < 1e-6 * total, "net {net:?}");
}
