//! Scalar gradient renormalisation of the pressure force (Bonet & Lok 1999, trace form):
//! exact for linear fields on the lattice, bounded on a disordered set, lists untouched.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::state::ParticleSet;

const R: f64 = 0.005;
const L: f64 = 0.16;

fn solver(jitter: f64, correct: bool) -> Solver {
    let s = 2.0 * R;
    let mut p = ParticleSet::default();
    let mut seed = 11u64;
    for x in sampling::block(Vec3::zeros(), Vec3::repeat(L), s) {
        let dx = common::lcg_vec(&mut seed);
        p.push_fluid(x + dx * (jitter * s), Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    let mut params = common::params(R, Vec3::zeros());
    params.gradient_correction = correct;
    let domain = Domain {
        min: Vec3::zeros(),
        max: Vec3::repeat(L),
        periodic: [true; 3],
    };
    Solver::new(params, domain, p, WallParticles::default()).unwrap()
}

/// Per particle, tr(sum_j V_j x_ji (x) g_ij grad W_ij) / 3 with the actual volumes
/// V_j = m_j / rho_j and the pressure force's pair factor g_ij = (gamma_i + gamma_j) / 2
/// (1 without the correction): 1 for an exact gradient of x.
fn traces(s: &Solver) -> Vec<f64> {
    let (p, d) = (&s.particles, s.domain());
    let gamma = s.neighbours().gamma();
    (0..p.len())
        .map(|i| {
            let (js, gs) = s.neighbours().fluid.of(i);
            js.iter()
                .zip(gs)
                .map(|(&j, &gf)| {
                    let j = j as usize;
                    let g = gamma.map_or(1.0, |g| 0.5 * (g[i] + g[j]));
                    let v = p.mass[j] / p.density[j];
                    -v * d.delta(&p.x[i], &p.x[j]).norm_squared() * gf * g
                })
                .sum::<f64>()
                / 3.0
        })
        .collect()
}

/// (|mean - 1|, rms of the deviation from 1).
fn deviation(t: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let mean = t.iter().sum::<f64>() / n;
    let rms = (t.iter().map(|v| (v - 1.0).powi(2)).sum::<f64>() / n).sqrt();
    ((mean - 1.0).abs(), rms)
}

#[test]
fn lattice_gradient_is_exact_after_correction() {
    let raw = traces(&solver(0.0, false));
    let fixed = traces(&solver(0.0, true));
    // Uncorrected: 2 % too steep on the cubic spline lattice with support 2 spacings.
    assert!(raw.iter().all(|t| (t - 1.0200).abs() < 1e-3), "{}", raw[0]);
    // Corrected: exact up to the lattice density (sum V W = 0.99997).
    assert!(fixed.iter().all(|t| (t - 1.0).abs() < 1e-4), "{}", fixed[0]);
}

#[test]
fn disordered_gradient_error_stays_bounded_and_lists_keep_the_kernel() {
    let raw = deviation(&traces(&solver(0.2, false)));
    let s = solver(0.2, true);
    let fixed = deviation(&traces(&s));
    eprintln!("(|mean tr/3 - 1|, rms): uncorrected {raw:.4?}, corrected {fixed:.4?}");
    // Measured (0.0025, 0.0179) -> (0.0096, 0.0221): with actual volumes a jittered set is
    // already right on average, and the trace form (own density for the neighbours', the
    // clamp) over-corrects it. The correction is for lattice-like fluid at rest, which is
    // why it is off by default.
    assert!(fixed.0 < 0.02 && fixed.1 < 0.03, "{fixed:?} vs {raw:?}");
    assert!(raw.0 < 0.01, "{raw:?}");
    // Only the pressure force is corrected: the lists keep the kernel's own factors.
    let raw = solver(0.2, false);
    assert!(raw.neighbours().gamma().is_none() && s.neighbours().gamma().is_some());
    for i in (0..s.particles.len()).step_by(97) {
        assert_eq!(s.neighbours().fluid.of(i).1, raw.neighbours().fluid.of(i).1);
    }
}
