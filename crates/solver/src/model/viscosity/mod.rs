//! Viscosity models.

pub mod weiler2018;
