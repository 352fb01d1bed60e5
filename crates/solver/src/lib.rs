//! splat-solver: the SPH solver core of splat.
//!
//! It knows nothing of case files, metrics or reports: the runner (package `splat`) builds a
//! [`state::ParticleSet`] and wall particles, chooses models, and drives
//! [`pipeline::Solver`]. SI units throughout.
//!
//! What lives where:
//! - [`state`]: the particles as structure of arrays; [`boundary`] and [`substrate`]: wall
//!   and conducting substrate particles; [`domain`]: the box and its periodic axes.
//! - [`kernel`], [`neighbour`]: kernels and the cell-grid neighbour search; [`par`]:
//!   deterministic parallel loops; [`linsolve`]: the block CG; [`buffer`], [`scratch`]:
//!   buffers without per-step allocation.
//! - [`stage`]: the narrow interface of a model; [`model`]: the published models, one file
//!   per paper; [`pipeline`]: the step and its time-step control.
//! - [`sampling`], [`rough_surface`], [`table`], [`rng`]: lattices, grit-blasted surfaces,
//!   material tables and the seeded generator.

pub mod boundary;
pub mod buffer;
pub mod domain;
pub mod height_distance;
pub mod kernel;
pub mod linsolve;
pub mod model;
pub mod neighbour;
pub mod par;
pub mod pipeline;
pub mod rng;
pub mod rough_surface;
pub mod sampling;
pub mod scratch;
pub mod stage;
pub mod state;
pub mod substrate;
pub mod table;

/// 3-vector of f64 used for every position, velocity and acceleration.
pub type Vec3 = nalgebra::Vector3<f64>;

/// Errors of the solver (values, never panics or prints).
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// The scene cannot be simulated as set up.
    #[error("invalid set-up: {0}")]
    Setup(String),
    /// A model failed.
    #[error("{model}: {message}")]
    Model {
        /// Model name.
        model: &'static str,
        /// What went wrong.
        message: String,
    },
}
