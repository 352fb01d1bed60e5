//! Divergence-free SPH (DFSPH).
//!
//! J. Bender and D. Koschier, "Divergence-free smoothed particle hydrodynamics", ACM
//! SIGGRAPH/Eurographics Symposium on Computer Animation (2015) 147-155,
//! doi:10.1145/2786784.2786796; and "Divergence-free SPH for incompressible and viscous
//! fluids", IEEE TVCG 23(3) (2017) 1193-1206, doi:10.1109/TVCG.2016.2578335.
//!
//! Densities are normalised, rho^_i = rho_i / rho0_i = sum_j V_j W_ij + sum_k V_k W_ik
//! (V_j rest volumes, V_k Akinci boundary volumes). The stiffness kappa_i [m^2/s^2] equals
//! rho0 p_i / rho_i^2, so the pressure acceleration is
//! a_i = -sum_j V_j (kappa_i + kappa_j) grad W_ij - sum_k V_k 2 kappa_i grad W_ik: walls (and
//! rigid particles) mirror the pressure of the fluid particle, p_k = p_i (Band et al. 2018,
//! "Pressure boundaries for implicit incompressible SPH", ACM TOG 37(2) 14), so a uniform
//! pressure is balanced exactly at a lattice wall. Akinci 2012's Eq. 10 keeps a single
//! kappa_i and relies on its larger wall volumes instead; with lattice volumes that single
//! term let a viscous column sink into the floor and never settle (0.06 m/s vs 0.015 m/s
//! peak speed in our hydrostatic case). Both solvers are Jacobi iterations with the DFSPH
//! factor alpha_i (Eq. 8 of the 2017 paper) acting on the compressive part of the error only
//! (the free-surface clamp: pressure never pulls), warm started from half of the previous
//! step's stiffness where compressed or nearly at rest density.

use crate::Vec3;
use crate::domain::Domain;
use crate::kernel::Kernel;
use crate::neighbour::Neighbours;
use crate::par;
use crate::state::Phase;

/// Particles with fewer neighbours than this are not corrected by the divergence solver
/// (they sit at a free surface with a deficient kernel support; SPlisHSPlasH uses 20 in 3D).
pub const MIN_DIVERGENCE_NEIGHBOURS: usize = 20;

/// Tolerances and iteration bounds.
#[derive(Clone, Copy, Debug)]
pub struct DfsphParams {
    /// Average relative density error at which the constant-density solve stops [-].
    pub density_tolerance: f64,
    /// Average relative density change per step at which the divergence solve stops [-].
    pub divergence_tolerance: f64,
    /// Iteration cap for each solve.
    pub max_iterations: u32,
    /// Minimum constant-density iterations.
    pub min_density_iterations: u32,
    /// Minimum divergence iterations.
    pub min_divergence_iterations: u32,
}

impl Default for DfsphParams {
    fn default() -> Self {
        Self {
            density_tolerance: 1e-4,
            divergence_tolerance: 1e-3,
            max_iterations: 100,
            min_density_iterations: 2,
            min_divergence_iterations: 1,
        }
    }
}

/// The warm start keeps half of last step's stiffness where the predicted error exceeds
/// -WARM_START_DEFICIT. SPlisHSPlasH keeps it only where compressing (error > 0): then a wall
/// particle that is under-dense by a hair for one step loses its mirrored wall pressure and
/// rattles (hydrostatic column peak speed 0.017 m/s; 0.0087 m/s with this constant).
/// Warm-starting every particle, free-surface ones with deficient support included, makes
/// the dam break blow up once its wave hits the far wall (66,116 steps instead of 529).
pub const WARM_START_DEFICIT: f64 = 0.01;

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveInfo {
    /// Iterations performed.
    pub iterations: u32,
    /// Final average error [-].
    pub avg_error: f64,
    /// Whether the tolerance was met within the cap.
    pub converged: bool,
}

/// Read-only view of what the pressure terms need.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub x: &'a [Vec3],
    pub rest_volume: &'a [f64],
    pub phase: &'a [Phase],
    pub nb: &'a Neighbours,
    pub bx: &'a [Vec3],
    pub bvol: &'a [f64],
    pub domain: &'a Domain,
    pub kernel: &'a Kernel,
}

