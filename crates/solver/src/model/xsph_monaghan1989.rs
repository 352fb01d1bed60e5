//! XSPH velocity smoothing.
//!
//! J.J. Monaghan, "On the problem of penetration in particle methods", Journal of
//! Computational Physics 82(1) (1989) 1-15, doi:10.1016/0021-9991(89)90032-6.
//!
//! v_i <- v_i + c sum_j (2 m_j / (rho_i + rho_j)) (v_j - v_i) W_ij over moving neighbours
//! (Eq. 2.8 of the paper with the symmetric density mean, so that sum_i m_i dv_i = 0 exactly).
//! Walls take no part (free slip). Runs in the `Velocity` slot, after the velocity prediction.

use crate::Vec3;
use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport};
use crate::state::Phase;

/// XSPH with coefficient `c` [-] (typically 0.01 to 0.1).
#[derive(Debug, Default)]
pub struct Xsph {
    /// Smoothing coefficient c [-].
    pub coefficient: f64,
    dv: Vec<Vec3>,
}

impl Xsph {
    /// XSPH with coefficient c.
    pub fn new(coefficient: f64) -> Self {
        Self {
            coefficient,
            dv: Vec::new(),
        }
    }
}

impl Stage for Xsph {
    fn name(&self) -> &'static str {
        "xsph_monaghan1989"
    }

    fn slot(&self) -> Slot {
        Slot::Velocity
    }

    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError> {
        let p = &*ctx.particles;
        let c = self.coefficient;
        let live = p.live();
        crate::buffer::resize_exact(&mut self.dv, live, Vec3::zeros());
        par::for_each(&mut self.dv, |i, dv| {
            *dv = Vec3::zeros();
            if p.phase[i] != Phase::Fluid {
                return;
            }
            let (vi, rho_i) = (p.v[i], p.density[i]);
            let (js, ws) = ctx.neighbours.fluid.of_kernel(i);
            for (&j, &w) in js.iter().zip(ws) {
                let j = j as usize;
                if p.phase[j] != Phase::Fluid {
                    continue;
                }
                *dv += (p.v[j] - vi) * (2.0 * p.mass[j] / (rho_i + p.density[j]) * w);
            }
            *dv *= c;
        });
        let dv = &self.dv;
        par::for_each(&mut ctx.particles.v[..live], |i, v| *v += dv[i]);
        Ok(StageReport::default())
    }
}
