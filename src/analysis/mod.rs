//! Case analyses: pure functions of the particle state that give series columns and metrics.

use crate::case::{Case, FluidBody, Wall};
use nalgebra::Matrix3;
use splat_solver::Vec3;
use splat_solver::pipeline::Solver;
use splat_solver::state::Phase;

mod sheet;
mod thermal;
pub use sheet::{Sheet, half_length, sheet_retraction};
pub use thermal::{Conduction1d, ContactTemperature, Stefan};

/// Geometry of a hydrostatic column: floor height \[m\] and base area [m^2], from the case's
/// first box wall (the column fills its base), else from the fluid bodies' bounding box.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// z of the floor surface \[m\].
    pub floor: f64,
    /// Base area [m^2].
    pub area: f64,
}

impl Column {
    /// The column of a case.
    pub fn of(case: &Case) -> Self {
        for w in &case.walls {
            if let Wall::Box { min, max, .. } = w {
                return Column {
                    floor: min[2],
                    area: (max[0] - min[0]) * (max[1] - min[1]),
                };
            }
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for b in &case.fluid {
            let (a, c) = match b {
                FluidBody::Block { min, max, .. } => (*min, *max),
                FluidBody::Sphere {
                    center,
                    diameter,
                    stretch,
                    ..
                } => (
                    [0, 1, 2].map(|a| center[a] - 0.5 * diameter * stretch[a]),
                    [0, 1, 2].map(|a| center[a] + 0.5 * diameter * stretch[a]),
                ),
            };
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        Column {
            floor: lo[2],
            area: (hi[0] - lo[0]) * (hi[1] - lo[1]),
        }
    }
}

/// Hydrostatic column: relative L2 error of the pressure profile against rho0 g depth.
/// The pressure is measured as a probe would, by the Shepard-normalised kernel average
/// p_i = sum_j V_j p_j W_ij / sum_j V_j W_ij over fluid neighbours (self included), as
/// DualSPHysics' gauges do; fluid particles are then binned by depth in layers of one
/// lattice spacing (depth from the free surface H = fluid rest volume / base area above the
/// floor), layers within two particle layers of the surface are left out, and each layer's
/// mean pressure, over all samples added, is compared with rho0 g times its mean depth:
/// sqrt(sum (p - p_exact)^2 / sum p_exact^2) over layers. Averaging over the steps of the
/// settled period is what a pressure gauge reports; a single step's DFSPH pressure carries
/// the solver's unconverged long-wavelength modes (a 1e-4 density tolerance leaves the
/// lowest mode of a 0.2 m column free to about 10 % of rho g H per step).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HydrostaticProfile {
    /// Per depth layer: (sum of probe pressures, sum of rho0 g depth, count).
    bins: Vec<(f64, f64, usize)>,
}

impl HydrostaticProfile {
    /// Adds the current state's particles to the layer sums.
    pub fn add(&mut self, solver: &Solver, column: &Column, gravity: f64) {
        let p = &solver.particles;
        let s = 2.0 * solver.params().particle_radius;
        let fluid = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid);
        let volume: f64 = fluid.clone().map(|i| p.rest_volume[i]).sum();
        let surface = column.floor + volume / column.area;
        let layers = ((surface - column.floor) / s).ceil().max(1.0) as usize;
        self.bins.resize(layers.max(self.bins.len()), (0.0, 0.0, 0));
        for i in fluid {
            let depth = surface - p.x[i].z;
            if depth <= 2.0 * s {
                continue;
            }
            let b = ((depth / s) as usize).min(layers - 1);
            self.bins[b].0 += shepard_pressure(solver, i);
            self.bins[b].1 += p.rest_density[i] * gravity * depth;
            self.bins[b].2 += 1;
        }
    }

    /// The relative L2 error of the mean profile (0 before any sample).
    pub fn error(&self) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for &(sp, se, n) in &self.bins {
            if n > 0 {
                let (mp, me) = (sp / n as f64, se / n as f64);
                num += (mp - me).powi(2);
                den += me * me;
            }
        }
        if den > 0.0 { (num / den).sqrt() } else { 0.0 }
    }
}

/// [`HydrostaticProfile`] error of the current state alone.
pub fn hydrostatic_pressure_error(solver: &Solver, column: &Column, gravity: f64) -> f64 {
    let mut profile = HydrostaticProfile::default();
    profile.add(solver, column, gravity);
    profile.error()
}

