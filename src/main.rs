//! The `splat` command line: run | reproduce | sweep | report | check | bench.

use clap::{Parser, Subcommand};
use splat::case::{Level, load_case};
use splat::run::{RunOptions, run};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "splat",
    version,
    about = "SPH droplet-impact reproduction suite (SI units)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case to its end time and write metrics.json, series.csv and frames.
    Run {
        /// Case file (TOML).
        case: PathBuf,
        /// Resolution level: smoke, coarse or paper.
        #[arg(long, value_name = "LEVEL", default_value = "coarse")]
        level: Level,
        /// Output directory (default runs/<case name>/<level>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Skip the VTU frames.
        #[arg(long)]
        no_frames: bool,
        /// Replace the outputs of an earlier run in the output directory.
        #[arg(long, conflicts_with = "resume")]
        force: bool,
        /// Continue from the newest complete checkpoint in the output directory.
        #[arg(long)]
        resume: bool,
        /// Wall time between checkpoints \[s\] (0: after every step).
        #[arg(long, value_name = "SECONDS", default_value_t = splat::run::DEFAULT_CHECKPOINT_EVERY, conflicts_with = "no_checkpoints")]
        checkpoint_every: f64,
        /// Write no checkpoints.
        #[arg(long)]
        no_checkpoints: bool,
    },
    /// Run every case in cases/paper/, each into DIR/<case name>/.
    Reproduce {
        /// Resolution level: smoke, coarse or paper.
        #[arg(long, value_name = "LEVEL", default_value = "coarse")]
        level: Level,
        /// Output directory (default reports/<level>).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Only these cases, comma-separated (e.g. flat_wall,preheated_300K).
        #[arg(long, value_name = "NAMES")]
        only: Option<String>,
        /// Every N-th case from the K-th (1-based), for job arrays.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Folder of the paper cases.
        #[arg(long, value_name = "DIR", default_value = "cases/paper")]
        cases: PathBuf,
        /// Folder of the verification cases (run into DIR/verification/).
        #[arg(long, value_name = "DIR", default_value = "cases/verification")]
        verification: PathBuf,
        /// Level of the verification cases (default: --level).
        #[arg(long, value_name = "LEVEL")]
        verification_level: Option<Level>,
        /// Skip the verification cases.
        #[arg(long)]
        no_verification: bool,
        /// Folder of paper.toml and analytic.toml.
        #[arg(long, value_name = "DIR", default_value = "reference")]
        reference: PathBuf,
        /// Continue: keep finished cases, resume checkpointed ones, start the rest.
        #[arg(long)]
        resume: bool,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Skip the VTU frames.
        #[arg(long)]
        no_frames: bool,
    },
    /// Run a study's matrix of points (STUDY.toml: a base case and axes of case keys).
    Sweep {
        /// Study file (TOML).
        study: PathBuf,
        /// Output directory (default runs/<study name>); points.csv is written there.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Every N-th point from the K-th (1-based), for job arrays.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Continue: keep finished points, resume checkpointed ones, start the rest.
        #[arg(long)]
        resume: bool,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Skip the VTU frames.
        #[arg(long)]
        no_frames: bool,
    },
    /// Render DIR's report from the runs in it (merges shards; runs nothing).
    Report {
        /// The reproduction folder.
        dir: PathBuf,
        /// Folder of the paper cases (for paper-level particle counts).
        #[arg(long, value_name = "DIR", default_value = "cases/paper")]
        cases: PathBuf,
        /// Folder of paper.toml and analytic.toml.
        #[arg(long, value_name = "DIR", default_value = "reference")]
        reference: PathBuf,
    },
    /// Validate a case and print its particle counts, estimated steps and memory.
    Check {
        /// Case file (TOML).
        case: PathBuf,
        /// Resolution level: smoke, coarse or paper.
        #[arg(long, value_name = "LEVEL", default_value = "coarse")]
        level: Level,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Time the standard falling-block scene.
    Bench {
        /// Particles per block edge (45 gives 91,125).
        #[arg(long, default_value_t = 45)]
        n: usize,
        /// Steps to time.
        #[arg(long, default_value_t = 400)]
        steps: usize,
        /// Fixed time step \[s\].
        #[arg(long, default_value_t = 1e-3)]
        dt: f64,
        /// Worker threads (default: all cores).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Renormalise the pressure force's kernel gradients (as case files can).
        #[arg(long)]
        gradient_correction: bool,
        /// Add Weiler 2018 implicit viscosity (mu = 10 Pa s).
        #[arg(long)]
        viscosity: bool,
        /// Add XSPH (coefficient 0.05).
        #[arg(long)]
        xsph: bool,
        /// Add CSS surface tension (sigma = 0.0728 N/m).
        #[arg(long)]
        surface_tension: bool,
        /// --viscosity --surface-tension --xsph.
        #[arg(long)]
        all: bool,
        /// Add Brookshaw conduction (block at 350 K, walls held at 300 K).
        #[arg(long)]
        heat: bool,
        /// Replace the floor by a 280 x 280 x 24 substrate (implies --heat).
        #[arg(long)]
        substrate: bool,
    },
}

