//! The scatter of a single run, from the replica studies beside a report
//! (`../studies/*/points.csv`, as `splat sweep` writes them): per case and level, the
//! mean, the sample standard deviation and the standard error of a metric over the points
//! of one study that share Re, We, Ste and particle radius, the change of the mean from the next coarser
//! level, and the seed's orderings read on the means. Where a study at the report's level
//! holds the report's own run, its means give the verdict ([`judge_on_means`]).

use std::path::Path;

use serde::Serialize;

use super::reference::{Kind, Paper};

/// The metrics summarised over replicas (a metric a case does not have, the undercut fill
/// of a flat surface, is passed over).
pub const METRICS: [&str; 8] = [
    "spread_factor",
    "splat_diameter",
    "spread_factor_max",
    "splash_fraction",
    "outline_circularity",
    "spread_end_time",
    "max_interface_temperature",
    "undercut_fill",
];

/// How far apart two means must be, in standard errors of their difference, for an
/// ordering to read as held (or reversed).
pub const RESOLVED_Z: f64 = 2.0;

/// One metric of one case over a replica study's points.
#[derive(Debug, Clone, Serialize)]
pub struct ReplicaStat {
    pub case: String,
    /// The study's folder name.
    pub study: String,
    pub level: String,
    pub metric: String,
    pub runs: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub sd: f64,
    /// sd / √n.
    pub standard_error: f64,
    /// The seed's value for this case and metric, where it states one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<f64>,
    /// mean / (the mean at the next coarser level with replicas of this case) − 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub change_from_coarser: Option<f64>,
    /// At the report's level: whether one of the study's points is the report's run of the
    /// case, bitwise in every metric both have (the same build and case file); only then
    /// do its means give the report's verdicts ([`judge_on_means`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds_report_run: Option<bool>,
}

/// A seed ordering between two cases (`than_case`) read on the replica means.
#[derive(Debug, Clone, Serialize)]
pub struct ReplicaOrder {
    pub level: String,
    pub case: String,
    pub than_case: String,
    pub metric: String,
    pub kind: Kind,
    /// mean(case) − mean(than_case).
    pub difference: f64,
    /// √(se_case² + se_than²).
    pub standard_error: f64,
    /// The difference over its standard error, signed so that positive agrees with the
    /// seed.
    pub z: f64,
    /// "holds", "reversed" or "not resolved" (|z| < [`RESOLVED_Z`]).
    pub reading: String,
}

/// Mean and sample standard deviation (sd NaN below two values), summed as offsets from
/// the first value, so that equal values give exactly that value and 0 (output times
/// that all agree carry no rounding noise).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let Some(&k) = v.first() else {
        return (f64::NAN, f64::NAN);
    };
    let n = v.len() as f64;
    let offset = v.iter().map(|x| x - k).sum::<f64>() / n;
    let sd = if v.len() < 2 {
        f64::NAN
    } else {
        (v.iter().map(|x| (x - k - offset).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    (k + offset, sd)
}

/// Whether points with these (Re, We, Ste, particle radius) are one impact repeated at one
/// resolution: two or more, Re finite, each number the same at every point (a number
/// without a value, Ste on a wall, counts as the same).
pub fn same_impact(numbers: &[[f64; 4]]) -> bool {
    let Some(first) = numbers.first() else {
        return false;
    };
    numbers.len() >= 2
        && first[0].is_finite()
        && numbers.iter().all(|n| {
            n.iter()
                .zip(first)
                .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()))
        })
}

