//! `splat sweep STUDY.toml`: the matrix of a study's points, each run like `splat run` into
//! `<out>/<point>/`, resumable and shardable like `reproduce`; `points.csv` in `<out>` has
//! one row per finished point: the point's values, Re, We, Ste, Pe, the splat's metrics and
//! the published correlations at its numbers.

pub mod study;

use crate::case::{Case, FluidBody, parse_case};
use crate::correlations::{Correlation, Impact};
use crate::run::{Progress, RunOptions, run};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
pub use study::{Study, StudyError, load};

/// Options of `splat sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Output folder.
    pub out: PathBuf,
    /// (K, N): only every N-th point from the K-th (1-based).
    pub shard: Option<(usize, usize)>,
    /// Keep finished points, resume checkpointed ones.
    pub resume: bool,
    /// Write VTU frames.
    pub frames: bool,
}

/// The file in a sweep's folder that names its study (the path as given to `splat sweep`).
pub const SWEEP_FILE: &str = "sweep.json";

/// The study of the sweep folder `dir`, if it is one: the path its `sweep.json` names, or,
/// for a folder kept without it (as `reports/studies/` commits them), the shipped study
/// `cases/studies/<name>.toml` (from the working directory) whose text is the folder's
/// `study.toml`.
pub fn study_of(dir: &Path) -> Option<PathBuf> {
    let linked = || -> Option<PathBuf> {
        let text = std::fs::read_to_string(dir.join(SWEEP_FILE)).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        Some(PathBuf::from(v.get("study")?.as_str()?))
    };
    linked().or_else(|| {
        let copy = std::fs::read_to_string(dir.join("study.toml")).ok()?;
        let table: toml::Table = toml::from_str(&copy).ok()?;
        let name = table.get("name")?.as_str()?;
        let plain = name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        let shipped = Path::new("cases/studies").join(format!("{name}.toml"));
        (plain && std::fs::read_to_string(&shipped).ok()? == copy).then_some(shipped)
    })
}

/// Whether `dir` holds a study's table (`study.toml` and `points.csv`), so that it is no
/// reproduction's folder.
pub fn is_study_folder(dir: &Path) -> bool {
    dir.join("study.toml").is_file() && dir.join("points.csv").is_file()
}

/// The metrics `points.csv` carries: the run's particle radius, then the splat's.
pub const METRICS: [&str; 12] = [
    "particle_radius",
    "spread_factor",
    "spread_factor_max",
    "deposit_spread_factor",
    "splat_diameter",
    "splash_fraction",
    "spread_end_time",
    "spread_end_time_from_contact",
    "max_interface_temperature",
    "solid_fraction",
    "outline_circularity",
    "undercut_fill",
];

/// The numbers of the first droplet of `case` on its first substrate (or held wall); None
/// when the case has no sphere of a material with a material file.
pub fn impact(case: &Case) -> Option<Impact> {
    let (material, diameter, velocity) = case.fluid.iter().find_map(|b| match b {
        FluidBody::Sphere {
            material,
            diameter,
            velocity,
            ..
        } => Some((
            material,
            *diameter,
            velocity.iter().map(|v| v * v).sum::<f64>().sqrt(),
        )),
        _ => None,
    })?;
    let m = case.material(material)?;
    let file = m.loaded.as_ref()?;
    let wall = case
        .substrates
        .first()
        .map(|s| s.temperature)
        .or_else(|| case.walls.iter().find_map(|w| w.temperature()))?;
    Some(Impact {
        diameter,
        velocity,
        density: m.density,
        viscosity: m.viscosity,
        surface_tension: m.surface_tension,
        contact_angle: std::f64::consts::FRAC_PI_2,
        specific_heat: file.liquid_specific_heat,
        conductivity: file.conductivity().eval(file.liquidus),
        latent_heat: file.latent_heat,
        melting_point: file.liquidus,
        substrate_temperature: wall,
    })
}