impl View<'_> {
    /// x_i - x_j, the minimum image where the domain is periodic (`P`, decided once per
    /// pass so that the pair loops carry no test).
    #[inline(always)]
    fn dx<const P: bool>(&self, xi: &Vec3, xj: &Vec3) -> Vec3 {
        if P {
            self.domain.delta(xi, xj)
        } else {
            xi - xj
        }
    }

    /// Predicted relative density change rate sum_j V_j (v_i - v_j) . grad W_ij (+ boundary,
    /// at rest) [1/s], with grad W_ij = x_ij (dW/dr)/r.
    #[inline(always)]
    fn divergence<const P: bool>(&self, i: usize, v: &[Vec3]) -> f64 {
        let (x, vol) = (self.x, self.rest_volume);
        let (xi, vi) = (x[i], v[i]);
        let (js, gs) = self.nb.fluid.of(i);
        let mut d = 0.0;
        for (&j, &gf) in js.iter().zip(gs) {
            let j = j as usize;
            d += (vol[j] * gf) * (vi - v[j]).dot(&self.dx::<P>(&xi, &x[j]));
        }
        let (ks, gs) = self.nb.boundary.of(i);
        let mut g = Vec3::zeros();
        for (&k, &gf) in ks.iter().zip(gs) {
            let k = k as usize;
            g += self.dx::<P>(&xi, &self.bx[k]) * (self.bvol[k] * gf);
        }
        d + vi.dot(&g)
    }

    /// Velocity change -dt [sum_j V_j (dk_i + dk_j) g_ij grad W_ij + sum_k V_k 2 dk_i g_i
    /// grad W_ik], with g_ij = (gamma_i + gamma_j) / 2 and g_i = gamma_i the gradient
    /// renormalisation (1 without it). A rigid neighbour j mirrors the pressure like a wall,
    /// dk_j = dk_i, as the factor alpha_i assumes; `R`: whether any particle is rigid (else
    /// the pair loop reads dk_j without testing phases).
    #[inline(always)]
    fn pressure_kick<const P: bool, const R: bool>(&self, i: usize, dk: &[f64], dt: f64) -> Vec3 {
        let (x, vol) = (self.x, self.rest_volume);
        let xi = x[i];
        let (js, gs) = self.nb.fluid.of(i);
        let ki = dk[i];
        let mut a = Vec3::zeros();
        let gamma = self.nb.gamma();
        let fluid = |j: usize| !R || self.phase[j] == Phase::Fluid;
        match gamma {
            None => {
                for (&j, &gf) in js.iter().zip(gs) {
                    let j = j as usize;
                    let kj = if fluid(j) { dk[j] } else { ki };
                    a += self.dx::<P>(&xi, &x[j]) * (gf * vol[j] * (ki + kj));
                }
            }
            Some(g) => {
                let gi = g[i];
                for (&j, &gf) in js.iter().zip(gs) {
                    let j = j as usize;
                    let (kj, gij) = if fluid(j) {
                        (dk[j], 0.5 * (gi + g[j]))
                    } else {
                        (ki, gi)
                    };
                    a += self.dx::<P>(&xi, &x[j]) * (gf * vol[j] * (ki + kj) * gij);
                }
            }
        }
        if ki != 0.0 {
            let gi = gamma.map_or(1.0, |g| g[i]);
            let (ks, gs) = self.nb.boundary.of(i);
            let mut b = Vec3::zeros();
            for (&k, &gf) in ks.iter().zip(gs) {
                let k = k as usize;
                b += self.dx::<P>(&xi, &self.bx[k]) * (gf * self.bvol[k]);
            }
            a += b * (2.0 * ki * gi);
        }
        -dt * a
    }
}

/// Density rho_i [kg/m^3] of every particle, rho0_i (V_i W(0) + sum_j V_j W_ij +
/// sum_k V_k W_ik), from the kernel sums of the neighbour search; escaped particles keep
/// the density they left with (the search skips them).
pub fn compute_density(view: &View, rest_density: &[f64], density: &mut [f64]) {
    let w0 = view.kernel.w_zero();
    let sums = &view.nb.kernel_sum;
    par::for_each(density, |i, d| {
        if view.phase[i] != Phase::Escaped {
            *d = rest_density[i] * (view.rest_volume[i] * w0 + sums[i])
        }
    });
}

/// DFSPH factor alpha_i [m^2]: the inverse of the diagonal of the pressure system,
/// 1 / ((G_f + 2 G_b) . (G_f + G_b) + sum_j |V_j grad W_ij|^2) with G_f = sum_j V_j grad W_ij
/// over moving neighbours and G_b over walls and rigid neighbours (Eq. 8 of Bender & Koschier
/// 2017 in volume form, with the mirrored wall pressure). Zero for isolated particles. Also
/// writes G_f + G_b, the volume gradient, to `gradient` (zero for particles not fluid).
pub fn compute_factor(view: &View, alpha: &mut [f64], gradient: &mut [Vec3]) {
    if view.domain.any_periodic() {
        factor::<true>(view, alpha, gradient)
    } else {
        factor::<false>(view, alpha, gradient)
    }
}