/// The replica statistics of every study folder in `studies` that holds a `study.toml`
/// with a `base` case and a `points.csv`, per level whose points are one impact repeated
/// at one resolution, in level order (smoke, coarse, paper), then case, then folder name.
/// Folders that are not replica studies are passed over.
pub fn replica_stats(studies: &Path, paper: &Paper) -> Vec<ReplicaStat> {
    let Ok(entries) = std::fs::read_dir(studies) else {
        return Vec::new();
    };
    let mut dirs: Vec<_> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    dirs.sort();
    let mut out = Vec::new();
    for dir in dirs {
        let Some(case) = base_case(&dir.join("study.toml")) else {
            continue;
        };
        let study = dir
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        for level in super::LEVELS {
            let Some((numbers, columns)) = level_points(&dir.join("points.csv"), level) else {
                continue;
            };
            if !same_impact(&numbers) {
                continue;
            }
            for (metric, values) in METRICS.iter().zip(columns) {
                let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
                if v.len() < 2 {
                    continue;
                }
                let (mean, sd) = mean_sd(&v);
                let seed = paper
                    .entry
                    .iter()
                    .find(|e| {
                        e.case == case
                            && e.metric == *metric
                            && e.kind == Kind::Equal
                            && e.than_case.is_none()
                    })
                    .and_then(|e| e.value);
                out.push(ReplicaStat {
                    case: case.clone(),
                    study: study.clone(),
                    level: level.to_string(),
                    metric: metric.to_string(),
                    runs: v.len(),
                    mean,
                    sd,
                    standard_error: sd / (v.len() as f64).sqrt(),
                    seed,
                    change_from_coarser: None,
                    holds_report_run: None,
                });
            }
        }
    }
    let rank = |l: &str| super::LEVELS.iter().position(|x| *x == l);
    out.sort_by(|a, b| {
        (rank(&a.level), &a.case, &a.study).cmp(&(rank(&b.level), &b.case, &b.study))
    });
    for i in 0..out.len() {
        let coarser = out[..i]
            .iter()
            .rev()
            .find(|c| c.case == out[i].case && c.metric == out[i].metric && c.level != out[i].level)
            .map(|c| c.mean);
        out[i].change_from_coarser = coarser.map(|c| out[i].mean / c - 1.0);
    }
    out
}

/// The seed's orderings between two cases (`than_case` entries) at each level where both
/// cases have replica statistics of the metric (the first study of each).
pub fn orders(stats: &[ReplicaStat], paper: &Paper) -> Vec<ReplicaOrder> {
    let find = |level: &str, case: &str, metric: &str| stat_of(stats, level, case, metric);
    let pairs = super::LEVELS
        .iter()
        .flat_map(|l| paper.entry.iter().map(move |e| (*l, e)));
    pairs
        .filter_map(|(level, e)| {
            let than = e.than_case.as_ref()?;
            let sign = match e.kind {
                Kind::GreaterThan => 1.0,
                Kind::LessThan => -1.0,
                _ => return None,
            };
            let (a, b) = (
                find(level, &e.case, &e.metric)?,
                find(level, than, &e.metric)?,
            );
            let difference = a.mean - b.mean;
            let standard_error = a.standard_error.hypot(b.standard_error);
            let z = sign * difference / standard_error;
            let reading = if z >= RESOLVED_Z {
                "holds"
            } else if z <= -RESOLVED_Z {
                "reversed"
            } else {
                "not resolved"
            };
            Some(ReplicaOrder {
                level: level.to_string(),
                case: e.case.clone(),
                than_case: than.clone(),
                metric: e.metric.clone(),
                kind: e.kind,
                difference,
                standard_error,
                z,
                reading: reading.into(),
            })
        })
        .collect()
}

/// Marks each statistic at `level` by whether its study holds the report's run of its case
/// (`runs`, the report's metrics by case), bitwise ([`study_holds_run`]).
pub fn mark_report_runs(
    stats: &mut [ReplicaStat],
    studies: &Path,
    level: &str,
    runs: &super::Runs,
) {
    for s in stats.iter_mut().filter(|s| s.level == level) {
        let run = runs.get(&s.case);
        s.holds_report_run =
            Some(run.is_some_and(|m| study_holds_run(&studies.join(&s.study), level, m)));
    }
}

