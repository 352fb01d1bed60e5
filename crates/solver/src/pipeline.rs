//! The step pipeline and time-step control.
//!
//! One step follows Algorithm 1 of Bender & Koschier 2017 (as in SPlisHSPlasH's
//! TimeStepDFSPH): neighbour search; densities and DFSPH factors; divergence-free solve;
//! time step from the CFL condition; non-pressure accelerations (gravity, `Force` stages);
//! velocity prediction; `Velocity` stages; constant-density solve; position update;
//! `PostStep` stages. The solver owns iteration and timing; models only say what happens to
//! particle i.

use crate::SolverError;
use crate::Vec3;
use crate::boundary::BoundarySet;
use crate::domain::Domain;
use crate::kernel::{Kernel, KernelKind};
use crate::model::gradient_correction_bonet1999;
use crate::model::pressure::dfsph_bender2015::{self as dfsph, DfsphParams, SolveInfo};
use crate::neighbour::{GridSpec, Neighbours};
use crate::par;
use crate::stage::{Slot, Stage, StageContext, StageReport};
use crate::state::{ParticleSet, PermuteScratch, Phase};
use std::time::Instant;

mod checkpoint;
pub use checkpoint::{Checkpoint, CheckpointRef};

/// The pressure solver's view of a [`Solver`]'s live particles, borrowing fields (not
/// `self`) so that the velocities and warm-start stiffnesses stay mutably borrowable beside
/// it.
macro_rules! view {
    ($s:ident) => {{
        let live = $s.particles.live();
        dfsph::View {
            x: &$s.particles.x[..live],
            rest_volume: &$s.particles.rest_volume[..live],
            phase: &$s.particles.phase[..live],
            nb: &$s.neighbours,
            bx: $s.boundary.x(),
            bvol: &$s.boundary.volume,
            domain: &$s.domain,
            kernel: &$s.kernel,
        }
    }};
}

/// The fraction by which a step may exceed the CFL step to land on an output time. Output
/// times a whole number of steps apart leave a last gap a rounding error above one step
/// (2e-3 s + 1e-17 s); halving it gave two half steps, whose pressure field (the hydrostatic
/// column's, at the output times) was 16 to 31 % off instead of 0.5 to 2 %.
pub const LANDING_STRETCH: f64 = 1e-6;

/// Solver settings (SI units).
#[derive(Clone, Copy, Debug)]
pub struct SolverParams {
    /// Kernel function.
    pub kernel: KernelKind,
    /// Particle radius r \[m\]; lattice spacing 2r, support radius 4r.
    pub particle_radius: f64,
    /// CFL factor lambda: dt = lambda * 2r / v_max [-].
    pub cfl_factor: f64,
    /// Lower bound of the time step \[s\].
    pub dt_min: f64,
    /// Upper bound of the time step \[s\].
    pub dt_max: f64,
    /// First time step \[s\] (None: from the CFL condition).
    pub dt_initial: Option<f64>,
    /// Fixed time step \[s\] overriding the CFL control (benchmarks).
    pub dt_fixed: Option<f64>,
    /// DFSPH tolerances and iteration bounds.
    pub dfsph: DfsphParams,
    /// Whether the divergence-free solve runs.
    pub divergence_solver: bool,
    /// Whether kernel gradients are renormalised (scalar Bonet & Lok 1999 correction).
    pub gradient_correction: bool,
    /// Steps between Z-order reorderings.
    pub reorder_interval: u32,
    /// Gravitational acceleration [m/s^2].
    pub gravity: Vec3,
}

/// Wall particles to build a [`BoundarySet`] from.
#[derive(Clone, Debug, Default)]
pub struct WallParticles {
    /// Positions \[m\].
    pub x: Vec<Vec3>,
    /// Wall index of each particle.
    pub wall: Vec<u16>,
    /// Volume [m^3] of each, or None for the Akinci 2012 volume.
    pub volume: Vec<Option<f64>>,
}

impl WallParticles {
    /// Appends the particles of wall `wall`; `akinci` replaces their lattice volumes by
    /// Akinci volumes.
    pub fn push(&mut self, wall: u16, sample: crate::sampling::WallSample, akinci: bool) {
        self.wall.extend(std::iter::repeat_n(wall, sample.x.len()));
        self.volume.extend(
            sample
                .volume
                .iter()
                .map(|&v| if akinci { None } else { Some(v) }),
        );
        if self.x.is_empty() {
            self.x = sample.x;
        } else {
            self.x.extend(sample.x);
        }
    }
}