/// Kernel average of the pressure around fluid particle i \[Pa\].
pub fn shepard_pressure(solver: &Solver, i: usize) -> f64 {
    let p = &solver.particles;
    let (k, d) = (solver.kernel(), solver.domain());
    let (mut num, mut den) = (
        p.rest_volume[i] * p.pressure[i] * k.w_zero(),
        p.rest_volume[i] * k.w_zero(),
    );
    for &j in solver.neighbours().fluid.of(i).0 {
        let j = j as usize;
        if p.phase[j] == Phase::Fluid {
            let w = p.rest_volume[j] * k.w(d.delta(&p.x[i], &p.x[j]).norm());
            num += w * p.pressure[j];
            den += w;
        }
    }
    num / den
}

/// Largest fluid speed [m/s].
pub fn max_speed(solver: &Solver) -> f64 {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.v[i].norm())
        .fold(0.0, f64::max)
}

/// Dam-break surge front: the largest x of a fluid particle plus its radius \[m\].
pub fn front_x(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let r = solver.params().particle_radius;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| p.x[i].x + r)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Largest compression max(rho / rho0 - 1, 0) of a fluid particle [-].
pub fn max_compression(solver: &Solver) -> f64 {
    let p = &solver.particles;
    (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .map(|i| (p.density[i] / p.rest_density[i] - 1.0).max(0.0))
        .fold(0.0, f64::max)
}

/// Planar Poiseuille flow along x between walls at z = lo and z = hi: the relative L2 error
/// sqrt(sum (u_i - u(z_i))^2 / sum u(z_i)^2) of the fluid particles' x velocities against
/// u(z) = g / (2 nu) (z - lo) (hi - z), with g the body force along x [m/s^2] and nu the
/// kinematic viscosity of each particle's material [m^2/s].
pub fn poiseuille_error(solver: &Solver, channel: [f64; 2], g: f64, nu: &[f64]) -> f64 {
    let p = &solver.particles;
    let (lo, hi) = (channel[0], channel[1]);
    let (mut num, mut den) = (0.0, 0.0);
    for i in (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid) {
        let z = p.x[i].z;
        let nu_i = nu.get(p.material[i] as usize).copied().unwrap_or(0.0);
        if nu_i <= 0.0 {
            continue;
        }
        let exact = g / (2.0 * nu_i) * (z - lo) * (hi - z);
        num += (p.v[i].x - exact).powi(2);
        den += exact * exact;
    }
    if den > 0.0 { (num / den).sqrt() } else { 0.0 }
}

/// A film sliding along x over a no-slip floor (`Analysis::SlidingFilm`): thickness H above
/// the floor, initial speed U and kinematic viscosity nu of `fluid[0]`.
#[derive(Clone, Copy, Debug)]
pub struct SlidingFilm {
    /// z of the floor \[m\].
    pub floor: f64,
    /// Film thickness above the floor \[m\].
    pub thickness: f64,
    /// Initial speed along x [m/s].
    pub speed: f64,
    /// Kinematic viscosity [m^2/s].
    pub nu: f64,
}

impl SlidingFilm {
    /// The set-up of a `sliding_film` case (`fluid[0]` a block moving along x).
    pub fn of(case: &Case) -> Option<Self> {
        let Some(crate::case::Analysis::SlidingFilm { surface_z }) = case.analysis else {
            return None;
        };
        let FluidBody::Block {
            material,
            max,
            velocity,
            ..
        } = case.fluid.first()?
        else {
            return None;
        };
        let m = case.materials.iter().find(|m| &m.name == material)?;
        Some(Self {
            floor: surface_z,
            thickness: max[2] - surface_z,
            speed: velocity[0],
            nu: m.viscosity / m.density,
        })
    }

    /// The Stokes layer's mean velocity over U at time t: a film with a no-slip floor and a
    /// free top, sum_n 8 / ((2n+1)^2 pi^2) exp(-(2n+1)^2 pi^2 nu t / (4 H^2)).
    pub fn exact(&self, t: f64) -> f64 {
        use std::f64::consts::PI;
        let tau = self.nu * t / (self.thickness * self.thickness);
        (0..2000)
            .map(|n| {
                let k = (2 * n + 1) as f64;
                8.0 / (k * k * PI * PI) * (-k * k * PI * PI * tau / 4.0).exp()
            })
            .sum()
    }

    /// The film's measured mean velocity along x over U: mass-weighted over the particles
    /// above the floor (the frozen ones at rest).
    pub fn measured(&self, solver: &Solver) -> f64 {
        let p = &solver.particles;
        let (mut m, mut mu) = (0.0, 0.0);
        let film = |i: usize| p.phase[i] != Phase::Escaped && p.x[i].z > self.floor;
        for i in (0..p.len()).filter(|&i| film(i)) {
            m += p.mass[i];
            mu += p.mass[i] * p.v[i].x;
        }
        if m > 0.0 { mu / (m * self.speed) } else { 0.0 }
    }
}

/// Droplet shape: R_eq / R_99, with R_eq = (3 V / 4 pi)^(1/3) the radius of the sphere of
/// the fluid's rest volume V and R_99 the 99th percentile over fluid particles of their
/// distance from the centre of mass plus one particle radius (the percentile ignores a few
/// stray particles). About 1 for a lattice-sampled sphere, 0.77 for a cube.
pub fn sphericity(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let r = solver.params().particle_radius;
    let Some((fluid, c)) = fluid_and_centre(solver) else {
        return 0.0;
    };
    let volume: f64 = fluid.iter().map(|&i| p.rest_volume[i]).sum();
    let r_eq = (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt();
    let mut d: Vec<f64> = fluid.iter().map(|&i| (p.x[i] - c).norm() + r).collect();
    d.sort_by(f64::total_cmp);
    let k = ((0.99 * d.len() as f64).ceil() as usize).clamp(1, d.len()) - 1;
    r_eq / d[k]
}

/// Indices of the fluid particles and their centre of mass (None without fluid).
fn fluid_and_centre(solver: &Solver) -> Option<(Vec<usize>, splat_solver::Vec3)> {
    let p = &solver.particles;
    let fluid: Vec<usize> = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Fluid)
        .collect();
    if fluid.is_empty() {
        return None;
    }
    let m: f64 = fluid.iter().map(|&i| p.mass[i]).sum();
    let c = fluid
        .iter()
        .map(|&i| p.x[i] * p.mass[i])
        .sum::<splat_solver::Vec3>()
        / m;
    Some((fluid, c))
}

/// Mode-2 deformation along x: (I_xx - (I_yy + I_zz) / 2) / (I_xx + I_yy + I_zz), with
/// I_aa = sum m (x - c)_a^2 the second moments about the centre of mass (0 for a sphere,
/// positive when stretched along x).
pub fn deformation(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let Some((fluid, c)) = fluid_and_centre(solver) else {
        return 0.0;
    };
    let mut i2 = [0.0; 3];
    for &i in &fluid {
        let d = p.x[i] - c;
        for (a, v) in i2.iter_mut().enumerate() {
            *v += p.mass[i] * d[a] * d[a];
        }
    }
    (i2[0] - 0.5 * (i2[1] + i2[2])) / (i2[0] + i2[1] + i2[2])
}

/// Speed of the fluid's centre of mass, |sum m v| / sum m [m/s] (0 without fluid): a free
/// droplet's stays at its initial value, zero from rest, if the forces conserve momentum.
pub fn centre_speed(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let (mut momentum, mut mass) = (Vec3::zeros(), 0.0);
    for i in 0..p.len() {
        if p.phase[i] == Phase::Fluid {
            momentum += p.v[i] * p.mass[i];
            mass += p.mass[i];
        }
    }
    if mass > 0.0 {
        momentum.norm() / mass
    } else {
        0.0
    }
}

/// Angular speed of the fluid about its centre of mass, |I^-1 L| [rad/s] (I the inertia
/// tensor and L the angular momentum about the centre, relative to its motion; 0 without
/// fluid or with a singular I): a free droplet at rest stays at zero if the forces conserve
/// angular momentum.
pub fn spin_rate(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let fluid = (0..p.len()).filter(|&i| p.phase[i] == Phase::Fluid);
    angular_speed(fluid.map(|i| (p.x[i], p.v[i], p.mass[i])))
}

/// |I^-1 L| of point masses (position, velocity, mass) about their centre of mass
/// [rad/s]: for a rigid motion v = u + omega x (x - c), exactly |omega|.
fn angular_speed(points: impl Iterator<Item = (Vec3, Vec3, f64)> + Clone) -> f64 {
    let mass: f64 = points.clone().map(|(_, _, m)| m).sum();
    if mass <= 0.0 {
        return 0.0;
    }
    let c = points.clone().map(|(x, _, m)| x * m).sum::<Vec3>() / mass;
    let u = points.clone().map(|(_, v, m)| v * m).sum::<Vec3>() / mass;
    let (mut l, mut inertia) = (Vec3::zeros(), Matrix3::zeros());
    for (x, v, m) in points {
        let q = x - c;
        l += q.cross(&((v - u) * m));
        inertia += (Matrix3::identity() * q.norm_squared() - q * q.transpose()) * m;
    }
    inertia.try_inverse().map_or(0.0, |inv| (inv * l).norm())
}

/// Turning points of a sampled oscillation, with hysteresis: a maximum (minimum) is recorded
/// once the signal has fallen (risen) by more than `threshold` below (above) it, so noise
/// smaller than the threshold makes no turning points. The first sample starts a maximum
/// (minimum) if it is positive (negative). Each turning point is the vertex of the parabola
/// through the extreme sample and its two neighbours (the first sample keeps its time): at
/// 14 samples a period the raw sample times are off by up to 3.6 % of it. The period is the
/// time from the first to the third turning point: one full oscillation, before damping
/// brings the amplitude down to the noise.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct TurningPoints {
    threshold: f64,
    /// Current running extreme (time, value) and whether it is a maximum.
    current: Option<(f64, f64, bool)>,
    /// The sample before the current extreme, and the one after it.
    #[serde(default)]
    around: [Option<(f64, f64)>; 2],
    /// The last sample.
    #[serde(default)]
    last: Option<(f64, f64)>,
    /// Times of the turning points \[s\].
    pub times: Vec<f64>,
}

