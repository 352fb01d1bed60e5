//! Landing on output times without slivers of steps, and a warm start that survives one.
//!
//! At the paper level, preheated_900K once took a 4.3e-12 s step to land on the output time
//! 2.8 us after 3.4e-9 s steps. Its density solve removed its error within the sliver
//! (stiffness alpha e / dt^2), and the next, normal step reused that stiffness as its warm
//! start: particles left at 1e8 m/s and the run stopped.

mod common;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::model::pressure::dfsph_bender2015::warm_scale;
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::state::ParticleSet;

const R: f64 = 0.005;

/// A blob sampled at 0.93 of the rest spacing (about 24 % over rest density), at rest,
/// without gravity or walls, with a fixed step `dt`.
fn compressed_blob(dt: f64) -> Solver {
    let s = 2.0 * R;
    let mut p = ParticleSet::default();
    for x in sampling::block(Vec3::repeat(0.1), Vec3::repeat(0.2), 0.93 * s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    let domain = Domain {
        min: Vec3::zeros(),
        max: Vec3::repeat(0.3),
        periodic: [false; 3],
    };
    let mut params = common::params(R, Vec3::zeros());
    params.dt_fixed = Some(dt);
    params.dt_min = 1e-15;
    Solver::new(params, domain, p, WallParticles::default()).unwrap()
}

/// The largest speed; infinite if any velocity is not finite.
fn max_speed(s: &Solver) -> f64 {
    s.particles
        .v
        .iter()
        .map(|v| v.norm())
        .map(|v| if v.is_finite() { v } else { f64::INFINITY })
        .fold(0.0, f64::max)
}

#[test]
fn steps_land_on_output_times_without_slivers() {
    let dt = 1e-4;
    let mut s = compressed_blob(dt);
    // Output times 2.0001 steps apart: landing by clipping would take a 1e-8 s sliver.
    let every = 2.0001 * dt;
    let mut steps = Vec::new();
    for k in 1..=4 {
        let out = k as f64 * every;
        while s.time() < out - 1e-15 {
            let info = s.step_capped(out - s.time()).unwrap();
            steps.push(info.dt);
        }
        assert!(
            (s.time() - out).abs() < 1e-15,
            "landed at {} for {out}",
            s.time()
        );
    }
    let shortest = steps.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        shortest >= 0.5 * dt * (1.0 - 1e-12),
        "shortest step {shortest:e} s of {dt:e} s: {steps:?}"
    );
}

/// Output times a whole number of steps apart are landed on in whole steps: the remainder
/// after the last whole step is then a rounding error above a step (or below), and must not
/// be halved into two half steps. The hydrostatic column at the coarse level (dt_max 2e-3 s,
/// outputs every 0.05 s) took two 1e-3 s steps at the end of 12 of its 20 intervals, and its
/// pressure at those output times was 16 to 31 % off instead of 0.5 to 2 %.
#[test]
fn outputs_a_whole_number_of_steps_apart_take_whole_steps() {
    let dt = 2e-3;
    let mut s = compressed_blob(dt);
    let every = 0.05;
    let mut steps = Vec::new();
    for k in 1..=20 {
        let out = k as f64 * every;
        while s.time() < out - 1e-9 * every {
            let info = s.step_capped(out - s.time()).unwrap();
            steps.push(info.dt);
        }
    }
    assert_eq!(
        steps.len(),
        500,
        "steps {:?}",
        &steps[..30.min(steps.len())]
    );
    assert!(steps.iter().all(|&h| (h / dt - 1.0).abs() < 1e-9));
}

#[test]
fn warm_scale_shrinks_only_when_the_step_grows() {
    assert_eq!(warm_scale(None, 1e-9), 1.0);
    assert_eq!(warm_scale(Some(2e-9), 1e-9), 1.0);
    assert!((warm_scale(Some(1e-12), 1e-9) - 1e-6).abs() < 1e-18);
}

/// A compressed blob's first step is a sliver (1e-6 of a step). Its density solve removes
/// the compression e within the sliver, through the positions; the velocities are then
/// zeroed so that only its stiffness carries over. The normal step after it, warm-started,
/// stays at the speed of a correction of e within one normal step, e h / dt (unscaled, the
/// sliver's stiffness alpha e / dt_sliver^2 would kick 1e12 times harder).
#[test]
fn a_slivers_stiffness_does_not_kick_the_next_step() {
    let dt = 1e-4;
    let mut s = compressed_blob(dt);
    s.step_capped(1e-6 * dt).unwrap();
    assert!(max_speed(&s) > 1e3, "the sliver itself kicks hard");
    s.particles.v.iter_mut().for_each(|v| *v = Vec3::zeros());
    s.step().unwrap();
    let e = 0.93f64.powi(-3) - 1.0;
    let scale = e * 4.0 * R / dt;
    let v = max_speed(&s);
    // Particles shot out of the domain stop there (speed 0): none may have left.
    assert_eq!(s.escaped, 0, "particles shot out of the domain");
    assert!(
        v <= 2.0 * scale,
        "after a sliver the warm-started step reaches {v:e} m/s; e h / dt = {scale:e} m/s"
    );
}
