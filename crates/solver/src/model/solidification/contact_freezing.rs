//! Contact freezing: the crust that grows under a melt from the moment it touches a colder
//! solid, resolved below the particle spacing (splat's model).
//!
//! A melt touching a solid below its solidus (a held wall, a substrate particle, or frozen
//! droplet material) freezes at once at the contact: its base becomes a crust, which grows
//! as Neumann's front s(tau) = K sqrt(tau), tau the time since that column was wetted, K
//! from [`super::neumann`] for the particle's temperature and the solid it touched (a held
//! wall is a Dirichlet substrate; a substrate or frozen particle a half-space of its
//! material at its temperature). Particles follow the front, not their own SPH temperature
//! (which cannot resolve a crust thinner than a spacing):
//! - a fluid particle that touches a colder solid is gripped by the crust: walls act on it
//!   as no-slip walls in the implicit viscosity ([`crate::state::ParticleSet::grip`]);
//! - it becomes rigid when the front passes its centre, at depth d = (distance to the solid
//!   particle) - r above the solid (d = r on the lattice);
//! - a fluid particle touching a rigid particle of a crust column continues that column:
//!   depth d_j + |x_ij|, the column's wetting time and K, so the front climbs through the
//!   particles at Neumann's rate whatever the spacing.
//!
//! The heat field stays the conduction stage's (enthalpy is conserved); rigid means
//! mechanically attached to the crust. `front_factor` multiplies K (1: Neumann's rate).

use super::neumann::{Problem, Region, Substrate};
use crate::model::heat::brookshaw1985::HeatMaterial;
use crate::neighbour::Neighbours;
use crate::par;
use crate::state::{ParticleSet, Phase};
use crate::substrate::SubstrateHeat;

/// A fluid particle touches a solid particle closer than this, in lattice spacings (on
/// the lattice a particle resting on a wall sits one spacing from the wall's top layer).
pub const TOUCH: f64 = 1.25;

/// The freezing range of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreezingRange {
    /// Solidus \[K\]: the front's temperature.
    pub solidus: f64,
    /// Liquidus \[K\].
    pub liquidus: f64,
}

/// Per fluid particle, what this step found (scattered to the by-id state serially).
#[derive(Clone, Copy, Debug, Default)]
struct Found {
    /// First touch this step: the particle's own front constant (0: the contact freezes
    /// nothing) and whether a wall or substrate particle gave it.
    touched: Option<(f64, bool)>,
    /// Freezes now, with this crust record (column wetting time, K, depth).
    freeze: Option<(f64, f64, f64)>,
    /// Touches a colder wall or substrate particle.
    grip: bool,
}

/// The contact-freezing state, by stable particle id.
#[derive(Debug, Default)]
pub struct ContactFreezing {
    /// Per material index: its freezing range (None: never freezes by contact).
    pub ranges: Vec<Option<FreezingRange>>,
    /// Multiplies every front constant (1: Neumann's).
    pub front_factor: f64,
    /// Fluid: the time it first touched a colder solid; rigid: its crust column's wetting
    /// time \[s\]. Infinite: none.
    time: Vec<f64>,
    /// Fluid: the front constant of its first touch; rigid: its column's [m/s^0.5].
    rate: Vec<f64>,
    /// Rigid: depth of its centre in its crust column \[m\].
    depth: Vec<f64>,
    /// Fluid: 1 when its clock was started by a wall or substrate particle, 0 by frozen
    /// droplet material (a later wall touch restarts it: the substrate's crust, not the
    /// warm frozen rim's, grows under it).
    by_wall: Vec<f64>,
    /// The batch of particles the solver added together (a droplet), numbered in order: a
    /// column continues only into particles of its own droplet, so a droplet landing on an
    /// earlier splat freezes from that splat's surface, not as part of its old column.
    batch: Vec<f64>,
    found: Vec<Found>,
}

/// What the model reads of the walls and substrates.
pub struct Solids<'a> {
    /// Per wall index: held temperature \[K\] (None: adiabatic).
    pub wall_temperature: &'a [Option<f64>],
    /// Wall index per boundary particle.
    pub wall: &'a [u16],
    /// Volume per boundary particle [m^3].
    pub volume: &'a [f64],
    /// Positions of the boundary particles \[m\].
    pub x: &'a [crate::Vec3],
    /// Substrate state (None: none).
    pub substrate: Option<&'a SubstrateHeat>,
}

impl ContactFreezing {
    /// A model for these freezing ranges (per material index).
    pub fn new(ranges: Vec<Option<FreezingRange>>) -> Self {
        Self {
            ranges,
            front_factor: 1.0,
            ..Default::default()
        }
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        use crate::buffer::bytes;
        bytes(&self.time)
            + bytes(&self.rate)
            + bytes(&self.depth)
            + bytes(&self.by_wall)
            + bytes(&self.batch)
            + bytes(&self.found)
    }

