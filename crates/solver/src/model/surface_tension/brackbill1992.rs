//! Continuum surface force (CSF).
//!
//! J.U. Brackbill, D.B. Kothe and C. Zemach, "A continuum method for modeling surface
//! tension", Journal of Computational Physics 100(2) (1992) 335-354,
//! doi:10.1016/0021-9991(92)90240-Y: f = sigma kappa n delta_s, in the SPH colour-field form
//! of M. Mueller, D. Charypar and M. Gross, "Particle-based fluid simulation for interactive
//! applications", SCA 2003, 154-159 (colour c = 1 in the fluid, 0 outside).
//!
//! Per fluid particle: the colour gradient g_i = sum_j V_j grad W_ij (it points into the
//! fluid; walls count as fluid, so a wetted wall is no free surface), then its Shepard
//! average over the fluid neighbours m_i = sum_j V_j W_ij g_j / sum_j V_j W_ij (self
//! included; splat's choice: on a lattice droplet the raw gradient's normals follow the
//! staircase, and the force they give kept a sphere at rest boiling with 300 times the
//! kinetic energy, see the README). Where |m_i| h > `NORMAL_THRESHOLD` the particle is a
//! surface particle with unit inward normal mh_i = m_i / |m_i|. The curvature is
//! kappa_i = -div(mh) = -2 sum_j V_j (mh_j - mh_i) . grad W_ij / (tr M_i - mh_i^T M_i mh_i)
//! over surface neighbours on i's side of the fluid (mh_i . mh_j > 0: in a film up to four
//! layers thick the opposite face's normals point the other way and would read a curvature
//! of a flat film), M_i = -sum_j V_j x_ij (x) grad W_ij their moment matrix: the
//! divergence renormalised by the moment matrix's part tangential to the surface, so that
//! it is exact for the normal field of a sphere, x / |x|, whether the neighbours lie in one
//! shell or fill the support (normalising by tr M / 3 instead reads 3 / R on a shell of
//! surface neighbours, 1.5 times the curvature). The curvature the force uses is its average
//! over the same side's surface neighbours weighted by the interface's delta,
//! kappa_i' = sum_j kappa_j |m_j| V_j W_ij / sum_j |m_j| V_j W_ij (self included; splat's
//! choice: the raw estimate's particle-scale noise kicks surface particles at random, which
//! at an Ohnesorge number of 0.003 heated a mode-2 droplet until 511 of its 4,192 particles
//! left; weighting by |m_j| keeps the few-neighbour particles' large estimates, which carry
//! little force, out of their neighbours'). The acceleration is a_i = sigma kappa_i'
//! m_i / (rho_i delta_1), pointing into the fluid for kappa > 0. With the fluid alone
//! carrying the colour, only the fluid half of the smeared interface exists: delta_1, the
//! integral of |m| across a flat free surface of the rest lattice (computed from the
//! kernel: 0.497 for the cubic spline at support 2 spacings), restores the unit integral of
//! the delta. Being explicit, it limits the time step to dt < sqrt(rho dx^3 / (2 pi sigma))
//! (Brackbill et al., Eq. 63), which the stage reports.

use crate::Vec3;
use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport};
use crate::state::Phase;

/// |m| h above which a particle counts as a surface particle (|m| h is about 0 inside and
/// about 1 at a flat free surface).
pub const NORMAL_THRESHOLD: f64 = 0.1;

/// Smallest trace of the surface neighbours' moment matrix for a curvature estimate (3 for
/// a full support).
pub const MIN_TRACE: f64 = 1.0;

/// CSF with one surface tension coefficient per material [N/m].
#[derive(Debug)]
pub struct Brackbill1992 {
    /// Surface tension coefficient per material index [N/m].
    pub sigma: Vec<f64>,
    /// Rest density per material index [kg/m^3] (for the time-step limit).
    pub density: Vec<f64>,
    /// The flat-surface delta integral of the kernel ([`flat_surface_delta`]).
    pub delta_1: f64,
    /// Whether |g_i| h exceeds the surface threshold (for the smoothing); then whether the
    /// smoothed normal does, i.e. whether the particle has a unit normal.
    above: Vec<bool>,
    /// Per particle: its raw curvature (NaN: none), then the smoothed one.
    kappa: Vec<f64>,
    /// Removes each closed free surface's net force and torque.
    closed: super::closed_surface::ClosedSurfaces,
}