/// Runs the points `opts` selects; a failing point does not stop the others. Returns
/// (point id, Ok(spread factor line) or Err(message)).
pub fn sweep(
    study: &Study,
    opts: &SweepOptions,
) -> Result<Vec<crate::reproduce::CaseOutcome>, String> {
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| format!("{}: cannot create: {e}", opts.out.display()))?;
    // The study beside its points (a record), and its path as given, for `splat report`.
    std::fs::copy(&study.source, opts.out.join("study.toml"))
        .map_err(|e| format!("{}: cannot copy the study: {e}", opts.out.display()))?;
    let link = serde_json::json!({ "study": study.source.to_string_lossy() });
    crate::io::atomic::write_atomic(&opts.out.join(SWEEP_FILE), link.to_string().as_bytes())
        .map_err(|e| format!("{}: {e}", opts.out.join(SWEEP_FILE).display()))?;
    let chosen: Vec<_> = study
        .points
        .iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|(k, n)| i % n == k - 1))
        .map(|(_, p)| p)
        .collect();
    eprintln!(
        "splat sweep {}: {} of {} points; outputs in {}",
        study.file.name,
        chosen.len(),
        study.points.len(),
        opts.out.display()
    );
    let mut outcomes = Vec::new();
    for (n, point) in chosen.iter().enumerate() {
        eprintln!(
            "[{}/{} of the matrix {}] {} ({})",
            n + 1,
            chosen.len(),
            study.points.len(),
            point.id,
            point.level
        );
        let result = (|| {
            let text = study::apply(&study.base_text, &point.values)?;
            let case = parse_case(&text, &study.base).map_err(|e| e.to_string())?;
            let dir = opts.out.join(&point.id);
            let finished = dir.join("metrics.json").exists();
            let saved = !crate::checkpoint::list(&dir.join("checkpoints")).is_empty();
            let metrics = if opts.resume && finished && !saved {
                eprintln!("{}: finished earlier, kept (--resume)", point.id);
                crate::report::read_metrics(&dir).map_err(|e| e.to_string())?
            } else {
                let ro = RunOptions {
                    level: point.level,
                    out: dir,
                    frames: opts.frames,
                    progress: Some(Progress::new(&point.id)),
                    force: !(opts.resume && saved),
                    resume: opts.resume && saved,
                    checkpoint_every: Some(crate::run::DEFAULT_CHECKPOINT_EVERY),
                };
                run(&case, &ro).map_err(|e| e.to_string())?.metrics
            };
            Ok(format!(
                "spread factor {:.3}",
                metrics.get("spread_factor").copied().unwrap_or(f64::NAN)
            ))
        })();
        outcomes.push((point.id.clone(), result));
        if crate::interrupt::requested() {
            return Err(format!(
                "interrupted during {}: its checkpoint is written; continue with `splat sweep \
                 --resume` and the same options",
                point.id
            ));
        }
    }
    report(study, &opts.out)?;
    Ok(outcomes)
}

/// Writes `<out>/points.csv` from every finished point in `out` (all shards'), in matrix
/// order; returns the rows written. Where no point's run folder is left but a points.csv
/// with rows is (a committed study kept without its runs), that file stands and its rows
/// are counted: rendering never empties it.
pub fn write_points(study: &Study, out: &Path) -> Result<usize, String> {
    let finished = study
        .points
        .iter()
        .filter(|p| out.join(&p.id).join("metrics.json").exists())
        .count();
    if finished == 0 {
        let kept = csv::Reader::from_path(out.join("points.csv"))
            .map(|mut r| r.records().filter(Result::is_ok).count())
            .unwrap_or(0);
        if kept > 0 {
            return Ok(kept);
        }
    }
    let keys: Vec<String> = study.points.first().map_or(Vec::new(), |p| {
        p.values.iter().map(|(k, _)| k.clone()).collect()
    });
    let mut header = vec!["point".to_string(), "level".to_string()];
    header.extend(keys.iter().cloned());
    header.extend(["Re", "We", "Ste", "Pe"].map(String::from));
    header.extend(METRICS.iter().map(|m| m.to_string()));
    header.extend(Correlation::ALL.iter().map(|c| format!("{c:?}")));
    let mut text = header.join(",") + "\n";
    let mut rows = 0;
    for point in &study.points {
        let dir = out.join(&point.id);
        if !dir.join("metrics.json").exists() {
            continue;
        }
        let m: BTreeMap<String, f64> =
            crate::report::read_metrics(&dir).map_err(|e| e.to_string())?;
        let case = study::apply(&study.base_text, &point.values)
            .and_then(|t| parse_case(&t, &study.base).map_err(|e| e.to_string()))?;
        let imp = impact(&case);
        let mut row = vec![point.id.clone(), point.level.as_str().to_string()];
        row.extend(point.values.iter().map(|(_, v)| csv_value(v)));
        // Empty where a number does not exist (a Stefan number without latent heat).
        let num = |v: Option<f64>| {
            v.filter(|v| v.is_finite())
                .map_or(String::new(), |v| format!("{v:e}"))
        };
        row.push(num(imp.map(|i| i.reynolds())));
        row.push(num(imp.map(|i| i.weber())));
        row.push(num(imp.map(|i| i.stefan())));
        row.push(num(imp.map(|i| i.peclet())));
        row.extend(METRICS.iter().map(|k| num(m.get(*k).copied())));
        row.extend(
            Correlation::ALL
                .iter()
                .map(|c| num(imp.and_then(|i| c.spread_factor(&i)))),
        );
        text += &(row.join(",") + "\n");
        rows += 1;
    }
    crate::io::atomic::write_atomic(&out.join("points.csv"), text.as_bytes())
        .map_err(|e| format!("{}: {e}", out.join("points.csv").display()))?;
    Ok(rows)
}