fn factor<const P: bool>(view: &View, alpha: &mut [f64], gradient: &mut [Vec3]) {
    let h = view.kernel.support_radius();
    let eps = 1e-9 / (h * h);
    par::for_each2(alpha, gradient, |i, a, g| {
        *a = 0.0;
        *g = Vec3::zeros();
        if view.phase[i] != Phase::Fluid {
            return;
        }
        let mut g_f = Vec3::zeros();
        let mut g_b = Vec3::zeros();
        let mut s = 0.0;
        let xi = view.x[i];
        let (js, gs) = view.nb.fluid.of(i);
        for (&j, &gf) in js.iter().zip(gs) {
            let j = j as usize;
            let gj = view.dx::<P>(&xi, &view.x[j]) * (gf * view.rest_volume[j]);
            if view.phase[j] == Phase::Fluid {
                g_f += gj;
                s += gj.norm_squared();
            } else {
                g_b += gj;
            }
        }
        let (ks, gs) = view.nb.boundary.of(i);
        for (&k, &gf) in ks.iter().zip(gs) {
            let k = k as usize;
            g_b += view.dx::<P>(&xi, &view.bx[k]) * (gf * view.bvol[k]);
        }
        *g = g_f + g_b;
        let denom = (g_f + 2.0 * g_b).dot(&(g_f + g_b)) + s;
        if denom > eps {
            *a = 1.0 / denom;
        }
    });
}

/// Per-particle buffers reused between steps.
#[derive(Default, Debug)]
pub struct Scratch {
    /// DFSPH factor [m^2].
    pub alpha: Vec<f64>,
    /// Stiffness increment not yet applied [m^2/s^2].
    dk: Vec<f64>,
}

impl Scratch {
    /// Sizes the buffers for n particles.
    pub fn resize(&mut self, n: usize) {
        crate::buffer::resize_exact(&mut self.alpha, n, 0.0);
        crate::buffer::resize_exact(&mut self.dk, n, 0.0);
    }
}

/// Which of the two DFSPH solves.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Algorithm 2 (2017): make the velocity field divergence-free; source dt * div.
    Divergence,
    /// Algorithm 3 (2017): predicted density rho^ + dt * div equals 1.
    Density,
}

/// The warm start's scale for a step of `dt` after one of `prev_dt` \[s\]: 1, or
/// (prev_dt / dt)^2 when the step grows. A stiffness is an error removed within its own step
/// (kappa = alpha e / dt^2), so reusing it unscaled in a longer step kicks (prev_dt / dt)^2
/// times too hard: after a 4e-12 s sliver of a step, the next 2.6e-9 s step reused it
/// 400,000 times over and shot particles out at 1e8 m/s (preheated_900K, paper level).
pub fn warm_scale(prev_dt: Option<f64>, dt: f64) -> f64 {
    prev_dt.map_or(1.0, |p| (p / dt).powi(2).min(1.0))
}

/// Divergence-free solve (Alg. 2 of Bender & Koschier 2017), after the neighbour search.
/// `kappa_v` carries the warm start (half of last step's value, times `warm` from
/// [`warm_scale`], is reused where compressing).
#[allow(clippy::too_many_arguments)]
pub fn divergence_solve(
    view: &View,
    params: &DfsphParams,
    dt: f64,
    warm: f64,
    density: &[f64],
    rest_density: &[f64],
    v: &mut [Vec3],
    kappa_v: &mut [f64],
    scratch: &mut Scratch,
) -> SolveInfo {
    // Monomorphised over periodicity, so that the pair loops carry no test.
    let solve = if view.domain.any_periodic() {
        solve::<true>
    } else {
        solve::<false>
    };
    solve(
        view,
        Kind::Divergence,
        params.divergence_tolerance,
        params.min_divergence_iterations,
        params.max_iterations,
        dt,
        warm,
        density,
        rest_density,
        v,
        kappa_v,
        scratch,
    )
}