/// Whether one point at `level` of the study in `dir` (its `points.csv`) has every
/// [`METRICS`] value that `run` also has bitwise equal to the run's, `spread_factor`
/// among them: the report's run, made by the same build from the same case.
pub fn study_holds_run(
    dir: &Path,
    level: &str,
    run: &std::collections::BTreeMap<String, f64>,
) -> bool {
    let Some((_, columns)) = level_points(&dir.join("points.csv"), level) else {
        return false;
    };
    let points = columns.first().map_or(0, Vec::len);
    (0..points).any(|k| {
        let mut compared = false;
        let same = METRICS.iter().zip(&columns).all(|(m, col)| {
            match (col[k], run.get(*m)) {
                (v, Some(&r)) if v.is_finite() && r.is_finite() => {
                    compared |= *m == "spread_factor";
                    v.to_bits() == r.to_bits()
                }
                // A metric one side lacks is not compared.
                _ => true,
            }
        });
        same && compared
    })
}

/// Reads each comparison's verdict on the replica means at the report's `level` where the
/// replicas hold the report's run of the row's case (and of the other case of an
/// ordering): a value row compares the mean with the seed's value as the single run's
/// value would be; an ordering passes only where it holds by [`RESOLVED_Z`] standard
/// errors of the difference. The single run's verdict is kept in `single_run_pass`.
pub fn judge_on_means(
    comparisons: &mut [super::reference::Comparison],
    stats: &[ReplicaStat],
    orders: &[ReplicaOrder],
    level: &str,
) {
    let find = |case: &str, metric: &str| {
        stat_of(stats, level, case, metric).filter(|s| s.holds_report_run == Some(true))
    };
    for c in comparisons.iter_mut().filter(|c| c.pass.is_some()) {
        let Some(a) = find(&c.case, &c.metric) else {
            continue;
        };
        let (pass, on) = match &c.than_case {
            Some(than) => {
                let Some(b) = find(than, &c.metric) else {
                    continue;
                };
                let Some(o) = order_of(orders, level, c) else {
                    continue;
                };
                (
                    o.reading == "holds",
                    format!("means of {} and {} runs", a.runs, b.runs),
                )
            }
            None => {
                let Some(r) = c.reference else { continue };
                let Some(p) = super::reference::verdict(c.kind, a.mean, r, c.tolerance) else {
                    continue;
                };
                (p, format!("mean of {} runs", a.runs))
            }
        };
        c.single_run_pass = c.pass;
        c.pass = Some(pass);
        c.verdict_on = Some(on);
    }
}

/// The statistic of `case`'s `metric` at `level`: the first study's (the one the orderings
/// and the verdicts read).
pub fn stat_of<'a>(
    stats: &'a [ReplicaStat],
    level: &str,
    case: &str,
    metric: &str,
) -> Option<&'a ReplicaStat> {
    stats
        .iter()
        .find(|s| s.level == level && s.case == case && s.metric == metric)
}

/// The ordering of a `than_case` comparison `c` read on the means at `level`.
pub fn order_of<'a>(
    orders: &'a [ReplicaOrder],
    level: &str,
    c: &super::reference::Comparison,
) -> Option<&'a ReplicaOrder> {
    let than = c.than_case.as_deref()?;
    orders.iter().find(|o| {
        o.level == level && o.case == c.case && o.than_case == than && o.metric == c.metric
    })
}

/// The stem of the `base` case file a study names.
fn base_case(study: &Path) -> Option<String> {
    let text = std::fs::read_to_string(study).ok()?;
    let table: toml::Table = toml::from_str(&text).ok()?;
    let base = table.get("base")?.as_str()?;
    Some(Path::new(base).file_stem()?.to_string_lossy().into_owned())
}

