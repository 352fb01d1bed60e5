//! Published SPH methods, one file per paper.

pub mod boundary;
pub mod pressure;
pub mod viscosity;
pub mod xsph_monaghan1989;
