//! Pressure solvers.

pub mod dfsph_bender2015;
