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

/// Chunk of the parallel pair pass \[particles\]: a chunk and the next one hold the partners
/// of nearly all of the chunk's pairs. Fixed, so the order of additions does not depend on
/// the threads.
pub const PAIR_CHUNK: usize = 1 << 15;

/// One substrate as the runner describes it.
#[derive(Clone, Debug)]
pub struct SubstrateSpec {
    /// Wall index of its particles in the boundary set.
    pub wall: u16,
    /// Material index (into the heat stage's materials).
    pub material: u16,
    /// Rest density of the material [kg/m^3].
    pub density: f64,
    /// Initial temperature \[K\].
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
    /// Temperature \[K\].
    pub temperature: Vec<f64>,
    /// Specific enthalpy [J/kg].
    pub enthalpy: Vec<f64>,
    /// Mass \[kg\].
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
    /// Pairs whose partner lies beyond the next chunk of [`PAIR_CHUNK`] particles:
    /// (k, index into `pairs`), in increasing order (the serial rest of the parallel pass).
    pub far_pairs: Vec<(u32, u32)>,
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
            far_pairs: Vec::new(),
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
        let cells = Cells::new(&members, x, kernel, domain);
        // Pass 1: gamma_k = min(1, -3 / sum_l V_l |x_kl|^2 gf_kl), the full-support bound and
        // the number of half pairs (pass 2 allocates them once; measured, this did not lower
        // the set-up peak, which came from elsewhere).
        let vol = &boundary.volume;
        let mut half_pairs = 0usize;
        for &k in &members {
            let (mut trace, mut sum) = (0.0, 0.0);
            cells.partners(k, x, kernel, domain, |l, r, gf| {
                trace += vol[l as usize] * r * r * gf;
                sum -= vol[l as usize] * gf;
                half_pairs += (l > k) as usize;
            });
            s.gamma[k as usize] = if trace < 0.0 {
                (-3.0 / trace).min(1.0)
            } else {
                1.0
            };
            s.full_support_sum = s.full_support_sum.max(sum);
        }
        // Pass 2: the half lists, partners in increasing order.
        s.pairs.reserve_exact(half_pairs);
        s.offsets.push(0);
        let mut list: Vec<(u32, f32)> = Vec::new();
        let mut at = 0usize;
        for k in 0..n as u32 {
            if at < members.len() && members[at] == k {
                list.clear();
                let ku = k as usize;
                cells.partners(k, x, kernel, domain, |l, _, gf| {
                    if l > k {
                        let g = 0.5 * (s.gamma[ku] + s.gamma[l as usize]);
                        list.push((l, (vol[ku] * vol[l as usize] * gf * g) as f32));
                    }
                });
                list.sort_unstable_by_key(|e| e.0);
                for (r, &(l, _)) in list.iter().enumerate() {
                    if l as usize / PAIR_CHUNK > ku / PAIR_CHUNK + 1 {
                        s.far_pairs.push((k, (s.pairs.len() + r) as u32));
                    }
                }
                s.pairs.extend_from_slice(&list);
                at += 1;
            }
            s.offsets.push(s.pairs.len() as u32);
        }
        s.pairs.shrink_to_fit();
        s.far_pairs.shrink_to_fit();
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

    /// Total enthalpy sum m h of the substrate particles \[J\].
    pub fn total_enthalpy(&self) -> f64 {
        (0..self.substrate.len())
            .filter(|&k| self.conducts(k))
            .map(|k| self.mass[k] * self.enthalpy[k])
            .sum()
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        let n = self.substrate.capacity();
        n * (2 + 2 + 1 + 8 * 4)
            + self.offsets.capacity() * 4
            + (self.pairs.capacity() + self.far_pairs.capacity()) * 8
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

/// The substrate particles sorted into cells of one support radius, for the partner search
/// done once at set-up.
struct Cells {
    dims: [i64; 3],
    h: f64,
    min: Vec3,
    sorted: Vec<(i64, u32)>,
}

impl Cells {
    fn new(members: &[u32], x: &[Vec3], kernel: &Kernel, domain: &Domain) -> Self {
        let h = kernel.support_radius();
        let size = domain.size();
        let dims = [0, 1, 2].map(|a| ((size[a] / h).floor() as i64).max(1));
        let mut c = Self {
            dims,
            h,
            min: domain.min,
            sorted: Vec::with_capacity(members.len()),
        };
        c.sorted = members
            .iter()
            .map(|&k| (c.key(c.cell(&x[k as usize])), k))
            .collect();
        c.sorted.sort_unstable();
        c
    }

    fn cell(&self, p: &Vec3) -> [i64; 3] {
        [0, 1, 2]
            .map(|a| (((p[a] - self.min[a]) / self.h).floor() as i64).clamp(0, self.dims[a] - 1))
    }

    fn key(&self, c: [i64; 3]) -> i64 {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Calls `f(l, r, gf)` for every member l != k within the support of k (edge pairs left
    /// out, see [`EDGE`]).
    fn partners(
        &self,
        k: u32,
        x: &[Vec3],
        kernel: &Kernel,
        domain: &Domain,
        mut f: impl FnMut(u32, f64, f64),
    ) {
        let c = self.cell(&x[k as usize]);
        let mut seen = [i64::MIN; 27];
        let mut nseen = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let mut q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let mut inside = true;
                    for (a, qa) in q.iter_mut().enumerate() {
                        if *qa < 0 || *qa >= self.dims[a] {
                            if domain.periodic[a] {
                                *qa = qa.rem_euclid(self.dims[a]);
                            } else {
                                inside = false;
                            }
                        }
                    }
                    let kk = self.key(q);
                    if !inside || seen[..nseen].contains(&kk) {
                        continue;
                    }
                    seen[nseen] = kk;
                    nseen += 1;
                    let lo = self.sorted.partition_point(|e| e.0 < kk);
                    for e in self.sorted[lo..].iter().take_while(|e| e.0 == kk) {
                        let l = e.1;
                        if l == k {
                            continue;
                        }
                        let r = domain.delta(&x[k as usize], &x[l as usize]).norm();
                        // Lattice partners two spacings away sit on the support's edge
                        // (gf ~ 1e-30 from rounding): left out, they would add 3 pairs each.
                        if r < self.h * (1.0 - EDGE) {
                            let gf = kernel.grad_factor(r);
                            if gf != 0.0 {
                                f(l, r, gf);
                            }
                        }
                    }
                }
            }
        }
    }
}
