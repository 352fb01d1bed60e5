//! `splat run`: drives the solver over a case and writes metrics, series and frames.

use crate::RunError;
use crate::analysis;
use crate::case::{Analysis, Case, Level};
use crate::io::atomic::write_atomic;
use crate::io::vtk::{Field, FieldData, PvdEntry, write_pvd, write_vtu};
use splat_solver::pipeline::Solver;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of one run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Resolution level.
    pub level: Level,
    /// Output directory.
    pub out: PathBuf,
    /// Write VTU frames (off for quick checks).
    pub frames: bool,
    /// Report progress on stderr (`splat reproduce`).
    pub progress: Option<Progress>,
    /// Replace the outputs of an earlier run in `out` (else such a folder is refused).
    pub force: bool,
}

/// The files and folders a run writes into its output folder.
const OUTPUTS: [&str; 10] = [
    "metrics.json",
    "series.csv",
    "profiles.csv",
    "snapshots.csv",
    "voids.csv",
    "boundary.vtu",
    "frames.pvd",
    "substrate.pvd",
    "frames",
    "substrate",
];

/// Refuses a folder holding another run's outputs unless `force`, in which case they are
/// removed first (so no stale frame of a longer run survives).
fn prepare_out(out: &Path, force: bool) -> Result<(), RunError> {
    let present: Vec<&str> = OUTPUTS
        .iter()
        .copied()
        .filter(|f| out.join(f).exists())
        .collect();
    if present.is_empty() {
        return Ok(());
    }
    if !force {
        return Err(RunError::Setup(format!(
            "{}: holds the outputs of another run ({}); pass --force to replace them",
            out.display(),
            present.join(", ")
        )));
    }
    for f in present {
        let p = out.join(f);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        r.map_err(|e| RunError::io(&p, e))?;
    }
    Ok(())
}

/// Progress reporting of a run: a bar redrawn in place on a terminal, else a plain line
/// every tenth of the simulated time.
#[derive(Clone, Debug)]
pub struct Progress {
    name: String,
    terminal: bool,
}