/// A value as one CSV field (arrays joined by spaces, strings bare).
fn csv_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.replace(',', " "),
        toml::Value::Array(a) => a.iter().map(csv_value).collect::<Vec<_>>().join(" "),
        other => other.to_string(),
    }
}

/// Renders `<out>/index.md` and the figures of a sweep from its `points.csv`: the spread
/// factor against Re, We and Ste, with the correlations at each point's numbers.
pub fn report(study: &Study, out: &Path) -> Result<(), String> {
    let rows = write_points(study, out)?;
    let path = out.join("points.csv");
    let mut r = csv::Reader::from_path(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| e.to_string())?
        .iter()
        .map(String::from)
        .collect();
    let records: Vec<csv::StringRecord> = r.records().filter_map(|x| x.ok()).collect();
    let col = |name: &str| header.iter().position(|c| c == name);
    let value = |rec: &csv::StringRecord, c: Option<usize>| {
        c.and_then(|c| rec.get(c)?.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).map_err(|e| format!("{}: {e}", figures.display()))?;
    let mut md = format!(
        "# Study {}\n\n{}\n\nBase case `{}`; {} of {} points finished. `points.csv` holds \
         every point's values, Re, We, Ste, Pe, splat's metrics and the correlations.\n\n",
        study.file.name,
        study.file.description,
        study.file.base,
        rows,
        study.points.len()
    );
    let base_impact = parse_case(&study.base_text, &study.base)
        .ok()
        .and_then(|c| impact(&c));
    for (x, label) in [("Re", "Re"), ("We", "We"), ("Ste", "Ste")] {
        let xs: Vec<f64> = records.iter().map(|r| value(r, col(x))).collect();
        let curves = base_impact.map_or(Vec::new(), |b| number_curves(&b, x, &xs));
        let mut lines = vec![(
            "splat".to_string(),
            records
                .iter()
                .map(|r| (value(r, col(x)), value(r, col("spread_factor"))))
                .collect(),
        )];
        for c in Correlation::ALL {
            let name = format!("{c:?}");
            lines.push((
                c.label().to_string(),
                records
                    .iter()
                    .map(|r| (value(r, col(x)), value(r, col(&name))))
                    .collect(),
            ));
        }
        let base = figures.join(format!("spread_factor_vs_{x}"));
        crate::report::figures::scatter_chart(
            &base,
            &crate::report::figures::LineChart {
                title: format!("Spread factor against {label}"),
                x_label: label,
                y_label: "spread factor xi",
                lines,
                marks: Vec::new(),
                log: false,
            },
            &curves,
        )?;
        md += &format!("![spread factor against {label}](figures/spread_factor_vs_{x}.png)\n\n");
    }
    md += &axis_figures(study, &records, &value, &col, &figures)?;
    // The points, line by line.
    let shown: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(i, h)| {
            *i < 2
                || study
                    .points
                    .first()
                    .is_some_and(|p| p.values.iter().any(|(k, _)| k == *h))
                || [
                    "Re",
                    "We",
                    "Ste",
                    "spread_factor",
                    "spread_factor_max",
                    "splash_fraction",
                ]
                .contains(&h.as_str())
                || Correlation::ALL.iter().any(|c| format!("{c:?}") == **h)
        })
        .map(|(i, _)| i)
        .collect();
    md += "## Points\n\n|";
    for &i in &shown {
        md += &format!(" {} |", header[i]);
    }
    md += "\n|";
    md += &"---|".repeat(shown.len());
    md += "\n";
    for r in &records {
        md += "|";
        for &i in &shown {
            let cell = r.get(i).unwrap_or("");
            let cell = match cell.parse::<f64>() {
                Ok(v) if i >= 2 => four_digits(v),
                _ => cell.to_string(),
            };
            md += &format!(" {cell} |");
        }
        md += "\n";
    }
    md += "\n";
    md += &replicas(&records, &value, &col);
    md += "## Correlations (evaluated at each point's numbers)\n\n| correlation | assumes |\n|---|---|\n";
    for c in Correlation::ALL {
        md += &format!("| {} | {} |\n", c.citation(), c.assumptions());
    }
    md += "\nMarkers: each correlation at each point's numbers. Lines: each correlation \
           against that number alone, the others held at the base case's (Re through the \
           viscosity, We through the surface tension, Ste through the substrate's \
           temperature).\n";
    md += "\nRe = rho v0 d0 / mu, We = rho v0^2 d0 / sigma, Ste = c (T_m - T_w) / L with the \
           melt's liquid properties from its material file and the substrate's temperature; \
           contact angle 90 degrees.\n";
    crate::io::atomic::write_atomic(&out.join("index.md"), md.as_bytes())
        .map_err(|e| format!("{}: {e}", out.join("index.md").display()))
}