/// Of the points at `level` in a `points.csv`: their (Re, We, Ste, particle radius; NaN
/// where a column is absent) and, per metric of
/// [`METRICS`], their values (NaN where absent). None without such points or columns.
type LevelPoints = (Vec<[f64; 4]>, Vec<Vec<f64>>);
fn level_points(points: &Path, level: &str) -> Option<LevelPoints> {
    let mut reader = csv::Reader::from_path(points).ok()?;
    let header = reader.headers().ok()?.clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let level_col = col("level")?;
    let number_cols = [
        Some(col("Re")?),
        Some(col("We")?),
        Some(col("Ste")?),
        col("particle_radius"),
    ];
    let metric_cols: Vec<Option<usize>> = METRICS.iter().map(|m| col(m)).collect();
    let value = |r: &csv::StringRecord, i: Option<usize>| {
        i.and_then(|i| r.get(i))
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    let mut numbers = Vec::new();
    let mut columns = vec![Vec::new(); METRICS.len()];
    for r in reader.records().filter_map(Result::ok) {
        if r.get(level_col) != Some(level) {
            continue;
        }
        numbers.push(number_cols.map(|i| value(&r, i)));
        for (c, &i) in columns.iter_mut().zip(&metric_cols) {
            c.push(value(&r, i));
        }
    }
    (!numbers.is_empty()).then_some((numbers, columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Paper {
        super::super::reference::fixture_paper()
    }

    fn study(root: &Path, name: &str, base: &str, rows: &[(&str, f64, f64, f64)]) {
        let d = root.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(
            d.join("study.toml"),
            format!("name = \"{name}\"\nbase = \"../paper/{base}.toml\"\n"),
        )
        .unwrap();
        let mut csv = String::from("point,level,x,Re,We,Ste,Pe,spread_factor,splash_fraction\n");
        for (i, (level, re, xi, splash)) in rows.iter().enumerate() {
            csv += &format!("p{i:03},{level},{i},{re},8888,NaN,1,{xi},{splash}\n");
        }
        std::fs::write(d.join("points.csv"), csv).unwrap();
    }

    #[test]
    fn mean_and_sample_deviation() {
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(mean_sd(&[1.0]).1.is_nan());
        // Output times that all agree: exactly that time, no rounding noise.
        assert_eq!(mean_sd(&[2e-7; 12]), (2e-7, 0.0));
    }

    #[test]
    fn replicas_share_their_numbers() {
        let nan = f64::NAN;
        assert!(same_impact(&[[1.0, 2.0, nan, 4.0], [1.0, 2.0, nan, 4.0]]));
        assert!(!same_impact(&[[1.0, 2.0, 3.0, 4.0], [1.0, 2.5, 3.0, 4.0]]));
        // The same impact at two resolutions is no replica.
        assert!(!same_impact(&[[1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0, 5.0]]));
        assert!(!same_impact(&[[1.0, 2.0, 3.0, 4.0]]));
        assert!(!same_impact(&[[nan, 2.0, 3.0, 4.0], [nan, 2.0, 3.0, 4.0]]));
    }

    /// The outline and the end of spreading are summarised as the spread factor is; a
    /// metric without values (the undercut fill of a flat wall) gives no row.
    #[test]
    fn replicas_summarise_outline_and_end_of_spreading() {
        let root = std::env::temp_dir().join(format!("splat-replica-m-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let d = root.join("flat");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("study.toml"), "base = \"../paper/flat.toml\"\n").unwrap();
        std::fs::write(
            d.join("points.csv"),
            "point,level,Re,We,Ste,particle_radius,outline_circularity,spread_end_time,undercut_fill\n\
             p000,coarse,600,8888,,8e-7,0.6,2e-7,\np001,coarse,600,8888,,8e-7,0.8,4e-7,\n",
        )
        .unwrap();
        let stats = replica_stats(&root, &paper());
        let metrics: Vec<_> = stats.iter().map(|s| s.metric.as_str()).collect();
        assert_eq!(metrics, ["outline_circularity", "spread_end_time"]);
        assert!((stats[0].mean - 0.7).abs() < 1e-12);
        assert!((stats[1].mean - 3e-7).abs() < 1e-18);
        assert!((stats[1].sd - 2f64.sqrt() * 1e-7).abs() < 1e-18);
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// Two replica studies at the report's level give their cases' statistics, the seed's
    /// value beside; a study whose points differ in Re and rows at another level are left
    /// out; the orderings read on the means by their z.
    #[test]
    fn replica_studies_beside_a_report() {
        let root = std::env::temp_dir().join(format!("splat-replicas-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let paper_runs = |xi: [f64; 3], splash: [f64; 3]| -> Vec<(&str, f64, f64, f64)> {
            (0..3).map(|k| ("paper", 600.0, xi[k], splash[k])).collect()
        };
        let mut cold = paper_runs([2.0, 2.1, 2.2], [0.05, 0.07, 0.06]);
        cold.push(("coarse", 600.0, 9.0, 0.5));
        let studies = [
            ("a_cold", "cold", cold),
            (
                "a_cold_coarse",
                "cold",
                vec![("coarse", 600.0, 1.9, 0.05), ("coarse", 600.0, 2.1, 0.05)],
            ),
            (
                "b_hot",
                "hot",
                paper_runs([2.6, 2.7, 2.8], [0.04, 0.06, 0.05]),
            ),
            (
                "c_sweep",
                "hot",
                vec![("paper", 500.0, 1.0, 0.1), ("paper", 600.0, 3.0, 0.1)],
            ),
        ];
        for (name, base, rows) in &studies {
            study(&root, name, base, rows);
        }
        // The same impact at two particle radii: a resolution study, no replicas.
        let d = root.join("d_resolution");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("study.toml"), "base = \"../paper/hot.toml\"\n").unwrap();
        std::fs::write(
            d.join("points.csv"),
            "point,level,Re,We,Ste,particle_radius,spread_factor\n\
             p000,paper,600,8888,NaN,8e-7,2.0\np001,paper,600,8888,NaN,4e-7,2.5\n",
        )
        .unwrap();
        let p = paper();
        let stats = replica_stats(&root, &p);
        let xi: Vec<_> = stats
            .iter()
            .filter(|s| s.metric == "spread_factor" && s.level == "paper")
            .collect();
        assert_eq!(xi.len(), 2);
        // The coarse study's two runs come first; the paper mean is 5 % above theirs.
        let coarse = &stats[0];
        assert_eq!((coarse.level.as_str(), coarse.runs), ("coarse", 2));
        assert!((coarse.mean - 2.0).abs() < 1e-12 && coarse.change_from_coarser.is_none());
        assert!((xi[0].change_from_coarser.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(xi[1].change_from_coarser, None);
        assert_eq!((xi[0].case.as_str(), xi[0].runs), ("cold", 3));
        assert!((xi[0].mean - 2.1).abs() < 1e-12);
        assert!((xi[0].sd - 0.1).abs() < 1e-12);
        assert!((xi[0].standard_error - 0.1 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(xi[0].seed, None);
        assert_eq!((xi[1].case.as_str(), xi[1].seed), ("hot", Some(2.2)));
        // No spread_factor_max column: no row for it.
        assert!(stats.iter().all(|s| s.metric != "spread_factor_max"));
        let o = orders(&stats, &p);
        assert_eq!(
            o.len(),
            2,
            "only at the paper level, where both cases have replicas"
        );
        assert!(o.iter().all(|o| o.level == "paper"));
        // 0.6 apart, standard error 0.1 * sqrt(2/3): z = 7.3.
        assert_eq!(o[0].reading, "holds");
        assert!((o[0].z - 0.6 / (0.1 * (2.0f64 / 3.0).sqrt())).abs() < 1e-9);
        // Splash 0.05 against 0.06, "less than": z = 0.01 / 0.0082 = 1.2.
        assert_eq!(o[1].reading, "not resolved");
        assert!(o[1].z > 1.0 && o[1].z < RESOLVED_Z);
        // The reverse statement reads as reversed.
        let mut flipped = p.clone();
        flipped.entry[1].kind = Kind::LessThan;
        assert_eq!(orders(&stats, &flipped)[0].reading, "reversed");
        assert!(stats.iter().all(|s| s.level != "smoke"));
        assert!(replica_stats(&root.join("none"), &p).is_empty());
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// The verdicts move to the means only where a study holds the report's run bitwise;
    /// there a value row is judged on the mean, an ordering on z (the single run's
    /// verdict kept), so a single run's pass can fail on the means.
    #[test]
    fn verdicts_read_on_means_only_where_the_study_holds_the_run() {
        use super::super::reference::compare_paper;
        let root = std::env::temp_dir().join(format!("splat-replica-v-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let rows = |xi: [f64; 3], splash: [f64; 3]| -> Vec<(&str, f64, f64, f64)> {
            (0..3).map(|k| ("paper", 600.0, xi[k], splash[k])).collect()
        };
        study(
            &root,
            "a_cold",
            "cold",
            &rows([2.0, 2.1, 2.2], [0.05, 0.07, 0.06]),
        );
        study(
            &root,
            "b_hot",
            "hot",
            &rows([2.6, 2.7, 2.8], [0.04, 0.06, 0.05]),
        );
        let mut p = paper();
        p.entry[0].value = Some(2.45);
        let run = |xi: f64, splash: f64| {
            [
                ("spread_factor", xi),
                ("splash_fraction", splash),
                ("steps", 9.0),
            ]
            .map(|(k, v)| (k.to_string(), v))
            .into_iter()
            .collect::<std::collections::BTreeMap<_, _>>()
        };
        let judge = |cold_run: (f64, f64)| {
            let runs: super::super::Runs = [
                ("hot".to_string(), run(2.6, 0.04)),
                ("cold".to_string(), run(cold_run.0, cold_run.1)),
            ]
            .into_iter()
            .collect();
            let mut stats = replica_stats(&root, &p);
            mark_report_runs(&mut stats, &root, "paper", &runs);
            let o = orders(&stats, &p);
            let get = |c: &str, m: &str, _: Option<&str>| runs.get(c)?.get(m).copied();
            let mut rows = compare_paper(&p, &get, &|_| true);
            judge_on_means(&mut rows, &stats, &o, "paper");
            (stats, rows)
        };
        // Both runs are points of their studies (hot p000, cold p002).
        let (stats, rows) = judge((2.2, 0.06));
        assert!(stats.iter().all(|s| s.holds_report_run == Some(true)));
        let got: Vec<_> = rows
            .iter()
            .map(|c| (c.pass, c.single_run_pass, c.verdict_on.as_deref()))
            .collect();
        assert_eq!(
            got,
            [
                // 2.6 is within 10 % of 2.45, the mean 2.7 is not.
                (Some(false), Some(true), Some("mean of 3 runs")),
                // hot above cold: z = 7.3.
                (Some(true), Some(true), Some("means of 3 and 3 runs")),
                // 0.04 < 0.06 in the single runs; on the means not resolved (z = 1.2).
                (Some(false), Some(true), Some("means of 3 and 3 runs")),
            ]
        );
        // A cold run no point reproduces (another build): its orderings stay single-run.
        let (stats, rows) = judge((2.2 + 1e-12, 0.06));
        let cold = stats.iter().find(|s| s.case == "cold").unwrap();
        assert_eq!(cold.holds_report_run, Some(false));
        assert_eq!(rows[0].verdict_on.as_deref(), Some("mean of 3 runs"));
        for c in &rows[1..] {
            assert_eq!(
                (c.pass, c.verdict_on.as_deref()),
                (Some(true), None),
                "{c:?}"
            );
        }
        std::fs::remove_dir_all(&root).unwrap();
    }
}
