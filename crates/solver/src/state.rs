//! Particle state as structure of arrays.
//!
//! [`ParticleSet`] holds the dynamic particles (fluid, and fluid that has become rigid).
//! Every persistent per-particle quantity lives here, so that reordering (see
//! [`ParticleSet::permute`]) keeps every model's data consistent. Static wall particles live
//! in [`crate::boundary::BoundarySet`].

use crate::Vec3;

/// Temperature of a new particle \[K\] until a heat model sets it.
pub const DEFAULT_TEMPERATURE: f64 = 300.0;

/// What a dynamic particle takes part in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Phase {
    /// Moves and takes part in the pressure solve.
    Fluid = 0,
    /// Frozen in place; acts as boundary for the fluid (set by later solidification models).
    Rigid = 1,
    /// Left the domain: stopped where it left and out of every model from then on (its mass
    /// and enthalpy stay in the totals).
    Escaped = 2,
}

/// Dynamic particles, one `Vec` per field; all fields have the same length.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ParticleSet {
    /// Position \[m\].
    pub x: Vec<Vec3>,
    /// Velocity [m/s].
    pub v: Vec<Vec3>,
    /// Mass \[kg\].
    pub mass: Vec<f64>,
    /// Rest volume m / rho0 [m^3].
    pub rest_volume: Vec<f64>,
    /// Rest density rho0 of the particle's material [kg/m^3].
    pub rest_density: Vec<f64>,
    /// Density [kg/m^3] (SPH estimate, updated every step).
    pub density: Vec<f64>,
    /// Pressure \[Pa\] (from the constant-density solve).
    pub pressure: Vec<f64>,
    /// Material index into the runner's material table.
    pub material: Vec<u16>,
    /// Phase (fluid or rigid).
    pub phase: Vec<Phase>,
    /// Stable particle id: its index at creation, kept through reordering.
    pub id: Vec<u32>,
    /// DFSPH warm start: density-solver stiffness, pressure / rho0 [m^2/s^2].
    pub kappa: Vec<f64>,
    /// DFSPH warm start: divergence-solver stiffness [m^2/s^2].
    pub kappa_v: Vec<f64>,
    /// Specific enthalpy [J/kg] (the conserved heat variable; 0 when no heat model runs).
    pub enthalpy: Vec<f64>,
    /// Temperature \[K\], T(enthalpy) after every heat step (300 K when no heat model runs).
    pub temperature: Vec<f64>,
    /// Whether a crust grips the particle: it touches a colder solid, so walls act on it
    /// as no-slip walls in the viscosity (set by contact freezing after each step).
    pub grip: Vec<bool>,
    /// How many trailing particles are escaped and parked out of every model (see
    /// [`ParticleSet::live`]). 0 (nothing known) whenever the order changes or particles are
    /// added; the solver sets it after reordering, which moves escaped particles last. Not
    /// saved: a restored set starts with every particle live.
    #[serde(skip)]
    parked: usize,
}

impl ParticleSet {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The particles the models work on: every particle from this index on has escaped
    /// (late in the coarse build-up, 104,177 of 223,040), and the solver's and stages'
    /// per-particle buffers, lists and loops stop here. Particles below it may be escaped
    /// too (parked, as they left during a step); they are moved past it by the next reorder.
    #[inline]
    pub fn live(&self) -> usize {
        self.len() - self.parked
    }

    /// Marks the trailing run of escaped particles as out of every model (after a reorder
    /// that put them last).
    pub fn park_escaped_tail(&mut self) {
        self.parked = self
            .phase
            .iter()
            .rev()
            .take_while(|&&ph| ph == Phase::Escaped)
            .count();
    }

    /// The nine real fields.
    fn reals_mut(&mut self) -> [&mut Vec<f64>; 9] {
        [
            &mut self.mass,
            &mut self.rest_volume,
            &mut self.rest_density,
            &mut self.density,
            &mut self.pressure,
            &mut self.kappa,
            &mut self.kappa_v,
            &mut self.enthalpy,
            &mut self.temperature,
        ]
    }

    /// Reserves room for exactly `extra` more particles in every field (adding a droplet
    /// without doubling every array).
    pub fn reserve_exact(&mut self, extra: usize) {
        self.x.reserve_exact(extra);
        self.v.reserve_exact(extra);
        for f in self.reals_mut() {
            f.reserve_exact(extra);
        }
        self.material.reserve_exact(extra);
        self.phase.reserve_exact(extra);
        self.id.reserve_exact(extra);
        self.grip.reserve_exact(extra);
    }