/// The vertex time of the parabola through three samples (t0 < t1 < t2), or t1 where they
/// are collinear or the vertex falls outside [t0, t2].
fn vertex(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    let (d1, d2) = ((b.1 - a.1) / (b.0 - a.0), (c.1 - b.1) / (c.0 - b.0));
    let curv = (d2 - d1) / (c.0 - a.0);
    if curv == 0.0 || !curv.is_finite() {
        return b.0;
    }
    // y' = d1 + curv (2 t - a.0 - b.0) = 0.
    let t = 0.5 * (a.0 + b.0) - d1 / (2.0 * curv);
    if (a.0..=c.0).contains(&t) { t } else { b.0 }
}

impl TurningPoints {
    /// A tracker with hysteresis `threshold` (in the signal's units).
    pub fn new(threshold: f64) -> Self {
        Self {
            threshold,
            current: None,
            around: [None, None],
            last: None,
            times: Vec::new(),
        }
    }

    /// Adds the sample (t, y).
    pub fn add(&mut self, t: f64, y: f64) {
        match self.current {
            None => self.current = Some((t, y, y >= 0.0)),
            Some((te, ye, is_max)) => {
                let beyond = if is_max { y > ye } else { y < ye };
                if beyond {
                    self.current = Some((t, y, is_max));
                    self.around = [self.last, None];
                } else {
                    if self.around[1].is_none() && self.last == Some((te, ye)) {
                        self.around[1] = Some((t, y));
                    }
                    if (y - ye).abs() > self.threshold {
                        let at = match self.around {
                            [Some(a), Some(c)] => vertex(a, (te, ye), c),
                            _ => te,
                        };
                        if at > self.times.last().copied().unwrap_or(f64::NEG_INFINITY) {
                            self.times.push(at);
                        }
                        self.current = Some((t, y, !is_max));
                        self.around = [self.last, None];
                    }
                }
            }
        }
        self.last = Some((t, y));
    }

