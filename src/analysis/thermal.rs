//! Analyses of the thermal verification cases: slab conduction (Fourier series), the
//! one-phase Stefan problem (Neumann) and the contact temperature of two half-spaces.

use crate::case::{Analysis, Case};
use splat_solver::pipeline::Solver;
use splat_solver::state::Phase;

/// A slab between two walls held at T1 (z = z1) and T2 (z = z2), initially at T0, with
/// constant diffusivity alpha = lambda / (rho c): the Fourier-series solution
/// T = T1 + (T2 - T1) xi + sum_n B_n sin(n pi xi) exp(-(n pi)^2 alpha t / L^2), xi = (z - z1)/L,
/// B_n = 2 / (n pi) ((T0 - T1)(1 - (-1)^n) + (T2 - T1)(-1)^n).
#[derive(Clone, Debug)]
pub struct Conduction1d {
    /// Wall surfaces \[m\].
    pub z: [f64; 2],
    /// Wall temperatures \[K\].
    pub t_wall: [f64; 2],
    /// Initial temperature \[K\].
    pub t0: f64,
    /// Thermal diffusivity [m^2/s].
    pub alpha: f64,
}

impl Conduction1d {
    /// The set-up of a `conduction_1d` case (None for other analyses).
    pub fn of(case: &Case) -> Option<Self> {
        let Some(Analysis::Conduction1d { channel }) = case.analysis else {
            return None;
        };
        let m = &case.materials[0];
        Some(Self {
            z: channel,
            t_wall: [case.walls[0].temperature()?, case.walls[1].temperature()?],
            t0: case.fluid[0].temperature(),
            alpha: m.conductivity? / (m.density * m.specific_heat?),
        })
    }

    /// The exact temperature at height z and time t \[K\].
    pub fn exact(&self, z: f64, t: f64) -> f64 {
        let l = self.z[1] - self.z[0];
        let xi = (z - self.z[0]) / l;
        let [t1, t2] = self.t_wall;
        let mut temp = t1 + (t2 - t1) * xi;
        let pi = std::f64::consts::PI;
        for n in 1..=10_000u32 {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            let nf = n as f64;
            let b = 2.0 / (nf * pi) * ((self.t0 - t1) * (1.0 - sign) + (t2 - t1) * sign);
            let decay = (-(nf * pi).powi(2) * self.alpha * t / (l * l)).exp();
            temp += b * (nf * pi * xi).sin() * decay;
            if decay < 1e-17 {
                break;
            }
        }
        temp
    }

    /// Relative L2 error of the particle temperatures against [`Conduction1d::exact`] at the
    /// solver's time, relative to the change from the initial temperature:
    /// sqrt(sum (T_i - T_exact)^2 / sum (T_exact - T0)^2).
    pub fn error(&self, solver: &Solver) -> f64 {
        let p = &solver.particles;
        let t = solver.time();
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..p.len() {
            let e = self.exact(p.x[i].z, t);
            num += (p.temperature[i] - e).powi(2);
            den += (e - self.t0).powi(2);
        }
        (num / den).sqrt()
    }
}

/// Mean temperature per layer of lattice spacing `s` upwards from `z0`: (centre z, mean T)
/// of every non-empty layer, in order.
fn layers(solver: &Solver, z0: f64, s: f64) -> Vec<(f64, f64)> {
    let p = &solver.particles;
    let mut bins: Vec<(f64, usize)> = Vec::new();
    for i in 0..p.len() {
        let k = ((p.x[i].z - z0) / s).floor();
        if k < 0.0 {
            continue;
        }
        let k = k as usize;
        if bins.len() <= k {
            bins.resize(k + 1, (0.0, 0));
        }
        bins[k].0 += p.temperature[i];
        bins[k].1 += 1;
    }
    bins.iter()
        .enumerate()
        .filter(|(_, b)| b.1 > 0)
        .map(|(k, b)| (z0 + (k as f64 + 0.5) * s, b.0 / b.1 as f64))
        .collect()
}