impl Progress {
    /// Progress of the case `name` on stderr.
    pub fn new(name: &str) -> Self {
        use std::io::IsTerminal;
        Self {
            name: name.to_string(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    /// Reports simulated time `t` of `end` after `steps` steps and `secs` of wall time;
    /// `last` is the tenth last reported (plain lines), updated.
    fn report(&self, t: f64, end: f64, steps: u64, secs: f64, last: &mut i64) {
        let f = (t / end).clamp(0.0, 1.0);
        let rate = if secs > 0.0 { steps as f64 / secs } else { 0.0 };
        let eta = if f > 0.0 {
            format!("{:.0} s", secs * (1.0 - f) / f)
        } else {
            "?".to_string()
        };
        let text = format!(
            "{}: t = {t:.3e} / {end:.3e} s ({:.0} %), {steps} steps, {rate:.0} steps/s, ETA {eta}",
            self.name,
            100.0 * f
        );
        if self.terminal {
            let width = 30;
            let done = (f * width as f64) as usize;
            eprint!(
                "\r[{}{}] {text}",
                "#".repeat(done),
                " ".repeat(width - done)
            );
            if f >= 1.0 {
                eprintln!();
            }
        } else {
            let tenth = (10.0 * f).floor() as i64;
            if tenth > *last {
                *last = tenth;
                eprintln!("{text}");
            }
        }
    }
}

/// What a finished run reports.
pub struct RunSummary {
    /// Flat metrics, also in `metrics.json`.
    pub metrics: BTreeMap<String, f64>,
}

/// Series columns: one row per output time.
struct Series {
    header: Vec<&'static str>,
    text: String,
}

impl Series {
    fn row(&mut self, values: &[f64]) {
        let cells: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
        let _ = writeln!(self.text, "{}", cells.join(","));
    }
}

/// Runs `case` to its end time, writing outputs into `opts.out` (created if needed).
pub fn run(case: &Case, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let wall = Instant::now();
    let mut solver = crate::scene::build(case, opts.level)?;
    prepare_out(&opts.out, opts.force)?;
    let frames_dir = opts.out.join("frames");
    std::fs::create_dir_all(&frames_dir).map_err(|e| RunError::io(&frames_dir, e))?;
    write_boundary(&solver, &opts.out.join("boundary.vtu"))?;

    let g = nalgebra::Vector3::from(case.physics.gravity).norm();
    let column = analysis::Column::of(case);
    let mut header = vec![
        "t",
        "steps",
        "dt",
        "kinetic_energy",
        "avg_density_error",
        "max_density_error",
        "pressure_iterations",
        "divergence_iterations",
        "viscosity_iterations",
        "viscosity_residual",
    ];
    let heat = case.materials.iter().any(|m| m.has_thermal());
    if heat {
        header.extend([
            "heat_substeps",
            "wall_heat",
            "total_enthalpy",
            "temperature_min",
            "temperature_max",
        ]);
    }
    let enthalpy_0 = total_enthalpy(&solver);
    let substrate = solver.substrate.is_some();
    let substrate_h0 = solver
        .substrate
        .as_ref()
        .map_or(0.0, |s| s.total_enthalpy());
    if substrate {
        header.extend(["substrate_temperature_max", "substrate_heat"]);
    }
    let solidification = case.physics.solidification;
    if solidification {
        header.push("solid_fraction");
    }
    let mut substrate_t_max: f64 = 0.0;
    let mut interface_t_max: f64 = 0.0;
    let substrate_dir = opts.out.join("substrate");
    if substrate && opts.frames {
        std::fs::create_dir_all(&substrate_dir).map_err(|e| RunError::io(&substrate_dir, e))?;
    }
    let mut wall_heat = 0.0;
    // Enthalpy brought in by bodies released during the run [J].
    let mut injected = 0.0;
    let conduction = analysis::Conduction1d::of(case);
    let stefan = analysis::Stefan::of(case);
    // Largest relative front error over the output times of the run's second half.
    let mut stefan_worst: f64 = 0.0;
    let contact = analysis::ContactTemperature::of(case);
    match case.analysis {
        Some(Analysis::Conduction1d { .. }) => header.push("conduction_error"),
        Some(Analysis::Stefan { .. }) => header.extend(["stefan_front", "stefan_front_exact"]),
        Some(Analysis::ContactTemperature { .. }) => header.push("contact_temperature"),
        Some(Analysis::Hydrostatic { .. }) => header.extend(["pressure_error", "max_velocity"]),
        Some(Analysis::DamBreak {}) => header.push("front_x"),
        Some(Analysis::Poiseuille { .. }) => header.push("poiseuille_error"),
        Some(Analysis::Sphericity {}) => header.push("sphericity"),
        Some(Analysis::Spread { .. }) => header.extend(["spread_factor", "deposit_spread_factor"]),
        Some(Analysis::OscillatingDroplet {}) => header.push("deformation"),
        None => {}
    }
    // The splat over the output times.
    let mut spread = match &case.analysis {
        Some(Analysis::Spread {
            diameter,
            surface_z,
            profile_times,
        }) => Some(crate::metrics::SpreadTracker::new(
            case,
            *diameter,
            *surface_z,
            2.0 * case.particle_radius(opts.level)?,
            profile_times,
        )),
        _ => None,
    };
    // Turning points of the deformation, with a tenth of the initial one as hysteresis.
    let d0 = analysis::deformation(&solver);
    let mut turning = analysis::TurningPoints::new(0.1 * d0.abs());
    turning.add(solver.time(), d0);
    let nu = kinematic_viscosities(case);
    let g_x = case.physics.gravity[0];
    let mut series = Series {
        text: header.join(",") + "\n",
        header,
    };
    let mut pvd = Vec::new();
    let mut run_stats = StepStats::default();
    let mut max_density_error: f64 = 0.0;
    let mut last = StepStats::default();
    let mut settle_max_v: f64 = 0.0;
    let mut settled = analysis::HydrostaticProfile::default();

    // Bodies still to be released, in release order.
    let r = case.particle_radius(opts.level)?;
    let mut pending: Vec<usize> = (0..case.fluid.len())
        .filter(|&k| case.fluid[k].release_time() > 0.0)
        .collect();
    pending.sort_by(|&a, &b| {
        case.fluid[a]
            .release_time()
            .total_cmp(&case.fluid[b].release_time())
    });
    let mut next_out = 0.0;
    let mut frame = 0usize;
    let mut reported = -1i64;
    let eps = 1e-9 * case.end_time;
    loop {
        let t = solver.time();
        if t >= next_out - eps {
            let compression = analysis::max_compression(&solver);
            max_density_error = max_density_error.max(compression);
            let mut row = vec![
                t,
                solver.steps() as f64,
                last.dt,
                solver.particles.kinetic_energy(),
                last.avg_density_error,
                compression,
                last.mean_pressure(),
                last.mean_divergence(),
                last.mean_viscosity(),
                last.viscosity_residual,
            ];
            if heat {
                let temp = &solver.particles.temperature;
                row.extend([
                    last.mean_heat_substeps(),
                    wall_heat,
                    total_enthalpy(&solver),
                    temp.iter().copied().fold(f64::INFINITY, f64::min),
                    temp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ]);
            }
            if let Some(sub) = &solver.substrate {
                let t_max = (0..sub.substrate.len())
                    .filter(|&k| sub.conducts(k))
                    .map(|k| sub.temperature[k])
                    .fold(f64::NEG_INFINITY, f64::max);
                substrate_t_max = substrate_t_max.max(t_max);
                interface_t_max =
                    interface_t_max.max(analysis::interface_temperature(&solver, case));
                row.extend([t_max, sub.total_enthalpy() - substrate_h0]);
            }
            if solidification {
                row.push(analysis::solid_fraction(&solver));
            }
            match case.analysis {
                Some(Analysis::Conduction1d { .. }) => {
                    row.push(conduction.as_ref().map_or(f64::NAN, |c| c.error(&solver)))
                }
                Some(Analysis::Stefan { .. }) => match &stefan {
                    Some(s) => {
                        let (front, exact) = (s.front(&solver), s.exact(t));
                        if t >= 0.5 * case.end_time - eps {
                            stefan_worst = stefan_worst.max((front / exact - 1.0).abs());
                        }
                        row.extend([front, exact])
                    }
                    None => row.extend([f64::NAN, f64::NAN]),
                },
                Some(Analysis::ContactTemperature { .. }) => {
                    row.push(contact.as_ref().map_or(f64::NAN, |c| c.measured(&solver)))
                }
                Some(Analysis::Hydrostatic { .. }) => row.extend([
                    analysis::hydrostatic_pressure_error(&solver, &column, g),
                    analysis::max_speed(&solver),
                ]),
                Some(Analysis::DamBreak {}) => row.push(analysis::front_x(&solver)),
                Some(Analysis::Poiseuille { channel }) => {
                    row.push(analysis::poiseuille_error(&solver, channel, g_x, &nu))
                }
                Some(Analysis::Sphericity {}) => row.push(analysis::sphericity(&solver)),
                Some(Analysis::Spread { .. }) => {
                    let tracker = spread.as_mut().expect("spread analysis has a tracker");
                    row.extend(tracker.sample(&solver, t))
                }
                Some(Analysis::OscillatingDroplet {}) => row.push(analysis::deformation(&solver)),
                None => {}
            }
            assert_eq!(
                row.len(),
                series.header.len(),
                "series row and header differ"
            );
            series.row(&row);
            if let Some(p) = &opts.progress {
                let secs = wall.elapsed().as_secs_f64();
                p.report(t, case.end_time, solver.steps(), secs, &mut reported);
            }
            if opts.frames {
                let name = format!("{frame:05}.vtu");
                write_frame(&solver, &frames_dir.join(&name), heat)?;
                if substrate {
                    write_substrate(&solver, &substrate_dir.join(&name))?;
                }
                pvd.push(PvdEntry {
                    time: t,
                    file: format!("frames/{name}"),
                });
            }
            frame += 1;
            last = StepStats::default();
            next_out = frame as f64 * case.output_interval;
        }
        if t >= case.end_time - eps {
            break;
        }
        // Bodies released by now join before the step.
        while let Some(&k) = pending.first() {
            if case.fluid[k].release_time() > t + eps {
                break;
            }
            pending.remove(0);
            injected += release(case, &mut solver, k, r)?;
        }
        let cap = next_out.min(case.end_time) - t;
        let info = solver
            .step_capped(cap)
            .map_err(|e| RunError::Solver(e.to_string()))?;
        crate::diagnose::check(&solver, &info).map_err(RunError::Solver)?;
        last.add(&info);
        run_stats.add(&info);
        wall_heat += info.stages.iter().map(|(_, r)| r.wall_heat).sum::<f64>();
        if let Some(Analysis::OscillatingDroplet {}) = case.analysis {
            turning.add(solver.time(), analysis::deformation(&solver));
        }
        if let Some(Analysis::Hydrostatic { settle_time }) = case.analysis {
            // Every step of the settled period counts, not only output times.
            if solver.time() >= settle_time - eps {
                settle_max_v = settle_max_v.max(analysis::max_speed(&solver));
                settled.add(&solver, &column, g);
            }
        }
    }

    let mut metrics = BTreeMap::new();
    let nf = solver.particles.len();
    metrics.insert("particles".into(), (nf + solver.boundary.len()) as f64);
    metrics.insert("fluid_particles".into(), nf as f64);
    let substrate_count = solver.substrate.as_ref().map_or(0, |s| s.count());
    metrics.insert(
        "boundary_particles".into(),
        (solver.boundary.len() - substrate_count) as f64,
    );
    metrics.insert("steps".into(), solver.steps() as f64);
    metrics.insert("particle_radius".into(), solver.params().particle_radius);
    metrics.insert("sim_time".into(), solver.time());
    metrics.insert("max_density_error".into(), max_density_error);
    metrics.insert("pressure_iterations_mean".into(), run_stats.mean_pressure());
    metrics.insert(
        "divergence_iterations_mean".into(),
        run_stats.mean_divergence(),
    );
    metrics.insert("unconverged_steps".into(), run_stats.unconverged as f64);
    metrics.insert("escaped_particles".into(), solver.escaped as f64);
    metrics.insert("dt_clamped_steps".into(), run_stats.clamped as f64);
    if solidification {
        metrics.insert("solid_fraction".into(), analysis::solid_fraction(&solver));
    }
    if let Some(sub) = &solver.substrate {
        metrics.insert("substrate_particles".into(), sub.count() as f64);
        metrics.insert("substrate_temperature_max".into(), substrate_t_max);
        metrics.insert("max_interface_temperature".into(), interface_t_max);
        metrics.insert("substrate_heat".into(), sub.total_enthalpy() - substrate_h0);
    }
    if heat {
        metrics.insert("heat_substeps_mean".into(), run_stats.mean_heat_substeps());
        metrics.insert("wall_heat".into(), wall_heat);
        // Energy account: enthalpy now plus heat given to held walls against the start and
        // what released bodies brought.
        let balance = total_enthalpy(&solver) + wall_heat - enthalpy_0 - injected;
        metrics.insert(
            "enthalpy_balance_error".into(),
            (balance / enthalpy_0).abs(),
        );
    }
    match case.analysis {
        Some(Analysis::Stefan { .. }) => {
            let s = stefan
                .as_ref()
                .expect("validated: material file and held wall");
            let (front, exact) = (s.front(&solver), s.exact(solver.time()));
            metrics.insert("stefan_front".into(), front);
            metrics.insert("stefan_front_exact".into(), exact);
            metrics.insert("stefan_front_error_end".into(), (front / exact - 1.0).abs());
            metrics.insert("stefan_front_error".into(), stefan_worst);
            metrics.insert("stefan_number".into(), s.stefan_number);
        }
        Some(Analysis::ContactTemperature { .. }) => {
            let c = contact.as_ref().expect("validated: constant properties");
            metrics.insert("contact_temperature".into(), c.measured(&solver));
            metrics.insert("contact_temperature_exact".into(), c.exact);
            metrics.insert("contact_temperature_error".into(), c.error(&solver));
        }
        Some(Analysis::Conduction1d { .. }) => {
            // The case studies its own convergence: the same case at 2 and 4 times r.
            let c = conduction.as_ref().expect("validated: two held walls");
            let fine = c.error(&solver);
            let e2 = c.error(&rerun_at(case, opts.level, 2.0)?);
            let e4 = c.error(&rerun_at(case, opts.level, 4.0)?);
            metrics.insert("conduction_error".into(), fine);
            metrics.insert("conduction_error_2r".into(), e2);
            metrics.insert("conduction_error_4r".into(), e4);
            metrics.insert("conduction_order".into(), (e2 / fine).log2());
            metrics.insert("conduction_order_coarse".into(), (e4 / e2).log2());
        }
        Some(Analysis::Hydrostatic { .. }) => {
            metrics.insert("hydrostatic_pressure_error".into(), settled.error());
            metrics.insert("max_velocity".into(), settle_max_v);
        }
        Some(Analysis::DamBreak {}) => {
            metrics.insert("front_x".into(), analysis::front_x(&solver));
        }
        Some(Analysis::Sphericity {}) => {
            metrics.insert("sphericity".into(), analysis::sphericity(&solver));
        }
        Some(Analysis::Spread { .. }) => {
            if let Some(tracker) = &mut spread {
                tracker.finish(&solver, &mut metrics);
                tracker.snapshot_end(&solver);
                if !tracker.profiles.is_empty() {
                    write_profiles(&opts.out.join("profiles.csv"), &tracker.profiles)?;
                }
                write_snapshots(&opts.out.join("snapshots.csv"), &tracker.snapshots)?;
                if !tracker.voids.is_empty() {
                    let mut text = String::from("x,y,z\n");
                    for v in &tracker.voids {
                        text.push_str(&format!("{:e},{:e},{:e}\n", v[0], v[1], v[2]));
                    }
                    let path = opts.out.join("voids.csv");
                    write_atomic(&path, text.as_bytes()).map_err(|e| RunError::io(&path, e))?;
                }
            }
        }
        Some(Analysis::OscillatingDroplet {}) => {
            let m = &case.materials[0];
            let volume: f64 = solver.particles.rest_volume.iter().sum();
            let r = (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt();
            let rayleigh = 2.0
                * std::f64::consts::PI
                * (m.density * r.powi(3) / (8.0 * m.surface_tension)).sqrt();
            metrics.insert("oscillation_period_rayleigh".into(), rayleigh);
            metrics.insert(
                "oscillation_turning_points".into(),
                turning.times.len() as f64,
            );
            for (k, t) in turning.times.iter().enumerate().take(3) {
                metrics.insert(format!("oscillation_turning_point_{k}"), *t);
            }
            if let Some(t) = turning.period() {
                metrics.insert("oscillation_period".into(), t);
                metrics.insert(
                    "oscillation_period_error".into(),
                    (t / rayleigh - 1.0).abs(),
                );
            }
        }
        Some(Analysis::Poiseuille { channel }) => {
            // The case studies its own convergence: the same case at twice the radius.
            let fine = analysis::poiseuille_error(&solver, channel, g_x, &nu);
            let coarse = rerun_at(case, opts.level, 2.0)?;
            let coarse_err = analysis::poiseuille_error(&coarse, channel, g_x, &nu);
            metrics.insert("poiseuille_error".into(), fine);
            metrics.insert("poiseuille_error_coarse".into(), coarse_err);
            metrics.insert("poiseuille_order".into(), (coarse_err / fine).log2());
        }
        None => {}
    }
    for (name, secs) in solver.times.entries() {
        metrics.insert(format!("time_{name}"), secs);
    }
    metrics.insert("threads".into(), rayon::current_num_threads() as f64);

    let series_path = opts.out.join("series.csv");
    write_atomic(&series_path, series.text.as_bytes())
        .map_err(|e| RunError::io(&series_path, e))?;
    if opts.frames {
        let p = opts.out.join("frames.pvd");
        write_pvd(&p, &pvd).map_err(|e| RunError::io(&p, e))?;
        if substrate {
            let entries: Vec<PvdEntry> = pvd
                .iter()
                .map(|e| PvdEntry {
                    time: e.time,
                    file: e.file.replacen("frames/", "substrate/", 1),
                })
                .collect();
            let p = opts.out.join("substrate.pvd");
            write_pvd(&p, &entries).map_err(|e| RunError::io(&p, e))?;
        }
    }
    metrics.insert("wall_seconds".into(), wall.elapsed().as_secs_f64());
    let json = serde_json::to_string_pretty(&metrics).expect("metrics serialise") + "\n";
    let mp = opts.out.join("metrics.json");
    write_atomic(&mp, json.as_bytes()).map_err(|e| RunError::io(&mp, e))?;
    Ok(RunSummary { metrics })
}

/// Adds fluid body `k` of `case` to the solver (particle radius r), with its temperature
/// and, when heat runs, its enthalpy.
fn release(case: &Case, solver: &mut Solver, k: usize, r: f64) -> Result<f64, RunError> {
    let b = crate::scene::sample_body(case, &case.fluid[k], r);
    let s = 2.0 * r;
    let first = solver.particles.len();
    solver.add_fluid(&b.x, b.v, s * s * s, b.density, b.material);
    let heat = crate::material::heat_material(&case.materials[b.material as usize]);
    let p = &mut solver.particles;
    let mut added = 0.0;
    for i in first..p.len() {
        p.temperature[i] = b.temperature;
        if let Some(h) = &heat {
            p.enthalpy[i] = h.enthalpy.eval(b.temperature);
            added += p.mass[i] * p.enthalpy[i];
        }
    }
    Ok(added)
}

/// The case run to its end time (no outputs) at `factor` times the level's particle radius.
fn rerun_at(case: &Case, level: Level, factor: f64) -> Result<Solver, RunError> {
    let r = case.particle_radius(level)?;
    let mut coarse_case = case.clone();
    coarse_case.levels.set_radius(level, factor * r);
    let mut coarse = crate::scene::build(&coarse_case, level)?;
    let eps = 1e-9 * case.end_time;
    while coarse.time() < case.end_time - eps {
        coarse
            .step_capped(case.end_time - coarse.time())
            .map_err(|e| RunError::Solver(format!("at {factor} x the particle radius: {e}")))?;
    }
    Ok(coarse)
}

/// Kinematic viscosity mu / rho [m^2/s] per material index.
fn kinematic_viscosities(case: &Case) -> Vec<f64> {
    case.materials
        .iter()
        .map(|m| m.viscosity / m.density)
        .collect()
}

/// Metric keys that measure the machine, not the physics (excluded from determinism checks).
pub fn is_timing_key(key: &str) -> bool {
    key == "wall_seconds" || key == "threads" || key.starts_with("time_")
}

/// Solver statistics over a span of steps (since the last output row, or the whole run).
#[derive(Default)]
struct StepStats {
    steps: u64,
    pressure: u64,
    divergence: u64,
    viscosity: u64,
    /// Largest relative residual of the viscosity CG.
    viscosity_residual: f64,
    unconverged: u64,
    clamped: u64,
    heat_substeps: u64,
    dt: f64,
    avg_density_error: f64,
}

impl StepStats {
    fn add(&mut self, info: &splat_solver::pipeline::StepInfo) {
        self.steps += 1;
        self.pressure += info.density.iterations as u64;
        self.divergence += info.divergence.iterations as u64;
        self.unconverged += u64::from(!info.density.converged);
        self.clamped += u64::from(info.dt_clamped);
        for (_, r) in info.stages.iter().filter(|(n, _)| *n == "brookshaw1985") {
            self.heat_substeps += r.iterations as u64;
        }
        for (_, r) in info.stages.iter().filter(|(n, _)| *n == "weiler2018") {
            self.viscosity += r.iterations as u64;
            self.viscosity_residual = self.viscosity_residual.max(r.residual);
        }
        self.dt = info.dt;
        self.avg_density_error = info.density.avg_error;
    }
    fn mean_pressure(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.pressure as f64 / self.steps as f64
        }
    }
    fn mean_heat_substeps(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.heat_substeps as f64 / self.steps as f64
        }
    }
    fn mean_viscosity(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.viscosity as f64 / self.steps as f64
        }
    }
    fn mean_divergence(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.divergence as f64 / self.steps as f64
        }
    }
}

