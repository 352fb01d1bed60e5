//! Mushy-zone momentum sink.
//!
//! K. Bobzin, H. Heinemann, K. Jeske, J. Bender, et al., "Smoothed particle hydrodynamics
//! simulation of the droplet impact in thermal spraying" (the seed), Eqs. 5-6: in the mushy
//! range T_l - dT_l <= T <= T_l a particle is decelerated by a Darcy term a = -nu C v (the
//! seed's Eq. 5 omits the velocity factor; a deceleration proportional to velocity is the
//! Darcy law of the enthalpy-porosity method), with C the morphological constant [1/m^2].
//! Applied implicitly, v <- v / (1 + dt nu C), so that any C is stable: the velocity decays
//! monotonically and never changes sign.

use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport};
use crate::state::Phase;

/// The mushy range and sink strength of one material.
#[derive(Clone, Copy, Debug)]
pub struct MushyZone {
    /// Solidus T_l - dT_l \[K\].
    pub solidus: f64,
    /// Liquidus T_l \[K\].
    pub liquidus: f64,
    /// nu C [1/s]: kinematic viscosity times the morphological constant.
    pub rate: f64,
}

/// The Darcy sink stage (per material index; None: no sink).
#[derive(Debug)]
pub struct Darcy {
    /// Per material index.
    pub zones: Vec<Option<MushyZone>>,
}

impl Stage for Darcy {
    fn name(&self) -> &'static str {
        "darcy_bobzin2023"
    }

    fn slot(&self) -> Slot {
        Slot::Velocity
    }

    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError> {
        let p = &mut *ctx.particles;
        let (t, mat, phase) = (&p.temperature, &p.material, &p.phase);
        let zones = &self.zones;
        let dt = ctx.dt;
        let live = p.live();
        par::for_each(&mut p.v[..live], |i, v| {
            if phase[i] != Phase::Fluid {
                return;
            }
            if let Some(z) = zones.get(mat[i] as usize).copied().flatten()
                && t[i] >= z.solidus
                && t[i] <= z.liquidus
            {
                *v /= 1.0 + dt * z.rate;
            }
        });
        Ok(StageReport::default())
    }
}
