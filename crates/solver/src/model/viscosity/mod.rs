//! Viscosity models.

pub mod quartic_correction;
pub mod weiler2018;