fn write_frame(solver: &Solver, path: &Path, heat: bool) -> Result<(), RunError> {
    let p = &solver.particles;
    let phase: Vec<u8> = p.phase.iter().map(|&ph| ph as u8).collect();
    let material: Vec<u32> = p.material.iter().map(|&m| m as u32).collect();
    let mut fields = vec![
        Field {
            name: "velocity",
            data: FieldData::Vec3(&p.v),
        },
        Field {
            name: "density",
            data: FieldData::F64(&p.density),
        },
        Field {
            name: "pressure",
            data: FieldData::F64(&p.pressure),
        },
        Field {
            name: "mass",
            data: FieldData::F64(&p.mass),
        },
        Field {
            name: "phase",
            data: FieldData::U8(&phase),
        },
        Field {
            name: "material",
            data: FieldData::U32(&material),
        },
        Field {
            name: "id",
            data: FieldData::U32(&p.id),
        },
    ];
    if heat {
        fields.push(Field {
            name: "temperature",
            data: FieldData::F64(&p.temperature),
        });
        fields.push(Field {
            name: "enthalpy",
            data: FieldData::F64(&p.enthalpy),
        });
    }
    write_vtu(path, &p.x, &fields).map_err(|e| RunError::io(path, e))
}

/// Enthalpy of the fluid and of every substrate particle [J].
fn total_enthalpy(solver: &Solver) -> f64 {
    solver.particles.total_enthalpy()
        + solver
            .substrate
            .as_ref()
            .map_or(0.0, |s| s.total_enthalpy())
}

