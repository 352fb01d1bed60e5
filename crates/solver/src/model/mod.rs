//! Published SPH methods, one file per paper.

pub mod boundary;
pub mod gradient_correction_bonet1999;
pub mod heat;
pub mod pressure;
pub mod solidification;
pub mod surface_tension;
pub mod viscosity;
pub mod xsph_monaghan1989;
