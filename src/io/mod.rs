//! File output: atomic writes and ParaView (VTK XML) writers.

pub mod atomic;
pub mod vtk;