    /// Visits the state for checkpoints: its length, then time, rate, depth, by_wall and
    /// batch by id.
    pub fn visit(&self, visit: &mut dyn FnMut(crate::stage::StateValue)) {
        use crate::stage::StateValue;
        visit(StateValue::Integer(self.time.len() as u32));
        for v in [
            &self.time,
            &self.rate,
            &self.depth,
            &self.by_wall,
            &self.batch,
        ] {
            for &x in v {
                visit(StateValue::Real(x));
            }
        }
    }

    /// Restores what [`ContactFreezing::visit`] gave, from `u[*ku..]` and `f[*kf..]`.
    pub fn load(
        &mut self,
        u: &[u32],
        f: &[f64],
        ku: &mut usize,
        kf: &mut usize,
    ) -> Result<(), String> {
        let n = *u.get(*ku).ok_or("contact freezing: state ends early")? as usize;
        *ku += 1;
        if f.len() < *kf + 5 * n {
            return Err("contact freezing: state ends early".into());
        }
        for v in [
            &mut self.time,
            &mut self.rate,
            &mut self.depth,
            &mut self.by_wall,
            &mut self.batch,
        ] {
            v.clear();
            v.extend_from_slice(&f[*kf..*kf + n]);
            *kf += n;
        }
        Ok(())
    }

    /// The Neumann front constant K [m/s^0.5] of a melt of material `mat` at `t_melt` \[K\]
    /// (density `rho`) on `solid`, or 0 where it does not freeze.
    pub fn front_rate(
        &self,
        materials: &[HeatMaterial],
        mat: usize,
        rho: f64,
        t_melt: f64,
        solid: Substrate,
    ) -> f64 {
        let Some(range) = self.ranges.get(mat).copied().flatten() else {
            return 0.0;
        };
        let m = &materials[mat];
        let (ts, tl) = (range.solidus, range.liquidus);
        let t0 = t_melt.max(tl);
        let melt = region(m, rho, tl, t0.max(tl + 1.0));
        let latent = (m.enthalpy.eval(tl) - m.enthalpy.eval(ts)).max(0.0);
        // The crust's properties are averaged over [T_c, T_s]: iterate on T_c.
        let mut tc = match solid {
            Substrate::Held(t) | Substrate::HalfSpace(_, t) => t,
        };
        let mut rate = 0.0;
        for _ in 0..4 {
            let p = Problem {
                crust: region(m, rho, tc.min(ts - 1.0), ts),
                melt,
                latent_heat: latent,
                front_temperature: ts,
                melt_temperature: t0,
                substrate: solid,
            };
            match p.solve() {
                Some(s) => {
                    tc = s.contact_temperature;
                    rate = s.rate;
                }
                None => return 0.0,
            }
        }
        rate * self.front_factor
    }