/// What one step did.
#[derive(Clone, Debug, Default)]
pub struct StepInfo {
    /// Time step taken \[s\].
    pub dt: f64,
    /// Whether the CFL step fell below dt_min and was clamped.
    pub dt_clamped: bool,
    /// Constant-density solve.
    pub density: SolveInfo,
    /// Divergence-free solve.
    pub divergence: SolveInfo,
    /// Reports of the stages, in pipeline order.
    pub stages: Vec<(&'static str, StageReport)>,
}

/// Wall-clock seconds spent per phase (for `time_<phase>` metrics; never asserted on).
#[derive(Clone, Debug, Default)]
pub struct PhaseTimes {
    pub neighbour_search: f64,
    pub density: f64,
    pub divergence_solve: f64,
    pub density_solve: f64,
    pub other: f64,
    /// Per stage name.
    pub stages: Vec<(&'static str, f64)>,
}

impl PhaseTimes {
    /// (name, seconds) pairs in a fixed order.
    pub fn entries(&self) -> Vec<(String, f64)> {
        let mut v = vec![
            ("neighbour_search".to_string(), self.neighbour_search),
            ("density".to_string(), self.density),
            ("divergence_solve".to_string(), self.divergence_solve),
            ("density_solve".to_string(), self.density_solve),
            ("other".to_string(), self.other),
        ];
        v.extend(self.stages.iter().map(|(n, t)| (n.to_string(), *t)));
        v
    }

    /// Zeroes every time, keeping the stage entries.
    pub fn reset(&mut self) {
        let stages = std::mem::take(&mut self.stages);
        *self = Self::default();
        self.stages = stages.into_iter().map(|(n, _)| (n, 0.0)).collect();
    }
}

/// The SPH solver: particles, walls, models and the clock.
pub struct Solver {
    params: SolverParams,
    kernel: Kernel,
    domain: Domain,
    spec: GridSpec,
    /// Dynamic particles.
    pub particles: ParticleSet,
    /// Static walls.
    pub boundary: BoundarySet,
    /// Thermal state of the wall particles that are discretized substrates (heat cases).
    pub substrate: Option<crate::substrate::SubstrateHeat>,
    neighbours: Neighbours,
    stages: Vec<Box<dyn Stage>>,
    scratch: dfsph::Scratch,
    accel: Vec<Vec3>,
    /// The stages' shared vector buffers.
    stage_scratch: crate::scratch::Vec3Pool,
    permute_scratch: PermuteScratch,
    perm: Vec<u32>,
    time: f64,
    steps: u64,
    last_dt: Option<f64>,
    /// Particles were added since the last search (the old grid's order is stale).
    grown: bool,
    /// The order the next reorder uses instead of the last search's grid (set when a
    /// checkpoint is restored, which holds no grid; cleared by the next search).
    pending_order: Option<Vec<u32>>,
    /// Fluid particles that have left the domain so far.
    pub escaped: usize,
    /// Accumulated wall time per phase.
    pub times: PhaseTimes,
    /// A particle id to trace: after every solve and stage of every step, its state goes to
    /// stderr (blow-up diagnosis; `SPLAT_TRACE_ID` in `splat run`). None: silent.
    pub trace: Option<u32>,
}

impl Solver {
    /// A solver over `particles` inside `domain`, with the wall particles of `walls`.
    pub fn new(
        params: SolverParams,
        domain: Domain,
        particles: ParticleSet,
        walls: WallParticles,
    ) -> Result<Self, SolverError> {
        let h = 4.0 * params.particle_radius;
        let kernel = Kernel::new(params.kernel, h);
        let spec = GridSpec::new(&domain, h).map_err(SolverError::Setup)?;
        let boundary = BoundarySet::new(walls.x, walls.wall, walls.volume, &spec, &domain, &kernel);
        let mut s = Self {
            params,
            kernel,
            domain,
            spec,
            particles,
            boundary,
            substrate: None,
            neighbours: Neighbours::default(),
            stages: Vec::new(),
            scratch: dfsph::Scratch::default(),
            accel: Vec::new(),
            stage_scratch: Default::default(),
            permute_scratch: PermuteScratch::default(),
            perm: Vec::new(),
            time: 0.0,
            steps: 0,
            last_dt: None,
            grown: false,
            pending_order: None,
            escaped: 0,
            times: PhaseTimes::default(),
            trace: None,
        };
        // Exact capacities: arrays grown by pushes hold up to twice their particles.
        s.particles.shrink_to_fit();
        s.reorder();
        s.refresh();
        Ok(s)
    }

