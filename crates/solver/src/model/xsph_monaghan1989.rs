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
}

impl Xsph {
    /// XSPH with coefficient c.
    pub fn new(coefficient: f64) -> Self {
        Self { coefficient }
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
        // The increments, in a buffer borrowed from the stages' pool.
        let mut dv = ctx.scratch.take(live);
        par::for_each(&mut dv, |i, dv| {
            *dv = Vec3::zeros();
            if p.phase[i] != Phase::Fluid {
                return;
            }
            let (vi, rho_i) = (p.v[i], p.density[i]);
            // Summed in a local (a register), not through `dv`.
            let mut sum = Vec3::zeros();
            let mut coef = [0.0; crate::neighbour::KERNEL_BLOCK];
            let nb = &ctx.neighbours.fluid;
            nb.kernel_blocks(i, &p.x, ctx.domain, ctx.kernel, |js, ws| {
                // The pair coefficients 2 m_j / (rho_i + rho_j) W_ij first, in a loop that
                // vectorises (its divisions four to an instruction).
                let coef = &mut coef[..js.len()];
                crate::par::gather_pairs(js, &p.mass, &p.density, coef, |m, rho, k| {
                    2.0 * m / (rho_i + rho) * ws[k]
                });
                for (&j, &c) in js.iter().zip(coef.iter()) {
                    let j = j as usize;
                    if p.phase[j] == Phase::Fluid {
                        sum += (p.v[j] - vi) * c;
                    }
                }
            });
            *dv = sum * c;
        });
        {
            let dv = &dv;
            par::for_each(&mut ctx.particles.v[..live], |i, v| *v += dv[i]);
        }
        ctx.scratch.give(dv);
        Ok(StageReport::default())
    }
}
