//! Continuum surface stress (CSS).
//!
//! B. Lafaurie, C. Nardone, R. Scardovelli, S. Zaleski and G. Zanetti, "Modelling merging and
//! fragmentation in multiphase flows with SURFER", Journal of Computational Physics 113(1)
//! (1994) 134-147, doi:10.1006/jcph.1994.1123: surface tension as the divergence of the
//! capillary stress, f = div T, T = sigma (|grad c| I - grad c (x) grad c / |grad c|) (Eq. 8),
//! which equals the CSF force sigma kappa n delta_s without any curvature estimate.
//!
//! Per fluid particle: m_i, the Shepard-averaged colour gradient of the CSF
//! ([`super::brackbill1992::smoothed_colour_gradient`]), and the stress
//! T_i = (sigma_i / delta_1) (|m_i| I - m_i (x) m_i / |m_i|), the tension of the smeared
//! interface (delta_1 as in the CSF: the fluid half of the interface alone carries colour).
//! The divergence in the symmetric SPH form (rest volumes V, grad W_ij = grad_i W(x_i - x_j))
//! is (1 / rho0_i) (T_i . g_i + sum_j V_j T_j . grad W_ij), g_i = sum_j V_j grad W_ij; across
//! any cut of a film it integrates to the film's tension 2 sigma, so it pulls a sheet's rim
//! with 2 sigma however well the rim's curvature is resolved, and a flat surface feels none
//! (T is tangential, g normal). splat applies its normal part only, per unit delta
//!   pi_i = mh_i . sum_j V_j T_j . grad W_ij / |m_i|   (sigma kappa / delta_1 in the continuum;
//! T_i . g_i is tangential, T_i mh_i = 0), averaged over i's side of the surface as the
//! CSF's curvature ([`super::brackbill1992::same_side_average`]), and applied along the same
//! neighbours' average normal nbar_i = sum_j V_j W_ij m_j / |...|:
//!   a_i = pi_i' |m_i| nbar_i / rho0_i.
//! That gives up the exact film tension: by Culick's momentum balance the rims of the
//! Taylor-Culick verification sheets are pulled with 0.55, 0.79 and 0.96 of 2 sigma at 2, 4
//! and 8 spacings (docs/physics.md). Applied along i's own normal instead, the average pull
//! of a rim's concave neck acts where the normal has already turned, and the 8-spacing rim
//! was pulled with 1.32 of 2 sigma.
//! The normal part and the average are splat's choices: for a uniform sigma the exact
//! divergence is normal, and the tangential part of the discrete one pulls pairs under
//! tension together (the tensile instability: Taylor-Culick sheets tore and a mode-2
//! droplet lost 208 of 4,192 particles with the whole vector); without the average a
//! droplet at an Ohnesorge number of 0.003 lost 213. Explicit: the capillary time-step
//! limit of the CSF applies.

use crate::Vec3;
use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport};
use crate::state::Phase;

use super::brackbill1992::{
    NORMAL_THRESHOLD, capillary_time_step, flat_surface_delta, same_side_average,
    smoothed_colour_gradient,
};
use super::closed_surface::ClosedSurfaces;

/// CSS with one surface tension coefficient per material [N/m].
#[derive(Debug)]
pub struct Lafaurie1994 {
    /// Surface tension coefficient per material index [N/m].
    pub sigma: Vec<f64>,
    /// Rest density per material index [kg/m^3] (for the time-step limit).
    pub density: Vec<f64>,
    /// The flat-surface delta integral of the kernel ([`flat_surface_delta`]).
    pub delta_1: f64,
    /// The smoothing's surface test buffer.
    above: Vec<bool>,
    /// Per particle: the capillary stress, its six independent components
    /// (xx, yy, zz, xy, xz, yz) [N/m^2].
    stress: Vec<[f64; 6]>,
    /// Per particle: the normal part of the stress divergence per unit |m| (NaN: none).
    pull: Vec<f64>,
    /// Removes each closed free surface's net force and torque.
    closed: ClosedSurfaces,
}

impl Lafaurie1994 {
    /// CSS with sigma\[material\] [N/m] for materials of rest density density\[material\],
    /// for the solver's `kernel`.
    pub fn new(sigma: Vec<f64>, density: Vec<f64>, kernel: &crate::kernel::Kernel) -> Self {
        Self {
            sigma,
            density,
            delta_1: flat_surface_delta(kernel),
            above: Vec::new(),
            stress: Vec::new(),
            pull: Vec::new(),
            closed: ClosedSurfaces::default(),
        }
    }
}

/// T . v for the packed symmetric stress.
#[inline(always)]
fn dot(t: &[f64; 6], v: &Vec3) -> Vec3 {
    Vec3::new(
        t[0] * v.x + t[3] * v.y + t[4] * v.z,
        t[3] * v.x + t[1] * v.y + t[5] * v.z,
        t[4] * v.x + t[5] * v.y + t[2] * v.z,
    )
}