/// Serves allocations above 64 KiB (neighbour-list chunks, particle arrays) from their own
/// mappings, so that a list that regrows returns its old block to the system instead of
/// leaving a hole in the heap. glibc's default threshold adapts upwards once such blocks
/// are freed, which cost the benchmark 100 B of peak RSS per particle (1,088 B -> 989 B).
fn allocator_policy() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only adjusts allocator parameters; it is called before any thread
    // starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 * 1024);
    }
}

fn main() -> ExitCode {
    allocator_policy();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command {
        Command::Run {
            case,
            level,
            out,
            threads,
            no_frames,
            force,
            resume,
            checkpoint_every,
            no_checkpoints,
        } => with_threads(threads, || {
            if !(checkpoint_every >= 0.0 && checkpoint_every.is_finite()) {
                return fail(
                    2,
                    &format!("--checkpoint-every: expected seconds >= 0, got {checkpoint_every}"),
                );
            }
            splat::interrupt::install();
            let case = match load_case(&case) {
                Ok(c) => c,
                Err(e) => return fail(2, &e.to_string()),
            };
            if let Err(e) = case.particle_radius(level) {
                return fail(2, &e.to_string());
            }
            let out =
                out.unwrap_or_else(|| PathBuf::from("runs").join(&case.name).join(level.as_str()));
            match run(
                &case,
                &RunOptions {
                    level,
                    out: out.clone(),
                    frames: !no_frames,
                    progress: None,
                    force,
                    resume,
                    checkpoint_every: (!no_checkpoints).then_some(checkpoint_every),
                },
            ) {
                Ok(s) => {
                    let m = &s.metrics;
                    println!(
                        "{}: {} particles, {} steps to t = {:e} s in {:.2} s; outputs in {}",
                        case.name,
                        m["particles"],
                        m["steps"],
                        m["sim_time"],
                        m["wall_seconds"],
                        out.display()
                    );
                    ExitCode::SUCCESS
                }
                Err(splat::RunError::Case(e)) => fail(2, &e.to_string()),
                Err(e @ splat::RunError::Setup(_)) => fail(2, &e.to_string()),
                Err(e @ splat::RunError::Io { .. }) => fail(2, &e.to_string()),
                Err(e @ splat::RunError::Interrupted(_)) => fail(130, &e.to_string()),
                Err(e) => fail(3, &e.to_string()),
            }
        }),
        Command::Reproduce {
            level,
            out,
            only,
            shard,
            cases,
            verification,
            verification_level,
            no_verification,
            reference,
            resume,
            threads,
            no_frames,
        } => with_threads(threads, || {
            splat::interrupt::install();
            let shard = match shard_arg(shard.as_deref()) {
                Ok(s) => s,
                Err(code) => return code,
            };
            let opts = splat::reproduce::ReproduceOptions {
                cases,
                level,
                out: out.unwrap_or_else(|| PathBuf::from("reports").join(level.as_str())),
                only: only.map(|s| s.split(',').map(|n| n.trim().to_string()).collect()),
                shard,
                frames: !no_frames,
                verification: (!no_verification).then_some(verification),
                verification_level: verification_level.unwrap_or(level),
                resume,
            };
            match splat::reproduce::reproduce(&opts) {
                Err(e) if splat::interrupt::requested() => fail(130, &e),
                Err(e) => fail(2, &e),
                Ok(outcomes) => {
                    let failed = print_outcomes(&outcomes);
                    println!(
                        "reproduce: {} of {} cases ran to their end time at level {level}; outputs in {}",
                        outcomes.len() - failed,
                        outcomes.len(),
                        opts.out.display()
                    );
                    let ro = splat::report::ReportOptions {
                        dir: opts.out.clone(),
                        cases: opts.cases.clone(),
                        reference,
                    };
                    let code = report_exit(&ro);
                    if failed > 0 { ExitCode::from(3) } else { code }
                }
            }
        }),
        Command::Sweep {
            study,
            out,
            shard,
            resume,
            threads,
            no_frames,
        } => with_threads(threads, || {
            splat::interrupt::install();
            let shard = match shard_arg(shard.as_deref()) {
                Ok(s) => s,
                Err(code) => return code,
            };
            let study = match splat::sweep::load(&study) {
                Ok(s) => s,
                Err(e) => return fail(2, &e.to_string()),
            };
            let opts = splat::sweep::SweepOptions {
                out: out.unwrap_or_else(|| PathBuf::from("runs").join(&study.file.name)),
                shard,
                resume,
                frames: !no_frames,
            };
            match splat::sweep::sweep(&study, &opts) {
                Err(e) if splat::interrupt::requested() => fail(130, &e),
                Err(e) => fail(2, &e),
                Ok(outcomes) => {
                    let failed = print_outcomes(&outcomes);
                    println!(
                        "sweep: {} of {} points ran; {}",
                        outcomes.len() - failed,
                        outcomes.len(),
                        opts.out.join("points.csv").display()
                    );
                    if failed > 0 {
                        ExitCode::from(3)
                    } else {
                        ExitCode::SUCCESS
                    }
                }
            }
        }),
        Command::Report {
            dir,
            cases,
            reference,
        } => report_exit(&splat::report::ReportOptions {
            dir,
            cases,
            reference,
        }),
        Command::Check { case, level, json } => {
            let report = load_case(&case).and_then(|c| splat::scene::check(&c, level));
            match report {
                Ok(r) if json => {
                    println!("{}", serde_json::to_string(&r).expect("report serialises"));
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    println!(
                        "case {} at level {} (particle radius {:e} m)",
                        r.case, r.level, r.particle_radius
                    );
                    println!("  particles           {}", r.particles);
                    println!("  fluid particles     {}", r.fluid_particles);
                    println!("  boundary particles  {}", r.boundary_particles);
                    println!("  substrate particles {}", r.substrate_particles);
                    for sf in &r.surfaces {
                        println!(
                            "  surface {}: Ra {:.3e} m (asked {}), on the lattice {:.3e} m, z {:.3e} .. {:.3e} m, {} pockets",
                            sf.owner,
                            sf.ra,
                            sf.ra_target.map_or("-".into(), |t| format!("{t:.3e} m")),
                            sf.ra_sampled,
                            sf.z_min,
                            sf.z_max,
                            sf.pockets
                        );
                    }
                    println!("  estimated steps     {}", r.estimated_steps);
                    println!(
                        "  estimated memory    {:.1} MiB",
                        r.estimated_memory_bytes as f64 / 1048576.0
                    );
                    println!(
                        "  memory budget       {:.1} MiB (1 KiB per fluid, 256 B per wall or substrate particle)",
                        r.memory_budget_bytes as f64 / 1048576.0
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => fail(2, &e.to_string()),
            }
        }
        Command::Bench {
            n,
            steps,
            dt,
            threads,
            json,
            gradient_correction,
            viscosity,
            xsph,
            surface_tension,
            all,
            heat,
            substrate,
        } => with_threads(threads, || {
            if n == 0 || steps == 0 || !(dt > 0.0 && dt.is_finite()) {
                return fail(
                    2,
                    "bench: --n and --steps must be >= 1 and --dt a positive number of seconds",
                );
            }
            match splat::bench::run(&splat::bench::BenchOptions {
                n,
                steps,
                dt,
                gradient_correction,
                viscosity: viscosity || all,
                xsph: xsph || all,
                surface_tension: surface_tension || all,
                heat,
                substrate,
            }) {
                Ok(r) if json => {
                    println!("{}", serde_json::to_string(&r).expect("bench serialises"));
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    println!(
                        "bench: {} particles, {} steps, dt {:e} s, {} thread(s)",
                        r["particles"], r["steps"], r["dt"], r["threads"]
                    );
                    println!(
                        "  particle-steps/s per thread  {:.0}",
                        r["particle_steps_per_second_per_thread"]
                    );
                    println!(
                        "  pressure iterations (mean)   {:.2}",
                        r["pressure_iterations_mean"]
                    );
                    println!(
                        "  divergence iterations (mean) {:.2}",
                        r["divergence_iterations_mean"]
                    );
                    if let Some(b) = r.get("peak_bytes_per_particle") {
                        println!("  peak memory per particle     {:.0} B", b);
                    }
                    if let Some(f) = r.get("peak_over_budget") {
                        println!(
                            "  peak memory over budget      {:.1} % of {:.1} MiB (1 KiB per fluid, 256 B per static particle)",
                            100.0 * f,
                            r["memory_budget_bytes"] / 1048576.0
                        );
                    }
                    for (k, v) in r.iter().filter(|(k, _)| k.starts_with("time_")) {
                        println!(
                            "  {:<28} {:.3} s ({:.1} ms/step)",
                            k,
                            v,
                            1e3 * v / steps as f64
                        );
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => fail(3, &e.to_string()),
            }
        }),
    }
}

/// `--shard K/N` as (K, N); a malformed one is exit 2 with the message.
fn shard_arg(shard: Option<&str>) -> Result<Option<(usize, usize)>, ExitCode> {
    shard
        .map(splat::reproduce::parse_shard)
        .transpose()
        .map_err(|e| fail(2, &e))
}

fn fail(code: u8, msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(code)
}

fn with_threads(threads: Option<usize>, f: impl FnOnce() -> ExitCode + Send) -> ExitCode {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return fail(2, "--threads must be >= 1");
        }
        b = b.num_threads(n);
    }
    match b.build() {
        Ok(pool) => pool.install(f),
        Err(e) => fail(2, &format!("cannot start threads: {e}")),
    }
}

/// Renders the report and prints its verdict; exit 0 when every comparison passes, 1 when
/// one fails, 2 when the report cannot be made.
/// Prints one line per outcome; returns how many failed.
fn print_outcomes(outcomes: &[splat::reproduce::CaseOutcome]) -> usize {
    let mut failed = 0;
    for (name, r) in outcomes {
        match r {
            Ok(line) => println!("{name}: ok, {line}"),
            Err(e) => {
                failed += 1;
                println!("{name}: FAILED: {e}");
            }
        }
    }
    failed
}

fn report_exit(opts: &splat::report::ReportOptions) -> ExitCode {
    // A sweep's folder: its study names the points (merging the shards' folders).
    if let Some(study) = splat::sweep::study_of(&opts.dir) {
        return match splat::sweep::load(&study)
            .map_err(|e| e.to_string())
            .and_then(|s| splat::sweep::report(&s, &opts.dir))
        {
            Ok(()) => {
                println!("report: {}", opts.dir.join("index.md").display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(2, &format!("report: {e}")),
        };
    }
    // A study's table whose study file cannot be found is not rendered as a reproduction
    // over its index.md.
    if splat::sweep::is_study_folder(&opts.dir) {
        return fail(
            2,
            &format!(
                "report: {}: a study's folder without its {} and with no study file of the same \
                 text in cases/studies/ (run from the repository root, or restore {})",
                opts.dir.display(),
                splat::sweep::SWEEP_FILE,
                opts.dir.join(splat::sweep::SWEEP_FILE).display()
            ),
        );
    }
    match splat::report::render(opts) {
        Err(e) => fail(2, &format!("report: {e}")),
        Ok(s) => {
            let all = s.comparisons.iter().chain(&s.verification);
            let failed = all.clone().filter(|c| c.pass == Some(false)).count();
            let judged = all.clone().filter(|c| !c.not_run).count();
            let left_out = if s.not_run.is_empty() {
                String::new()
            } else {
                let rows = all.clone().filter(|c| c.not_run).count();
                format!(
                    "; {rows} {} not run here ({})",
                    if rows == 1 {
                        "row's case"
                    } else {
                        "rows' cases"
                    },
                    s.not_run.join(", ")
                )
            };
            println!(
                "report: {} of {judged} comparisons pass{left_out}; {}",
                judged - failed,
                opts.dir.join("index.html").display()
            );
            if failed > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
    }
}
