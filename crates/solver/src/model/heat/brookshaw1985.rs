//! Heat conduction on enthalpy.
//!
//! L. Brookshaw, "A method of calculating radiative heat diffusion in particle simulations",
//! Proceedings of the Astronomical Society of Australia 6(2) (1985) 207-210,
//! doi:10.1017/S1323358000018117; with the harmonic-mean conductivity of Cleary & Monaghan
//! 1999 (J. Comput. Phys. 148, 227), as in the seed's Eq. 7:
//!
//!   rho_i dh_i/dt = sum_j V_j 4 lambda_i lambda_j / (lambda_i + lambda_j) (T_i - T_j)
//!                   (grad_i W_ij . x_ij) / |x_ij|^2,
//!
//! with V_j = m_j / rho_j. Since grad_i W_ij = x_ij gf_ij, the last factor is gf_ij (< 0), so
//! heat flows from hot to cold. Each pair's heat m_i dh_i = V_i V_j K_ij (T_i - T_j) gf_ij dt
//! is antisymmetric in i and j, so the total enthalpy of an isolated set is conserved to
//! rounding. Wall particles of a wall held at T_w (Dirichlet) enter with the fluid's own
//! conductivity (K = 2 lambda_i) at the temperature extrapolated linearly through the wall
//! surface, T_k = T_w - (T_i - T_w) d_k / d_i (d_k the wall particle's depth behind the
//! surface, d_i the fluid particle's height above it, at least half a spacing): the mirror
//! of Morris, Fox & Zhu 1997 (J. Comput. Phys. 136, 214, Eq. 30) without its cap, so that a
//! linear profile through T_w is exact and the wall condition is second-order. Without wall
//! geometry the wall particles sit at T_w (first order: the profile kinks at the surface).
//! Other walls and free surfaces are adiabatic. Temperatures follow from enthalpy through
//! each material's exact inverse table after every substep.
//!
//! The pair conductance carries the moment normalisation (gamma_i + gamma_j) / 2 with
//! gamma_i = min(1, -3 / sum_j V_j |x_ij|^2 gf_ij) (the trace form of Bonet & Lok 1999, as
//! the pressure gradient's), from the trace the neighbour search sums anyway (rest volumes,
//! all listed partners; the pressure renormalisation's gamma where it ran): on the
//! cubic-spline lattice the trace is 2 % too large, which made every long-wave decay rate
//! 1.5 to 2 % too fast (measured: 1.013 of alpha k^2 at 40 spacings per wavelength without
//! it). The clamp at 1 leaves free surfaces, where the support is deficient, as they are;
//! the pair mean keeps the pair heat antisymmetric. Computing it here over the conducting
//! partners cost a third of the stage (64 -> 29 ms per step for the 91k block, together
//! with merging the stability and heat passes).
//!
//! Explicit (forward Euler) in substeps: the substep is at most half of 1 / max_i D_i with
//! D_i = sum_j V_j K_ij |gf_ij| / (rho_i c_i), c_i = dh/dT at T_i. 1 / D_i is the bound under
//! which the update is monotone (and, by Gershgorin, stable); the half covers the change of
//! c and lambda with temperature within a step.

use crate::model::solidification::contact_freezing::{ContactFreezing, Solids};
use crate::model::solidification::rigidification_bobzin2023::RigidContacts;
use crate::neighbour::Neighbours;
use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport, StageState, StateValue};
use crate::state::{ParticleSet, Phase};
use crate::substrate::{PAIR_CHUNK, SubstrateHeat};
use crate::table::Table;
use rayon::prelude::*;

/// Fraction of the monotonicity bound 1 / max D_i used as the substep.
pub const SUBSTEP_SAFETY: f64 = 0.5;

/// Upper bound on substeps per flow step: more means the heat step is far tighter than the
/// flow step, which the run reports as an error instead of grinding on.
pub const MAX_SUBSTEPS: u32 = 100_000;