    /// Decides which fluid particles the crust takes this step (at time `now`, after the
    /// step), marks them in `pinned`, records their crust, and sets every particle's grip.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        p: &mut ParticleSet,
        nb: &Neighbours,
        materials: &[HeatMaterial],
        solids: &Solids,
        domain: &crate::domain::Domain,
        spacing: f64,
        now: f64,
        pinned: &mut Vec<bool>,
    ) {
        let n = p.live();
        let ids = p.id.iter().copied().max().map_or(0, |m| m as usize + 1);
        crate::buffer::resize_exact(&mut self.time, ids, f64::INFINITY);
        crate::buffer::resize_exact(&mut self.rate, ids, 0.0);
        crate::buffer::resize_exact(&mut self.depth, ids, 0.0);
        crate::buffer::resize_exact(&mut self.by_wall, ids, 0.0);
        // Ids the solver added since the last step form the next batch.
        let batches = self.batch.last().map_or(0.0, |b| b + 1.0);
        crate::buffer::resize_exact(&mut self.batch, ids, batches);
        crate::buffer::resize_exact(&mut self.found, n, Found::default());
        let (radius, touch) = (0.5 * spacing, TOUCH * spacing);
        let mut found = std::mem::take(&mut self.found);
        let this = &*self;
        let pr = &*p;
        par::for_each(&mut found, |i, out| {
            *out = Found::default();
            if pr.phase[i] != Phase::Fluid {
                return;
            }
            let mat = pr.material[i] as usize;
            let Some(range) = this.ranges.get(mat).copied().flatten() else {
                return;
            };
            let ts = range.solidus;
            if pr.temperature[i] < ts {
                // Frozen already: rigid at this step's end, not a melt that touches.
                return;
            }
            let xi = pr.x[i];
            // The nearest colder solid (distance, which) and whether a colder wall or
            // substrate particle is within touch.
            #[derive(Clone, Copy)]
            enum Solid {
                Boundary(usize),
                Frozen(usize),
            }
            let mut near: Option<(f64, Solid)> = None;
            let mut near_wall: Option<(f64, Solid)> = None;
            let closer = |n: &mut Option<(f64, Solid)>, r: f64, s: Solid| {
                if n.is_none_or(|(d, _)| r < d) {
                    *n = Some((r, s));
                }
            };
            let (ks, _) = nb.boundary.of(i);
            for &k in ks {
                let k = k as usize;
                let cold = match solids.wall_temperature[solids.wall[k] as usize] {
                    Some(tw) => tw < ts,
                    None => solids
                        .substrate
                        .is_some_and(|s| s.conducts(k) && s.temperature[k] < ts),
                };
                if cold {
                    let r = domain.delta(&xi, &solids.x[k]).norm();
                    closer(&mut near, r, Solid::Boundary(k));
                    closer(&mut near_wall, r, Solid::Boundary(k));
                    out.grip |= r <= touch;
                }
            }
            // Rigid partners: colder frozen material, and crust columns to continue.
            let mut best = f64::INFINITY;
            let mut record = None;
            let batch = this.batch[pr.id[i] as usize];
            let (js, _) = nb.fluid.of(i);
            // Frozen material: rigid, or fluid below its solidus (rigid from this step's
            // end: a body that starts frozen is frozen at the first touch).
            let below = |j: usize| {
                let m = pr.material[j] as usize;
                this.ranges
                    .get(m)
                    .copied()
                    .flatten()
                    .is_some_and(|r| pr.temperature[j] < r.solidus)
            };
            for &j in js {
                let j = j as usize;
                let rigid = pr.phase[j] == Phase::Rigid;
                if !(rigid || pr.phase[j] == Phase::Fluid && below(j)) {
                    continue;
                }
                let r = domain.delta(&xi, &pr.x[j]).norm();
                if pr.temperature[j] < ts {
                    closer(&mut near, r, Solid::Frozen(j));
                }
                if !rigid {
                    continue;
                }
                let jd = pr.id[j] as usize;
                let (tw, k) = (this.time[jd], this.rate[jd]);
                let own = this.batch[jd] == batch;
                if own && tw.is_finite() && k > 0.0 {
                    let d = this.depth[jd] + r;
                    let tf = tw + (d / k).powi(2);
                    if tf < best {
                        best = tf;
                        record = Some((tw, k, d));
                    }
                }
            }
            let id = pr.id[i] as usize;
            let (mut tw, mut k) = (this.time[id], this.rate[id]);
            // The clock starts at the first touch, and again at the first touch of a wall or
            // substrate particle after one of frozen droplet material.
            let wall_now = near_wall.filter(|n| n.0 <= touch);
            let start = if !tw.is_finite() {
                wall_now.or(near.filter(|n| n.0 <= touch))
            } else if this.by_wall[id] == 0.0 {
                wall_now
            } else {
                None
            };
            if let Some((_, solid)) = start {
                // The front constant of this melt on this solid.
                let substrate = match solid {
                    Solid::Boundary(k) => match solids.wall_temperature[solids.wall[k] as usize] {
                        Some(tw) => Substrate::Held(tw),
                        None => {
                            let s = solids.substrate.expect("a colder substrate particle");
                            let (tk, rho) = (s.temperature[k], s.mass[k] / solids.volume[k]);
                            let m = &materials[s.material[k] as usize];
                            Substrate::HalfSpace(region(m, rho, tk, tk + 1.0), tk)
                        }
                    },
                    Solid::Frozen(j) => {
                        let (tj, m) = (pr.temperature[j], &materials[pr.material[j] as usize]);
                        Substrate::HalfSpace(region(m, pr.rest_density[j], tj, tj + 1.0), tj)
                    }
                };
                k = this.front_rate(
                    materials,
                    mat,
                    pr.rest_density[i],
                    pr.temperature[i],
                    substrate,
                );
                tw = now;
                out.touched = Some((k, matches!(solid, Solid::Boundary(_))));
            }
            // The particle's own crust, grown from the nearest colder solid.
            if let Some((r, _)) = near
                && tw.is_finite()
                && k > 0.0
            {
                let d = (r - radius).max(0.0);
                let tf = tw + (d / k).powi(2);
                if tf < best {
                    best = tf;
                    record = Some((tw, k, d));
                }
            }
            if now >= best {
                out.freeze = record;
            }
        });
        self.found = found;
        crate::buffer::resize_exact(pinned, n, false);
        for (i, (f, pin)) in self.found.iter().zip(pinned.iter_mut()).enumerate() {
            let id = p.id[i] as usize;
            if let Some((k, wall)) = f.touched {
                self.time[id] = now;
                self.rate[id] = k;
                self.by_wall[id] = if wall { 1.0 } else { 0.0 };
            }
            p.grip[i] = f.grip;
            *pin = f.freeze.is_some();
            if let Some((tw, k, d)) = f.freeze {
                self.time[id] = tw;
                self.rate[id] = k;
                self.depth[id] = d;
                p.grip[i] = false;
            }
        }
    }
}

/// Thermal properties of material `m` (density `rho`) over [a, b] \[K\]: mean conductivity
/// and the enthalpy's mean slope.
fn region(m: &HeatMaterial, rho: f64, a: f64, b: f64) -> Region {
    let (lo, hi) = (a.min(b), a.max(b));
    let k = (0..8)
        .map(|q| m.conductivity.eval(lo + (hi - lo) * (q as f64 + 0.5) / 8.0))
        .sum::<f64>()
        / 8.0;
    Region {
        conductivity: k,
        density: rho,
        specific_heat: (m.enthalpy.eval(hi) - m.enthalpy.eval(lo)) / (hi - lo),
    }
}
