//! Solver statistics accumulated over the steps of a run.

use serde::{Deserialize, Serialize};

/// Solver statistics over a span of steps (since the last output row, or the whole run).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct StepStats {
    pub(super) steps: u64,
    pressure: u64,
    divergence: u64,
    viscosity: u64,
    /// Largest relative residual of the viscosity CG.
    pub(super) viscosity_residual: f64,
    pub(super) unconverged: u64,
    pub(super) clamped: u64,
    heat_substeps: u64,
    pub(super) dt: f64,
    pub(super) avg_density_error: f64,
}

impl StepStats {
    pub(super) fn add(&mut self, info: &splat_solver::pipeline::StepInfo) {
        self.steps += 1;
        self.pressure += info.density.iterations as u64;
        self.divergence += info.divergence.iterations as u64;
        self.unconverged += u64::from(!info.density.converged);
        self.clamped += u64::from(info.dt_clamped);
        for (_, r) in info.stages.iter().filter(|(n, _)| *n == "brookshaw1985") {
            self.heat_substeps += r.iterations as u64;
        }
        for (_, r) in info.stages.iter().filter(|(n, _)| *n == "weiler2018") {
            self.viscosity += r.iterations as u64;
            self.viscosity_residual = self.viscosity_residual.max(r.residual);
        }
        self.dt = info.dt;
        self.avg_density_error = info.density.avg_error;
    }
    /// `total` per step of the span (0 for an empty span).
    fn per_step(&self, total: u64) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            total as f64 / self.steps as f64
        }
    }
    pub(super) fn mean_pressure(&self) -> f64 {
        self.per_step(self.pressure)
    }
    pub(super) fn mean_heat_substeps(&self) -> f64 {
        self.per_step(self.heat_substeps)
    }
    pub(super) fn mean_viscosity(&self) -> f64 {
        self.per_step(self.viscosity)
    }
    pub(super) fn mean_divergence(&self) -> f64 {
        self.per_step(self.divergence)
    }
}