    /// Releases capacity beyond the particles held in every field.
    pub fn shrink_to_fit(&mut self) {
        self.x.shrink_to_fit();
        self.v.shrink_to_fit();
        for f in self.reals_mut() {
            f.shrink_to_fit();
        }
        self.material.shrink_to_fit();
        self.phase.shrink_to_fit();
        self.id.shrink_to_fit();
        self.grip.shrink_to_fit();
    }

    /// Appends a fluid particle at rest density.
    pub fn push_fluid(
        &mut self,
        x: Vec3,
        v: Vec3,
        rest_volume: f64,
        rest_density: f64,
        material: u16,
    ) {
        let id = self.len() as u32;
        // Appended after any parked tail: that tail is no longer the last particles.
        self.parked = 0;
        self.x.push(x);
        self.v.push(v);
        self.mass.push(rest_volume * rest_density);
        self.rest_volume.push(rest_volume);
        self.rest_density.push(rest_density);
        self.density.push(rest_density);
        self.pressure.push(0.0);
        self.material.push(material);
        self.phase.push(Phase::Fluid);
        self.id.push(id);
        self.kappa.push(0.0);
        self.kappa_v.push(0.0);
        self.enthalpy.push(0.0);
        self.temperature.push(DEFAULT_TEMPERATURE);
        self.grip.push(false);
    }

    /// Reorders every field so that new index k holds old particle `perm[k]`.
    /// `scratch` is reused between calls to avoid allocation.
    pub fn permute(&mut self, perm: &[u32], scratch: &mut PermuteScratch) {
        debug_assert_eq!(perm.len(), self.len());
        self.parked = 0;
        permute_vec(&mut self.x, perm, &mut scratch.v3);
        permute_vec(&mut self.v, perm, &mut scratch.v3);
        permute_vec(&mut self.mass, perm, &mut scratch.f);
        permute_vec(&mut self.rest_volume, perm, &mut scratch.f);
        permute_vec(&mut self.rest_density, perm, &mut scratch.f);
        permute_vec(&mut self.density, perm, &mut scratch.f);
        permute_vec(&mut self.pressure, perm, &mut scratch.f);
        permute_vec(&mut self.kappa, perm, &mut scratch.f);
        permute_vec(&mut self.kappa_v, perm, &mut scratch.f);
        permute_vec(&mut self.enthalpy, perm, &mut scratch.f);
        permute_vec(&mut self.temperature, perm, &mut scratch.f);
        permute_vec(&mut self.material, perm, &mut scratch.u16);
        permute_vec(&mut self.phase, perm, &mut scratch.phase);
        permute_vec(&mut self.id, perm, &mut scratch.u32);
        permute_vec(&mut self.grip, perm, &mut scratch.flag);
    }

    /// Total enthalpy sum m h \[J\] (deterministic reduction).
    pub fn total_enthalpy(&self) -> f64 {
        crate::par::sum(self.len(), |i| self.mass[i] * self.enthalpy[i])
    }

    /// Kinetic energy sum m v^2 / 2 \[J\] (deterministic reduction).
    pub fn kinetic_energy(&self) -> f64 {
        crate::par::sum(self.len(), |i| {
            0.5 * self.mass[i] * self.v[i].norm_squared()
        })
    }
}

/// Reusable buffers for [`ParticleSet::permute`].
#[derive(Default, Debug)]
pub struct PermuteScratch {
    pub(crate) v3: Vec<Vec3>,
    pub(crate) f: Vec<f64>,
    u16: Vec<u16>,
    u32: Vec<u32>,
    phase: Vec<Phase>,
    flag: Vec<bool>,
}

fn permute_vec<T: Copy>(data: &mut Vec<T>, perm: &[u32], tmp: &mut Vec<T>) {
    tmp.clear();
    crate::buffer::reserve_for(tmp, perm.len());
    tmp.extend(perm.iter().map(|&p| data[p as usize]));
    std::mem::swap(data, tmp);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_moves_every_field_together() {
        let mut p = ParticleSet::default();
        for i in 0..5 {
            p.push_fluid(
                Vec3::new(i as f64, 0.0, 0.0),
                Vec3::new(0.0, i as f64, 0.0),
                1.0,
                1000.0 + i as f64,
                i,
            );
            p.kappa[i as usize] = i as f64 * 2.0;
            p.temperature[i as usize] = 300.0 + i as f64;
        }
        let mut s = PermuteScratch::default();
        p.permute(&[4, 2, 0, 1, 3], &mut s);
        for k in 0..5 {
            let id = p.id[k] as f64;
            assert_eq!(p.x[k].x, id);
            assert_eq!(p.v[k].y, id);
            assert_eq!(p.rest_density[k], 1000.0 + id);
            assert_eq!(p.kappa[k], 2.0 * id);
            assert_eq!(p.temperature[k], 300.0 + id);
            assert_eq!(p.material[k] as f64, id);
        }
    }
}
