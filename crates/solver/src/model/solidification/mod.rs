//! Solidification: the mushy-zone momentum sink and rigidification of frozen particles.

pub mod darcy_bobzin2023;
mod rigid_contacts;
pub mod rigidification_bobzin2023;