    /// The period \[s\], if at least three turning points were seen.
    pub fn period(&self) -> Option<f64> {
        (self.times.len() >= 3).then(|| self.times[2] - self.times[0])
    }
}

/// Mass fraction of the dynamic particles that have rigidified [-].
pub fn solid_fraction(solver: &Solver) -> f64 {
    let p = &solver.particles;
    let total: f64 = p.mass.iter().sum();
    // fold from +0: an empty f64 sum is -0.
    let rigid = (0..p.len())
        .filter(|&i| p.phase[i] == Phase::Rigid)
        .fold(0.0, |s, i| s + p.mass[i]);
    if total > 0.0 { rigid / total } else { 0.0 }
}

/// Heights above a rough surface are exact up to this many lattice spacings (the splat
/// metrics look within a few).
pub const HEIGHT_CAP_SPACINGS: f64 = 8.0;

/// The surface the splat lies on: the plane z = `surface_z`, or the case's rough wall or
/// substrate (the first one), whose height above a point is phi (the distance to it).
pub enum Surface {
    /// z = this.
    Plane(f64),
    /// A rough surface, and the height up to which its distance is exact \[m\] (the metrics
    /// test heights within a few spacings).
    Rough(
        std::sync::Arc<splat_solver::rough_surface::RoughSurface>,
        f64,
    ),
}