/// One-phase Stefan problem: melt at the melting temperature T_m frozen from a wall held at
/// T_w < T_m (surface at z = `surface`, solid growing upwards). Neumann's solution: the
/// front is at s(t) = 2 lambda sqrt(alpha_s t), where lambda e^(lambda^2) erf(lambda) =
/// St / sqrt(pi), St = c_s (T_m - T_w) / L. T_m is the middle of the mushy range, where
/// the front is read off the layer-averaged temperature profile.
///
/// Without a wall the melt lies on a half-space of its own frozen material at T_s (a
/// droplet on an earlier splat): the crust and the old solid are one medium, T = T_s +
/// (T_m - T_s) (1 + erf(z / (2 sqrt(alpha t)))) / (1 + erf(lambda)) below the front, and the
/// Stefan condition gives lambda e^(lambda^2) (1 + erf(lambda)) = St / sqrt(pi), St =
/// c_s (T_m - T_s) / L: the front grows about half as fast as on a wall held at T_s.
#[derive(Clone, Debug)]
pub struct Stefan {
    /// Wall surface z \[m\].
    pub surface: f64,
    /// Front temperature: the middle of the mushy range \[K\].
    pub t_front: f64,
    /// Neumann's lambda [-].
    pub lambda: f64,
    /// Diffusivity of the solid [m^2/s].
    pub alpha: f64,
    /// Stefan number [-].
    pub stefan_number: f64,
}

/// erf(x) to 1.2e-7 (Numerical Recipes' erfc Chebyshev fit).
fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398
                                + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 { 1.0 - erfc } else { erfc - 1.0 }
}

