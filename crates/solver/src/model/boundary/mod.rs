//! Boundary handling.

pub mod akinci2012;