/// Calls `f` for the boundary partners of dynamic particle i (its searched list, or a rigid
/// particle's static one), in the rate pass's order: (boundary index, gradient factor).
#[inline(always)]
fn visit_boundary(
    i: usize,
    nb: &Neighbours,
    p: &ParticleSet,
    contacts: &RigidContacts,
    mut f: impl FnMut(usize, f64),
) {
    if p.phase[i] == Phase::Fluid {
        let (ks, gs) = nb.boundary.of(i);
        for (&k, &gf) in ks.iter().zip(gs) {
            f(k as usize, gf);
        }
    } else {
        for c in contacts.boundary_of(p.id[i] as usize) {
            f(c.j as usize, c.gf as f64);
        }
    }
}

pub use crate::boundary::WallPoint;

/// Thermal properties of one material.
#[derive(Clone, Debug)]
pub struct HeatMaterial {
    /// Specific enthalpy h(T) [J/kg], strictly increasing.
    pub enthalpy: Table,
    /// Its inverse T(h) \[K\].
    pub temperature: Table,
    /// Thermal conductivity lambda(T) [W/(m K)].
    pub conductivity: Table,
}

impl HeatMaterial {
    /// From h(T) (strictly increasing) and lambda(T).
    pub fn new(enthalpy: Table, conductivity: Table) -> Self {
        let temperature = enthalpy.inverse();
        Self {
            enthalpy,
            temperature,
            conductivity,
        }
    }
}

/// The conduction stage.
#[derive(Debug)]
pub struct Brookshaw1985 {
    /// Per material index.
    pub materials: Vec<HeatMaterial>,
    /// Per wall index: the temperature it is held at \[K\], or None (adiabatic).
    pub wall_temperature: Vec<Option<f64>>,
    /// Per boundary particle, its place behind its wall's surface (empty: wall particles
    /// sit at the wall temperature, first order).
    pub wall_geometry: Vec<WallPoint>,
    /// Heat that has flowed from the particles into the held walls since the start \[J\].
    pub wall_heat: f64,
    /// Substeps of the last step.
    pub substeps: u32,
    rate: Vec<[f64; 3]>,
    volume: Vec<f64>,
    lambda: Vec<f64>,
    gamma: Vec<f64>,
    q_sub: Vec<f64>,
    lambda_sub: Vec<f64>,
    /// Per material: the solidus below which a particle rigidifies (None: never); None
    /// altogether: no rigidification.
    pub solidus: Option<Vec<Option<f64>>>,
    /// Static partners of the rigid particles.
    pub contacts: RigidContacts,
    /// Particles that froze in the last step.
    pub frozen: usize,
    /// Contact freezing: the crust under a melt that touches a colder solid (None: off;
    /// rigidification follows the temperature alone).
    pub freezing: Option<ContactFreezing>,
    pinned: Vec<bool>,
    index_of: Vec<u32>,
}

impl Brookshaw1985 {
    /// A stage for these materials and wall temperatures.
    pub fn new(materials: Vec<HeatMaterial>, wall_temperature: Vec<Option<f64>>) -> Self {
        Self {
            materials,
            wall_temperature,
            wall_geometry: Vec::new(),
            wall_heat: 0.0,
            substeps: 0,
            rate: Vec::new(),
            volume: Vec::new(),
            lambda: Vec::new(),
            gamma: Vec::new(),
            q_sub: Vec::new(),
            lambda_sub: Vec::new(),
            solidus: None,
            contacts: RigidContacts::default(),
            frozen: 0,
            freezing: None,
            pinned: Vec::new(),
            index_of: Vec::new(),
        }
    }

    /// Sets every particle's enthalpy from its temperature (call once before the first step).
    pub fn init_enthalpy(&self, p: &mut crate::state::ParticleSet) {
        for i in 0..p.len() {
            p.enthalpy[i] = self.materials[p.material[i] as usize]
                .enthalpy
                .eval(p.temperature[i]);
        }
    }