    /// Adds fluid particles between steps (a droplet released later): they join the next
    /// step's search and reordering. Their temperature and enthalpy are the caller's to set
    /// (the last `count` particles).
    pub fn add_fluid(
        &mut self,
        x: &[Vec3],
        v: Vec3,
        rest_volume: f64,
        rest_density: f64,
        material: u16,
    ) {
        self.particles.reserve_exact(x.len());
        for &xi in x {
            self.particles
                .push_fluid(xi, v, rest_volume, rest_density, material);
        }
        self.grown = true;
        // The next step searches afresh (the first step of a solver does not).
        if self.steps == 0 {
            self.reorder();
            self.refresh();
        }
    }

    /// Adds a model stage; stages of one slot run in the order they were added.
    pub fn add_stage(&mut self, stage: Box<dyn Stage>) {
        self.times.stages.push((stage.name(), 0.0));
        self.stages.push(stage);
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The kernel.
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// The domain.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The parameters.
    pub fn params(&self) -> &SolverParams {
        &self.params
    }

    /// Current neighbour lists.
    pub fn neighbours(&self) -> &Neighbours {
        &self.neighbours
    }

    /// Bytes held by the solver's buffers (particles, walls, substrate, lists, stages' scratch).
    pub fn heap_bytes(&self) -> usize {
        let n = self.particles.x.capacity();
        // Particle fields (x, v; nine reals; material, phase, id, grip) and the
        // permutation's narrow scratch (its wide buffers are lent: see `reorder`).
        n * (2 * 24 + 9 * 8 + 2 + 1 + 4 + 1 + 2 + 1 + 4 + 1)
            + self.boundary.heap_bytes()
            + self.neighbours.heap_bytes()
            + (self.scratch.alpha.capacity() * 2 + self.accel.capacity() * 3) * 8
            + self.substrate.as_ref().map_or(0, |s| s.heap_bytes())
            + self.stage_scratch.heap_bytes()
            + self.stages.iter().map(|s| s.heap_bytes()).sum::<usize>()
    }

    /// The next reorder's order from the last search's grid: its particles in Z-order
    /// (escaped ones last), then the parked tail it did not cover.
    fn search_order(&self) -> impl Iterator<Item = u32> + '_ {
        let searched = self.neighbours.searched() as u32;
        let n = self.particles.len() as u32;
        self.neighbours.grid().z_order().chain(searched..n)
    }

    /// Reorders particles along the Z-order curve of their cells, using the order of the
    /// last neighbour search (a step old, so nearly sorted, and no second grid is needed).
    /// Escaped particles go last and out of every model ([`ParticleSet::live`]).
    fn reorder(&mut self) {
        let pending = self.pending_order.take();
        if let (Some(order), false) = (pending, self.grown) {
            self.perm = order;
        } else if self.neighbours.grid().cells() == 0 || self.grown {
            self.grown = false;
            let mut grid = crate::neighbour::CellGrid::default();
            let phase = &self.particles.phase;
            grid.build_parked(&self.spec, &self.particles.x, |i| {
                phase[i] == Phase::Escaped
            });
            self.perm.clear();
            crate::buffer::reserve_for(&mut self.perm, self.particles.len());
            self.perm.extend(grid.z_order());
        } else {
            let mut perm = std::mem::take(&mut self.perm);
            perm.clear();
            crate::buffer::reserve_for(&mut perm, self.particles.len());
            perm.extend(self.search_order());
            self.perm = perm;
        }
        // The permutation's two widest scratch buffers are lent by buffers that are dead
        // here: the accelerations (reset before the Force slot) and the kernel sums (the
        // search that follows every reorder recomputes them). 32 B a particle less held.
        let s = &mut self.permute_scratch;
        std::mem::swap(&mut s.v3, &mut self.accel);
        std::mem::swap(&mut s.f, &mut self.neighbours.kernel_sum);
        self.particles.permute(&self.perm, s);
        std::mem::swap(&mut s.v3, &mut self.accel);
        std::mem::swap(&mut s.f, &mut self.neighbours.kernel_sum);
        self.particles.park_escaped_tail();
        let live = self.particles.live();
        self.neighbours.permute_rigid_shares(&self.perm[..live]);
    }