/// Integral of |m| across a flat free surface of the lattice of spacing h / 2 [-]: the sum
/// over surface-parallel layers of |m_layer| (the Shepard-averaged colour gradient of the
/// half-space lattice) times the spacing.
pub fn flat_surface_delta(kernel: &crate::kernel::Kernel) -> f64 {
    const LAYERS: usize = 8;
    let h = kernel.support_radius();
    let s = 0.5 * h;
    let z = |k: usize| -(0.5 + k as f64) * s;
    // The sum over a lattice of layers `0..LAYERS` of f(offset, layer) around a point of
    // layer `layer`, within the support.
    let around = |layer: usize, f: &mut dyn FnMut(Vec3, usize)| {
        for i in -3i32..=3 {
            for j in -3i32..=3 {
                for k in 0..LAYERS {
                    let d = Vec3::new(i as f64 * s, j as f64 * s, z(layer) - z(k));
                    if d.norm() < h {
                        f(d, k);
                    }
                }
            }
        }
    };
    let mut raw = [0.0; LAYERS];
    for (layer, g) in raw.iter_mut().enumerate() {
        around(layer, &mut |d, _| {
            let r = d.norm();
            if r > 0.0 {
                *g += s * s * s * d.z * kernel.grad_factor(r);
            }
        });
    }
    let mut total = 0.0;
    // Layers deep enough to have a full support have no gradient; the first three carry it.
    for layer in 0..3 {
        let (mut acc, mut wsum) = (0.0, 0.0);
        around(layer, &mut |d, k| {
            let w = kernel.w(d.norm());
            acc += w * raw[k];
            wsum += w;
        });
        total += (acc / wsum).abs() * s;
    }
    total
}

/// Brackbill et al.'s capillary time-step limit (Eq. 63), dt < sqrt(rho dx^3 / (2 pi
/// sigma_eff)), over the materials with sigma > 0 \[s\]; the force is sigma / delta_1 per unit
/// curvature, so sigma_eff = sigma / delta_1.
pub fn capillary_time_step(
    sigma: &[f64],
    density: &[f64],
    delta_1: f64,
    spacing: f64,
) -> Option<f64> {
    sigma
        .iter()
        .zip(density)
        .filter(|(s, _)| **s > 0.0)
        .map(|(s, rho)| {
            let s_eff = s / delta_1;
            (rho * spacing.powi(3) / (2.0 * std::f64::consts::PI * s_eff)).sqrt()
        })
        .reduce(f64::min)
}

/// The average of `values` (NaN: none) over particle i's side of the surface, weighted by
/// the delta |m_j| V_j W_ij, self included: over the fluid neighbours j with a value and a
/// unit normal facing i's, `ui` (`unit(j)`, the normals of m); and the same neighbours'
/// normal sum, sum_j V_j W_ij m_j (never zero: every term faces `ui`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn same_side_average(
    i: usize,
    values: &[f64],
    m: &[Vec3],
    unit: &impl Fn(usize) -> Option<Vec3>,
    ui: Vec3,
    p: &crate::state::ParticleSet,
    nb: &crate::neighbour::Neighbours,
    d: &crate::domain::Domain,
    k: &crate::kernel::Kernel,
) -> (f64, Vec3) {
    let w0 = p.rest_volume[i] * k.w(0.0);
    let n0 = m[i].norm();
    let (mut acc, mut wsum, mut normal) = (values[i] * w0 * n0, w0 * n0, m[i] * w0);
    nb.fluid.each_kernel(i, &p.x, d, k, |j, wij| {
        let vj = values[j];
        if vj.is_nan() || unit(j).is_none_or(|uj| uj.dot(&ui) <= 0.0) {
            return;
        }
        let (w, nj) = (p.rest_volume[j] * wij, m[j].norm());
        acc += vj * w * nj;
        wsum += w * nj;
        normal += m[j] * w;
    });
    (acc / wsum, normal)
}

/// The Shepard-averaged colour gradient m_i of every live fluid particle (zero for others)
/// into `out`, from the raw gradient of the neighbour search (module docs); `above` is the
/// caller's buffer for the raw gradient's surface test.
pub fn smoothed_colour_gradient(
    p: &crate::state::ParticleSet,
    nb: &crate::neighbour::Neighbours,
    d: &crate::domain::Domain,
    k: &crate::kernel::Kernel,
    above: &mut Vec<bool>,
    out: &mut [Vec3],
) {
    let h = k.support_radius();
    // The raw colour gradient g_i = sum_j V_j grad W_ij (both lists, rest volumes) is
    // the volume gradient the DFSPH factor pass summed for these lists.
    let raw = &nb.volume_gradient;
    crate::buffer::resize_exact(above, p.live(), false);
    par::for_each(above, |i, a| {
        *a = p.phase[i] == Phase::Fluid && raw[i].norm() * h > NORMAL_THRESHOLD
    });
    let above = &*above;
    par::for_each(out, |i, m| {
        *m = Vec3::zeros();
        if p.phase[i] != Phase::Fluid {
            return;
        }
        // Where neither i nor any neighbour is above the threshold, the average is not
        // either (a convex combination): i is no surface particle whichever it keeps.
        let js = nb.fluid.of(i).0;
        if !above[i] && !js.iter().any(|&j| above[j as usize]) {
            *m = raw[i];
            return;
        }
        let w0 = p.rest_volume[i] * k.w(0.0);
        let (mut acc, mut wsum) = (raw[i] * w0, w0);
        nb.fluid.each_kernel(i, &p.x, d, k, |j, wij| {
            if p.phase[j] == Phase::Fluid {
                let w = p.rest_volume[j] * wij;
                acc += raw[j] * w;
                wsum += w;
            }
        });
        *m = acc / wsum;
    });
}