    /// Sets every substrate particle's enthalpy from its temperature.
    pub fn init_substrate_enthalpy(&self, s: &mut SubstrateHeat) {
        for k in 0..s.substrate.len() {
            if s.conducts(k) {
                s.enthalpy[k] = self.materials[s.material[k] as usize]
                    .enthalpy
                    .eval(s.temperature[k]);
            }
        }
    }
}

impl Stage for Brookshaw1985 {
    fn name(&self) -> &'static str {
        "brookshaw1985"
    }

    fn visit_state(&self, visit: &mut dyn FnMut(StateValue)) {
        visit(StateValue::Real(self.wall_heat));
        self.contacts.visit(visit);
        if let Some(f) = &self.freezing {
            f.visit(visit);
        }
    }

    fn restore_state(&mut self, state: StageState) -> Result<(), crate::SolverError> {
        let bad = |message: String| crate::SolverError::Model {
            model: "brookshaw1985",
            message,
        };
        let (mut ku, mut kf) = (0, 1);
        self.wall_heat = *state.f.first().ok_or_else(|| bad("empty state".into()))?;
        self.contacts = RigidContacts::load(&state.u, &state.f, &mut ku, &mut kf).map_err(bad)?;
        if let Some(f) = &mut self.freezing {
            f.load(&state.u, &state.f, &mut ku, &mut kf).map_err(bad)?;
        }
        if ku != state.u.len() || kf != state.f.len() {
            return Err(bad("state longer than its contents".into()));
        }
        Ok(())
    }

    fn slot(&self) -> Slot {
        Slot::PostStep
    }

    fn heap_bytes(&self) -> usize {
        use crate::buffer::bytes;
        bytes(&self.rate)
            + bytes(&self.volume)
            + bytes(&self.lambda)
            + bytes(&self.gamma)
            + bytes(&self.q_sub)
            + bytes(&self.lambda_sub)
            + bytes(&self.index_of)
            + bytes(&self.pinned)
            + self.contacts.heap_bytes()
            + self.freezing.as_ref().map_or(0, |f| f.heap_bytes())
    }

    fn apply(&mut self, ctx: &mut StageContext) -> Result<StageReport, crate::SolverError> {
        let p = &mut *ctx.particles;
        let mut sub = ctx.substrate.as_deref_mut();
        let nb = ctx.neighbours;
        let (bvol, bwall) = (&ctx.boundary.volume, &ctx.boundary.wall);
        let mats = &self.materials;
        let walls = &self.wall_temperature;
        let geometry = &self.wall_geometry;
        let (bx, domain) = (ctx.boundary.x(), ctx.domain);
        let half_spacing = 0.25 * ctx.kernel.support_radius();
        // (T_i - T_k) / (T_i - T_w) for fluid particle at x and wall particle k.
        let mirror = |x: &crate::Vec3, k: usize| -> f64 {
            geometry.get(k).map_or(1.0, |g| {
                g.mirror_factor(&domain.delta(x, &bx[k]), half_spacing)
            })
        };
        // The live particles (escaped ones past them take no part).
        let n = p.live();
        let nbnd = ctx.boundary.len();
        crate::buffer::resize_exact(&mut self.rate, n, [0.0; 3]);
        crate::buffer::resize_exact(&mut self.lambda, n, 0.0);
        crate::buffer::resize_exact(&mut self.gamma, n, 1.0);
        let ids = p.id.iter().copied().max().map_or(0, |m| m as usize + 1);
        crate::buffer::resize_exact(&mut self.index_of, ids, u32::MAX);
        for i in 0..n {
            self.index_of[p.id[i] as usize] = i as u32;
        }
        if sub.is_some() {
            self.q_sub.resize(nbnd, 0.0);
            self.lambda_sub.resize(nbnd, 0.0);
        }
        // gamma_i from the search's trace sum_j w_j |x_ij|^2 gf_ij (rest volumes, all
        // listed partners), or the pressure renormalisation's gamma where it ran: the same
        // lattice moment, computed once per step for free.
        {
            let trace = &nb.gradient_trace;
            let ready = nb.gamma_ready;
            par::for_each(&mut self.gamma, |i, g| {
                *g = if ready {
                    trace[i]
                } else if trace[i] < 0.0 {
                    (-3.0 / trace[i]).min(1.0)
                } else {
                    1.0
                };
            });
        }
        // Volumes, once per step: m / rho, and the rest volume for rigid particles (their
        // SPH density misses the wall's share: they are not searched against the walls).
        crate::buffer::resize_exact(&mut self.volume, n, 0.0);
        {
            let pr = &*p;
            par::for_each(&mut self.volume, |i, v| {
                *v = if pr.phase[i] == Phase::Fluid {
                    pr.mass[i] / pr.density[i]
                } else {
                    pr.rest_volume[i]
                };
            });
        }
        // Contact freezing reads the solids as they were when this step's contact began,
        // before its conduction warms them (a half-space at its undisturbed temperature).
        self.pinned.clear();
        if let Some(f) = &mut self.freezing {
            let solids = Solids {
                wall_temperature: walls,
                wall: bwall,
                volume: bvol,
                x: bx,
                substrate: sub.as_deref(),
            };
            let spacing = 0.5 * ctx.kernel.support_radius();
            let now = ctx.time + ctx.dt;
            f.advance(p, nb, mats, &solids, domain, spacing, now, &mut self.pinned);
        }
        let mut remaining = ctx.dt;
        let mut substeps = 0u32;
        let mut step_wall_heat = 0.0;
        while remaining > 0.0 {
            {
                let (t, mat) = (&p.temperature, &p.material);
                par::for_each(&mut self.lambda, |i, l| {
                    *l = mats[mat[i] as usize].conductivity.eval(t[i]);
                });
                if let Some(s) = sub.as_deref() {
                    par::for_each(&mut self.lambda_sub, |k, l| {
                        *l = if s.conducts(k) {
                            mats[s.material[k] as usize]
                                .conductivity
                                .eval(s.temperature[k])
                        } else {
                            0.0
                        };
                    });
                }
            }
            let (lambda, lambda_sub, gamma) = (&self.lambda, &self.lambda_sub, &self.gamma);
            let sref = sub.as_deref();
            let (t, mass, x) = (&p.temperature, &p.mass, &p.x);
            let pr = &*p;
            let (contacts, index_of) = (&self.contacts, &self.index_of);
            let volume = &self.volume;
            let vol = |i: usize| volume[i];
            // The harmonic mean 4 a b / (a + b); 2 a without a division for equal partners
            // (one material at one conductivity: the common case).
            let harmonic = |a: f64, b: f64| {
                if a == b {
                    2.0 * a
                } else {
                    4.0 * a * b / (a + b)
                }
            };
            // Harmonic-mean conductance of a fluid pair, with the moment normalisation.
            let conductance =
                |i: usize, j: usize| 0.5 * (gamma[i] + gamma[j]) * harmonic(lambda[i], lambda[j]);
            // Fluid i with substrate particle k: (conductance [W/(m K)], partner T [K]),
            // the contact conductance in series as h_c |x_ik| / S per pair (see
            // `substrate::contact_lattice_sum`).
            let with_substrate = |s: &SubstrateHeat, i: usize, k: usize| -> (f64, f64) {
                let mut kk = 0.5 * (gamma[i] + s.gamma[k]) * harmonic(lambda[i], lambda_sub[k]);
                if let Some(hc) = s.contact[s.substrate[k] as usize] {
                    let r = domain.delta(&x[i], &bx[k]).norm();
                    kk /= 1.0 + kk * s.contact_sum / (hc * r);
                }
                (kk, s.temperature[k])
            };
            // One pass: each particle's heat rate [W] (all partners, the held-wall part
            // and the substrate part apart) and D_i [1/s] of the monotonicity bound.
            let d_fluid = par::for_each_max(&mut self.rate, |i, r| {
                let vi = vol(i);
                let (mut dyn_rate, mut wall_rate, mut sub_rate, mut d) = (0.0, 0.0, 0.0, 0.0);
                // Every conduction partner: the searched lists, and a rigid particle's
                // static ones. Plain loops: through a visiting closure (not inlined) every
                // partner paid a call and four stores.
                macro_rules! dynamic {
                    ($j:expr, $gf:expr) => {{
                        let j = $j;
                        let kv = vol(j) * conductance(i, j) * $gf;
                        dyn_rate += kv * (t[i] - t[j]);
                        d -= kv;
                    }};
                }
                macro_rules! boundary {
                    ($k:expr, $gf:expr) => {{
                        let (k, gf) = ($k, $gf);
                        if let Some(tw) = walls[bwall[k] as usize] {
                            let kv = bvol[k] * (2.0 * gamma[i] * lambda[i]) * mirror(&x[i], k) * gf;
                            wall_rate += kv * (t[i] - tw);
                            d -= kv;
                        } else if let Some(sb) = sref.filter(|sb| sb.conducts(k)) {
                            let (kk, tk) = with_substrate(sb, i, k);
                            sub_rate += bvol[k] * kk * gf * (t[i] - tk);
                            d -= bvol[k] * kk * gf;
                        }
                    }};
                }
                let (js, gs) = nb.fluid.of(i);
                for (&j, &gf) in js.iter().zip(gs) {
                    dynamic!(j as usize, gf);
                }
                if pr.phase[i] == Phase::Fluid {
                    let (ks, gs) = nb.boundary.of(i);
                    for (&k, &gf) in ks.iter().zip(gs) {
                        boundary!(k as usize, gf);
                    }
                } else {
                    let id = pr.id[i] as usize;
                    for c in contacts.rigid_of(id) {
                        dynamic!(index_of[c.j as usize] as usize, c.gf as f64);
                    }
                    for c in contacts.boundary_of(id) {
                        boundary!(c.j as usize, c.gf as f64);
                    }
                }
                *r = [vi * (dyn_rate + wall_rate), vi * wall_rate, vi * sub_rate];
                let c = mats[pr.material[i] as usize].enthalpy.slope(t[i]);
                d * vi / (mass[i] * c)
            });
            let d_sub = sref.map_or(0.0, |s| {
                par::max(nbnd, |k| {
                    if !s.conducts(k) || s.held[k] {
                        return 0.0;
                    }
                    let m = &mats[s.material[k] as usize];
                    let rho_c = s.mass[k] / bvol[k] * m.enthalpy.slope(s.temperature[k]);
                    s.full_support_sum * 2.0 * lambda_sub[k] / rho_c
                })
            });
            let d_max = d_fluid.max(d_sub);
            let h = if d_max > 0.0 {
                remaining.min(SUBSTEP_SAFETY / d_max)
            } else {
                remaining
            };
            // Heat into fluid particle i from substrate particle k this substep [J] (the
            // substrate's side, pair by pair).
            let fs_heat = |s: &SubstrateHeat, i: usize, k: usize, gf: f64| -> f64 {
                let (kk, tk) = with_substrate(s, i, k);
                vol(i) * (bvol[k] * kk * gf * (t[i] - tk)) * h
            };
            let rate = &self.rate;
            let wall_q = -par::sum(n, |i| rate[i][1]) * h;
            let mut held_q = 0.0;
            if let Some(s) = sref {
                // Substrate pairs (half lists), scattered to both partners, in chunks of
                // PAIR_CHUNK particles and two colours: the windows of a chunk and the
                // next one write disjoint parts of q and run in parallel; the few pairs
                // that reach further (`far_pairs`) follow serially. Each q[k] takes its
                // additions in an order fixed by the chunks, whatever the threads.
                let q = &mut self.q_sub;
                q.iter_mut().for_each(|v| *v = 0.0);
                let c = PAIR_CHUNK;
                let heat = |k: usize, l: usize, coef: f32| {
                    let kk = harmonic(lambda_sub[k], lambda_sub[l]);
                    coef as f64 * kk * (s.temperature[k] - s.temperature[l]) * h
                };
                let pass = |window: &mut [f64], base: usize| {
                    for k in base..(base + c).min(nbnd) {
                        if !s.conducts(k) {
                            continue;
                        }
                        let range = s.offsets[k] as usize..s.offsets[k + 1] as usize;
                        for &(l, coef) in &s.pairs[range] {
                            let l = l as usize;
                            if l - base < window.len() {
                                let q = heat(k, l, coef);
                                window[k - base] += q;
                                window[l - base] -= q;
                            }
                        }
                    }
                };
                q.par_chunks_mut(2 * c)
                    .enumerate()
                    .for_each(|(m, w)| pass(w, 2 * m * c));
                if nbnd > c {
                    q[c..]
                        .par_chunks_mut(2 * c)
                        .enumerate()
                        .for_each(|(m, w)| pass(w, c + 2 * m * c));
                }
                for &(k, r) in &s.far_pairs {
                    let (k, (l, coef)) = (k as usize, s.pairs[r as usize]);
                    let q_kl = heat(k, l as usize, coef);
                    q[k] += q_kl;
                    q[l as usize] -= q_kl;
                }
                // The fluid's heat, scattered in particle order (serial: deterministic;
                // over the boundary partners alone).
                for i in 0..n {
                    visit_boundary(i, nb, pr, contacts, |k, gf| {
                        if walls[bwall[k] as usize].is_none() && s.conducts(k) {
                            q[k] -= fs_heat(s, i, k, gf);
                        }
                    });
                }
                held_q = (0..nbnd).filter(|&k| s.held[k]).map(|k| q[k]).sum();
            }
            self.wall_heat += wall_q + held_q;
            step_wall_heat += wall_q + held_q;
            {
                let rate = &self.rate;
                let (mass, mat) = (&p.mass, &p.material);
                par::for_each(&mut p.enthalpy[..n], |i, e| {
                    *e += (rate[i][0] * h + rate[i][2] * h) / mass[i];
                });
                let e = &p.enthalpy;
                par::for_each(&mut p.temperature[..n], |i, t| {
                    *t = mats[mat[i] as usize].temperature.eval(e[i]);
                });
            }
            if let Some(s) = sub.as_deref_mut() {
                let q = &self.q_sub;
                let (substrate, held, mass, material) =
                    (&s.substrate, &s.held, &s.mass, &s.material);
                let free = |k: usize| substrate[k] != crate::substrate::NONE && !held[k];
                par::for_each(&mut s.enthalpy, |k, e| {
                    if free(k) {
                        *e += q[k] / mass[k];
                    }
                });
                let e = &s.enthalpy;
                par::for_each(&mut s.temperature, |k, t| {
                    if free(k) {
                        *t = mats[material[k] as usize].temperature.eval(e[k]);
                    }
                });
            }
            remaining -= h;
            substeps += 1;
            if substeps > MAX_SUBSTEPS {
                return Err(crate::SolverError::Model {
                    model: "brookshaw1985",
                    message: format!(
                        "more than {MAX_SUBSTEPS} heat substeps in one step of {:.3e} s \
                         (substep {h:.3e} s): lower solver.dt_max",
                        ctx.dt
                    ),
                });
            }
        }
        self.substeps = substeps;
        self.frozen = match &self.solidus {
            Some(solidus) => self.contacts.rigidify(p, nb, solidus, &self.pinned),
            None => 0,
        };
        Ok(StageReport {
            iterations: substeps,
            residual: 0.0,
            wall_heat: step_wall_heat,
            unconverged: false,
        })
    }
}
