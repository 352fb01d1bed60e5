//! Blow-up diagnosis after every step: non-finite state and a collapsed time step
//! stop the run with the step, the time, the quantity, the particle and a hint.

use splat_solver::pipeline::{Solver, StepInfo};
use splat_solver::state::Phase;

/// The first particle (not escaped) with a non-finite position, velocity or temperature:
/// (index, quantity).
fn non_finite(solver: &Solver) -> Option<(usize, &'static str)> {
    let p = &solver.particles;
    (0..p.len()).find_map(|i| {
        if p.phase[i] == Phase::Escaped {
            return None;
        }
        if !p.x[i].iter().all(|c| c.is_finite()) {
            Some((i, "position"))
        } else if !p.v[i].iter().all(|c| c.is_finite()) {
            Some((i, "velocity"))
        } else if !p.temperature[i].is_finite() {
            Some((i, "temperature"))
        } else {
            None
        }
    })
}

/// The fastest particle not escaped: (index, speed).
fn fastest(solver: &Solver) -> Option<(usize, f64)> {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] != Phase::Escaped)
        .map(|i| (i, p.v[i].norm()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// Checks the state after a step; Err(message) stops the run.
pub fn check(solver: &Solver, info: &StepInfo) -> Result<(), String> {
    let (step, t) = (solver.steps(), solver.time());
    let at = |i: usize| {
        let x = solver.particles.x[i];
        let id = solver.particles.id[i];
        format!(
            "particle {i} (id {id}) at ({:e}, {:e}, {:e}) m",
            x.x, x.y, x.z
        )
    };
    if let Some((i, q)) = non_finite(solver) {
        return Err(format!(
            "blow-up at step {step}, t = {t:e} s: non-finite {q} of {}; hint: lower \
             solver.cfl_factor or solver.dt_max, or look for a model that is unstable at this \
             resolution",
            at(i)
        ));
    }
    if info.dt_clamped {
        let (i, v) = fastest(solver).unwrap_or((0, f64::NAN));
        return Err(format!(
            "time step collapsed at step {step}, t = {t:e} s: the CFL step fell below \
             solver.dt_min = {:e} s; velocity {v:.3e} m/s at {}; hint: a particle is being \
             shot out (look at the frames before this time) or solver.dt_min is too large",
            solver.params().dt_min,
            at(i)
        ));
    }
    Ok(())
}

/// Checks the run's trends after a step: a solver stuck at its iteration cap for
/// `solver.max_unconverged_steps` steps in a row, or more fluid than
/// `solver.max_escaped_fraction` gone from the domain; Err(message) stops the run.
pub fn check_run(
    solver: &Solver,
    spec: &crate::case::SolverSpec,
    unconverged_streak: u32,
    info: &StepInfo,
) -> Result<(), String> {
    let (step, t) = (solver.steps(), solver.time());
    let cap = spec.max_unconverged_steps;
    if cap > 0 && unconverged_streak >= cap {
        let which = if info.density.converged {
            "the viscosity CG (solver.viscosity_max_iterations)"
        } else {
            "the density solve (solver.max_iterations)"
        };
        let (i, v) = fastest(solver).unwrap_or((0, f64::NAN));
        let x = solver.particles.x.get(i).copied().unwrap_or_default();
        return Err(format!(
            "not converging at step {step}, t = {t:e} s: {which} ended at its iteration cap \
             unconverged for {unconverged_streak} steps in a row (solver.max_unconverged_steps \
             = {cap}); velocity {v:.3e} m/s at particle {i} at ({:e}, {:e}, {:e}) m (the \
             fastest); hint: lower solver.cfl_factor, or raise the iteration cap if the \
             residual is falling",
            x.x, x.y, x.z
        ));
    }
    let n = solver.particles.len();
    let fraction = solver.escaped as f64 / n.max(1) as f64;
    if fraction > spec.max_escaped_fraction {
        let p = &solver.particles;
        let last = (0..n).rev().find(|&i| p.phase[i] == Phase::Escaped);
        let at = last.map_or(String::new(), |i| {
            let x = p.x[i];
            format!(
                " (e.g. particle {i}, stopped at ({:e}, {:e}, {:e}) m)",
                x.x, x.y, x.z
            )
        });
        return Err(format!(
            "particles leaving the domain at step {step}, t = {t:e} s: {} of {n} fluid \
             particles ({:.1} %) have left{at}, more than solver.max_escaped_fraction = {}; \
             hint: enlarge the domain or look for a particle shot out in the frames",
            solver.escaped,
            100.0 * fraction,
            spec.max_escaped_fraction
        ));
    }
    Ok(())
}
