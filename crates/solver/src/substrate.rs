//! Discretized substrates: static wall particles that carry a temperature and conduct.
//!
//! A substrate's particles are boundary particles (the fluid's pressure, viscosity and
//! adhesion see them as walls). Here they also get enthalpy, temperature and a material,
//! and conduct among themselves through static half lists built once (each pair stored by
//! its lower index, with the geometry-only coefficient V_k V_l gf_kl (gamma_k + gamma_l)/2
//! in single precision), so a substrate particle costs one pass over about 13 pairs per
//! heat substep and about 150 bytes. Particles of a held bottom keep their temperature.

use crate::Vec3;
use crate::boundary::BoundarySet;
use crate::domain::Domain;
use crate::kernel::Kernel;

/// Relative distance below the support radius under which a pair is kept.
const EDGE: f64 = 1e-9;

/// Marks a boundary particle that belongs to no substrate.
pub const NONE: u16 = u16::MAX;

/// One substrate as the runner describes it.
#[derive(Clone, Debug)]
pub struct SubstrateSpec {
    /// Wall index of its particles in the boundary set.
    pub wall: u16,
    /// Material index (into the heat stage's materials).
    pub material: u16,
    /// Rest density of the material [kg/m^3].
    pub density: f64,
    /// Initial temperature [K].
    pub temperature: f64,
    /// Particles below this z are held at the initial temperature (None: adiabatic bottom).
    pub held_below: Option<f64>,
    /// Thermal contact conductance with the fluid [W/(m^2 K)] (None: perfect contact).
    pub contact_conductance: Option<f64>,
}

/// Thermal state of the substrate particles, indexed by boundary particle.
#[derive(Clone, Debug, Default)]
pub struct SubstrateHeat {
    /// Substrate index of each boundary particle, or [`NONE`].
    pub substrate: Vec<u16>,
    /// Material index per boundary particle (meaningful for substrate particles).
    pub material: Vec<u16>,
    /// Whether the particle is held at its temperature.
    pub held: Vec<bool>,
    /// Temperature [K].
    pub temperature: Vec<f64>,
    /// Specific enthalpy [J/kg].
    pub enthalpy: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Moment normalisation gamma_k from the substrate partners (1 at the surface).
    pub gamma: Vec<f64>,
    /// Per substrate: contact conductance with the fluid [W/(m^2 K)].
    pub contact: Vec<Option<f64>>,
    /// The lattice's contact sum ([`contact_lattice_sum`]).
    pub contact_sum: f64,
    /// Half lists: partners of k are `pairs[offsets[k]..offsets[k + 1]]`, all with index > k.
    pub offsets: Vec<u32>,
    /// (partner, V_k V_l gf_kl (gamma_k + gamma_l) / 2 [m^4]).
    pub pairs: Vec<(u32, f32)>,
    /// Largest sum over a full support of V_l |gf_kl| [1/m^2]: with K <= 2 lambda_k it bounds
    /// the stability coefficient of a substrate particle whatever its fluid partners.
    pub full_support_sum: f64,
}

impl SubstrateHeat {
    /// Builds the substrate state for the boundary particles of the walls in `specs`.
    pub fn build(
        boundary: &BoundarySet,
        specs: &[SubstrateSpec],
        kernel: &Kernel,
        domain: &Domain,
    ) -> Self {
        let n = boundary.len();
        let x = boundary.x();
        let mut s = Self {
            substrate: vec![NONE; n],
            material: vec![0; n],
            held: vec![false; n],
            temperature: vec![0.0; n],
            enthalpy: vec![0.0; n],
            mass: vec![0.0; n],
            gamma: vec![1.0; n],
            contact: specs.iter().map(|p| p.contact_conductance).collect(),
            contact_sum: contact_lattice_sum(kernel),
            offsets: Vec::with_capacity(n + 1),
            pairs: Vec::new(),
            full_support_sum: 0.0,
        };
        for (k, &w) in boundary.wall.iter().enumerate() {
            if let Some((id, p)) = specs.iter().enumerate().find(|(_, p)| p.wall == w) {
                s.substrate[k] = id as u16;
                s.material[k] = p.material;
                s.temperature[k] = p.temperature;
                s.mass[k] = boundary.volume[k] * p.density;
                s.held[k] = p.held_below.is_some_and(|z| x[k].z < z);
            }
        }
        let members: Vec<u32> = (0..n as u32)
            .filter(|&k| s.substrate[k as usize] != NONE)
            .collect();
        let full = neighbour_pairs(&members, x, kernel, domain);
        // gamma_k = min(1, -3 / sum_l V_l |x_kl|^2 gf_kl) and the full-support bound.
        let vol = &boundary.volume;
        for (k, list) in &full {
            let (mut trace, mut sum) = (0.0, 0.0);
            for &(l, gf) in list {
                let r2 = domain.delta(&x[*k as usize], &x[l as usize]).norm_squared();
                trace += vol[l as usize] * r2 * gf;
                sum -= vol[l as usize] * gf;
            }
            s.gamma[*k as usize] = if trace < 0.0 {
                (-3.0 / trace).min(1.0)
            } else {
                1.0
            };
            s.full_support_sum = s.full_support_sum.max(sum);
        }
        let mut at = 0usize;
        s.offsets.push(0);
        for k in 0..n as u32 {
            if at < full.len() && full[at].0 == k {
                for &(l, gf) in &full[at].1 {
                    if l > k {
                        let (ku, lu) = (k as usize, l as usize);
                        let g = 0.5 * (s.gamma[ku] + s.gamma[lu]);
                        s.pairs.push((l, (vol[ku] * vol[lu] * gf * g) as f32));
                    }
                }
                at += 1;
            }
            s.offsets.push(s.pairs.len() as u32);
        }
        s.pairs.shrink_to_fit();
        s
    }