impl Stefan {
    /// The set-up of a `stefan` case: `materials[0]` from a material file, and `walls[0]`
    /// held, or without walls `fluid[0]`, the frozen material below the surface.
    pub fn of(case: &Case) -> Option<Self> {
        let Some(Analysis::Stefan { surface_z }) = case.analysis else {
            return None;
        };
        let m = &case.materials[0];
        let file = m.loaded.as_ref()?;
        let mushy = m.mushy_range.unwrap_or(file.mushy_range);
        let t_front = file.liquidus - 0.5 * mushy;
        let (tw, half_space) = match case.walls.first() {
            Some(w) => (w.temperature()?, false),
            None => (case.fluid.first()?.temperature(), true),
        };
        let h = crate::material::heat_material(m)?;
        let c = h.enthalpy.slope(tw);
        let alpha = h.conductivity.eval(tw) / (m.density * c);
        let st = c * (t_front - tw) / file.latent_heat;
        // lambda e^(lambda^2) erf(lambda), or (1 + erf(lambda)), is increasing: bisection.
        let f = |l: f64| {
            let e = if half_space { 1.0 + erf(l) } else { erf(l) };
            l * (l * l).exp() * e - st / std::f64::consts::PI.sqrt()
        };
        let (mut lo, mut hi) = (0.0, 3.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(Self {
            surface: surface_z,
            t_front,
            lambda: 0.5 * (lo + hi),
            alpha,
            stefan_number: st,
        })
    }

    /// Neumann's front position at time t [m above the surface].
    pub fn exact(&self, t: f64) -> f64 {
        2.0 * self.lambda * (self.alpha * t).sqrt()
    }

    /// The frozen thickness: the rest volume of the rigid particles above the surface over
    /// the area of the first fluid body's footprint \[m\] (periodic in x and y: the slab
    /// covers it).
    pub fn crust(&self, solver: &Solver, area: f64) -> f64 {
        let p = &solver.particles;
        let v: f64 = (0..p.len())
            .filter(|&i| p.phase[i] == Phase::Rigid && p.x[i].z > self.surface)
            .map(|i| p.rest_volume[i])
            .sum();
        v / area
    }

    /// The front of the particles: where the layer-averaged temperature first reaches
    /// `t_front` going up from the wall, linearly interpolated between layer centres [m
    /// above the surface]; 0 before any layer has frozen.
    pub fn front(&self, solver: &Solver) -> f64 {
        let s = 2.0 * solver.params().particle_radius;
        let prof = layers(solver, self.surface, s);
        let mut below = (self.surface, f64::NEG_INFINITY);
        for &(z, t) in &prof {
            if t >= self.t_front {
                if below.1 == f64::NEG_INFINITY {
                    return 0.0;
                }
                let u = (self.t_front - below.1) / (t - below.1);
                return below.0 + u * (z - below.0) - self.surface;
            }
            below = (z, t);
        }
        below.0 - self.surface
    }
}

/// Two half-spaces at T_a (fluid\[0\], below z = `interface`) and T_b (fluid\[1\], above) with
/// constant properties put in contact: the interface holds (e_a T_a + e_b T_b) / (e_a + e_b)
/// with effusivities e = sqrt(lambda rho c). The particles' interface temperature is
/// extrapolated from the two layers beside the interface with flux continuity,
/// (lambda_a T_1 + lambda_b T_2) / (lambda_a + lambda_b).
#[derive(Clone, Debug)]
pub struct ContactTemperature {
    /// Interface z \[m\].
    pub interface: f64,
    /// Conductivities below and above [W/(m K)].
    pub lambda: [f64; 2],
    /// The exact interface temperature \[K\].
    pub exact: f64,
    /// Initial temperature difference |T_a - T_b| \[K\].
    pub difference: f64,
}

impl ContactTemperature {
    /// The set-up of a `contact_temperature` case (constant properties): below is
    /// `substrates[0]` if the case has one, else `fluid[0]`; above is the next fluid body.
    pub fn of(case: &Case) -> Option<Self> {
        let Some(Analysis::ContactTemperature { interface_z }) = case.analysis else {
            return None;
        };
        let side = |material: &str, t: f64| -> Option<(f64, f64, f64)> {
            let m = case.material(material)?;
            let (c, l) = (m.specific_heat?, m.conductivity?);
            Some((t, l, (l * m.density * c).sqrt()))
        };
        let body = |k: usize| {
            let b = case.fluid.get(k)?;
            side(b.material(), b.temperature())
        };
        let ((ta, la, ea), (tb, lb, eb)) = match case.substrates.first() {
            Some(sub) => (side(&sub.material, sub.temperature)?, body(0)?),
            None => (body(0)?, body(1)?),
        };
        Some(Self {
            interface: interface_z,
            lambda: [la, lb],
            exact: (ea * ta + eb * tb) / (ea + eb),
            difference: (ta - tb).abs(),
        })
    }

    /// The particles' interface temperature \[K\] (fluid and substrate particles alike).
    pub fn measured(&self, solver: &Solver) -> f64 {
        let s = 2.0 * solver.params().particle_radius;
        let p = &solver.particles;
        let mut points: Vec<(f64, f64)> =
            (0..p.len()).map(|i| (p.x[i].z, p.temperature[i])).collect();
        if let Some(sub) = &solver.substrate {
            let bx = solver.boundary.x();
            points.extend(
                (0..sub.substrate.len())
                    .filter(|&k| sub.conducts(k))
                    .map(|k| (bx[k].z, sub.temperature[k])),
            );
        }
        let mean = |lo: f64, hi: f64| {
            let (mut sum, mut n) = (0.0, 0usize);
            for &(z, t) in &points {
                if z >= lo && z < hi {
                    sum += t;
                    n += 1;
                }
            }
            sum / n.max(1) as f64
        };
        let below = mean(self.interface - s, self.interface);
        let above = mean(self.interface, self.interface + s);
        let [la, lb] = self.lambda;
        (la * below + lb * above) / (la + lb)
    }

    /// |measured - exact| / |T_a - T_b|.
    pub fn error(&self, solver: &Solver) -> f64 {
        (self.measured(solver) - self.exact).abs() / self.difference
    }
}
