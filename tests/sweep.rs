//! `splat sweep`: a 2 x 2 study at the smoke level, shards that merge into the same
//! `points.csv` as one run, a study rendered again without its run folders, and an axis
//! that names no case key rejected by name.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("splat-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 2 x 2 study of the flat-wall case at the smoke level (diameter 40 and 45 um, speed 150
/// and 200 m/s), written into `dir`; `key` replaces the diameter's case key.
fn study(dir: &Path, key: &str) -> PathBuf {
    let base = std::fs::canonicalize("cases/paper/flat_wall.toml").unwrap();
    let text = format!(
        "name = \"tiny\"\nbase = {:?}\nlevels = [\"smoke\"]\n\
         [[axes]]\nname = \"diameter\"\n[axes.set]\n\"{key}\" = [4.0e-5, 4.5e-5]\n\
         \"analysis.diameter\" = [4.0e-5, 4.5e-5]\n\
         [[axes]]\nname = \"velocity\"\n[axes.set]\n\"fluid[0].velocity[2]\" = [-150.0, -200.0]\n",
        base.display().to_string()
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn sweep(study: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_splat"))
        .arg("sweep")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(["--no-frames", "--threads", "1"])
        .args(extra)
        .output()
        .unwrap()
}

/// `splat report DIR`.
fn report(dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_splat"))
        .arg("report")
        .arg(dir)
        .output()
        .unwrap()
}

fn rows(out: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(out.join("points.csv")).unwrap();
    let mut all = vec![r.headers().unwrap().iter().map(String::from).collect()];
    all.extend(
        r.records()
            .map(|x| x.unwrap().iter().map(String::from).collect::<Vec<_>>()),
    );
    all
}

#[test]
fn two_by_two_sweep_writes_a_row_per_point_and_shards_merge_to_the_same_table() {
    let dir = scratch("2x2");
    let s = study(&dir, "fluid[0].diameter");
    let whole = dir.join("whole");
    let o = sweep(&s, &whole, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = rows(&whole);
    let h = &table[0];
    assert_eq!(table.len(), 5, "{table:?}");
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (re, we, xi, pf) = (
        col("Re"),
        col("We"),
        col("spread_factor"),
        col("PasandidehFard1996"),
    );
    // The matrix order: the diameter varies slowest; Re = rho v d / mu of each point.
    let num = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    for (r, (d, v)) in table[1..].iter().zip([
        (4.0e-5, 150.0),
        (4.0e-5, 200.0),
        (4.5e-5, 150.0),
        (4.5e-5, 200.0),
    ]) {
        let want = 3950.0 * v * d / 0.055;
        assert!((num(r, re) / want - 1.0).abs() < 1e-9, "{r:?}");
        assert!(
            num(r, we) > 1000.0 && num(r, xi) > 1.0 && num(r, pf) > 1.0,
            "{r:?}"
        );
    }
    // Faster droplets spread further (PF 1996 at the same numbers says so too).
    assert!(num(&table[2], pf) > num(&table[1], pf));
    // Two shards into one folder give the same table, byte for byte.
    let shards = dir.join("shards");
    for k in ["1/2", "2/2"] {
        let o = sweep(&s, &shards, &["--shard", k]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let a = std::fs::read(whole.join("points.csv")).unwrap();
    let b = std::fs::read(shards.join("points.csv")).unwrap();
    assert_eq!(a, b);
    // `splat report` on the sharded folder renders the sweep's report and the same table.
    let o = report(&shards);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(shards.join("points.csv")).unwrap(), a);
    let md = std::fs::read_to_string(shards.join("index.md")).unwrap();
    assert!(
        md.contains("4 of 4 points") && md.contains("Roisman"),
        "{md}"
    );
    // Points at different numbers are no replicas.
    assert!(!md.contains("## Replicas"), "{md}");
    assert_eq!(
        md.lines().filter(|l| l.starts_with("| p00")).count(),
        4,
        "{md}"
    );
    // Both axes take numbers that differ: a figure against each, shown in the report.
    for x in ["diameter", "velocity"] {
        assert!(
            md.contains(&format!("figures/spread_factor_vs_{x}.png")),
            "{md}"
        );
    }
    for x in ["Re", "We", "Ste", "diameter", "velocity"] {
        let png = shards.join(format!("figures/spread_factor_vs_{x}.png"));
        assert!(
            std::fs::metadata(&png).unwrap().len() > 10_000,
            "{}",
            png.display()
        );
    }
    // --resume keeps the finished points and writes the same table.
    let o = sweep(&s, &whole, &["--resume"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("p003: finished earlier, kept"));
    assert_eq!(std::fs::read(whole.join("points.csv")).unwrap(), a);
    // A study kept without its run folders (as committed) renders from its points.csv,
    // which stays as it was.
    for k in 0..4 {
        std::fs::remove_dir_all(shards.join(format!("p00{k}"))).unwrap();
    }
    let o = report(&shards);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(shards.join("points.csv")).unwrap(), a);
    let md = std::fs::read_to_string(shards.join("index.md")).unwrap();
    assert!(md.contains("4 of 4 points"), "{md}");
}

#[test]
fn an_axis_that_names_no_case_key_is_rejected_by_name() {
    let dir = scratch("bad");
    let s = study(&dir, "fluid[0].diametre");
    let o = sweep(&s, &dir.join("out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("axes[0].set.\"fluid[0].diametre\"") && err.contains("names no key"),
        "{err}"
    );
    assert!(
        !dir.join("out").exists(),
        "nothing may be written for a bad study"
    );
}

/// Points that differ only in a shift of the droplet (the 900 K case at smoke, shifted by 0
/// to 3 nm: the same Re, We and Ste) are replicas: the report gives the mean, the sample
/// standard deviation and the range of their spread factor, recomputed here from
/// `points.csv` (measured 2.189 +- 0.015, 2.168 to 2.200).
#[test]
fn replicas_report_the_scatter_of_a_single_run() {
    let dir = scratch("replicas");
    let base = std::fs::canonicalize("cases/paper/preheated_900K.toml").unwrap();
    let text = format!(
        "name = \"shift\"\nbase = {:?}\nlevels = [\"smoke\"]\n\
         [[axes]]\nname = \"offset\"\n[axes.set]\n\"fluid[0].center[0]\" = [0.0, 1.0e-9, 2.0e-9, 3.0e-9]\n",
        base.display().to_string()
    );
    let s = dir.join("study.toml");
    std::fs::write(&s, text).unwrap();
    let out = dir.join("out");
    let o = sweep(&s, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = rows(&out);
    let xi = table[0].iter().position(|c| c == "spread_factor").unwrap();
    let v: Vec<f64> = table[1..].iter().map(|r| r[xi].parse().unwrap()).collect();
    assert_eq!(v.len(), 4);
    let mean = v.iter().sum::<f64>() / 4.0;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 3.0).sqrt();
    eprintln!("spread factors {v:?}: mean {mean}, sd {sd}");
    let md = std::fs::read_to_string(out.join("index.md")).unwrap();
    let row = md
        .lines()
        .find(|l| l.starts_with("| spread_factor |"))
        .unwrap_or_else(|| panic!("{md}"));
    let cells: Vec<f64> = row
        .split('|')
        .filter_map(|c| c.trim().parse::<f64>().ok())
        .collect();
    assert_eq!(cells.len(), 4, "{row}");
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for (got, want) in cells.iter().zip([mean, sd, lo, hi]) {
        assert!(
            (got - want).abs() <= 1e-3 * want.abs().max(1e-3),
            "{row}: {want}"
        );
    }
}

/// The shipped scatter studies load: the seed's droplet on the 300 K and 900 K substrates
/// at sixteen sideways shifts at coarse and twelve at paper; the resolution studies at five particle
/// radii from coarse's down, each point's own.
#[test]
fn shipped_scatter_studies_validate() {
    for t in ["300K", "900K"] {
        let path = format!("cases/studies/resolution_{t}.toml");
        let s = splat::sweep::load(Path::new(&path)).unwrap();
        assert_eq!(s.points.len(), 5, "{path}");
        let radii: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.values[0].1.as_float().unwrap())
            .collect();
        assert_eq!(
            radii[0], 0.8e-6,
            "{path}: the first point is the coarse level"
        );
        assert!(radii.windows(2).all(|w| w[1] < w[0]), "{path}: {radii:?}");
    }
    // The grit-blasted substrate's paper run takes about 28 min: no paper replicas.
    let coarse = ("", splat::case::Level::Coarse);
    let paper = ("_paper", splat::case::Level::Paper);
    for t in ["300K", "900K", "flat_wall", "grit_wall", "grit_substrate"] {
        let levels = if t == "grit_substrate" {
            vec![coarse]
        } else {
            vec![coarse, paper]
        };
        for (suffix, level) in levels {
            let path = format!("cases/studies/scatter_{t}{suffix}.toml");
            let s = splat::sweep::load(Path::new(&path)).unwrap();
            // 64 coarse shifts on the preheated substrates, where 16 did not resolve their
            // spread factors' ordering; 16 on the others, 12 at paper.
            let runs = match (suffix, t) {
                ("", "300K" | "900K") => 64,
                ("", _) => 16,
                _ => 12,
            };
            assert_eq!(s.points.len(), runs, "{path}");
            assert!(s.points.iter().all(|p| p.level == level), "{path}");
            // A shift of the droplet is the only axis.
            assert!(
                s.points
                    .iter()
                    .all(|p| p.values.len() == 1 && p.values[0].0 == "fluid[0].center[0]"),
                "{path}"
            );
        }
    }
    let shipped = std::fs::read_dir("cases/studies")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("scatter_"))
        .count();
    assert_eq!(shipped, 9, "every replica study is checked above");
}

/// A committed study's folder (its study.toml and points.csv, no sweep.json, no run
/// folders) renders from the shipped study of the same text; with another text it is
/// refused, and its index.md is left alone.
#[test]
fn a_committed_study_folder_renders_from_its_shipped_study() {
    let dir = scratch("committed");
    std::fs::copy("cases/studies/scatter_300K.toml", dir.join("study.toml")).unwrap();
    std::fs::copy(
        "reports/studies/scatter_300K/points.csv",
        dir.join("points.csv"),
    )
    .unwrap();
    let o = report(&dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    let n = splat::sweep::load(Path::new("cases/studies/scatter_300K.toml"))
        .unwrap()
        .points
        .len();
    assert!(
        md.starts_with("# Study scatter_300K") && md.contains(&format!("{n} of {n} points")),
        "{md}"
    );
    assert!(md.contains("## Replicas"), "{md}");
    std::fs::write(dir.join("index.md"), "kept").unwrap();
    let changed = std::fs::read_to_string(dir.join("study.toml")).unwrap() + "# edited\n";
    std::fs::write(dir.join("study.toml"), changed).unwrap();
    let o = report(&dir);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sweep.json") && err.contains("cases/studies"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("index.md")).unwrap(),
        "kept"
    );
    assert!(!dir.join("summary.json").exists());
}

/// The shipped study loads: 4 diameters x 4 speeds at the coarse level, every point's
/// case valid, the seed's droplet (45 um, 200 m/s) among them.
#[test]
fn shipped_study_validates() {
    let s = splat::sweep::load(Path::new("cases/studies/al2o3_diameter.toml")).unwrap();
    assert_eq!(s.points.len(), 16);
    assert!(
        s.points
            .iter()
            .all(|p| p.level == splat::case::Level::Coarse)
    );
    let seed = s.points.iter().find(|p| {
        p.values
            .iter()
            .any(|(k, v)| k == "fluid[0].diameter" && v.as_float() == Some(4.5e-5))
            && p.values
                .iter()
                .any(|(k, v)| k == "fluid[0].velocity[2]" && v.as_float() == Some(-200.0))
    });
    assert_eq!(seed.map(|p| p.id.as_str()), Some("p010"));
}
