//! `splat run`: drives the solver over a case and writes metrics, series and frames.

mod outputs;
mod progress;
mod stats;

use crate::RunError;
use crate::analysis;
use crate::case::{Analysis, Case, Level};
use crate::io::atomic::write_atomic;
use crate::io::vtk::{PvdEntry, write_pvd};
use outputs::*;
pub use progress::Progress;
use serde::{Deserialize, Serialize};
use splat_solver::pipeline::{Checkpoint, Solver};
use stats::StepStats;
use std::collections::BTreeMap;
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
    /// Continue from the newest complete checkpoint in `out/checkpoints`.
    pub resume: bool,
    /// Wall time between checkpoints \[s\] (None: no checkpoints).
    pub checkpoint_every: Option<f64>,
}

/// Default wall time between checkpoints \[s\] (10 minutes).
pub const DEFAULT_CHECKPOINT_EVERY: f64 = 600.0;

/// Everything the run loop carries from step to step besides the solver; checkpointed with
/// it, so a resumed run continues exactly where the saved one stood.
#[derive(Serialize, Deserialize)]
struct RunState {
    series: Series,
    /// (time, file) of the frames written.
    pvd: Vec<(f64, String)>,
    run_stats: StepStats,
    /// Statistics since the last output row.
    last: StepStats,
    max_density_error: f64,
    settle_max_v: f64,
    settled: analysis::HydrostaticProfile,
    /// Bodies still to be released, in release order.
    pending: Vec<usize>,
    next_out: f64,
    frame: usize,
    substrate_t_max: f64,
    interface_t_max: f64,
    wall_heat: f64,
    /// Enthalpy brought in by bodies released during the run \[J\].
    injected: f64,
    /// Largest relative Stefan front error over the output times of the run's second half.
    stefan_worst: f64,
    /// Largest distance between the frozen thickness and Neumann's front over the output
    /// times, in lattice spacings.
    crust_worst: f64,
    /// Largest deviation of a sliding film's mean velocity from the Stokes layer's [-].
    film_worst: f64,
    /// Turning points of the deformation (oscillating droplet).
    turning: analysis::TurningPoints,
    enthalpy_0: f64,
    substrate_h0: f64,
    spread: Option<crate::metrics::SpreadState>,
    /// Wall time of the run's earlier segments (before a resume) \[s\].
    wall_before: f64,
    /// Steps in a row that ended with a solver at its cap unconverged.
    unconverged_streak: u32,
    /// Wall time spent writing checkpoints \[s\].
    checkpoint_seconds: f64,
    /// Checkpoints written.
    checkpoints_written: u64,
}

/// What identifies a checkpoint's run: the case (as parsed) and the level.
fn stamp(case: &Case, level: Level) -> String {
    let json = serde_json::to_string(case).expect("a case serialises");
    format!(
        "{} {:016x}",
        level.as_str(),
        crate::checkpoint::fnv(json.as_bytes())
    )
}

/// What a finished run reports.
pub struct RunSummary {
    /// Flat metrics, also in `metrics.json`.
    pub metrics: BTreeMap<String, f64>,
}