    /// Neighbour search, densities and DFSPH factors for the current positions.
    fn refresh(&mut self) {
        self.pending_order = None;
        let t0 = Instant::now();
        let p = &self.particles;
        let live = p.live();
        self.neighbours.search(
            &self.spec,
            &self.domain,
            &self.kernel,
            &p.x[..live],
            &p.phase[..live],
            &p.id[..live],
            &p.rest_volume[..live],
            &self.boundary.volume,
            self.boundary.grid(),
        );
        let t1 = Instant::now();
        self.scratch.resize(live);
        {
            let view = view!(self);
            dfsph::compute_density(
                &view,
                &self.particles.rest_density[..live],
                &mut self.particles.density[..live],
            );
        }
        if self.params.gradient_correction {
            let p = &self.particles;
            gradient_correction_bonet1999::renormalise(
                &mut self.neighbours,
                &p.phase[..live],
                &p.density[..live],
                &p.rest_density[..live],
            );
        }
        // The volume gradient lives with the lists it was summed over (CSF reads it).
        let mut gradient = std::mem::take(&mut self.neighbours.volume_gradient);
        crate::buffer::resize_exact(&mut gradient, live, Vec3::zeros());
        let view = view!(self);
        dfsph::compute_factor(&view, &mut self.scratch.alpha, &mut gradient);
        self.neighbours.volume_gradient = gradient;
        self.times.neighbour_search += (t1 - t0).as_secs_f64();
        self.times.density += t1.elapsed().as_secs_f64();
    }

    /// The time step the CFL condition allows now, clamped to [dt_min, dt_max], and whether
    /// it was clamped from below.
    fn choose_dt(&self) -> (f64, bool) {
        if let Some(dt) = self.params.dt_fixed {
            return (dt, false);
        }
        if let (Some(dt), None) = (self.params.dt_initial, self.last_dt) {
            return (dt, false);
        }
        let p = &self.particles;
        let vmax = par::max(p.len(), |i| {
            if p.phase[i] == Phase::Fluid {
                p.v[i].norm()
            } else {
                0.0
            }
        });
        // Include the velocity gravity adds over one step so a fluid at rest does not take
        // dt_max blindly.
        let prev = self.last_dt.unwrap_or(self.params.dt_max);
        let v = vmax.max(0.0) + self.params.gravity.norm() * prev;
        let mut dt = if v > 0.0 {
            self.params.cfl_factor * 2.0 * self.params.particle_radius / v
        } else {
            self.params.dt_max
        };
        let spacing = 2.0 * self.params.particle_radius;
        for stage in &self.stages {
            if let Some(limit) = stage.max_time_step(spacing) {
                dt = dt.min(limit);
            }
        }
        dt = dt.min(self.params.dt_max);
        if dt < self.params.dt_min {
            (self.params.dt_min, true)
        } else {
            (dt, false)
        }
    }

    /// Advances one time step.
    pub fn step(&mut self) -> Result<StepInfo, SolverError> {
        self.step_capped(f64::INFINITY)
    }