impl Surface {
    /// The surface of `case`: its first rough wall or substrate, else z = `surface_z`; for
    /// metrics at lattice spacing `s`.
    pub fn of(case: &Case, surface_z: f64, s: f64) -> Self {
        let walls = case.walls.iter().filter_map(|w| match w {
            crate::case::Wall::Rough { roughness, .. } => roughness.surface.clone(),
            _ => None,
        });
        let subs = case
            .substrates
            .iter()
            .filter_map(|s| s.roughness.as_ref()?.surface.clone());
        match walls.chain(subs).next() {
            Some(r) => Surface::Rough(r, HEIGHT_CAP_SPACINGS * s),
            None => Surface::Plane(surface_z),
        }
    }

    /// Height of x above the surface \[m\] (negative inside a rough solid).
    pub fn height(&self, x: &splat_solver::Vec3) -> f64 {
        match self {
            Surface::Plane(z) => x.z - z,
            Surface::Rough(r, cap) => r.phi(x, *cap),
        }
    }
}

/// Highest temperature of the substrate's contact layer \[K\]: substrate particles within one
/// lattice spacing below the top of `substrates[0]` (below its rough surface, if it has
/// one; 0 without a substrate).
pub fn interface_temperature(solver: &Solver, case: &Case) -> f64 {
    let (Some(sub), Some(spec)) = (&solver.substrate, case.substrates.first()) else {
        return 0.0;
    };
    let s = 2.0 * solver.params().particle_radius;
    let bx = solver.boundary.x();
    let rough = spec.roughness.as_ref().and_then(|r| r.surface.clone());
    let depth = |x: &splat_solver::Vec3| match &rough {
        Some(r) => -r.phi(x, 2.0 * s),
        None => spec.max[2] - x.z,
    };
    (0..sub.substrate.len())
        .filter(|&k| sub.conducts(k) && depth(&bx[k]) < s)
        .map(|k| sub.temperature[k])
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::{TurningPoints, Vec3, angular_speed};

    /// A lopsided cloud of unequal masses moving rigidly: the angular speed is |omega|
    /// whatever its drift, and zero for the drift alone.
    #[test]
    fn angular_speed_of_a_rigid_motion_is_its_rate() {
        let mut rng = splat_solver::rng::SplitMix64(3);
        let mut rand = || rng.unit();
        let x: Vec<Vec3> = (0..200)
            .map(|_| Vec3::new(2.0 * rand(), rand(), 0.5 * rand()))
            .collect();
        let m: Vec<f64> = (0..200).map(|_| 1.0 + rand()).collect();
        let c = x.iter().zip(&m).map(|(x, m)| x * *m).sum::<Vec3>() / m.iter().sum::<f64>();
        let drift = Vec3::new(3.0, -1.0, 2.0);
        for omega in [
            Vec3::new(0.0, 0.0, 0.7),
            Vec3::new(-1.5, 0.4, 2.0),
            Vec3::zeros(),
        ] {
            let v: Vec<Vec3> = x.iter().map(|x| drift + omega.cross(&(x - c))).collect();
            let w = angular_speed((0..200).map(|i| (x[i], v[i], m[i])));
            assert!(
                (w - omega.norm()).abs() < 1e-9,
                "{w} against {}",
                omega.norm()
            );
        }
    }

    /// A cosine sampled 14 times a period: the parabola vertices give the period to 0.5 %,
    /// where the raw sample times are up to 3.6 % off, at several phases of the sampling.
    #[test]
    fn turning_points_find_the_period_between_samples() {
        let period = 0.0702;
        for dt in [0.0047, 0.0051, 0.0055] {
            let mut tp = TurningPoints::new(0.01);
            for k in 0..40 {
                let t = k as f64 * dt;
                let y = 0.1 * (2.0 * std::f64::consts::PI * t / period).cos();
                tp.add(t, y);
            }
            let p = tp.period().unwrap();
            assert!(
                (p / period - 1.0).abs() < 0.005,
                "dt {dt}: {p} against {period}"
            );
        }
        // Three turning points at least; fewer give none.
        let mut short = TurningPoints::new(0.01);
        for k in 0..5 {
            short.add(k as f64 * 0.005, (k as f64).cos());
        }
        assert_eq!(short.period(), None);
    }
}