/// Runs `case` to its end time, writing outputs into `opts.out` (created if needed); with
/// `opts.resume`, continues from the newest complete checkpoint there.
pub fn run(case: &Case, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let wall = Instant::now();
    let mut solver = crate::scene::build(case, opts.level)?;
    // Blow-up diagnosis: SPLAT_TRACE_ID=<particle id> prints that particle's state after
    // every solve and stage (docs/outputs.md, "Blow-up diagnosis").
    solver.trace = std::env::var("SPLAT_TRACE_ID")
        .ok()
        .and_then(|s| s.trim().parse().ok());
    let checkpoints = opts.out.join("checkpoints");
    let stamp = stamp(case, opts.level);
    let resumed = if opts.resume {
        // A run killed mid-write leaves its temporary files; the files are intact.
        for sub in ["", "frames", "substrate", "checkpoints"] {
            let dir = opts.out.join(sub);
            crate::io::atomic::remove_stale_temps(&dir).map_err(|e| RunError::io(&dir, e))?;
        }
        let (path, (saved, state, ck)): (PathBuf, (String, RunState, Checkpoint)) =
            crate::checkpoint::read_newest(&checkpoints).map_err(RunError::Setup)?;
        if saved != stamp {
            return Err(RunError::Setup(format!(
                "{}: written for another case or level ({saved}, this run is {stamp}); \
                 rerun with --force instead of --resume to start afresh",
                path.display()
            )));
        }
        solver
            .restore(ck)
            .map_err(|e| RunError::Setup(format!("{}: {e}", path.display())))?;
        eprintln!(
            "resuming from {} (step {}, t = {:e} s)",
            path.display(),
            solver.steps(),
            solver.time()
        );
        Some(state)
    } else {
        prepare_out(&opts.out, opts.force)?;
        None
    };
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
    let substrate = solver.substrate.is_some();
    if substrate {
        header.extend(["substrate_temperature_max", "substrate_heat"]);
    }
    let solidification = case.physics.solidification;
    if solidification {
        header.push("solid_fraction");
    }
    let substrate_dir = opts.out.join("substrate");
    if substrate && opts.frames {
        std::fs::create_dir_all(&substrate_dir).map_err(|e| RunError::io(&substrate_dir, e))?;
    }
    let conduction = analysis::Conduction1d::of(case);
    let stefan = analysis::Stefan::of(case);
    let contact = analysis::ContactTemperature::of(case);
    let film = analysis::SlidingFilm::of(case);
    match case.analysis {
        Some(Analysis::Conduction1d { .. }) => header.push("conduction_error"),
        Some(Analysis::Stefan { .. }) => {
            header.extend(["stefan_front", "stefan_front_exact", "crust_front"])
        }
        Some(Analysis::ContactTemperature { .. }) => header.push("contact_temperature"),
        Some(Analysis::Hydrostatic { .. }) => header.extend(["pressure_error", "max_velocity"]),
        Some(Analysis::DamBreak {}) => header.push("front_x"),
        Some(Analysis::Poiseuille { .. }) => header.push("poiseuille_error"),
        Some(Analysis::Sphericity {}) => header.push("sphericity"),
        Some(Analysis::Spread { .. }) => header.extend(["spread_factor", "deposit_spread_factor"]),
        Some(Analysis::OscillatingDroplet {}) => {
            header.extend(["deformation", "centre_speed", "spin_rate"])
        }
        Some(Analysis::SheetRetraction {}) => header.extend(["half_length", "half_momentum"]),
        Some(Analysis::SlidingFilm { .. }) => header.extend(["film_speed", "film_speed_exact"]),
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
    let nu = kinematic_viscosities(case);
    let g_x = case.physics.gravity[0];
    let r = case.particle_radius(opts.level)?;
    let mut st = match resumed {
        Some(mut st) => {
            if let (Some(tracker), Some(saved)) = (&mut spread, st.spread.take()) {
                tracker.restore(saved);
            }
            st
        }
        None => {
            // Turning points of the deformation, with a tenth of the initial one as
            // hysteresis.
            let d0 = analysis::deformation(&solver);
            let mut turning = analysis::TurningPoints::new(0.1 * d0.abs());
            turning.add(solver.time(), d0);
            let mut pending: Vec<usize> = (0..case.fluid.len())
                .filter(|&k| case.fluid[k].release_time() > 0.0)
                .collect();
            pending.sort_by(|&a, &b| {
                case.fluid[a]
                    .release_time()
                    .total_cmp(&case.fluid[b].release_time())
            });
            RunState {
                series: Series {
                    text: header.join(",") + "\n",
                    header: header.iter().map(|h| h.to_string()).collect(),
                },
                pvd: Vec::new(),
                run_stats: StepStats::default(),
                last: StepStats::default(),
                max_density_error: 0.0,
                settle_max_v: 0.0,
                settled: analysis::HydrostaticProfile::default(),
                pending,
                next_out: 0.0,
                frame: 0,
                substrate_t_max: 0.0,
                interface_t_max: 0.0,
                wall_heat: 0.0,
                injected: 0.0,
                stefan_worst: 0.0,
                crust_worst: 0.0,
                film_worst: 0.0,
                turning,
                enthalpy_0: total_enthalpy(&solver),
                substrate_h0: solver
                    .substrate
                    .as_ref()
                    .map_or(0.0, |s| s.total_enthalpy()),
                spread: None,
                wall_before: 0.0,
                unconverged_streak: 0,
                checkpoint_seconds: 0.0,
                checkpoints_written: 0,
            }
        }
    };
    if st.series.header.len() != header.len() {
        return Err(RunError::Setup(
            "checkpoint: its series columns differ from the case's".into(),
        ));
    }
    let mut reported = -1i64;
    let eps = 1e-9 * case.end_time;
    let mut last_checkpoint = Instant::now();
    let pvd_paths = Pvd {
        frames: opts.frames,
        substrate,
    };
    loop {
        let t = solver.time();
        if t >= st.next_out - eps {
            let last = &st.last;
            let compression = analysis::max_compression(&solver);
            st.max_density_error = st.max_density_error.max(compression);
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
                    st.wall_heat,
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
                st.substrate_t_max = st.substrate_t_max.max(t_max);
                st.interface_t_max = st
                    .interface_t_max
                    .max(analysis::interface_temperature(&solver, case));
                row.extend([t_max, sub.total_enthalpy() - st.substrate_h0]);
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
                            st.stefan_worst = st.stefan_worst.max((front / exact - 1.0).abs());
                        }
                        let crust = s.crust(&solver, footprint_area(case));
                        let spacing = 2.0 * solver.params().particle_radius;
                        st.crust_worst = st.crust_worst.max((crust - exact).abs() / spacing);
                        row.extend([front, exact, crust])
                    }
                    None => row.extend([f64::NAN, f64::NAN, f64::NAN]),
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
                Some(Analysis::OscillatingDroplet {}) => row.extend([
                    analysis::deformation(&solver),
                    analysis::centre_speed(&solver),
                    analysis::spin_rate(&solver),
                ]),
                Some(Analysis::SheetRetraction {}) => {
                    let sheet = analysis::Sheet::of(case).expect("validated: a block");
                    row.extend([analysis::half_length(&solver), sheet.half_momentum(&solver)])
                }
                Some(Analysis::SlidingFilm { .. }) => {
                    let f = film.as_ref().expect("validated: a moving block");
                    let (u, exact) = (f.measured(&solver), f.exact(t));
                    st.film_worst = st.film_worst.max((u - exact).abs());
                    row.extend([u, exact]);
                }
                None => {}
            }
            assert_eq!(
                row.len(),
                st.series.header.len(),
                "series row and header differ"
            );
            st.series.row(&row);
            if let Some(p) = &opts.progress {
                let secs = wall.elapsed().as_secs_f64();
                p.report(t, case.end_time, solver.steps(), secs, &mut reported);
            }
            if opts.frames {
                let name = format!("{:05}.vtu", st.frame);
                write_frame(&solver, &frames_dir.join(&name), heat)?;
                if substrate {
                    write_substrate(&solver, &substrate_dir.join(&name))?;
                }
                st.pvd.push((t, format!("frames/{name}")));
            }
            st.frame += 1;
            st.last = StepStats::default();
            st.next_out = st.frame as f64 * case.output_interval;
        }
        if t >= case.end_time - eps {
            break;
        }
        // Between steps: a checkpoint when one is due or an interrupt asks for one.
        let interrupted = crate::interrupt::requested();
        let due = opts
            .checkpoint_every
            .is_some_and(|every| last_checkpoint.elapsed().as_secs_f64() >= every);
        if solver.steps() > 0 && (due || interrupted) {
            let t0 = Instant::now();
            st.checkpoints_written += 1;
            st.spread = spread.as_ref().map(|s| s.save());
            // Saved with this segment's wall time included, so a resume continues the count.
            let segment = wall.elapsed().as_secs_f64();
            st.wall_before += segment;
            let payload = (&stamp, &st, solver.checkpoint());
            let written = crate::checkpoint::write(&checkpoints, &payload);
            st.wall_before -= segment;
            st.spread = None;
            written.map_err(|e| RunError::io(&checkpoints, e))?;
            pvd_paths.write_partial(&st, &opts.out)?;
            st.checkpoint_seconds += t0.elapsed().as_secs_f64();
            last_checkpoint = Instant::now();
        }
        if interrupted {
            pvd_paths.write_partial(&st, &opts.out)?;
            return Err(RunError::Interrupted(format!(
                "interrupted at step {}, t = {:e} s; {}",
                solver.steps(),
                solver.time(),
                if solver.steps() > 0 {
                    format!(
                        "checkpoint written in {}: continue with --resume",
                        checkpoints.display()
                    )
                } else {
                    "before the first step: nothing to resume".to_string()
                }
            )));
        }
        // Bodies released by now join before the step.
        while let Some(&k) = st.pending.first() {
            if case.fluid[k].release_time() > t + eps {
                break;
            }
            st.pending.remove(0);
            st.injected += release(case, &mut solver, k, r)?;
        }
        let cap = st.next_out.min(case.end_time) - t;
        let stepped = solver
            .step_capped(cap)
            .map_err(|e| e.to_string())
            .and_then(|info| {
                crate::diagnose::check(&solver, &info)?;
                Ok(info)
            });
        let info = match stepped {
            Ok(info) => info,
            Err(why) => {
                pvd_paths.write_partial(&st, &opts.out)?;
                return Err(RunError::Solver(format!(
                    "{why}\n(series.csv and frames up to t = {:e} s and the last checkpoint \
                     are kept)",
                    t
                )));
            }
        };
        st.last.add(&info);
        st.run_stats.add(&info);
        let unconverged = !info.density.converged || info.stages.iter().any(|(_, r)| r.unconverged);
        st.unconverged_streak = if unconverged {
            st.unconverged_streak + 1
        } else {
            0
        };
        if let Err(why) =
            crate::diagnose::check_run(&solver, &case.solver, st.unconverged_streak, &info)
        {
            pvd_paths.write_partial(&st, &opts.out)?;
            return Err(RunError::Solver(why));
        }
        st.wall_heat += info.stages.iter().map(|(_, r)| r.wall_heat).sum::<f64>();
        if let Some(Analysis::OscillatingDroplet {}) = case.analysis {
            st.turning
                .add(solver.time(), analysis::deformation(&solver));
        }
        if let Some(Analysis::Hydrostatic { settle_time }) = case.analysis {
            // Every step of the settled period counts, not only output times.
            if solver.time() >= settle_time - eps {
                st.settle_max_v = st.settle_max_v.max(analysis::max_speed(&solver));
                st.settled.add(&solver, &column, g);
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
    metrics.insert("max_density_error".into(), st.max_density_error);
    metrics.insert(
        "pressure_iterations_mean".into(),
        st.run_stats.mean_pressure(),
    );
    metrics.insert(
        "divergence_iterations_mean".into(),
        st.run_stats.mean_divergence(),
    );
    metrics.insert("unconverged_steps".into(), st.run_stats.unconverged as f64);
    metrics.insert("escaped_particles".into(), solver.escaped as f64);
    metrics.insert("dt_clamped_steps".into(), st.run_stats.clamped as f64);
    if solidification {
        metrics.insert("solid_fraction".into(), analysis::solid_fraction(&solver));
    }
    if let Some(sub) = &solver.substrate {
        metrics.insert("substrate_particles".into(), sub.count() as f64);
        metrics.insert("substrate_temperature_max".into(), st.substrate_t_max);
        metrics.insert("max_interface_temperature".into(), st.interface_t_max);
        metrics.insert(
            "substrate_heat".into(),
            sub.total_enthalpy() - st.substrate_h0,
        );
    }
    if heat {
        metrics.insert(
            "heat_substeps_mean".into(),
            st.run_stats.mean_heat_substeps(),
        );
        metrics.insert("wall_heat".into(), st.wall_heat);
        // Energy account: enthalpy now plus heat given to held walls against the start and
        // what released bodies brought.
        let balance = total_enthalpy(&solver) + st.wall_heat - st.enthalpy_0 - st.injected;
        metrics.insert(
            "enthalpy_balance_error".into(),
            (balance / st.enthalpy_0).abs(),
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
            metrics.insert("stefan_front_error".into(), st.stefan_worst);
            metrics.insert("stefan_number".into(), s.stefan_number);
            let crust = s.crust(&solver, footprint_area(case));
            metrics.insert("crust_front".into(), crust);
            metrics.insert("crust_front_error_end".into(), (crust / exact - 1.0).abs());
            metrics.insert("crust_front_deviation".into(), st.crust_worst);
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
            metrics.insert("hydrostatic_pressure_error".into(), st.settled.error());
            metrics.insert("max_velocity".into(), st.settle_max_v);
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
                let path = opts.out.join("contact.csv");
                write_atomic(
                    &path,
                    crate::metrics::contact::csv(&tracker.contact).as_bytes(),
                )
                .map_err(|e| RunError::io(&path, e))?;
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
            let drift = st.series.column("centre_speed");
            let drift = drift.iter().map(|(_, v)| *v).fold(0.0, f64::max);
            metrics.insert("centre_speed_max".into(), drift);
            let spin = st.series.column("spin_rate");
            let spin = spin.iter().map(|(_, v)| *v).fold(0.0, f64::max);
            metrics.insert("spin_rate_max".into(), spin);
            metrics.insert(
                "oscillation_turning_points".into(),
                st.turning.times.len() as f64,
            );
            for (k, t) in st.turning.times.iter().enumerate().take(3) {
                metrics.insert(format!("oscillation_turning_point_{k}"), *t);
            }
            if let Some(t) = st.turning.period() {
                metrics.insert("oscillation_period".into(), t);
                metrics.insert(
                    "oscillation_period_error".into(),
                    (t / rayleigh - 1.0).abs(),
                );
            }
        }
        Some(Analysis::SheetRetraction {}) => {
            let [edge, momentum] = ["half_length", "half_momentum"].map(|k| st.series.column(k));
            analysis::sheet_retraction(case, &solver, &edge, &momentum, &mut metrics);
        }
        Some(Analysis::SlidingFilm { .. }) => {
            let f = film.as_ref().expect("validated: a moving block");
            metrics.insert("film_speed".into(), f.measured(&solver));
            metrics.insert("film_speed_exact".into(), f.exact(solver.time()));
            metrics.insert("film_speed_error".into(), st.film_worst);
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
    metrics.insert("time_checkpoint".into(), st.checkpoint_seconds);
    metrics.insert("checkpoints_written".into(), st.checkpoints_written as f64);

    pvd_paths.write_partial(&st, &opts.out)?;
    metrics.insert(
        "wall_seconds".into(),
        st.wall_before + wall.elapsed().as_secs_f64(),
    );
    let json = serde_json::to_string_pretty(&metrics).expect("metrics serialise") + "\n";
    let mp = opts.out.join("metrics.json");
    write_atomic(&mp, json.as_bytes()).map_err(|e| RunError::io(&mp, e))?;
    // The run is complete: its checkpoints are no longer needed.
    if checkpoints.exists() {
        std::fs::remove_dir_all(&checkpoints).map_err(|e| RunError::io(&checkpoints, e))?;
    }
    Ok(RunSummary { metrics })
}

/// Which collections a run writes beside `series.csv`.
struct Pvd {
    frames: bool,
    substrate: bool,
}

impl Pvd {
    /// Writes `series.csv` and the frame collections as they stand (at checkpoints, at a
    /// stop and at the end), each atomically.
    fn write_partial(&self, st: &RunState, out: &Path) -> Result<(), RunError> {
        let series_path = out.join("series.csv");
        write_atomic(&series_path, st.series.text.as_bytes())
            .map_err(|e| RunError::io(&series_path, e))?;
        if !self.frames {
            return Ok(());
        }
        let entries = |folder: &str| -> Vec<PvdEntry> {
            st.pvd
                .iter()
                .map(|(time, file)| PvdEntry {
                    time: *time,
                    file: file.replacen("frames/", folder, 1),
                })
                .collect()
        };
        let p = out.join("frames.pvd");
        write_pvd(&p, &entries("frames/")).map_err(|e| RunError::io(&p, e))?;
        if self.substrate {
            let p = out.join("substrate.pvd");
            write_pvd(&p, &entries("substrate/")).map_err(|e| RunError::io(&p, e))?;
        }
        Ok(())
    }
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
    key == "wall_seconds"
        || key == "threads"
        || key == "checkpoints_written"
        || key.starts_with("time_")
}

/// Footprint area of the first fluid body [m^2] (a block's x-y extent; a sphere's
/// cross-section).
fn footprint_area(case: &Case) -> f64 {
    match case.fluid.first() {
        Some(crate::case::FluidBody::Block { min, max, .. }) => {
            (max[0] - min[0]) * (max[1] - min[1])
        }
        Some(crate::case::FluidBody::Sphere { diameter, .. }) => {
            std::f64::consts::PI * 0.25 * diameter * diameter
        }
        None => f64::NAN,
    }
}
