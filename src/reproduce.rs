//! `splat reproduce`: every case in `cases/paper/`, each into its own folder.

use crate::case::{Level, load_case};
use crate::run::{Progress, RunOptions, run};
use std::path::{Path, PathBuf};

/// Options of `splat reproduce`.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Folder holding the paper cases.
    pub cases: PathBuf,
    /// Resolution level.
    pub level: Level,
    /// Output folder; each case writes into `<out>/<case name>/`.
    pub out: PathBuf,
    /// Only these case names (None: all).
    pub only: Option<Vec<String>>,
    /// (K, N): only every N-th case starting at the K-th (1-based), after `only`.
    pub shard: Option<(usize, usize)>,
    /// Write VTU frames.
    pub frames: bool,
    /// Folder of the verification cases, run into `<out>/verification/<case name>/`
    /// (None: skip them).
    pub verification: Option<PathBuf>,
    /// Level of the verification cases.
    pub verification_level: Level,
    /// Continue an interrupted reproduction: keep finished cases, resume cases that have
    /// checkpoints, start the rest.
    pub resume: bool,
}

/// One case's outcome: (case name, Ok(metrics line) or Err(message)).
pub type CaseOutcome = (String, Result<String, String>);

/// The case files `opts` selects, in name order.
/// The case files of a folder, in name order.
fn list(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("{}: cannot list cases: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    Ok(files)
}

/// The case files `opts` selects: the paper cases in name order, then the verification
/// cases; `--only` and `--shard` apply to the whole list.
pub fn select(opts: &ReproduceOptions) -> Result<Vec<PathBuf>, String> {
    let mut files = list(&opts.cases)?;
    if let Some(v) = &opts.verification {
        files.extend(list(v)?);
    }
    if let Some(only) = &opts.only {
        for name in only {
            if !files.iter().any(|f| stem(f) == *name) {
                return Err(format!(
                    "--only: no case {name:?} in {} (have {})",
                    opts.cases.display(),
                    files.iter().map(|f| stem(f)).collect::<Vec<_>>().join(", ")
                ));
            }
        }
        files.retain(|f| only.contains(&stem(f)));
    }
    if let Some((k, n)) = opts.shard {
        files = files
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, f)| f)
            .collect();
    }
    Ok(files)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Cost of one particle in one step on one thread \[s\]: fluid, substrate and wall particles.
/// Fitted to the paper cases' wall times on a 2-core machine (docs/benchmarks.md); with
/// `splat check`'s step estimate the total is good to about a factor of two.
const COST_PER_STEP: [f64; 3] = [2.0e-6, 1.6e-7, 3.0e-8];

/// Estimated wall time \[s\] of `files` on `threads` threads (cases that do not load count
/// nothing: their error comes when they run).
pub fn estimate_seconds(files: &[PathBuf], opts: &ReproduceOptions, threads: usize) -> f64 {
    let mut total = 0.0;
    for file in files {
        let verify = opts
            .verification
            .as_ref()
            .is_some_and(|v| file.starts_with(v));
        let level = if verify {
            opts.verification_level
        } else {
            opts.level
        };
        let Ok(r) = load_case(file).and_then(|c| crate::scene::check(&c, level)) else {
            continue;
        };
        let [f, s, w] = COST_PER_STEP;
        total += r.estimated_steps as f64
            * (f * r.fluid_particles as f64
                + s * r.substrate_particles as f64
                + w * r.boundary_particles as f64);
    }
    total / threads.max(1) as f64
}

/// Runs the selected cases one after the other; a failing case does not stop the others.
pub fn reproduce(opts: &ReproduceOptions) -> Result<Vec<CaseOutcome>, String> {
    let files = select(opts)?;
    let threads = rayon::current_num_threads();
    let secs = estimate_seconds(&files, opts, threads);
    eprintln!(
        "splat reproduce: {} cases at the {} level, threads: {threads}, estimated {:.0} min \
         (within about a factor of two); report: {}",
        files.len(),
        opts.level,
        (secs / 60.0).max(1.0),
        opts.out.join("index.html").display()
    );
    let mut outcomes = Vec::new();
    for (i, file) in files.iter().enumerate() {
        let name = stem(file);
        let verify = opts
            .verification
            .as_ref()
            .is_some_and(|v| file.starts_with(v));
        let (level, out) = if verify {
            (opts.verification_level, opts.out.join("verification"))
        } else {
            (opts.level, opts.out.clone())
        };
        eprintln!("[{}/{}] {name} ({level})", i + 1, files.len());
        let mut folder = out.join(&name);
        let result = load_case(file)
            .map_err(|e| e.to_string())
            .and_then(|case| {
                let dir = out.join(&case.name);
                folder = dir.clone();
                let finished = dir.join("metrics.json").exists();
                let saved = !crate::checkpoint::list(&dir.join("checkpoints")).is_empty();
                if opts.resume && finished && !saved {
                    eprintln!("{name}: finished earlier, kept (--resume)");
                    let m = crate::report::read_metrics(&dir).map_err(|e| e.to_string())?;
                    return Ok(crate::run::RunSummary { metrics: m });
                }
                let ro = RunOptions {
                    level,
                    out: dir,
                    frames: opts.frames && !verify,
                    progress: Some(Progress::new(&case.name)),
                    // The suite replaces its own case folders (unless resuming one).
                    force: !(opts.resume && saved),
                    resume: opts.resume && saved,
                    checkpoint_every: Some(crate::run::DEFAULT_CHECKPOINT_EVERY),
                };
                run(&case, &ro).map_err(|e| e.to_string())
            })
            .map(|s| summary(&s.metrics));
        match &result {
            Err(e) => record_failure(&folder, e),
            // A resumed case that had failed before.
            Ok(_) => drop(std::fs::remove_file(folder.join(FAILED_FILE))),
        }
        outcomes.push((name, result));
        if crate::interrupt::requested() {
            return Err(format!(
                "interrupted during {}: its checkpoint is written; continue with `splat \
                 reproduce --resume` and the same options",
                file.display()
            ));
        }
    }
    Ok(outcomes)
}

/// Leaves `failed.txt` with the error in a failed case's folder, so that its report rows
/// fail instead of reading as a case left out of the reproduction. Best effort: the error
/// is printed as well.
fn record_failure(dir: &Path, error: &str) {
    let written = std::fs::create_dir_all(dir).and_then(|_| {
        crate::io::atomic::write_atomic(&dir.join(FAILED_FILE), format!("{error}\n").as_bytes())
    });
    if let Err(e) = written {
        eprintln!("{}: cannot record the failure: {e}", dir.display());
    }
}

/// The file a failed case leaves in its folder.
pub const FAILED_FILE: &str = "failed.txt";

/// The one-line summary of a finished case.
fn summary(m: &std::collections::BTreeMap<String, f64>) -> String {
    let mut parts = vec![format!(
        "{} particles, {} steps, {:.1} s",
        m.get("particles").copied().unwrap_or(0.0),
        m.get("steps").copied().unwrap_or(0.0),
        m.get("wall_seconds").copied().unwrap_or(0.0)
    )];
    for (key, label) in [
        ("spread_factor", "spread factor"),
        ("spread_factor_max", "max"),
        ("solid_fraction", "solid fraction"),
        ("max_interface_temperature", "interface max [K]"),
    ] {
        if let Some(v) = m.get(key) {
            parts.push(format!("{label} {v:.3}"));
        }
    }
    parts.join(", ")
}

/// Parses `K/N` (1 <= K <= N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard: expected K/N with 1 <= K <= N, got {s:?}");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}