    /// Advances one time step no longer than `cap` \[s\] (to land on output times).
    pub fn step_capped(&mut self, cap: f64) -> Result<StepInfo, SolverError> {
        let mut info = StepInfo::default();
        if self.steps > 0 {
            if self
                .steps
                .is_multiple_of(self.params.reorder_interval as u64)
            {
                let t = Instant::now();
                self.reorder();
                self.times.neighbour_search += t.elapsed().as_secs_f64();
            }
            self.refresh();
        }
        let (dt, clamped) = self.choose_dt();
        // Land on `cap` without a sliver of a step: where the step would leave less than one
        // step before `cap`, take half the gap. A sliver (4e-12 s after 3e-9 s steps) makes
        // the density solve remove its error within it, kicking at e h / dt. A gap a rounding
        // error above one step is taken whole (LANDING_STRETCH), not as two half steps.
        let dt = if cap <= dt * (1.0 + LANDING_STRETCH) {
            cap
        } else if cap < 2.0 * dt {
            0.5 * cap
        } else {
            dt
        };
        let dt = dt.max(self.params.dt_min);
        let warm = dfsph::warm_scale(self.last_dt, dt);
        // Escaped particles past `live` take no part in the step.
        let live = self.particles.live();
        info.dt = dt;
        info.dt_clamped = clamped;

        if self.params.divergence_solver {
            let t = Instant::now();
            let view = view!(self);
            info.divergence = dfsph::divergence_solve(
                &view,
                &self.params.dfsph,
                dt,
                warm,
                &self.particles.density[..live],
                &self.particles.rest_density[..live],
                &mut self.particles.v[..live],
                &mut self.particles.kappa_v[..live],
                &mut self.scratch,
            );
            self.times.divergence_solve += t.elapsed().as_secs_f64();
            self.trace_point("divergence_solve", dt);
        }

        self.accel.clear();
        crate::buffer::resize_exact(&mut self.accel, live, self.params.gravity);
        self.run_stages(Slot::Force, dt, &mut info)?;
        let t_pred = Instant::now();
        {
            let p = &mut self.particles;
            let accel = &self.accel;
            let phase = &p.phase;
            par::for_each(&mut p.v[..live], |i, v| {
                if phase[i] == Phase::Fluid {
                    *v += accel[i] * dt;
                }
            });
        }
        self.times.other += t_pred.elapsed().as_secs_f64();
        self.trace_point("forces", dt);
        self.run_stages(Slot::Velocity, dt, &mut info)?;

        let t = Instant::now();
        {
            let view = view!(self);
            info.density = dfsph::density_solve(
                &view,
                &self.params.dfsph,
                dt,
                warm,
                &self.particles.density[..live],
                &self.particles.rest_density[..live],
                &mut self.particles.v[..live],
                &mut self.particles.kappa[..live],
                &mut self.scratch,
            );
            let p = &mut self.particles;
            // Both solves kick the velocity with the same operator within this step, so the
            // step's pressure is the sum of their stiffnesses.
            let (kappa, kappa_v) = (&p.kappa, &p.kappa_v);
            let (density, rho0) = (&p.density, &p.rest_density);
            par::for_each(&mut p.pressure[..live], |i, pr| {
                *pr = (kappa[i] + kappa_v[i]) * density[i] * density[i] / rho0[i]
            });
        }
        self.times.density_solve += t.elapsed().as_secs_f64();
        self.trace_point("density_solve", dt);

        let t = Instant::now();
        {
            let p = &mut self.particles;
            let (v, phase, domain) = (&p.v, &p.phase, &self.domain);
            par::for_each(&mut p.x[..live], |i, x| {
                if phase[i] == Phase::Fluid {
                    *x += v[i] * dt;
                    domain.wrap(x);
                }
            });
            // Fluid that left the domain stops there and leaves the simulation: splash
            // flying off at several hundred m/s would otherwise set every later time step.
            for i in 0..live {
                if p.phase[i] == Phase::Fluid && !self.domain.contains(&p.x[i]) {
                    p.phase[i] = Phase::Escaped;
                    p.v[i] = Vec3::zeros();
                    self.escaped += 1;
                }
            }
        }
        self.times.other += t.elapsed().as_secs_f64();
        self.trace_point("advect", dt);
        self.run_stages(Slot::PostStep, dt, &mut info)?;

        self.time += dt;
        self.steps += 1;
        self.last_dt = Some(dt);
        Ok(info)
    }

    fn run_stages(&mut self, slot: Slot, dt: f64, info: &mut StepInfo) -> Result<(), SolverError> {
        for k in 0..self.stages.len() {
            let stage = &mut self.stages[k];
            if stage.slot() != slot {
                continue;
            }
            let t = Instant::now();
            let mut ctx = StageContext {
                particles: &mut self.particles,
                accel: &mut self.accel,
                boundary: &self.boundary,
                substrate: self.substrate.as_mut(),
                neighbours: &self.neighbours,
                kernel: &self.kernel,
                domain: &self.domain,
                scratch: &mut self.stage_scratch,
                dt,
                time: self.time,
            };
            let report = stage.apply(&mut ctx)?;
            info.stages.push((stage.name(), report));
            self.times.stages[k].1 += t.elapsed().as_secs_f64();
            if self.trace.is_some() {
                let name = self.stages[k].name();
                self.trace_point(name, dt);
            }
        }
        Ok(())
    }

    /// Prints the traced particle's state after `what` (see [`Solver::trace`]).
    fn trace_point(&self, what: &str, dt: f64) {
        let Some(id) = self.trace else { return };
        let p = &self.particles;
        let Some(i) = p.id.iter().position(|&k| k == id) else {
            return;
        };
        let (x, v) = (p.x[i], p.v[i]);
        // Parked particles past the search have no lists.
        let nb = &self.neighbours;
        let counts = if i < nb.searched() {
            (nb.fluid.count(i), nb.boundary.count(i))
        } else {
            (0, 0)
        };
        eprintln!(
            "trace step {} t {:e} dt {:e} {what}: id {id} index {i} {:?} x ({:e}, {:e}, {:e}) \
             v ({:e}, {:e}, {:e}) |v| {:e} rho {:e} kappa {:e} kappa_v {:e} alpha {:e} \
             neighbours {} + {} boundary T {:e}",
            self.steps,
            self.time,
            dt,
            p.phase[i],
            x.x,
            x.y,
            x.z,
            v.x,
            v.y,
            v.z,
            v.norm(),
            p.density[i],
            p.kappa[i],
            p.kappa_v[i],
            self.scratch.alpha.get(i).copied().unwrap_or(f64::NAN),
            counts.0,
            counts.1,
            p.temperature[i],
        );
    }
}
