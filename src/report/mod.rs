//! Reproduction reports: every statement of the seed beside splat's value, with
//! tolerance and verdict, the analytic estimates, the verification cases, and figures.
//! `render(DIR)` reads only what the runs left in DIR, so `splat report DIR` re-renders and
//! merges shards without re-running.

pub mod figures;
pub mod reference;
pub mod replicas;
pub mod seed_figures;
pub mod write;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use reference::{Analytic, Comparison, Paper};
use serde::Serialize;

/// Where a report's inputs live.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// The reproduction folder (case folders, `verification/`).
    pub dir: PathBuf,
    /// Folder of the paper case files (for paper-level particle counts).
    pub cases: PathBuf,
    /// Folder holding `paper.toml` and `analytic.toml`.
    pub reference: PathBuf,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// splat's commit and the machine the report was rendered on.
    pub commit: String,
    pub machine: String,
    /// Levels of the runs found (from their metrics), by case.
    pub levels: BTreeMap<String, String>,
    /// Seed statements against splat.
    pub comparisons: Vec<Comparison>,
    /// Analytic estimates beside splat (no verdict).
    pub estimates: Vec<Comparison>,
    /// Verification cases against their analytic criteria.
    pub verification: Vec<Comparison>,
    /// The single-droplet cases at every level found beside DIR (see [`levels_beside`]).
    pub convergence: Vec<LevelRow>,
    /// The replica studies beside a DIR named after a level (`../studies/`): each case's
    /// scatter per level, and the seed's orderings read on the means (no verdict).
    pub replicas: Vec<replicas::ReplicaStat>,
    pub replica_orders: Vec<replicas::ReplicaOrder>,
    /// The level DIR is named after (its replica rows stand beside the verdicts).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub level: Option<String>,
    /// Figures written, relative to DIR.
    pub figures: Vec<String>,
    /// The figures that stand beside the seed's Figs. 3 to 7.
    pub seed_figures: Vec<seed_figures::SeedFigure>,
    /// The cases of the seed's rows with no run folder here (left out of this reproduction):
    /// their rows have no verdict.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_run: Vec<String>,
    /// The run folders here that a failed case left (`failed.txt`): (folder, its error's
    /// first line).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub failed_runs: Vec<(String, String)>,
    /// Whether every comparison and verification that ran passed.
    pub pass: bool,
}

/// Runs by case name: their metrics.
pub type Runs = BTreeMap<String, BTreeMap<String, f64>>;

/// One single-droplet case at one level.
#[derive(Debug, Clone, Serialize)]
pub struct LevelRow {
    pub case: String,
    pub level: String,
    /// Particle radius \[m\].
    pub radius: f64,
    /// Spread factor at the end and at its largest [-].
    pub spread_factor: f64,
    pub spread_factor_max: f64,
    /// Spread factor of everything deposited on the surface at the end (the splat and the
    /// pieces that broke off it onto the surface) [-].
    pub deposit_spread_factor: f64,
    /// Mass outside the splat over the droplet's [-].
    pub splash_fraction: f64,
    /// The splat's mass over everything deposited on the surface [-].
    pub splat_share_of_deposit: f64,
    /// End of spreading from the start and from contact \[s\].
    pub spread_end_time: Option<f64>,
    pub spread_end_time_from_contact: Option<f64>,
}

/// The levels, coarsest first.
pub const LEVELS: [&str; 3] = ["smoke", "coarse", "paper"];

/// The level `dir` is named after, if any.
fn report_level(dir: &Path) -> Option<&'static str> {
    let own = dir.file_name()?.to_string_lossy();
    LEVELS.into_iter().find(|l| *l == own)
}