impl Stage for Lafaurie1994 {
    fn name(&self) -> &'static str {
        "css_lafaurie1994"
    }

    fn slot(&self) -> Slot {
        Slot::Force
    }

    fn heap_bytes(&self) -> usize {
        crate::buffer::bytes(&self.above)
            + crate::buffer::bytes(&self.stress)
            + crate::buffer::bytes(&self.pull)
            + self.closed.heap_bytes()
    }

    fn max_time_step(&self, spacing: f64) -> Option<f64> {
        capillary_time_step(&self.sigma, &self.density, self.delta_1, spacing)
    }

    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError> {
        let p = &*ctx.particles;
        let (d, nb, k) = (ctx.domain, ctx.neighbours, ctx.kernel);
        let h = k.support_radius();
        let mut mbuf = ctx.scratch.take(p.live());
        smoothed_colour_gradient(p, nb, d, k, &mut self.above, &mut mbuf);
        let m = &mbuf;
        let (sigma, scale) = (&self.sigma, 1.0 / self.delta_1);
        crate::buffer::resize_exact(&mut self.stress, p.live(), [0.0; 6]);
        par::for_each(&mut self.stress, |i, t| {
            *t = [0.0; 6];
            let s = sigma.get(p.material[i] as usize).copied().unwrap_or(0.0);
            let n = m[i].norm();
            // Inside the fluid (no interface within the support) there is no stress.
            if p.phase[i] != Phase::Fluid || s == 0.0 || n * h <= NORMAL_THRESHOLD {
                return;
            }
            let (c, u) = (s * scale, m[i] / n);
            *t = [
                c * n * (1.0 - u.x * u.x),
                c * n * (1.0 - u.y * u.y),
                c * n * (1.0 - u.z * u.z),
                -c * n * u.x * u.y,
                -c * n * u.x * u.z,
                -c * n * u.y * u.z,
            ];
        });
        let stress = &self.stress;
        // Unit normals once per step (zero: none), not once per pair.
        let mut normals = ctx.scratch.take(p.live());
        par::for_each(&mut normals, |i, u| {
            let n = m[i].norm();
            let surface = p.phase[i] == Phase::Fluid && n * h > NORMAL_THRESHOLD;
            *u = if surface { m[i] / n } else { Vec3::zeros() };
        });
        let units = &normals;
        let unit = |i: usize| (units[i] != Vec3::zeros()).then(|| units[i]);
        // The normal part of the divergence per unit |m| (sigma kappa / delta_1 in the
        // continuum): the exact divergence is normal to the surface for a uniform sigma, its
        // tangential part is discretisation error between pairs under tension, which clumps
        // them (the tensile instability). T_i . g_i is tangential (T_i mh_i = 0): only the
        // neighbours' stresses count.
        crate::buffer::resize_exact(&mut self.pull, p.live(), f64::NAN);
        par::for_each(&mut self.pull, |i, pull| {
            *pull = f64::NAN;
            let Some(u) = unit(i) else { return };
            let (js, gs) = nb.fluid.of(i);
            let mut f = 0.0;
            for (&j, &gf) in js.iter().zip(gs) {
                let j = j as usize;
                let tj = &stress[j];
                if p.phase[j] == Phase::Fluid && tj[0] + tj[1] + tj[2] != 0.0 {
                    let grad = d.delta(&p.x[i], &p.x[j]) * (p.rest_volume[j] * gf);
                    f += u.dot(&dot(tj, &grad));
                }
            }
            *pull = f / m[i].norm();
        });
        // Its average over i's side of the surface weighted by the delta |m_j| (as the CSF's
        // curvature: the raw value's particle-scale noise would kick surface particles at
        // random), applied along the same neighbours' average normal: a_i = pull_i' |m_i|
        // nbar_i / rho0_i. Where the normal turns (a rim's neck), the average pull along i's
        // own normal pulled sheets 8 spacings thick with 1.32 of 2 sigma.
        let pull = &self.pull;
        let mut own = ctx.scratch.take(p.live());
        par::for_each(&mut own, |i, a| {
            *a = Vec3::zeros();
            let Some(ui) = unit(i) else { return };
            if pull[i].is_nan() {
                return;
            }
            let (avg, normal) = same_side_average(i, pull, m, &unit, ui, p, nb, d, k);
            *a = normal.normalize() * (avg * m[i].norm() / p.rest_density[i]);
        });
        self.closed.remove_net_force_and_torque(p, nb, d, &mut own);
        par::for_each(ctx.accel, |i, a| *a += own[i]);
        ctx.scratch.give(own);
        ctx.scratch.give(normals);
        ctx.scratch.give(mbuf);
        Ok(StageReport::default())
    }
}
