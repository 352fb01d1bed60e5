//! The solver's state for checkpoints: everything a later step reads that is not rebuilt
//! from the scene (particles, substrate temperatures, clock, stage state, and the particle
//! order the next reorder would take from the last search's grid). A solver built from the
//! same scene and restored from it continues bitwise as the saved one would have.

use super::Solver;
use crate::SolverError;
use crate::stage::{StageState, StreamedState};
use crate::state::ParticleSet;
use serde::{Deserialize, Serialize};

/// A borrowed view of a solver's state, to serialise without copying the particles.
#[derive(Serialize)]
pub struct CheckpointRef<'a> {
    particles: &'a ParticleSet,
    substrate: Option<(&'a [f64], &'a [f64])>,
    time: f64,
    steps: u64,
    last_dt: Option<f64>,
    grown: bool,
    escaped: u64,
    times: Vec<f64>,
    order: Vec<u32>,
    /// Streamed from the stages: the rigid contacts are not copied to be written.
    stages: Vec<(String, StreamedState<'a>)>,
}

/// An owned solver state, as read back ([`Solver::restore`]); the same fields as
/// [`CheckpointRef`], so one deserialises what the other serialised.
#[derive(Deserialize)]
pub struct Checkpoint {
    particles: ParticleSet,
    substrate: Option<(Vec<f64>, Vec<f64>)>,
    time: f64,
    steps: u64,
    last_dt: Option<f64>,
    grown: bool,
    escaped: u64,
    times: Vec<f64>,
    order: Vec<u32>,
    stages: Vec<(String, StageState)>,
}

impl Solver {
    /// The state to checkpoint.
    pub fn checkpoint(&self) -> CheckpointRef<'_> {
        let t = &self.times;
        let mut times = vec![
            t.neighbour_search,
            t.density,
            t.divergence_solve,
            t.density_solve,
            t.other,
        ];
        times.extend(t.stages.iter().map(|(_, s)| *s));
        // The next reorder's order: the last search's grid, unless particles were added
        // since (then the next reorder builds a grid of its own).
        let order = match &self.pending_order {
            Some(o) => o.clone(),
            None if !self.grown && self.neighbours.grid().cells() > 0 => {
                self.search_order().collect()
            }
            None => Vec::new(),
        };
        CheckpointRef {
            particles: &self.particles,
            substrate: self
                .substrate
                .as_ref()
                .map(|s| (&s.temperature[..], &s.enthalpy[..])),
            time: self.time,
            steps: self.steps,
            last_dt: self.last_dt,
            grown: self.grown,
            escaped: self.escaped as u64,
            times,
            order,
            stages: self
                .stages
                .iter()
                .map(|s| (s.name().to_string(), StreamedState(&**s)))
                .collect(),
        }
    }

    /// Replaces this solver's state by `c`; the solver must have been built from the same
    /// scene (walls, substrates, stages in the same order), which is checked where it can be.
    pub fn restore(&mut self, c: Checkpoint) -> Result<(), SolverError> {
        let bad = |m: String| SolverError::Setup(format!("checkpoint does not fit: {m}"));
        let n = c.particles.len();
        let p = &c.particles;
        let lens = [
            p.v.len(),
            p.mass.len(),
            p.rest_volume.len(),
            p.rest_density.len(),
            p.density.len(),
            p.pressure.len(),
            p.material.len(),
            p.phase.len(),
            p.id.len(),
            p.kappa.len(),
            p.kappa_v.len(),
            p.enthalpy.len(),
            p.temperature.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(bad("particle fields of different lengths".into()));
        }
        if !c.order.is_empty() && (c.order.len() != n || c.order.iter().any(|&i| i as usize >= n)) {
            return Err(bad("particle order does not match the particles".into()));
        }
        if c.stages.len() != self.stages.len()
            || c.stages
                .iter()
                .zip(&self.stages)
                .any(|((name, _), s)| name != s.name())
        {
            return Err(bad("models differ from the case's".into()));
        }
        if c.times.len() != 5 + self.times.stages.len() {
            return Err(bad("phase timers differ from the case's".into()));
        }
        match (&mut self.substrate, c.substrate) {
            (None, None) => {}
            (Some(s), Some((t, h))) if t.len() == s.temperature.len() && h.len() == t.len() => {
                s.temperature = t;
                s.enthalpy = h;
            }
            _ => return Err(bad("substrate differs from the case's".into())),
        }
        for (stage, (_, state)) in self.stages.iter_mut().zip(c.stages) {
            stage.restore_state(state)?;
        }
        let t = &mut self.times;
        [
            t.neighbour_search,
            t.density,
            t.divergence_solve,
            t.density_solve,
            t.other,
        ] = [c.times[0], c.times[1], c.times[2], c.times[3], c.times[4]];
        for (s, v) in t.stages.iter_mut().zip(&c.times[5..]) {
            s.1 = *v;
        }
        self.particles = c.particles;
        self.time = c.time;
        self.steps = c.steps;
        self.last_dt = c.last_dt;
        self.grown = c.grown;
        self.escaped = c.escaped as usize;
        self.pending_order = (!c.order.is_empty()).then_some(c.order);
        // The cached rigid shares are another state's: the next search recomputes them (in
        // the partners' id order, so bitwise as the saved run has them).
        self.neighbours.forget_rigid_shares();
        // The next step searches afresh; scratch sized now so nothing reads a stale length.
        self.scratch.resize(n);
        Ok(())
    }
}