/// The substrate particles with their temperature and enthalpy.
fn write_substrate(solver: &Solver, path: &Path) -> Result<(), RunError> {
    let Some(s) = &solver.substrate else {
        return Ok(());
    };
    let keep: Vec<usize> = (0..s.substrate.len()).filter(|&k| s.conducts(k)).collect();
    let x: Vec<_> = keep.iter().map(|&k| solver.boundary.x()[k]).collect();
    let t: Vec<f64> = keep.iter().map(|&k| s.temperature[k]).collect();
    let h: Vec<f64> = keep.iter().map(|&k| s.enthalpy[k]).collect();
    let held: Vec<u8> = keep.iter().map(|&k| s.held[k] as u8).collect();
    let fields = [
        Field {
            name: "temperature",
            data: FieldData::F64(&t),
        },
        Field {
            name: "enthalpy",
            data: FieldData::F64(&h),
        },
        Field {
            name: "held",
            data: FieldData::U8(&held),
        },
    ];
    write_vtu(path, &x, &fields).map_err(|e| RunError::io(path, e))
}

fn write_boundary(solver: &Solver, path: &Path) -> Result<(), RunError> {
    let b = &solver.boundary;
    let wall: Vec<u32> = b.wall.iter().map(|&w| w as u32).collect();
    let fields = [
        Field {
            name: "volume",
            data: FieldData::F64(&b.volume),
        },
        Field {
            name: "wall",
            data: FieldData::U32(&wall),
        },
    ];
    write_vtu(path, b.x(), &fields).map_err(|e| RunError::io(path, e))
}

/// `profiles.csv`: t [s], z [m], mean temperature [K] and particle count per layer of the
/// vertical profiles through the splat centre.
fn write_profiles(path: &Path, rows: &[[f64; 4]]) -> Result<(), RunError> {
    let mut text = String::from("t,z,temperature,particles\n");
    for r in rows {
        text.push_str(&format!("{:e},{:e},{:e},{}\n", r[0], r[1], r[2], r[3]));
    }
    write_atomic(path, text.as_bytes()).map_err(|e| RunError::io(path, e))
}

/// `snapshots.csv`: t [s], x, y, z [m], temperature [K], kind (0 splat, 1 other deposit,
/// 2 in flight, 3 substrate section) of the particles at the profile times and the end.
fn write_snapshots(path: &Path, rows: &[[f64; 6]]) -> Result<(), RunError> {
    let mut text = String::from("t,x,y,z,temperature,kind\n");
    for r in rows {
        text.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:.1},{}\n",
            r[0], r[1], r[2], r[3], r[4], r[5]
        ));
    }
    write_atomic(path, text.as_bytes()).map_err(|e| RunError::io(path, e))
}