/// Per axis whose first key takes numbers that differ between the points (a particle
/// radius, a shift, a temperature): the spread factor at the end and at its largest
/// against that key's value, `figures/spread_factor_vs_<axis>.png`; returns their
/// markdown.
fn axis_figures(
    study: &Study,
    records: &[csv::StringRecord],
    value: &dyn Fn(&csv::StringRecord, Option<usize>) -> f64,
    col: &dyn Fn(&str) -> Option<usize>,
    figures: &Path,
) -> Result<String, String> {
    let mut md = String::new();
    for axis in &study.file.axes {
        let Some(key) = axis.set.keys().next() else {
            continue;
        };
        let mut xs: Vec<f64> = records.iter().map(|r| value(r, col(key))).collect();
        if xs.iter().any(|x| !x.is_finite()) || xs.iter().all(|x| *x == xs[0]) {
            continue;
        }
        // Shown in units of 10^e, e a multiple of 3, so the ticks read (0.32 um as 0.32e-6).
        let top = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let e = 3 * (top.log10() / 3.0).floor() as i32;
        let x_label = if e == 0 {
            key.clone()
        } else {
            xs.iter_mut().for_each(|x| *x /= 10f64.powi(e));
            format!("{key} [1e{e}]")
        };
        let line = |m: &str| -> Vec<(f64, f64)> {
            records
                .iter()
                .zip(&xs)
                .map(|(r, x)| (*x, value(r, col(m))))
                .collect()
        };
        let name: String = axis
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        crate::report::figures::scatter_chart(
            &figures.join(format!("spread_factor_vs_{name}")),
            &crate::report::figures::LineChart {
                title: format!("Spread factor against {}", axis.name),
                x_label: &x_label,
                y_label: "spread factor xi",
                lines: vec![
                    ("at the end".into(), line("spread_factor")),
                    ("at its largest".into(), line("spread_factor_max")),
                ],
                marks: Vec::new(),
                log: false,
            },
            &[],
        )?;
        md += &format!("![spread factor against {name}](figures/spread_factor_vs_{name}.png)\n\n");
    }
    Ok(md)
}

