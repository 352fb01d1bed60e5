//! End-to-end tests of `splat run` and `splat check` on the verification cases (smoke level).

use std::path::{Path, PathBuf};
use std::process::Command;

fn splat() -> Command {
    Command::new(env!("CARGO_BIN_EXE_splat"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("splat-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn metrics(dir: &Path) -> serde_json::Map<String, serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("metrics.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn series(dir: &Path, column: &str) -> Vec<(f64, f64)> {
    let mut r = csv::Reader::from_path(dir.join("series.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let (ti, ci) = (
        h.iter().position(|c| c == "t").unwrap(),
        h.iter().position(|c| c == column).unwrap(),
    );
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[ti].parse().unwrap(), rec[ci].parse().unwrap())
        })
        .collect()
}

/// A copy of a verification case with another end time, written into `dir`.
fn shortened(case: &str, end_time: f64, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(format!("cases/verification/{case}.toml")).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("end_time") {
                format!("end_time = {end_time}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(format!("{case}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_case_is_rejected_with_file_and_field_and_writes_nothing() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("bad.toml");
    let text = std::fs::read_to_string("cases/verification/dam_break.toml").unwrap();
    std::fs::write(
        &case,
        text.replace("cfl_factor", "x")
            .replace("dt_max = 2e-3", "dt_max = 2e-3\ncfl_factor = 1.5"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = splat()
        .args([
            "run",
            case.to_str().unwrap(),
            "--level",
            "smoke",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("solver.cfl_factor"),
        "{err}"
    );
    assert!(!out.exists(), "nothing may be written for a bad case");

    std::fs::write(&case, text.replace("[physics]", "[physics]\ncolour = 3")).unwrap();
    let o = splat()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("colour"), "{err}");
    assert!(!out.exists());

    let o = splat().args(["run", "no/such/case.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/case.toml"));
    let o = splat()
        .args([
            "run",
            "cases/verification/dam_break.toml",
            "--level",
            "huge",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn check_prints_counts_as_json() {
    let o = splat()
        .args([
            "check",
            "cases/verification/hydrostatic.toml",
            "--level",
            "smoke",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["fluid_particles"], 2000);
    for k in [
        "particles",
        "substrate_particles",
        "estimated_steps",
        "estimated_memory_bytes",
    ] {
        assert!(v[k].as_f64().unwrap() >= 0.0, "{k}");
    }
    assert!(v["particles"].as_u64().unwrap() > 2000);
    // The memory budget: 1 KiB per fluid particle, 256 B per wall or substrate particle.
    let count = |k: &str| v[k].as_u64().unwrap();
    assert_eq!(
        count("memory_budget_bytes"),
        1024 * count("fluid_particles")
            + 256 * (count("boundary_particles") + count("substrate_particles"))
    );
}

#[test]
fn run_is_bitwise_identical_with_one_and_two_threads() {
    let dir = scratch("det");
    let case = shortened("dam_break", 0.06, &dir);
    let mut outs = Vec::new();
    for threads in ["1", "2", "2"] {
        let out = dir.join(format!("t{threads}-{}", outs.len()));
        let o = splat()
            .args([
                "run",
                case.to_str().unwrap(),
                "--level",
                "smoke",
                "--threads",
                threads,
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(out);
    }
    let read = |p: &Path| std::fs::read(p).unwrap();
    for other in &outs[1..] {
        assert_eq!(
            read(&outs[0].join("series.csv")),
            read(&other.join("series.csv"))
        );
        let frames = std::fs::read_dir(outs[0].join("frames")).unwrap().count();
        assert!(frames >= 4);
        for f in std::fs::read_dir(outs[0].join("frames")).unwrap() {
            let name = f.unwrap().file_name();
            assert_eq!(
                read(&outs[0].join("frames").join(&name)),
                read(&other.join("frames").join(&name)),
                "{name:?}"
            );
        }
        let (a, b) = (metrics(&outs[0]), metrics(other));
        for (k, v) in &a {
            if !splat::run::is_timing_key(k) {
                assert_eq!(v, &b[k], "{k}");
            }
        }
    }
    let pvd = std::fs::read_to_string(outs[0].join("frames.pvd")).unwrap();
    assert!(pvd.contains("frames/00000.vtu") && outs[0].join("boundary.vtu").exists());
}

/// The surge front of the dam break advances and never outruns Ritter's dry-bed front
/// x0 + 2 sqrt(g H) t (the inviscid shallow-water upper bound).
#[test]
fn dam_break_front_advances_below_ritter_bound() {
    let dir = scratch("dam");
    let case = shortened("dam_break", 0.25, &dir);
    let (out, _) = run_smoke(case.to_str().unwrap(), "dam_out");
    let front = series(&out, "front_x");
    let (x0, h, g): (f64, f64, f64) = (0.2, 0.4, 9.81);
    assert!((front[0].1 - x0).abs() < 1e-9);
    for w in front.windows(2) {
        assert!(w[1].1 >= w[0].1 - 0.005, "front retreats: {w:?}");
    }
    for &(t, x) in &front {
        assert!(x <= x0 + 2.0 * (g * h).sqrt() * t + 0.01, "t={t} x={x}");
    }
    let last = front.last().unwrap();
    assert!(last.1 > 0.5, "front at {last:?}");
    let m = metrics(&out);
    assert_eq!(m["fluid_particles"], 8000.0);
    assert!(m["max_density_error"].as_f64().unwrap() < 0.05);
}

fn run_hydrostatic_smoke(tag: &str) -> serde_json::Map<String, serde_json::Value> {
    run_smoke("cases/verification/hydrostatic.toml", tag).1
}

/// The settled pressure profile (time-averaged probe pressure per layer) matches
/// rho g depth within 2 % below the top two layers. Measured: 0.0139; 0.031 without the
/// gradient correction, 0.063 without the hydrostatic wall pressure.
#[test]
fn hydrostatic_pressure_matches_rho_g_h() {
    let m = run_hydrostatic_smoke("hydro_p");
    let e = m["hydrostatic_pressure_error"].as_f64().unwrap();
    assert!(e > 0.0 && e < 0.02, "hydrostatic_pressure_error {e}");
}

/// The peak speed over every settled step stays below 1 % of sqrt(g H) =
/// 0.014 m/s. Measured: 0.0087 m/s; 0.017 m/s with SPlisHSPlasH's compressed-only warm
/// start (single wall particles rattle for a step; see `WARM_START_DEFICIT`).
#[test]
fn hydrostatic_column_comes_to_rest() {
    let m = run_hydrostatic_smoke("hydro_v");
    let v = m["max_velocity"].as_f64().unwrap();
    assert!(
        v > 0.0 && v < 0.01 * (9.81f64 * 0.2).sqrt(),
        "max_velocity {v}"
    );
}

/// `splat bench` with every model flag runs and reports its keys (a tiny block: this is a
/// smoke test of the command, not a measurement).
#[test]
fn bench_with_all_models_reports_its_keys() {
    let o = splat()
        .args([
            "bench",
            "--n",
            "6",
            "--steps",
            "3",
            "--all",
            "--threads",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["particles"], 216.0);
    for k in [
        "particle_steps_per_second_per_thread",
        "pressure_iterations_mean",
        "divergence_iterations_mean",
        "viscosity_iterations_mean",
        "time_weiler2018",
        "time_xsph_monaghan1989",
        "time_css_lafaurie1994",
        "time_neighbour_search",
    ] {
        assert!(v[k].as_f64().is_some_and(|x| x >= 0.0), "{k}: {}", v[k]);
    }
}

/// The Poiseuille profile is within 3 % of the parabola at the finer resolution
/// and the error decreases with refinement (measured: 0.0178 at r = 0.5 mm, 0.0076 at
/// r = 0.25 mm, order 1.22, with the no-slip mirror and the quartic moment correction).
#[test]
fn poiseuille_profile_within_three_percent_and_converging() {
    let m = run_smoke("cases/verification/poiseuille.toml", "pois").1;
    let (fine, coarse) = (
        m["poiseuille_error"].as_f64().unwrap(),
        m["poiseuille_error_coarse"].as_f64().unwrap(),
    );
    assert!(fine > 0.0 && fine < 0.03, "fine {fine}");
    assert!(fine < coarse, "fine {fine}, coarse {coarse}");
    assert!(m["poiseuille_order"].as_f64().unwrap() > 0.5);
}

fn run_smoke(
    case: &str,
    tag: &str,
) -> (
    std::path::PathBuf,
    serde_json::Map<String, serde_json::Value>,
) {
    run_level(Path::new(case), "smoke", tag)
}

/// A cube in zero gravity becomes a sphere under surface tension (sphericity 0.80 at the
/// start, measured 1.009 at 0.4 s with the CSS, 1.020 with the CSF; target > 0.95).
#[test]
fn cube_relaxes_to_a_sphere() {
    let (out, m) = run_smoke("cases/verification/cube_to_sphere.toml", "cube");
    let s = series(&out, "sphericity");
    assert!(s[0].1 < 0.85, "start {}", s[0].1);
    let end = m["sphericity"].as_f64().unwrap();
    assert!(end > 0.95, "sphericity {end}");
}

/// A stretched droplet oscillates with Rayleigh's mode-2 period within 10 %
/// (measured 0.0693 s against 0.0703 s: 0.014; the CSF: 0.0646 s, 0.081), and the
/// oscillation is clean: no later excursion exceeds the initial deformation (the CSF
/// force pumped energy in before its colour gradient was averaged: 0.108 grew to 0.31).
#[test]
fn droplet_oscillates_with_the_rayleigh_period() {
    let (out, m) = run_smoke("cases/verification/oscillating_droplet.toml", "osc");
    let e = m["oscillation_period_error"].as_f64().unwrap();
    assert!(e < 0.1, "oscillation_period_error {e}");
    let d = series(&out, "deformation");
    let d0 = d[0].1.abs();
    let later = d
        .iter()
        .filter(|(t, _)| *t > 0.035)
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max);
    assert!(
        later < d0,
        "deformation {later} after half a period, {d0} at the start"
    );
}

/// Ten times less viscous (Ohnesorge number 0.003), the droplet keeps every particle:
/// measured 0 of 4,192 lost, period error 0.004 (the CSF lost 85, and 511 with its
/// per-particle curvature unaveraged).
#[test]
fn light_droplet_keeps_every_particle() {
    let (_, m) = run_smoke(
        "cases/variants/oscillating_droplet_oh0003.toml",
        "osc-light",
    );
    let lost = m["escaped_particles"].as_f64().unwrap();
    assert!(lost == 0.0, "{lost} particles left");
    let e = m["oscillation_period_error"].as_f64().unwrap();
    assert!(e < 0.1, "oscillation_period_error {e}");
}

/// The melt viscosity mu(T) of the material file reaches the solver: the variant with
/// `viscosity_table = true` runs, and its splat differs from the paper case's at the same
/// level (at the coarse level: spread factor 2.077 against 2.070, splash 0.076 against 0.036).
#[test]
fn viscosity_table_variant_runs_and_changes_the_splat() {
    let (a, _) = run_smoke("cases/paper/preheated_300K.toml", "mu-const");
    let (b, m) = run_smoke(
        "cases/variants/preheated_300K_viscosity_table.toml",
        "mu-table",
    );
    assert!(m["spread_factor"].as_f64().unwrap() > 1.0);
    let ke = |d: &Path| series(d, "kinetic_energy");
    assert_ne!(ke(&a), ke(&b), "mu(T) left the run unchanged");
}

/// A copy of `text` with the first line of each `key = ...` replaced by `key = value`.
fn with_keys(text: &str, keys: &[(&str, String)]) -> String {
    let mut done = vec![false; keys.len()];
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            for (n, (k, v)) in keys.iter().enumerate() {
                if !done[n] && l.starts_with(&format!("{k} =")) {
                    done[n] = true;
                    return format!("{k} = {v}");
                }
            }
            l.to_string()
        })
        .collect();
    assert!(done.iter().all(|d| *d), "keys {keys:?}");
    lines.join("\n")
}

/// The mode-2 droplet from Ohnesorge number mu / sqrt(rho sigma R) = 0.003 to 0.1, at
/// R = 10 mm and at 5 mm with the particles, the domain and the time step scaled alike:
/// the period within 10 % of Rayleigh's and no particle lost. Measured at smoke (CSS),
/// Oh 0.003 / 0.01 / 0.03 / 0.1: errors 0.005 / 0.001 / 0.037 / 0.042 at 10 mm, 0.012 /
/// 0.001 / 0.037 / 0.034 at 5 mm, none lost (with the pull applied along each particle's
/// own normal, 8 left at 5 mm and Oh 0.003). The CSF gave 0.032 / 0.126 / 0.083 / 0.064.
#[test]
fn droplet_period_holds_from_ohnesorge_0003_to_01_at_two_radii() {
    let dir = scratch("oh-sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string("cases/verification/oscillating_droplet.toml").unwrap();
    let mut worst = (0.0f64, String::new());
    for (radius, tag) in [(0.01f64, "r10"), (0.005, "r5")] {
        let f = radius / 0.01;
        let t = f.powf(1.5);
        for oh in [0.003f64, 0.01, 0.03, 0.1] {
            let mu = oh * (1000.0 * 1.0 * radius).sqrt();
            let mut keys = vec![("viscosity", format!("{mu}"))];
            if f != 1.0 {
                keys.extend([
                    ("end_time", format!("{}", 0.12 * t)),
                    ("output_interval", format!("{}", 0.005 * t)),
                    ("particle_radius", format!("{}", 0.0005 * f)),
                    ("dt_max", format!("{}", 5e-4 * t)),
                    ("min", format!("[{0}, {0}, {0}]", -0.03 * f)),
                    ("max", format!("[{0}, {0}, {0}]", 0.03 * f)),
                    ("diameter", format!("{}", 2.0 * radius)),
                ]);
            }
            let case = dir.join(format!("{tag}-{oh}.toml"));
            std::fs::write(&case, with_keys(&base, &keys)).unwrap();
            let (_, m) = run_smoke(case.to_str().unwrap(), &format!("oh-{tag}-{oh}"));
            let e = m["oscillation_period_error"].as_f64().unwrap();
            let lost = m["escaped_particles"].as_f64().unwrap();
            let n = m["fluid_particles"].as_f64().unwrap();
            eprintln!("R {radius} m, Oh {oh}: period error {e:.3}, {lost} of {n} lost");
            assert!(e < 0.1, "R {radius} m, Oh {oh}: period error {e}");
            assert!(
                lost == 0.0,
                "R {radius} m, Oh {oh}: {lost} of {n} particles lost"
            );
            if e > worst.0 {
                worst = (e, format!("R {radius} m, Oh {oh}"));
            }
        }
    }
    eprintln!("worst period error {:.3} ({})", worst.0, worst.1);
}

/// The same droplet unstretched stays at rest, with either surface form, over 0.5 s (seven
/// periods): its kinetic energy averages under 5 % of the stretched droplet's mode-2
/// energy sigma 4 pi R^2 0.4 a^2 = 4.8e-6 J (a = 0.0975) from 0.06 s on, and its centre of
/// mass moves at under 1e-4 m/s (0.03 % of the capillary speed sqrt(sigma / (rho R)) =
/// 0.32 m/s) and it turns at under 0.01 rad/s (its surface at under 1e-4 m/s). Measured:
/// the CSS 4.1e-8 J, 1.4e-6 m/s and 2.1e-4 rad/s; the CSF 5.1e-8 J, 9.3e-7 m/s and
/// 8.6e-5 rad/s. Before each free surface lost its net force the droplet drifted off at
/// 12 mm/s by 0.5 s (the CSF: 4.5 mm/s), and before it lost its torque it turned at
/// 0.1 rad/s by 0.5 s; with the raw colour gradient's normals it boiled at 1.5e-4 J.
#[test]
fn droplet_at_rest_stays_at_rest() {
    let dir = scratch("rest");
    std::fs::create_dir_all(&dir).unwrap();
    let case = "cases/verification/oscillating_droplet.toml";
    let text = std::fs::read_to_string(case).unwrap();
    let from = "stretch = [1.1, 0.953462589, 0.953462589]";
    assert!(text.contains(from));
    let text = with_keys(
        &text.replacen(from, "stretch = [1.0, 1.0, 1.0]", 1),
        &[
            ("end_time", "0.5".into()),
            ("output_interval", "0.01".into()),
        ],
    );
    for form in ["css", "csf"] {
        let modified = dir.join(format!("{form}.toml"));
        let text = text.replacen(
            "[solver]",
            &format!("[solver]\nsurface_tension = \"{form}\""),
            1,
        );
        std::fs::write(&modified, text).unwrap();
        let (out, m) = run_smoke(modified.to_str().unwrap(), &format!("rest_{form}"));
        let ke: Vec<f64> = series(&out, "kinetic_energy")
            .into_iter()
            .filter(|(t, _)| *t >= 0.06)
            .map(|(_, v)| v)
            .collect();
        let mean = ke.iter().sum::<f64>() / ke.len() as f64;
        let drift = m["centre_speed_max"].as_f64().unwrap();
        let spin = m["spin_rate_max"].as_f64().unwrap();
        eprintln!(
            "{form}: kinetic energy {mean:.2e} J, centre speed up to {drift:.2e} m/s, \
             spin up to {spin:.2e} rad/s"
        );
        assert!(
            mean < 0.05 * 4.8e-6,
            "{form}: kinetic energy {mean} J at rest"
        );
        assert!(drift < 1e-4, "{form}: the centre moves at {drift} m/s");
        assert!(spin < 1e-2, "{form}: the droplet turns at {spin} rad/s");
    }
}

/// The Taylor-Culick sheet (4 mm thick, eight spacings at smoke): the analysis measures
/// what it says. The half length starts at the block's; Culick's speed is
/// sqrt(2 sigma / (rho h)) of the case; the edge speed is the least-squares fall of the
/// half length L over the run's second half, the rim speed that of the rim's centre
/// L - sqrt(h (L(0) - L) / pi), the pull that of the half's momentum over 2 sigma per unit
/// width, all recomputed here from `series.csv`. Measured: rim 1.013 of Culick's speed,
/// edge 0.870 (it trails the centre by the growing rim's radius), pull 0.962 of 2 sigma,
/// largest part 0.997; the rim speed squared agrees with the pull (1.025).
#[test]
fn sheet_retraction_reports_the_rim_speed_and_pull_against_culick() {
    let (out, m) = run_smoke("cases/verification/sheet_retraction.toml", "sheet");
    let l = series(&out, "half_length");
    assert!((l[0].1 - 0.06).abs() < 1e-12, "starts at {}", l[0].1);
    let culick = m["retraction_speed_culick"].as_f64().unwrap();
    assert!((culick - (2.0f64 / (1000.0 * 0.004)).sqrt()).abs() < 1e-12);
    let fall = |c: &[(f64, f64)]| {
        let late: Vec<&(f64, f64)> = c
            .iter()
            .filter(|(t, y)| *t >= 0.015 - 1e-12 && y.is_finite())
            .collect();
        let n = late.len() as f64;
        let (mt, my) = (
            late.iter().map(|p| p.0).sum::<f64>() / n,
            late.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxy: f64 = late.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
        let sxx: f64 = late.iter().map(|p| (p.0 - mt).powi(2)).sum();
        -sxy / sxx
    };
    let edge = m["retraction_speed"].as_f64().unwrap();
    assert!((edge - fall(&l)).abs() < 1e-9 * culick, "{edge}");
    let centre: Vec<(f64, f64)> = l
        .iter()
        .map(|&(t, x)| {
            (
                t,
                x - (0.004 * (0.06 - x).max(0.0) / std::f64::consts::PI).sqrt(),
            )
        })
        .collect();
    let rim = m["rim_speed"].as_f64().unwrap();
    assert!((rim - fall(&centre)).abs() < 1e-9 * culick, "{rim}");
    assert!(edge < rim, "the edge {edge} trails the rim {rim}");
    let pull = m["rim_pull"].as_f64().unwrap();
    let momentum = series(&out, "half_momentum");
    assert!(
        (pull - fall(&momentum) / (2.0 * 1.0 * 0.008)).abs() < 1e-9,
        "{pull}"
    );
    let e = m["rim_speed_error"].as_f64().unwrap();
    assert!((e - (rim / culick - 1.0).abs()).abs() < 1e-12);
    assert!(e < 0.1, "rim_speed_error {e}");
    assert!((pull - 1.0).abs() < 0.1, "rim pull {pull}");
    let agree = (rim / culick).powi(2) / pull;
    assert!((agree - 1.0).abs() < 0.1, "rim {rim}, pull {pull}");
    assert!((m["rim_pull_error"].as_f64().unwrap() - (pull - 1.0).abs()).abs() < 1e-12);
    let whole = m["sheet_largest_fraction"].as_f64().unwrap();
    assert!(whole > 0.95 && whole <= 1.0 + 1e-12, "{whole}");
    assert!(l.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) < 0.06 - 0.005);
}

/// The seed's droplet on a free-slip wall spreads (smoke level: spread factor
/// 0.39 at the start, largest 2.52 at 0.6 us, then the one-particle-thick sheet tears).
#[test]
fn isothermal_impact_records_the_spread_factor() {
    let (out, m) = run_smoke("cases/verification/isothermal_impact.toml", "impact");
    let s = series(&out, "spread_factor");
    assert_eq!(s.len(), 31);
    assert!(s[0].1 < 0.5, "start {}", s[0].1);
    let max = m["spread_factor_max"].as_f64().unwrap();
    let t = m["spread_factor_max_time"].as_f64().unwrap();
    assert!(max > 1.5 && s.iter().all(|&(_, v)| v <= max), "max {max}");
    assert!(t > 0.0 && t < 3e-6, "at {t}");
}

/// Conduction across a slab between held walls matches the Fourier series within
/// 1 % at the finest of three resolutions and converges at second order; the enthalpy
/// account (particles plus heat into the walls) closes to rounding. Measured: error
/// 3.4e-4, order 2.11, balance 2.2e-15.
#[test]
fn conduction_matches_fourier_series_at_second_order() {
    let (out, m) = run_smoke("cases/verification/conduction_1d.toml", "cond");
    let get = |k: &str| m[k].as_f64().unwrap();
    let e = get("conduction_error");
    assert!(e > 0.0 && e < 0.01, "conduction_error {e}");
    assert!(
        get("conduction_error_2r") > e && get("conduction_error_4r") > get("conduction_error_2r")
    );
    let order = get("conduction_order");
    assert!(order > 1.5, "conduction_order {order}");
    assert!(get("enthalpy_balance_error") < 1e-10);
    assert!(get("wall_heat") > 0.0, "the 1000 K slab heats the walls");
    assert!(get("heat_substeps_mean") >= 2.0, "the heat step sub-cycles");
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header = series.lines().next().unwrap();
    for col in [
        "heat_substeps",
        "wall_heat",
        "total_enthalpy",
        "conduction_error",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "{col} missing: {header}"
        );
    }
}

/// The one-phase Stefan front follows Neumann's solution within 5 % over the
/// second half of the run (latent heat over a 2 K mushy range), with frozen particles
/// rigidified and conducting through their static partners. Measured: largest error 0.013,
/// 6e-5 at the end (4.139 mm against 4.139 mm); solid fraction 1/3 (16 of 48 layers).
#[test]
fn stefan_front_follows_neumann() {
    let (_, m) = run_smoke("cases/verification/stefan.toml", "stefan");
    let e = m["stefan_front_error"].as_f64().unwrap();
    assert!(e > 0.0 && e < 0.05, "stefan_front_error {e}");
    let front = m["stefan_front"].as_f64().unwrap();
    assert!(front > 0.003, "the front moved 4 mm in 2 s: {front}");
    assert!(m["enthalpy_balance_error"].as_f64().unwrap() < 1e-10);
    // Rigid particles sit behind the front: the solid fraction follows it.
    let solid = m["solid_fraction"].as_f64().unwrap();
    assert!(
        (solid - front / 0.012).abs() < 0.03,
        "solid_fraction {solid}"
    );
}

/// Runs `case` at `level` (no frames) into a scratch folder tagged `tag`.
fn run_level(
    case: &Path,
    level: &str,
    tag: &str,
) -> (PathBuf, serde_json::Map<String, serde_json::Value>) {
    let out = scratch(tag);
    let o = splat()
        .arg("run")
        .arg(case)
        .args(["--level", level, "--no-frames", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = metrics(&out);
    (out, m)
}

/// Contact freezing: a melt film 6 and 12 spacings thick (smoke, coarse) on a held cold
/// wall freezes at Neumann's rate: the frozen thickness stays within 0.75 spacings of the
/// front at every output time, at both resolutions (it steps by whole layers, so half a
/// spacing is the best a lattice can do). Measured: 0.53 and 0.63 spacings; 4.0 mm against
/// 4.14 mm at 2 s. The crust grown at twice Neumann's rate fails it.
#[test]
fn crust_front_follows_neumann_at_two_resolutions() {
    let case = Path::new("cases/verification/crust_growth.toml");
    for level in ["smoke", "coarse"] {
        let (_, m) = run_level(case, level, &format!("crust-{level}"));
        let dev = m["crust_front_deviation"].as_f64().unwrap();
        assert!(
            dev > 0.0 && dev <= 0.75,
            "{level}: crust_front_deviation {dev}"
        );
        let end = m["crust_front_error_end"].as_f64().unwrap();
        assert!(end < 0.05, "{level}: crust_front_error_end {end}");
        assert!(m["enthalpy_balance_error"].as_f64().unwrap() < 1e-10);
    }
    // The same film with the crust growing twice as fast.
    let fast = with_crust_factor(case, 2.0, "crust-fast");
    let (_, m) = run_level(&fast, "smoke", "crust-fast");
    let dev = m["crust_front_deviation"].as_f64().unwrap();
    assert!(dev > 1.0, "a doubled front constant passes: {dev}");
}

/// A copy of a verification-melt `case` with `physics.crust_growth_factor = factor`.
fn with_crust_factor(case: &Path, factor: f64, tag: &str) -> std::path::PathBuf {
    let dir = scratch(&format!("{tag}-case"));
    std::fs::create_dir_all(&dir).unwrap();
    let melt = std::fs::canonicalize("reference/materials/verification_melt.toml").unwrap();
    let text = std::fs::read_to_string(case)
        .unwrap()
        .replace(
            "../../reference/materials/verification_melt.toml",
            melt.to_str().unwrap(),
        )
        .replace(
            "contact_freezing = true",
            &format!("contact_freezing = true\ncrust_growth_factor = {factor:?}"),
        );
    let path = dir.join(format!("{tag}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// A melt on a block of its own frozen material (a droplet landing on an earlier splat)
/// freezes at Neumann's rate for a half-space of that solid, lambda e^(lambda^2)
/// (1 + erf(lambda)) = St / sqrt(pi): front 2.72 mm at 4 s, where a wall held at the
/// block's 900 K would give 5.85 mm. Measured: the largest deviation 0.58 spacings at
/// smoke and 0.65 at coarse, the end error 0.10 and 0.08; the SPH temperature front ends
/// within 0.016 and 0.003 of Neumann's. At half the rate the deviation is 1.02 spacings.
#[test]
fn crust_on_frozen_material_follows_neumann_on_a_half_space() {
    let case = Path::new("cases/verification/crust_on_frozen.toml");
    for level in ["smoke", "coarse"] {
        let (_, m) = run_level(case, level, &format!("frozen-{level}"));
        let exact = m["stefan_front_exact"].as_f64().unwrap();
        assert!((exact - 2.7219e-3).abs() < 1e-6, "{level}: Neumann {exact}");
        let dev = m["crust_front_deviation"].as_f64().unwrap();
        assert!(dev <= 0.75, "{level}: crust_front_deviation {dev}");
        let end = m["crust_front_error_end"].as_f64().unwrap();
        assert!(end < 0.15, "{level}: crust_front_error_end {end}");
        let sph = m["stefan_front_error_end"].as_f64().unwrap();
        assert!(sph < 0.03, "{level}: stefan_front_error_end {sph}");
        assert!(m["enthalpy_balance_error"].as_f64().unwrap() < 1e-10);
    }
    let slow = with_crust_factor(case, 0.5, "frozen-slow");
    let (_, m) = run_level(&slow, "smoke", "frozen-slow");
    let dev = m["crust_front_deviation"].as_f64().unwrap();
    assert!(dev > 0.9, "a halved front constant passes: {dev}");
}

/// A film sliding over a wall that grips it (contact freezing) and over a frozen layer of
/// its own material (rigid particles, the velocity mirrored through their surface) slows
/// as the Stokes layer with a no-slip floor: the mean velocity over U within 0.05 of it at
/// every output time. Measured: 0.036 on the wall, 0.024 on the frozen layer (0.065 with the
/// rigid particles at rest instead of mirrored; 0.83 free-slip, without the grip). Free
/// slip would keep it at 1, twice the viscosity would leave 0.035 against 0.173 at the end.
#[test]
fn sliding_films_slow_as_the_stokes_layer() {
    for (case, tag) in [
        ("cases/verification/sliding_film.toml", "film-wall"),
        ("cases/verification/sliding_film_frozen.toml", "film-frozen"),
    ] {
        let (_, m) = run_smoke(case, tag);
        let e = m["film_speed_error"].as_f64().unwrap();
        assert!(e < 0.05, "{case}: film_speed_error {e}");
        let (u, exact) = (
            m["film_speed"].as_f64().unwrap(),
            m["film_speed_exact"].as_f64().unwrap(),
        );
        assert!(
            (exact - 0.1734).abs() < 1e-3 && u < 0.25,
            "{case}: {u} against {exact}"
        );
    }
}

/// Two half-spaces in contact hold the effusivity-weighted interface temperature
/// within 3 % of their difference (the check of the seed's 1100 K). Measured: 1133.24 K
/// against 1133.24 K (error 8e-8). Asserted at 1e-3, tighter than the criterion's 3 %: an
/// arithmetic instead of harmonic mean conductance at the interface gives 0.0025, a doubled
/// conductivity on one side 0.08.
#[test]
fn contact_temperature_is_the_effusivity_mean() {
    let (_, m) = run_smoke("cases/verification/contact_temperature.toml", "contact");
    let e = m["contact_temperature_error"].as_f64().unwrap();
    assert!(e < 1e-3, "contact_temperature_error {e}");
    let exact = m["contact_temperature_exact"].as_f64().unwrap();
    assert!((exact - 1133.24).abs() < 0.01, "exact {exact}");
}

/// A melt on a discretized substrate (static particles conducting through their
/// own static lists and with the fluid) holds the same effusivity-mean interface
/// temperature, and the isolated system (adiabatic bottom) conserves its enthalpy.
/// Measured: 1133.15 K against 1133.24 K (error 4.2e-5), balance 8e-15.
#[test]
fn contact_temperature_on_a_discretized_substrate() {
    let out = scratch("contact_sub");
    let o = splat()
        .args([
            "run",
            "cases/verification/contact_substrate.toml",
            "--level",
            "smoke",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = metrics(&out);
    let get = |k: &str| m[k].as_f64().unwrap();
    assert!(get("contact_temperature_error") < 1e-3);
    assert!(get("enthalpy_balance_error") < 1e-10);
    assert_eq!(get("wall_heat"), 0.0);
    assert_eq!(get("substrate_particles"), 1440.0);
    assert_eq!(get("boundary_particles"), 0.0);
    let t_max = get("substrate_temperature_max");
    assert!(
        t_max > 1000.0 && t_max < 1134.0,
        "substrate_temperature_max {t_max}"
    );
    let frames = std::fs::read_dir(out.join("substrate")).unwrap().count();
    assert_eq!(frames, 21);
    assert!(out.join("substrate.pvd").exists());
}

/// Heat with a substrate is bitwise identical with 1 and 2 threads: series, metrics and
/// the fluid and substrate frames (the substrate's scatter is serial, the fluid's sums
/// are deterministic reductions).
#[test]
fn heat_with_a_substrate_is_bitwise_identical_with_one_and_two_threads() {
    let dir = scratch("det_heat");
    let outs: Vec<_> = ["1", "2"]
        .iter()
        .map(|threads| {
            let out = dir.join(format!("t{threads}"));
            let o = splat()
                .args([
                    "run",
                    "cases/verification/contact_substrate.toml",
                    "--level",
                    "smoke",
                ])
                .args(["--threads", threads, "--out"])
                .arg(&out)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            out
        })
        .collect();
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(
        read(&outs[0].join("series.csv")),
        read(&outs[1].join("series.csv"))
    );
    for sub in ["frames", "substrate"] {
        for f in std::fs::read_dir(outs[0].join(sub)).unwrap() {
            let name = f.unwrap().file_name();
            assert_eq!(
                read(&outs[0].join(sub).join(&name)),
                read(&outs[1].join(sub).join(&name)),
                "{sub}/{name:?}"
            );
        }
    }
    let (a, b) = (metrics(&outs[0]), metrics(&outs[1]));
    for (k, v) in &a {
        if !splat::run::is_timing_key(k) {
            assert_eq!(v, &b[k], "{k}");
        }
    }
}

/// A contact conductance h_c in series carries h_c per unit area: in the
/// resistance-dominated limit (h_c sqrt(alpha t) / lambda = 0.005) the substrate takes
/// h_c (T_a - T_b) A t within 3 %. Measured: 0.990 (0.60 before the lattice's contact sum
/// entered the pair conductance).
/// Runs `case` at the smoke level with the first `from` replaced by `to` (no frames);
/// returns its metrics.
fn run_modified(
    case: &str,
    from: &str,
    to: &str,
    tag: &str,
) -> serde_json::Map<String, serde_json::Value> {
    let dir = scratch(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(case).unwrap();
    assert!(text.contains(from), "{from:?} not in {case}");
    let modified = dir.join("case.toml");
    std::fs::write(&modified, text.replacen(from, to, 1)).unwrap();
    let (_, m) = run_smoke(modified.to_str().unwrap(), &format!("{tag}_out"));
    m
}

#[test]
fn contact_conductance_carries_h_c_per_area() {
    let m = run_modified(
        "cases/verification/contact_substrate.toml",
        "bottom = \"adiabatic\"",
        "bottom = \"adiabatic\"\ncontact_conductance = 100.0",
        "hc",
    );
    let q = m["substrate_heat"].as_f64().unwrap();
    let expected = 100.0 * 2200.0 * 0.6e-3 * 0.6e-3 * 0.2;
    assert!(
        (q / expected - 1.0).abs() < 0.03,
        "substrate heat {q} against {expected}"
    );
}

/// A held wall given as a height field (flat, here) conducts like the plane it
/// replaces: its particles get depths and normals from the height field, and the slab
/// still matches the Fourier series within 1 %.
#[test]
fn held_height_field_wall_conducts_like_a_plane() {
    let m = run_modified(
        "cases/verification/conduction_1d.toml",
        "shape = \"plane\"\npoint = [0.003, 0.003, 0.0]\nnormal = [0.0, 0.0, 1.0]\nsize = [0.006, 0.006]",
        "shape = \"height_field\"\norigin = [0.0, 0.0]\nspacing = [0.003, 0.003]\n\
         heights = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
        "hf_wall",
    );
    let e = m["conduction_error"].as_f64().unwrap();
    assert!(e < 0.01, "conduction_error {e}");
}

/// `splat reproduce --level smoke` runs every paper case to its end time, each
/// into its own folder, with the metrics the report needs; `--only` and `--shard` select.
/// It runs the verification cases too and writes the report (checked below).
#[test]
fn reproduce_runs_every_paper_case_at_smoke() {
    let out = scratch("reproduce");
    let o = splat()
        .args(["reproduce", "--level", "smoke", "--no-frames", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    // 0: every comparison passes, 1: one fails (3 would be a case that did not run).
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // It says at the start how long it expects to take and where the report will be.
    let stderr = String::from_utf8_lossy(&o.stderr);
    let first = stderr.lines().next().unwrap_or("");
    assert!(
        first.contains("estimated") && first.contains(" min") && first.contains("index.html"),
        "{first}"
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let cases: Vec<String> = std::fs::read_dir("cases/paper")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(cases.len() >= 6);
    for name in &cases {
        assert!(stdout.contains(&format!("{name}: ok")), "{stdout}");
        let m = metrics(&out.join(name));
        for key in [
            "spread_factor",
            "splat_diameter",
            "splat_diameter_max",
            "splat_height",
            "splash_fraction",
            "circularity",
            "outline_circularity",
            "deposit_spread_factor",
            "deposited_fraction",
            "contact_area_ratio",
            "cooling_rate",
            "solid_fraction",
            "particles",
            "steps",
            "wall_seconds",
        ] {
            assert!(m.contains_key(key), "{name}: {key} missing");
        }
        contact_layer_is_traced(&out.join(name), name);
        let frac =
            m["splash_fraction"].as_f64().unwrap() + m["deposited_fraction"].as_f64().unwrap();
        assert!(frac >= 1.0 - 1e-12, "{name}: splat is part of the deposit");
        if name == "buildup_20" {
            let p = m["coating_porosity"].as_f64().unwrap();
            assert!((0.0..1.0).contains(&p), "{name}: porosity {p}");
            assert!(m["coating_thickness_mean"].as_f64().unwrap() > 0.0);
        } else if name.starts_with("preheated") || name == "grit_substrate" {
            // The temperature profile through splat and substrate at 2 us.
            let prof = std::fs::read_to_string(out.join(name).join("profiles.csv")).unwrap();
            assert!(prof.lines().count() > 5, "{name}: {prof}");
        }
        let t = m["sim_time"].as_f64().unwrap();
        let end = if name == "buildup_20" { 3e-5 } else { 4e-6 };
        assert!((t - end).abs() < 1e-12 * end / 4e-6, "{name} ran to {t}");
        if name.starts_with("preheated") || name == "grit_substrate" {
            let ti = m["max_interface_temperature"].as_f64().unwrap();
            assert!(ti > 500.0 && ti < 2500.0, "{name}: interface {ti}");
        }
    }
    report_compares_every_entry(&out, &o);
    let list = |args: &[&str]| {
        let o = splat()
            .args(["reproduce", "--level", "smoke", "--no-frames", "--out"])
            .arg(out.join("sel"))
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, _, err) = list(&["--only", "no_such_case"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no_such_case"), "{err}");
    let (code, _, err) = list(&["--shard", "3/2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--shard"), "{err}");
}

/// `contact.csv` traces the contact layer at every output time: radial bins of a tenth of
/// the droplet diameter, each with its particles, rigid fraction in [0, 1], temperature
/// within the case's range and finite speeds; the layer exists once the droplet lands and
/// some of it freezes by the end.
fn contact_layer_is_traced(dir: &std::path::Path, name: &str) {
    let text = std::fs::read_to_string(dir.join("contact.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,r,particles,rigid_fraction,temperature,radial_velocity,speed_max")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10, "{name}: {} rows", rows.len());
    let times: std::collections::BTreeSet<u64> = rows.iter().map(|r| r[0].to_bits()).collect();
    assert!(times.len() > 5, "{name}: {} times", times.len());
    for r in &rows {
        assert!(r[2] >= 1.0, "{name}: empty bin {r:?}");
        assert!((0.0..=1.0).contains(&r[3]), "{name}: rigid fraction {r:?}");
        assert!(r[4] > 250.0 && r[4] < 2600.0, "{name}: temperature {r:?}");
        assert!(
            r[5].is_finite() && r[6] >= 0.0 && r[6] < 1e4,
            "{name}: speed {r:?}"
        );
        // Bins are a tenth of the 45 um diameter wide.
        let b = r[1] / 4.5e-6;
        assert!((b - b.round()).abs() < 1e-6, "{name}: bin edge {r:?}");
    }
    let last = rows.last().unwrap()[0];
    assert!(
        rows.iter().any(|r| r[0] == last && r[3] > 0.0),
        "{name}: nothing in the contact layer froze"
    );
}

/// At the paper level the particle counts match the seed within 2 %: droplet
/// 91,136, preheated cases 1,972,736 in all with a 1,881,600-particle substrate, the
/// discretized grit-blasted substrate 3,520,932 in all, the build-up 1,822,720.
#[test]
fn paper_level_counts_match_the_seed() {
    let check = |case: &str| {
        let o = splat()
            .args(["check", case, "--level", "paper", "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let near = |got: f64, want: f64| (got / want - 1.0).abs() < 0.02;
    let flat = check("cases/paper/flat_wall.toml");
    assert!(
        near(flat["fluid_particles"].as_f64().unwrap(), 91136.0),
        "{flat}"
    );
    // The build-up: 20 droplets, 1,822,720 particles.
    let buildup = check("cases/paper/buildup_20.toml");
    assert!(
        near(buildup["fluid_particles"].as_f64().unwrap(), 1_822_720.0),
        "{buildup}"
    );
    // The seed's discretized grit-blasted substrate: 3,520,932 particles in all.
    let grit = check("cases/paper/grit_substrate.toml");
    assert!(
        near(grit["particles"].as_f64().unwrap(), 3_520_932.0),
        "{grit}"
    );
    for t in ["300K", "900K"] {
        let v = check(&format!("cases/paper/preheated_{t}.toml"));
        assert_eq!(v["substrate_particles"].as_u64(), Some(1_881_600), "{v}");
        assert!(near(v["particles"].as_f64().unwrap(), 1_972_736.0), "{v}");
        assert!(near(v["fluid_particles"].as_f64().unwrap(), 91136.0), "{v}");
    }
}

/// A droplet stream releases seeded droplets one after another during the run;
/// each joins with its temperature and enthalpy, and the energy account includes what
/// they bring (the build-up's machinery, on two droplets of the flat-wall case).
#[test]
fn stream_releases_droplets_during_the_run() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string("cases/paper/flat_wall.toml").unwrap();
    let (head, rest) = text.split_once("[[fluid]]").unwrap();
    let walls = &rest[rest.find("[[walls]]").unwrap()..];
    let stream = "[[streams]]\nmaterial = \"alumina\"\ncount = 2\ninterval = 1e-6\nseed = 7\n\
                  diameter = 4.5e-5\ncenter_z = 3.6e-5\nregion_min = [-2e-5, -2e-5]\n\
                  region_max = [2e-5, 2e-5]\nvelocity = [0.0, 0.0, -200.0]\ntemperature = 2500.0\n\n";
    let case_text = format!("{head}{stream}{walls}")
        .replace("end_time = 4e-6", "end_time = 2e-6")
        .replace("../../reference", &format!("{root}/reference"));
    let dir = scratch("stream");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("stream.toml");
    std::fs::write(&case, case_text).unwrap();
    let (out, m) = run_smoke(case.to_str().unwrap(), "stream_out");
    let single = run_smoke("cases/paper/flat_wall.toml", "stream_single").1;
    let one = single["fluid_particles"].as_f64().unwrap();
    assert!(m["fluid_particles"].as_f64().unwrap() > 1.9 * one, "{m:?}");
    assert!(m["enthalpy_balance_error"].as_f64().unwrap() < 1e-10);
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "total_enthalpy").unwrap();
    let h: Vec<f64> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(
        h.last().unwrap() > &(1.5 * h[0]),
        "the second droplet's enthalpy joined"
    );
}

/// The grit-blasted surfaces come out with Ra within 5 % of the seed's 6 um at
/// every level, as generated and as the particle lattice resolves them, with undercut
/// pockets (`splat check --json` reports them).
#[test]
fn grit_surfaces_have_the_seeds_roughness_at_every_level() {
    for case in [
        "cases/paper/grit_wall.toml",
        "cases/paper/grit_substrate.toml",
    ] {
        for level in ["smoke", "coarse", "paper"] {
            let o = splat()
                .args(["check", case, "--level", level, "--json"])
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let sf = &v["surfaces"][0];
            for key in ["ra", "ra_sampled"] {
                let ra = sf[key].as_f64().unwrap();
                assert!((ra / 6e-6 - 1.0).abs() < 0.05, "{case} {level} {key}: {ra}");
            }
            assert!(sf["pockets"].as_u64().unwrap() >= 10, "{sf}");
        }
    }
}

/// A measured height map (CSV of x, y, z in m) is imported as a rough wall;
/// ragged rows, NaN and a non-uniform grid are rejected naming the file, the line and
/// what was expected.
#[test]
fn height_map_import_and_its_errors() {
    let dir = scratch("height_map");
    std::fs::create_dir_all(&dir).unwrap();
    // A 60 um x 60 um map at 1 um: a sine ridge pattern of amplitude 5 um.
    let grid = |last_x: f64| {
        let mut csv = String::from("x,y,z\n");
        for j in 0..=60 {
            for i in 0..=60 {
                let x = if i == 60 { last_x } else { i as f64 * 1e-6 };
                let y = j as f64 * 1e-6;
                let z = 5e-6 * (2.0 * std::f64::consts::PI * x / 2e-5).sin();
                csv.push_str(&format!("{x:e},{y:e},{z:e}\n"));
            }
        }
        csv
    };
    let csv = grid(60e-6);
    std::fs::write(dir.join("map.csv"), &csv).unwrap();
    let case = |map: &str| {
        format!(
            r#"name = "map"
end_time = 1e-7
output_interval = 1e-7
[levels.smoke]
particle_radius = 1e-6
[domain]
min = [-4e-5, -4e-5, -2e-5]
max = [4e-5, 4e-5, 4e-5]
[[materials]]
name = "m"
density = 1000.0
[[fluid]]
shape = "sphere"
material = "m"
center = [0.0, 0.0, 2e-5]
diameter = 1.6e-5
[[walls]]
shape = "rough"
point = [0.0, 0.0, 0.0]
size = [5e-5, 5e-5]
[walls.roughness]
height_map = "{map}"
"#
        )
    };
    std::fs::write(dir.join("ok.toml"), case("map.csv")).unwrap();
    let o = splat()
        .args(["check", "--level", "smoke", "--json"])
        .arg(dir.join("ok.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Ra of a sine of amplitude a is 2 a / pi = 3.18 um.
    let ra = v["surfaces"][0]["ra"].as_f64().unwrap();
    assert!(
        (ra / (2.0 * 5e-6 / std::f64::consts::PI) - 1.0).abs() < 0.05,
        "{ra}"
    );
    assert!(
        v["boundary_particles"].as_u64().unwrap() > 2 * 25 * 25,
        "{v}"
    );
    let lines: Vec<&str> = csv.lines().collect();
    let bad = [
        (
            "ragged.csv",
            format!("{}\n{}\n1e-6,2e-6\n", lines[0], lines[1]),
            "line 3: expected 3 fields",
        ),
        (
            "nan.csv",
            csv.replacen("0e0,0e0,0e0", "0e0,0e0,NaN", 1),
            "z is NaN",
        ),
        ("uneven.csv", grid(60.5e-6), "x is not uniformly spaced"),
        (
            "small.csv",
            format!("{}\n0,0,0\n1e-6,0,0\n0,1e-6,0\n1e-6,1e-6,0\n", lines[0]),
            "the map spans",
        ),
    ];
    for (name, text, want) in bad {
        std::fs::write(dir.join(name), text).unwrap();
        std::fs::write(dir.join("bad.toml"), case(name)).unwrap();
        let o = splat()
            .args(["check", "--level", "smoke"])
            .arg(dir.join("bad.toml"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        for part in ["bad.toml", "walls[0].roughness.height_map", name, want] {
            assert!(err.contains(part), "{name}: {part:?} not in {err}");
        }
    }
}

/// The report of a smoke reproduction compares every entry of
/// `reference/paper.toml`, gives every comparison the fields `summary.json` promises, runs
/// the verification cases against `reference/analytic.toml`, exits 1 exactly when a
/// comparison fails, writes a self-contained HTML page with its figures, and its Markdown
/// tables (2 significant digits) match the stored snapshot.
fn report_compares_every_entry(out: &Path, o: &std::process::Output) {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let paper: toml::Table =
        toml::from_str(&std::fs::read_to_string("reference/paper.toml").unwrap()).unwrap();
    let entries = paper["entry"].as_array().unwrap();
    let comps = summary["comparisons"].as_array().unwrap();
    assert_eq!(comps.len(), entries.len());
    for (e, c) in entries.iter().zip(comps) {
        assert_eq!(e["case"].as_str(), c["case"].as_str());
        assert_eq!(e["metric"].as_str(), c["metric"].as_str());
        for k in [
            "case",
            "metric",
            "value",
            "reference",
            "tolerance",
            "kind",
            "pass",
        ] {
            assert!(c.get(k).is_some(), "{k} missing in {c}");
        }
        // Every case ran, so every row has a verdict.
        assert!(c.get("not_run").is_none(), "{c}");
    }
    assert!(summary.get("not_run").is_none());
    let verification = summary["verification"].as_array().unwrap();
    let analytic: toml::Table =
        toml::from_str(&std::fs::read_to_string("reference/analytic.toml").unwrap()).unwrap();
    assert_eq!(
        verification.len(),
        analytic["verification"].as_array().unwrap().len()
    );
    let failed = comps
        .iter()
        .chain(verification)
        .any(|c| c["pass"].as_bool() == Some(false));
    assert_eq!(o.status.code(), Some(if failed { 1 } else { 0 }));
    assert_eq!(summary["pass"].as_bool(), Some(!failed));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("data:image/png;base64,"), "figures embedded");
    for f in summary["figures"].as_array().unwrap() {
        let f = f.as_str().unwrap();
        assert!(
            out.join(f).exists() && out.join(f).with_extension("svg").exists(),
            "{f}"
        );
    }
    assert!(out.join("figures/spread_factor.png").exists());
    // One figure per seed figure, written and non-empty, each beside the seed's caption
    // and splat's numbers in the report.
    let seed = summary["seed_figures"].as_array().unwrap();
    let names: Vec<&str> = seed.iter().map(|f| f["figure"].as_str().unwrap()).collect();
    assert_eq!(names, ["Fig. 3", "Fig. 4", "Fig. 5", "Fig. 6", "Fig. 7"]);
    let md = std::fs::read_to_string(out.join("index.md")).unwrap();
    for f in seed {
        let file = f["file"].as_str().unwrap();
        for ext in ["png", "svg"] {
            let p = out.join(file).with_extension(ext);
            let len = std::fs::metadata(&p).map_or(0, |m| m.len());
            assert!(len > 10_000, "{} is {len} bytes", p.display());
        }
        assert!(md.contains(&format!("]({file})")), "index.md shows {file}");
        assert!(
            md.contains(f["seed"].as_str().unwrap()),
            "the seed's statement"
        );
        let numbers = f["splat"].as_str().unwrap();
        assert!(!numbers.contains("missing"), "{file}: {numbers}");
        assert!(html.contains(&format!("alt=\"{}\"", f["figure"].as_str().unwrap())));
    }
    assert!(out.join("index.md").exists());
    // `splat report DIR` re-renders the same summary without running anything.
    let again = splat().arg("report").arg(out).output().unwrap();
    assert_eq!(again.status.code(), o.status.code());
    let s2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s2["comparisons"], summary["comparisons"]);
    // The tables, rounded, against the stored snapshot.
    let opts = splat::report::ReportOptions {
        dir: out.to_path_buf(),
        cases: "cases/paper".into(),
        reference: "reference".into(),
    };
    let s = splat::report::render(&opts).unwrap();
    let paper: splat::report::reference::Paper =
        splat::report::reference::load(Path::new("reference/paper.toml")).unwrap();
    insta::assert_snapshot!(
        "smoke_report_tables",
        splat::report::write::tables(&s, &paper, 2)
    );
}

/// Two shards into one folder, then `splat report`, give the same comparisons as
/// one unsharded run.
#[test]
fn shards_merge_into_the_same_report() {
    let sel = "flat_wall,grit_wall,cube_to_sphere,contact_temperature";
    let run = |dir: &Path, shard: Option<&str>| {
        let mut c = splat();
        c.args([
            "reproduce",
            "--level",
            "smoke",
            "--no-frames",
            "--only",
            sel,
            "--out",
        ])
        .arg(dir);
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        let o = c.output().unwrap();
        assert!(
            o.status.code().is_some_and(|c| c <= 1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (one, two) = (scratch("unsharded"), scratch("sharded"));
    run(&one, None);
    run(&two, Some("1/2"));
    run(&two, Some("2/2"));
    let o = splat().arg("report").arg(&two).output().unwrap();
    assert!(o.status.code().is_some_and(|c| c <= 1));
    let read = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let (a, b) = (read(&one), read(&two));
    for k in [
        "comparisons",
        "estimates",
        "verification",
        "figures",
        "pass",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    assert!(b["verification"].as_array().unwrap().len() >= 2);
}

/// `splat run` into a folder holding another run's outputs refuses (exit 2, naming
/// the folder and `--force`) and writes nothing; with `--force` it replaces them.
#[test]
fn run_refuses_a_used_folder_unless_forced() {
    let out = scratch("used");
    let run = |extra: &[&str]| {
        splat()
            .args([
                "run",
                "cases/verification/contact_temperature.toml",
                "--level",
                "smoke",
                "--no-frames",
                "--out",
            ])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(run(&[]).status.success());
    let before = std::fs::read(out.join("metrics.json")).unwrap();
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--force") && err.contains("metrics.json"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("metrics.json")).unwrap(), before);
    let o = run(&["--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A time step that collapses below `solver.dt_min` stops the run with exit 3 and
/// a message naming the step, the time, the speed, the particle and its position, and a
/// hint; nothing half-written is left (no metrics.json).
#[test]
fn collapsed_time_step_stops_the_run_with_a_diagnosis() {
    let dir = scratch("collapse");
    std::fs::create_dir_all(&dir).unwrap();
    let case = "cases/verification/isothermal_impact.toml";
    let text = std::fs::read_to_string(case).unwrap();
    // The droplet at 200 m/s needs steps near 1e-9 s; a 5e-9 s minimum cannot be kept.
    let modified = text.replacen("dt_max = 1e-8", "dt_max = 1e-8\ndt_min = 5e-9", 1);
    assert_ne!(modified, text);
    std::fs::write(dir.join("case.toml"), modified).unwrap();
    let o = splat()
        .args(["run", "--level", "smoke", "--no-frames", "--out"])
        .arg(dir.join("out"))
        .arg(dir.join("case.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    for part in [
        "time step collapsed at step",
        "t = ",
        "m/s at particle",
        "(id ",
        "hint",
    ] {
        assert!(err.contains(part), "{part:?} not in {err}");
    }
    assert!(!dir.join("out/metrics.json").exists());
}

/// A report over a reproduction that left cases out (`--only`): their rows read "not run"
/// with no verdict and do not count against it, while a case whose run failed (its folder
/// holds `failed.txt`, which `splat reproduce` leaves, and no metrics) fails its rows.
#[test]
fn rows_of_cases_left_out_read_not_run_and_failed_runs_fail() {
    let out = scratch("not-run");
    let cases = out.join("cases");
    std::fs::create_dir_all(&cases).unwrap();
    std::fs::write(
        cases.join("broken.toml"),
        "name = \"broken\"\nend_time = -1.0\n",
    )
    .unwrap();
    let o = splat()
        .args([
            "reproduce",
            "--level",
            "smoke",
            "--no-verification",
            "--no-frames",
        ])
        .arg("--cases")
        .arg(&cases)
        .arg("--out")
        .arg(out.join("runs"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let failed = std::fs::read_to_string(out.join("runs/broken/failed.txt")).unwrap();
    assert!(failed.contains("broken.toml"), "{failed}");

    // One case with its metrics, one failed run, the rest left out.
    let dir = out.join("report");
    std::fs::create_dir_all(dir.join("flat_wall")).unwrap();
    std::fs::create_dir_all(dir.join("grit_wall")).unwrap();
    std::fs::write(
        dir.join("flat_wall/metrics.json"),
        r#"{"spread_factor": 1.9, "spread_end_time": 1.1e-6, "outline_circularity": 0.9}"#,
    )
    .unwrap();
    std::fs::write(dir.join("grit_wall/failed.txt"), "the run failed\n").unwrap();
    let o = splat().arg("report").arg(&dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("cases not run here (preheated_300K"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let row = |case: &str, metric: &str| {
        summary["comparisons"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["case"] == case && c["metric"] == metric && c["than_case"].is_null())
            .cloned()
            .unwrap()
    };
    let flat = row("flat_wall", "spread_end_time");
    assert_eq!(flat["pass"].as_bool(), Some(true), "{flat}");
    let grit = row("grit_wall", "spread_end_time");
    assert_eq!(grit["pass"].as_bool(), Some(false), "{grit}");
    assert!(grit.get("not_run").is_none(), "{grit}");
    let left = row("buildup_20", "coating_porosity");
    assert!(left["pass"].is_null() && left["not_run"] == true, "{left}");
    let not_run = summary["not_run"].as_array().unwrap();
    assert!(not_run.iter().any(|c| c == "buildup_20"), "{summary}");
    assert!(!not_run.iter().any(|c| c == "grit_wall" || c == "flat_wall"));
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    assert!(
        md.contains("| buildup_20 | coating_porosity | 0 | – | > | not run |"),
        "{md}"
    );
    assert!(
        md.contains("**grit_wall failed to run**: the run failed"),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