/// The levels' report folders beside `dir` (its siblings named after a level, `dir`
/// itself included), in level order, with their single-droplet runs; a `dir` not named
/// after a level alone.
pub fn levels_beside(dir: &Path) -> Vec<(String, PathBuf, Runs)> {
    let parent = dir.parent().map(Path::to_path_buf).unwrap_or_default();
    let singles = |d: &Path| -> BTreeMap<_, _> {
        runs(d)
            .into_iter()
            .filter(|(_, m)| write::single(m))
            .collect()
    };
    let Some(own) = report_level(dir) else {
        // A folder not named after a level stands alone.
        let r = singles(dir);
        return if r.is_empty() {
            Vec::new()
        } else {
            vec![("this folder".to_string(), dir.to_path_buf(), r)]
        };
    };
    LEVELS
        .into_iter()
        .filter_map(|level| {
            let d = if level == own {
                dir.to_path_buf()
            } else {
                parent.join(level)
            };
            let r = singles(&d);
            (!r.is_empty()).then(|| (level.to_string(), d, r))
        })
        .collect()
}

fn level_rows(dir: &Path) -> Vec<LevelRow> {
    let mut rows = Vec::new();
    for (level, _, runs) in levels_beside(dir) {
        for (case, m) in runs {
            let g = |k: &str| m.get(k).copied();
            let splash = g("splash_fraction").unwrap_or(f64::NAN);
            rows.push(LevelRow {
                case,
                level: level.clone(),
                radius: g("particle_radius").unwrap_or(f64::NAN),
                spread_factor: g("spread_factor").unwrap_or(f64::NAN),
                spread_factor_max: g("spread_factor_max").unwrap_or(f64::NAN),
                deposit_spread_factor: g("deposit_spread_factor").unwrap_or(f64::NAN),
                splash_fraction: splash,
                splat_share_of_deposit: (1.0 - splash)
                    / g("deposited_fraction").unwrap_or(f64::NAN),
                spread_end_time: g("spread_end_time"),
                spread_end_time_from_contact: g("spread_end_time_from_contact"),
            });
        }
    }
    rows.sort_by(|a, b| a.case.cmp(&b.case));
    rows
}

/// The numeric entries of `dir/metrics.json`.
pub fn read_metrics(dir: &Path) -> Result<BTreeMap<String, f64>, String> {
    let p = dir.join("metrics.json");
    let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let v: BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
    Ok(v.into_iter()
        .filter_map(|(k, v)| v.as_f64().map(|x| (k, x)))
        .collect())
}

/// metrics.json of every run folder below `dir` (one level), by case name.
fn runs(dir: &Path) -> Runs {
    let mut out = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        let Ok(m) = read_metrics(&p) else {
            continue;
        };
        if let Some(name) = p.file_name().map(|n| n.to_string_lossy().into_owned()) {
            out.insert(name, m);
        }
    }
    out
}

/// The folders below `dir` (one level) holding a `failed.txt` from `splat reproduce`, in
/// name order, with the first line of each error.
fn failed_runs(dir: &Path) -> Vec<(String, String)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<(String, String)> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let text = std::fs::read_to_string(p.join(crate::reproduce::FAILED_FILE)).ok()?;
            let name = p.file_name()?.to_string_lossy().into_owned();
            Some((name, text.lines().next().unwrap_or("").trim().to_string()))
        })
        .collect();
    out.sort();
    out
}