/// Where every point has the same Re, We, Ste and particle radius (and there are two or
/// more; a number without a value, Ste on a wall, counts as the same), the points
/// are replicas of one impact that differ only in what the axes set (a shift of the
/// droplet, say): the section giving the mean, the sample standard deviation and the range
/// of the spread factor, its maximum and the splash fraction over them, the scatter of a
/// single run. Empty otherwise.
fn replicas(
    records: &[csv::StringRecord],
    value: &dyn Fn(&csv::StringRecord, Option<usize>) -> f64,
    col: &dyn Fn(&str) -> Option<usize>,
) -> String {
    let numbers: Vec<[f64; 4]> = records
        .iter()
        .map(|r| ["Re", "We", "Ste", "particle_radius"].map(|n| value(r, col(n))))
        .collect();
    if !crate::report::replicas::same_impact(&numbers) {
        return String::new();
    }
    let mut md = format!(
        "## Replicas\n\nEvery point has the same Re, We, Ste and particle radius: the {} points \
         differ only in what the axes set, and their spread is the scatter of a single run.\n\n\
         | metric | mean | standard deviation | min | max |\n|---|---|---|---|---|\n",
        records.len()
    );
    for name in crate::report::replicas::METRICS {
        let v: Vec<f64> = records
            .iter()
            .map(|r| value(r, col(name)))
            .filter(|x| x.is_finite())
            .collect();
        if v.len() < 2 {
            continue;
        }
        let (mean, sd) = crate::report::replicas::mean_sd(&v);
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        md += &format!(
            "| {name} | {} | {} | {} | {} |\n",
            four_digits(mean),
            four_digits(sd),
            four_digits(lo),
            four_digits(hi)
        );
    }
    md + "\n"
}

/// Per correlation (by its series index: splat is 0), its spread factor against the number
/// `x` ("Re", "We" or "Ste") over the span of `xs`, every other number held at `base`'s:
/// Re moves through the viscosity, We through the surface tension, Ste through the
/// substrate's temperature (each enters no other number).
pub fn number_curves(base: &Impact, x: &str, xs: &[f64]) -> Vec<(usize, Vec<(f64, f64)>)> {
    let (lo, hi) = xs
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
    if !(lo.is_finite() && hi > lo) {
        return Vec::new();
    }
    let at = |n: f64| {
        let mut i = *base;
        match x {
            "Re" => i.viscosity = i.density * i.velocity * i.diameter / n,
            "We" => i.surface_tension = i.density * i.velocity * i.velocity * i.diameter / n,
            _ => i.substrate_temperature = i.melting_point - n * i.latent_heat / i.specific_heat,
        }
        i
    };
    const SAMPLES: usize = 64;
    Correlation::ALL
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let line = (0..=SAMPLES)
                .filter_map(|j| {
                    let n = lo + (hi - lo) * j as f64 / SAMPLES as f64;
                    c.spread_factor(&at(n)).map(|xi| (n, xi))
                })
                .collect();
            (k + 1, line)
        })
        .collect()
}

/// `v` to four significant digits (scientific outside 0.01 to 1e5).
fn four_digits(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let decimals = (3 - a.max(1e-300).log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The curves move one number and hold the rest: through the base point they give the
    /// base point's values; against Ste only the 1998 balance (the one with freezing) moves.
    #[test]
    fn number_curves_hold_the_other_numbers_at_the_base() {
        let b = crate::correlations::tests::seed();
        for (x, v) in [("Re", b.reynolds()), ("We", b.weber()), ("Ste", b.stefan())] {
            let curves = number_curves(&b, x, &[0.5 * v, 1.5 * v]);
            assert_eq!(curves.len(), Correlation::ALL.len());
            for (k, line) in &curves {
                let c = Correlation::ALL[k - 1];
                let (n, xi) = line[32];
                assert!((n / v - 1.0).abs() < 1e-12, "{x}");
                let want = c.spread_factor(&b).unwrap();
                assert!(
                    (xi / want - 1.0).abs() < 1e-9,
                    "{c:?} against {x}: {xi} {want}"
                );
                let span = line.last().unwrap().1 - line[0].1;
                let moves = x != "Ste" || c == Correlation::PasandidehFard1998;
                assert_eq!(span.abs() > 1e-6, moves, "{c:?} against {x}: {span}");
            }
        }
        assert!(number_curves(&b, "Re", &[f64::NAN, 2.0]).is_empty());
    }
}