/// Constant-density solve (Alg. 3 of Bender & Koschier 2017), after the velocity prediction.
/// `kappa` carries the warm start (scaled by `warm`, see [`warm_scale`]) and, on return, the
/// stiffness of this step.
#[allow(clippy::too_many_arguments)]
pub fn density_solve(
    view: &View,
    params: &DfsphParams,
    dt: f64,
    warm: f64,
    density: &[f64],
    rest_density: &[f64],
    v: &mut [Vec3],
    kappa: &mut [f64],
    scratch: &mut Scratch,
) -> SolveInfo {
    // Monomorphised over periodicity, so that the pair loops carry no test.
    let solve = if view.domain.any_periodic() {
        solve::<true>
    } else {
        solve::<false>
    };
    solve(
        view,
        Kind::Density,
        params.density_tolerance,
        params.min_density_iterations,
        params.max_iterations,
        dt,
        warm,
        density,
        rest_density,
        v,
        kappa,
        scratch,
    )
}

#[allow(clippy::too_many_arguments)]
fn solve<const P: bool>(
    view: &View,
    kind: Kind,
    tol: f64,
    min_iter: u32,
    max_iter: u32,
    dt: f64,
    warm: f64,
    density: &[f64],
    rest_density: &[f64],
    v: &mut [Vec3],
    kappa: &mut [f64],
    scratch: &mut Scratch,
) -> SolveInfo {
    let nfluid = view.phase.iter().filter(|&&p| p == Phase::Fluid).count();
    if nfluid == 0 {
        return SolveInfo {
            iterations: 0,
            avg_error: 0.0,
            converged: true,
        };
    }
    let alpha = &scratch.alpha;
    let dk = &mut scratch.dk;
    // Predicted error of particle i with the current velocities: rho^* - 1 for the density
    // solve, dt * (D rho^/Dt) for the divergence solve; None where the particle is skipped.
    let error = |i: usize, v: &[Vec3]| -> Option<f64> {
        if view.phase[i] != Phase::Fluid {
            return None;
        }
        match kind {
            Kind::Density => {
                Some(density[i] / rest_density[i] + dt * view.divergence::<P>(i, v) - 1.0)
            }
            Kind::Divergence => {
                if view.nb.fluid.count(i) + view.nb.boundary.count(i) < MIN_DIVERGENCE_NEIGHBOURS {
                    None
                } else {
                    Some(dt * view.divergence::<P>(i, v))
                }
            }
        }
    };
    let inv_dt2 = 1.0 / (dt * dt);
    // Warm start (Sect. 4.3 of the 2017 paper): half of last step's stiffness where the
    // particle is compressed or within WARM_START_DEFICIT of rest (see the constant). The
    // error decides only where there is a positive stiffness to keep.
    {
        let vv = &*v;
        par::for_each(dk, |i, d| {
            let keep = 0.5 * warm * kappa[i].max(0.0);
            *d = if keep == 0.0 {
                0.0
            } else {
                match error(i, vv) {
                    Some(e) if e > -WARM_START_DEFICIT => keep,
                    _ => 0.0,
                }
            };
        });
    }
    kappa.iter_mut().for_each(|k| *k = 0.0);
    let rigid = view.phase.contains(&Phase::Rigid);
    let apply = |v: &mut [Vec3], kappa: &mut [f64], dk: &[f64]| {
        par::for_each(v, |i, vi| {
            if view.phase[i] == Phase::Fluid {
                *vi += if rigid {
                    view.pressure_kick::<P, true>(i, dk, dt)
                } else {
                    view.pressure_kick::<P, false>(i, dk, dt)
                };
            }
        });
        for i in 0..kappa.len() {
            kappa[i] += dk[i];
        }
    };
    // Jacobi step on the compressive part of the error only (pressure never pulls): the
    // increment alpha_i e_i / dt^2 (Eqs. 9 and 12 of the 2017 paper); returns max(e_i, 0).
    let update = |i: usize, v: &[Vec3], dki: &mut f64| -> f64 {
        let e = error(i, v).unwrap_or(0.0).max(0.0);
        *dki = e * alpha[i] * inv_dt2;
        e
    };
    if dk.iter().any(|&k| k != 0.0) {
        apply(v, kappa, dk);
    }
    let mut err = {
        let vv = &*v;
        par::for_each_sum(dk, |i, d| update(i, vv, d)) / nfluid as f64
    };
    let mut iterations = 0;
    while (iterations < min_iter || err > tol) && iterations < max_iter {
        apply(v, kappa, dk);
        let vv = &*v;
        err = par::for_each_sum(dk, |i, d| update(i, vv, d)) / nfluid as f64;
        iterations += 1;
    }
    SolveInfo {
        iterations,
        avg_error: err,
        converged: err <= tol,
    }
}