/// The commit: `SPLAT_COMMIT` when set (the runs' commit, when the report is rendered
/// later), else `git rev-parse HEAD`, else "unknown".
fn commit() -> String {
    std::env::var("SPLAT_COMMIT")
        .ok()
        .or_else(|| {
            std::process::Command::new("git")
                .args(["rev-parse", "--short=12", "HEAD"])
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The machine: host name, OS and logical CPUs.
fn machine() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown host".into());
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!(
        "{host}, {} {}, {cpus} logical CPUs",
        std::env::consts::OS,
        std::env::consts::ARCH
    )
}

/// Renders `index.md`, `index.html`, `summary.json` and `figures/` into `opts.dir`.
pub fn render(opts: &ReportOptions) -> Result<Summary, String> {
    let paper: Paper = reference::load(&opts.reference.join("paper.toml"))?;
    let analytic: Analytic = reference::load(&opts.reference.join("analytic.toml"))?;
    let cases = runs(&opts.dir);
    let verification = runs(&opts.dir.join("verification"));
    let mut counts: BTreeMap<String, Option<crate::scene::CheckReport>> = BTreeMap::new();
    let mut paper_count = |case: &str, metric: &str| -> Option<f64> {
        let r = counts.entry(case.to_string()).or_insert_with(|| {
            let c = crate::case::load_case(&opts.cases.join(format!("{case}.toml"))).ok()?;
            crate::scene::check(&c, crate::case::Level::Paper).ok()
        });
        let r = r.as_ref()?;
        match metric {
            "particles" => Some(r.particles as f64),
            "fluid_particles" => Some(r.fluid_particles as f64),
            "substrate_particles" => Some(r.substrate_particles as f64),
            _ => None,
        }
    };
    // Paper-level counts first (they need the case files), then the lookups.
    let mut paper_counts: BTreeMap<(String, String), Option<f64>> = BTreeMap::new();
    for e in paper
        .entry
        .iter()
        .filter(|e| e.level.as_deref() == Some("paper"))
    {
        let v = paper_count(&e.case, &e.metric);
        paper_counts.insert((e.case.clone(), e.metric.clone()), v);
    }
    let get = |case: &str, metric: &str, level: Option<&str>| -> Option<f64> {
        match level {
            Some("paper") => paper_counts
                .get(&(case.to_string(), metric.to_string()))
                .copied()
                .flatten(),
            _ => cases.get(case).and_then(|m| m.get(metric)).copied(),
        }
    };
    let get_v = |case: &str, metric: &str, _: Option<&str>| -> Option<f64> {
        verification.get(case).and_then(|m| m.get(metric)).copied()
    };
    let get_any = |case: &str, metric: &str, level: Option<&str>| -> Option<f64> {
        get(case, metric, level).or_else(|| get_v(case, metric, level))
    };
    // A case left out of this reproduction has no folder; a failed run leaves one.
    let ran = |case: &str| opts.dir.join(case).is_dir();
    let mut comparisons = reference::compare_paper(&paper, &get, &ran);
    let mut not_run: Vec<String> = Vec::new();
    for c in comparisons.iter().filter(|c| c.not_run) {
        for case in std::iter::once(&c.case).chain(&c.than_case) {
            if !ran(case) && !not_run.contains(case) {
                not_run.push(case.clone());
            }
        }
    }
    let estimates = reference::compare_estimates(&analytic, &get_any);
    let verif: Vec<Comparison> = reference::compare_verification(&analytic, &get_v)
        .into_iter()
        .filter(|c| verification.contains_key(&c.case))
        .collect();
    let figures = write::figures(&opts.dir, &cases, &verification)?;
    let seed_figures = seed_figures::seed_figures(&opts.dir, &cases)?;
    let convergence = level_rows(&opts.dir);
    let level = report_level(&opts.dir);
    let studies = opts.dir.parent().unwrap_or(Path::new("")).join("studies");
    let replicas = level.map_or_else(Vec::new, |level| {
        let mut stats = replicas::replica_stats(&studies, &paper);
        replicas::mark_report_runs(&mut stats, &studies, level, &cases);
        stats
    });
    let replica_orders = replicas::orders(&replicas, &paper);
    if let Some(level) = level {
        replicas::judge_on_means(&mut comparisons, &replicas, &replica_orders, level);
    }
    let levels = cases
        .iter()
        .chain(verification.iter())
        .map(|(k, m)| {
            let r = m.get("particle_radius").copied().unwrap_or(f64::NAN);
            (k.clone(), format!("r = {r:e} m"))
        })
        .collect();
    let pass = comparisons
        .iter()
        .chain(&verif)
        .all(|c| c.pass != Some(false));
    let summary = Summary {
        commit: commit(),
        machine: machine(),
        levels,
        comparisons,
        estimates,
        verification: verif,
        convergence,
        replicas,
        replica_orders,
        level: level.map(String::from),
        figures,
        seed_figures,
        not_run,
        failed_runs: failed_runs(&opts.dir),
        pass,
    };
    write::documents(&opts.dir, &summary, &paper)?;
    Ok(summary)
}
