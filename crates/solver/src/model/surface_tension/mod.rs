//! Surface tension and cohesion.

pub mod akinci2013;
pub mod brackbill1992;
pub mod closed_surface;
pub mod lafaurie1994;