    /// Whether boundary particle k conducts.
    #[inline]
    pub fn conducts(&self, k: usize) -> bool {
        self.substrate.get(k).is_some_and(|&s| s != NONE)
    }

    /// Number of substrate particles.
    pub fn count(&self) -> usize {
        self.substrate.iter().filter(|&&s| s != NONE).count()
    }

    /// Total enthalpy sum m h of the substrate particles [J].
    pub fn total_enthalpy(&self) -> f64 {
        (0..self.substrate.len())
            .filter(|&k| self.conducts(k))
            .map(|k| self.mass[k] * self.enthalpy[k])
            .sum()
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        let n = self.substrate.capacity();
        n * (2 + 2 + 1 + 8 * 4) + self.offsets.capacity() * 4 + self.pairs.capacity() * 8
    }
}

/// The contact sum S of the lattice: the pairs straddling a flat interface, per unit area,
/// sum V_i V_k |x_ik| |gf_ik| / A [-]. A pair conductance h' |x_ik| then carries h' S per
/// unit area across the interface, so a contact conductance h_c enters each pair as
/// h_c |x_ik| / S (S = 0.635 for the cubic spline at support 2 spacings).
pub fn contact_lattice_sum(kernel: &Kernel) -> f64 {
    let h = kernel.support_radius();
    let s = 0.5 * h;
    let vol = s * s * s;
    let mut total = 0.0;
    for a in 0..3 {
        let zi = (a as f64 + 0.5) * s;
        for i in -3i32..=3 {
            for j in -3i32..=3 {
                for b in 0..3 {
                    let zk = -(b as f64 + 0.5) * s;
                    let d = Vec3::new(i as f64 * s, j as f64 * s, zi - zk);
                    let r = d.norm();
                    total += vol * r * kernel.grad_factor(r).abs();
                }
            }
        }
    }
    // Particles above the interface per unit area: 1 / s^2, each of volume s^3.
    total * s
}

/// Full neighbour lists (partner, gf) among `members` within the support, by sorting the
/// members into cells of one support radius: (particle, list) in increasing particle order.
fn neighbour_pairs(
    members: &[u32],
    x: &[Vec3],
    kernel: &Kernel,
    domain: &Domain,
) -> Vec<(u32, Vec<(u32, f64)>)> {
    let h = kernel.support_radius();
    let size = domain.size();
    let dims = [0, 1, 2].map(|a| ((size[a] / h).floor() as i64).max(1));
    let cell = |p: &Vec3| -> [i64; 3] {
        [0, 1, 2].map(|a| (((p[a] - domain.min[a]) / h).floor() as i64).clamp(0, dims[a] - 1))
    };
    let key = |c: [i64; 3]| (c[2] * dims[1] + c[1]) * dims[0] + c[0];
    let mut sorted: Vec<(i64, u32)> = members
        .iter()
        .map(|&k| (key(cell(&x[k as usize])), k))
        .collect();
    sorted.sort_unstable();
    let range = |kk: i64| {
        let lo = sorted.partition_point(|e| e.0 < kk);
        let hi = sorted.partition_point(|e| e.0 <= kk);
        lo..hi
    };
    let mut out = Vec::with_capacity(members.len());
    for &k in members {
        let c = cell(&x[k as usize]);
        let mut list = Vec::new();
        let mut seen_cells: Vec<i64> = Vec::with_capacity(27);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let mut q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let mut inside = true;
                    for a in 0..3 {
                        if q[a] < 0 || q[a] >= dims[a] {
                            if domain.periodic[a] {
                                q[a] = q[a].rem_euclid(dims[a]);
                            } else {
                                inside = false;
                            }
                        }
                    }
                    if !inside {
                        continue;
                    }
                    let kk = key(q);
                    if seen_cells.contains(&kk) {
                        continue;
                    }
                    seen_cells.push(kk);
                    for e in &sorted[range(kk)] {
                        let l = e.1;
                        if l == k {
                            continue;
                        }
                        let r = domain.delta(&x[k as usize], &x[l as usize]).norm();
                        let gf = kernel.grad_factor(r);
                        // Lattice partners two spacings away sit on the support's edge
                        // (gf ~ 1e-30 from rounding): left out, they would add 3 pairs each.
                        if r < h * (1.0 - EDGE) && gf != 0.0 {
                            list.push((l, gf));
                        }
                    }
                }
            }
        }
        list.sort_unstable_by_key(|e| e.0);
        out.push((k, list));
    }
    out
}