impl Brackbill1992 {
    /// CSF with sigma\[material\] [N/m] for materials of rest density density\[material\],
    /// for the solver's `kernel`.
    pub fn new(sigma: Vec<f64>, density: Vec<f64>, kernel: &crate::kernel::Kernel) -> Self {
        Self {
            sigma,
            density,
            delta_1: flat_surface_delta(kernel),
            above: Vec::new(),
            kappa: Vec::new(),
            closed: Default::default(),
        }
    }
}

impl Stage for Brackbill1992 {
    fn name(&self) -> &'static str {
        "csf_brackbill1992"
    }

    fn slot(&self) -> Slot {
        Slot::Force
    }

    fn heap_bytes(&self) -> usize {
        crate::buffer::bytes(&self.above)
            + crate::buffer::bytes(&self.kappa)
            + self.closed.heap_bytes()
    }

    fn max_time_step(&self, spacing: f64) -> Option<f64> {
        capillary_time_step(&self.sigma, &self.density, self.delta_1, spacing)
    }

    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError> {
        let p = &*ctx.particles;
        let (d, nb, h) = (ctx.domain, ctx.neighbours, ctx.kernel.support_radius());
        let k = ctx.kernel;
        let mut smoothed = ctx.scratch.take(p.live());
        smoothed_colour_gradient(ctx.particles, nb, d, k, &mut self.above, &mut smoothed);
        let mut normals = ctx.scratch.take(p.live());
        let m = &smoothed;
        // `above` now marks the particles with a unit normal (a surface particle's).
        par::for_each2(&mut normals, &mut self.above, |i, u, has| {
            let n = m[i].norm();
            *has = p.phase[i] == Phase::Fluid && n * h > NORMAL_THRESHOLD;
            *u = if *has { m[i] / n } else { Vec3::zeros() };
        });
        let (units, has) = (&normals, &self.above);
        let unit = |i: usize| -> Option<Vec3> { has[i].then(|| units[i]) };
        let sigma = &self.sigma;
        let delta_1 = self.delta_1;
        crate::buffer::resize_exact(&mut self.kappa, p.live(), f64::NAN);
        par::for_each(&mut self.kappa, |i, kap| {
            *kap = f64::NAN;
            let s = sigma.get(p.material[i] as usize).copied().unwrap_or(0.0);
            let Some(mi) = unit(i) else { return };
            if s == 0.0 {
                return;
            }
            let (js, gs) = nb.fluid.of(i);
            // div: sum (mh_j - mh_i) . V_j grad W_ij; trace and normal: tr M and mh^T M mh.
            let (mut div, mut trace, mut normal) = (0.0, 0.0, 0.0);
            for (&j, &gf) in js.iter().zip(gs) {
                let j = j as usize;
                let Some(mj) = unit(j) else { continue };
                // A neighbour on the film's other face.
                if mj.dot(&mi) <= 0.0 {
                    continue;
                }
                let xij = d.delta(&p.x[i], &p.x[j]);
                let g = xij * (p.rest_volume[j] * gf);
                div += (mj - mi).dot(&g);
                trace -= xij.dot(&g);
                normal -= xij.dot(&mi) * g.dot(&mi);
            }
            // Too few surface neighbours (a third of a full support) give no usable
            // divergence: such particles get no CSF force.
            let tangential = trace - normal;
            if trace < MIN_TRACE || tangential <= 0.0 {
                return;
            }
            // div(mh) of the inward normal; the curvature of the surface is its negative
            // for the outward normal: kappa = div(n_out) = -div(mh). Bounded by the
            // curvature of a sphere of radius h / 4.
            *kap = (-2.0 * div / tangential).clamp(-4.0 / h, 4.0 / h);
        });
        let raw_kappa = &self.kappa;
        let mut own = ctx.scratch.take(p.live());
        par::for_each(&mut own, |i, a| {
            *a = Vec3::zeros();
            let s = sigma.get(p.material[i] as usize).copied().unwrap_or(0.0);
            let Some(mi) = unit(i) else { return };
            if s == 0.0 || raw_kappa[i].is_nan() {
                return;
            }
            // The curvature's Shepard average over i's side of the surface.
            let (kappa, _) = same_side_average(i, raw_kappa, m, &unit, mi, p, nb, d, k);
            *a = m[i] * (s * kappa / (p.density[i] * delta_1));
        });
        self.closed.remove_net_force_and_torque(p, nb, d, &mut own);
        par::for_each(ctx.accel, |i, a| *a += own[i]);
        ctx.scratch.give(own);
        ctx.scratch.give(smoothed);
        ctx.scratch.give(normals);
        Ok(StageReport::default())
    }
}
