//! The narrow interface through which models join the step pipeline.

use crate::Vec3;
use crate::boundary::BoundarySet;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::neighbour::Neighbours;
use crate::state::ParticleSet;

/// Where in the step a stage runs (see [`crate::pipeline::Solver::step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// After the divergence solve and time-step choice: adds a non-pressure acceleration
    /// [m/s^2] to `accel` (surface tension, adhesion). Must not change velocities.
    Force,
    /// After the velocity prediction v* = v + dt a, before the constant-density solve: may
    /// change velocities (implicit viscosity, XSPH, Darcy sink).
    Velocity,
    /// After the position update: may change scalar fields and phases (heat, solidification),
    /// never positions.
    PostStep,
}

/// Everything a stage may read, and the fields it may write according to its [`Slot`].
pub struct StageContext<'a> {
    /// Dynamic particles. Neighbour lists index into these.
    pub particles: &'a mut ParticleSet,
    /// Non-pressure acceleration accumulator [m/s^2] (gravity is already in it).
    pub accel: &'a mut [Vec3],
    /// Static boundary particles.
    pub boundary: &'a BoundarySet,
    /// Thermal state of the boundary particles that are substrates (heat stages write it).
    pub substrate: Option<&'a mut crate::substrate::SubstrateHeat>,
    /// Neighbour lists of this step (positions they were built for are those at step start).
    pub neighbours: &'a Neighbours,
    /// The kernel.
    pub kernel: &'a Kernel,
    /// The domain (use [`Domain::delta`] for pair vectors).
    pub domain: &'a Domain,
    /// This step's time step [s].
    pub dt: f64,
    /// Time at the start of this step [s].
    pub time: f64,
}

/// What a stage reports for the series (iterations of an inner solver, residual).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageReport {
    /// Inner solver iterations (0 for explicit stages).
    pub iterations: u32,
    /// Final residual of an inner solver (0 for explicit stages).
    pub residual: f64,
    /// Heat that flowed into walls held at a temperature during the step [J] (heat stages).
    pub wall_heat: f64,
    /// An inner solver stopped at its iteration cap short of its tolerance.
    pub unconverged: bool,
}

/// One model in the step pipeline. Contract: a stage writes only what its slot allows, works
/// per particle through [`crate::par`] (never its own threads), and keeps any persistent
/// per-particle data in [`ParticleSet`] so that reordering keeps it consistent.
pub trait Stage: Send {
    /// Identifier, the model's paper name (e.g. `"weiler2018"`).
    fn name(&self) -> &'static str;
    /// Where it runs.
    fn slot(&self) -> Slot;
    /// Applies the model for one step.
    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError>;

    /// The largest stable time step of an explicit model [s] for lattice spacing `spacing`
    /// [m] (None: no limit). The solver takes the smallest of these and the CFL step.
    fn max_time_step(&self, _spacing: f64) -> Option<f64> {
        None
    }

    /// State the stage carries from step to step beyond [`ParticleSet`] (for checkpoints;
    /// most stages carry none).
    fn save_state(&self) -> StageState {
        StageState::default()
    }

    /// Restores what [`Stage::save_state`] gave, on a stage built from the same settings.
    fn restore_state(&mut self, _state: StageState) -> Result<(), crate::SolverError> {
        Ok(())
    }
}

/// A stage's persistent state as plain numbers (the stage decides the layout).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageState {
    /// Real values.
    pub f: Vec<f64>,
    /// Integer values.
    pub u: Vec<u32>,
}
