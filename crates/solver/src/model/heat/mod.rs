//! Heat transfer.

pub mod brookshaw1985;
