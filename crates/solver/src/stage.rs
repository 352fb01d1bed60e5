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
    /// Dynamic particles. Neighbour lists index into these and cover the first
    /// [`ParticleSet::live`] of them; stages work on those alone (the rest have escaped).
    pub particles: &'a mut ParticleSet,
    /// Non-pressure acceleration accumulator [m/s^2] (gravity is already in it), one per
    /// live particle.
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
    /// Per-particle vector buffers to borrow for this `apply` and give back
    /// ([`crate::scratch::Vec3Pool`]), shared by the stages.
    pub scratch: &'a mut crate::scratch::Vec3Pool,
    /// This step's time step \[s\].
    pub dt: f64,
    /// Time at the start of this step \[s\].
    pub time: f64,
}

/// What a stage reports for the series (iterations of an inner solver, residual).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageReport {
    /// Inner solver iterations (0 for explicit stages).
    pub iterations: u32,
    /// Final residual of an inner solver (0 for explicit stages).
    pub residual: f64,
    /// Heat that flowed into walls held at a temperature during the step \[J\] (heat stages).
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

    /// Bytes of the buffers the stage keeps between steps (its per-particle scratch), for
    /// [`crate::pipeline::Solver::heap_bytes`].
    fn heap_bytes(&self) -> usize {
        0
    }

    /// The largest stable time step of an explicit model \[s\] for lattice spacing `spacing`
    /// \[m\] (None: no limit). The solver takes the smallest of these and the CFL step.
    fn max_time_step(&self, _spacing: f64) -> Option<f64> {
        None
    }

    /// Visits the state the stage carries from step to step beyond [`ParticleSet`] (for
    /// checkpoints; most stages carry none), value by value: the reals in the order of
    /// [`StageState::f`], the integers in that of [`StageState::u`], interleaved as it
    /// likes. Checkpoints stream it ([`StreamedState`]), so a large state (the build-up's
    /// rigid contacts) is never copied while it is written. It must visit the same values
    /// each time while the stage is unchanged.
    fn visit_state(&self, _visit: &mut dyn FnMut(StateValue)) {}

    /// The state [`Stage::visit_state`] visits, as an owned copy (sized exactly).
    fn save_state(&self) -> StageState {
        let (mut f, mut u) = (0, 0);
        self.visit_state(&mut |v| match v {
            StateValue::Real(_) => f += 1,
            StateValue::Integer(_) => u += 1,
        });
        let mut state = StageState {
            f: Vec::with_capacity(f),
            u: Vec::with_capacity(u),
        };
        self.visit_state(&mut |v| state.push(v));
        state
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

impl StageState {
    /// Appends one visited value to its kind's list.
    pub fn push(&mut self, v: StateValue) {
        match v {
            StateValue::Real(x) => self.f.push(x),
            StateValue::Integer(k) => self.u.push(k),
        }
    }
}

/// One value of a stage's state (see [`Stage::visit_state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StateValue {
    /// Goes to [`StageState::f`].
    Real(f64),
    /// Goes to [`StageState::u`].
    Integer(u32),
}

/// A stage's state serialised as its [`StageState`] would be, straight from the stage (three
/// visits: counting, reals, integers), without the owned copy.
pub struct StreamedState<'a>(pub &'a dyn Stage);

impl serde::Serialize for StreamedState<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let (mut f, mut u) = (0, 0);
        self.0.visit_state(&mut |v| match v {
            StateValue::Real(_) => f += 1,
            StateValue::Integer(_) => u += 1,
        });
        let mut st = s.serialize_struct("StageState", 2)?;
        st.serialize_field("f", &StreamedKind(self.0, f, true))?;
        st.serialize_field("u", &StreamedKind(self.0, u, false))?;
        st.end()
    }
}

/// The reals (`true`) or the integers of a stage's state, `.1` of them, as a sequence.
struct StreamedKind<'a>(&'a dyn Stage, usize, bool);

impl serde::Serialize for StreamedKind<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{Error, SerializeSeq};
        let mut seq = s.serialize_seq(Some(self.1))?;
        let (mut count, mut failed) = (0usize, None);
        self.0.visit_state(&mut |v| {
            let r = match (v, self.2) {
                (StateValue::Real(x), true) => seq.serialize_element(&x),
                (StateValue::Integer(k), false) => seq.serialize_element(&k),
                _ => return,
            };
            count += 1;
            if let (Err(e), None) = (r, &failed) {
                failed = Some(e);
            }
        });
        if let Some(e) = failed {
            return Err(e);
        }
        if count != self.1 {
            return Err(S::Error::custom(format!(
                "stage {} visited {count} values of a kind, then {}",
                self.0.name(),
                self.1
            )));
        }
        seq.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stage whose state interleaves reals and integers.
    struct Interleaved(Vec<StateValue>);

    impl Stage for Interleaved {
        fn name(&self) -> &'static str {
            "interleaved"
        }
        fn slot(&self) -> Slot {
            Slot::PostStep
        }
        fn apply(&mut self, _: &mut StageContext) -> Result<StageReport, crate::SolverError> {
            Ok(StageReport::default())
        }
        fn visit_state(&self, visit: &mut dyn FnMut(StateValue)) {
            self.0.iter().for_each(|&v| visit(v));
        }
    }

    #[test]
    fn streamed_state_serialises_as_the_owned_copy() {
        use StateValue::{Integer as I, Real as R};
        let values = vec![
            I(3),
            R(-2.5e20),
            R(0.0),
            I(u32::MAX),
            I(0),
            R(f64::MIN),
            I(300),
        ];
        let stage = Interleaved(values);
        let owned = stage.save_state();
        assert_eq!(owned.f, vec![-2.5e20, 0.0, f64::MIN]);
        assert_eq!(owned.u, vec![3, u32::MAX, 0, 300]);
        assert_eq!((owned.f.capacity(), owned.u.capacity()), (3, 4));
        let streamed = postcard::to_allocvec(&StreamedState(&stage)).unwrap();
        assert_eq!(streamed, postcard::to_allocvec(&owned).unwrap());
        let back: StageState = postcard::from_bytes(&streamed).unwrap();
        assert_eq!(back, owned);
        let empty = Interleaved(Vec::new());
        let bytes = postcard::to_allocvec(&StreamedState(&empty)).unwrap();
        assert_eq!(
            bytes,
            postcard::to_allocvec(&StageState::default()).unwrap()
        );
    }
}
