//! Writing the report: figures from the runs' files, then `summary.json`, `index.md` and a
//! self-contained `index.html` (figures embedded).

use std::collections::BTreeMap;
use std::path::Path;

use super::Summary;
use super::figures::{LineChart, line_chart, map};
use super::reference::{Comparison, Kind, Paper};
use crate::io::atomic::write_atomic;

use super::Runs;

/// Columns `cols` of a CSV file with a header, as rows of f64 (rows with a non-number
/// skipped).
pub(super) fn read_csv(path: &Path, cols: &[&str]) -> Vec<Vec<f64>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return Vec::new();
    };
    let names: Vec<&str> = header.split(',').collect();
    let Some(idx) = cols
        .iter()
        .map(|c| names.iter().position(|n| n == c))
        .collect::<Option<Vec<usize>>>()
    else {
        return Vec::new();
    };
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            idx.iter()
                .map(|&i| f.get(i).and_then(|v| v.parse::<f64>().ok()))
                .collect()
        })
        .collect()
}

/// Whether a case is a single-droplet impact (not the build-up).
pub fn single(m: &BTreeMap<String, f64>) -> bool {
    m.contains_key("spread_factor") && !m.contains_key("coating_porosity")
}

/// The figures; returns their paths relative to `dir` (PNG; an SVG lies beside each).
pub fn figures(dir: &Path, cases: &Runs, verification: &Runs) -> Result<Vec<String>, String> {
    let fig = dir.join("figures");
    std::fs::create_dir_all(&fig).map_err(|e| format!("{}: {e}", fig.display()))?;
    let mut out = Vec::new();
    // Spread factor against time, all single-droplet cases, the seed's final values marked.
    let lines: Vec<(String, Vec<(f64, f64)>)> = cases
        .iter()
        .filter(|(_, m)| single(m))
        .map(|(name, _)| {
            let rows = read_csv(&dir.join(name).join("series.csv"), &["t", "spread_factor"]);
            (
                name.clone(),
                rows.iter().map(|r| (r[0] * 1e6, r[1])).collect(),
            )
        })
        .filter(|(_, l): &(String, Vec<(f64, f64)>)| !l.is_empty())
        .collect();
    if !lines.is_empty() {
        let c = LineChart {
            title: "Spread factor of the deposited splat (Figs. 3, 5)".into(),
            x_label: "t [us]",
            y_label: "spread factor D/d0 [-]",
            lines,
            marks: vec![
                ("seed, 300 K substrate: 2.09".into(), 2.09),
                ("seed, 900 K substrate: 2.18".into(), 2.18),
            ],
            log: false,
        };
        line_chart(&fig.join("spread_factor"), &c)?;
        out.push("figures/spread_factor.png".into());
    }
    // Each single-droplet case at every level found beside DIR: the same quantity at two or
    // three resolutions.
    let levels = super::levels_beside(dir);
    for name in cases.keys().filter(|n| single(&cases[*n])) {
        let lines: Vec<(String, Vec<(f64, f64)>)> = levels
            .iter()
            .filter(|(_, _, runs)| runs.contains_key(name))
            .map(|(level, d, runs)| {
                let r = runs[name]
                    .get("particle_radius")
                    .copied()
                    .unwrap_or(f64::NAN);
                let rows = read_csv(&d.join(name).join("series.csv"), &["t", "spread_factor"]);
                (
                    format!("{level}, r = {:.2} um", r * 1e6),
                    rows.iter().map(|r| (r[0] * 1e6, r[1])).collect(),
                )
            })
            .collect();
        let marks = match name.as_str() {
            "preheated_300K" => vec![("seed: 2.09".to_string(), 2.09)],
            "preheated_900K" => vec![("seed: 2.18".to_string(), 2.18)],
            _ => Vec::new(),
        };
        let c = LineChart {
            title: format!("{name}: spread factor at each level"),
            x_label: "t [us]",
            y_label: "spread factor D/d0 [-]",
            lines,
            marks,
            log: false,
        };
        line_chart(&fig.join(format!("{name}_levels")), &c)?;
        out.push(format!("figures/{name}_levels.png"));
    }
    // Temperature profiles through the splat centre (Figs. 4, 6).
    let profiles: Vec<(String, Vec<(f64, f64)>)> = cases
        .keys()
        .filter_map(|name| {
            let rows = read_csv(
                &dir.join(name).join("profiles.csv"),
                &["t", "z", "temperature"],
            );
            let t0 = rows.first()?[0];
            let l: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r[0] == t0)
                .map(|r| (r[1] * 1e6, r[2]))
                .collect();
            (l.len() > 1).then(|| (format!("{name} at {:.2} us", t0 * 1e6), l))
        })
        .collect();
    if !profiles.is_empty() {
        let c = LineChart {
            title: "Temperature along the vertical axis through the splat centre".into(),
            x_label: "z [um]",
            y_label: "T [K]",
            lines: profiles,
            marks: Vec::new(),
            log: false,
        };
        line_chart(&fig.join("profiles"), &c)?;
        out.push("figures/profiles.png".into());
    }
    // Top views and sections from the snapshots (Figs. 3 to 7).
    for (name, m) in cases {
        let snaps = super::seed_figures::Snapshots::read(dir, name, m);
        for (k, t) in snaps.times().into_iter().enumerate() {
            let tag = format!("{:.0}ns", t * 1e9);
            let title = format!("{name}: top view at {:.2} us (deposited droplet)", t * 1e6);
            map(&fig.join(format!("{name}_top_{tag}")), &snaps.top(title, t))?;
            out.push(format!("figures/{name}_top_{tag}.png"));
            if k > 0 {
                continue; // one section, at the first snapshot time
            }
            // The build-up's section runs through its voids' row (its only snapshot is the
            // end, where the voids were found); a splat's through its centre.
            let voids = read_csv(&dir.join(name).join("voids.csv"), &["x", "y", "z"]);
            let yc = voids.first().map_or_else(|| snaps.centre_y(t), |v| v[1]);
            let title = format!(
                "{name}: vertical section y = {:.1} um at {:.2} us",
                yc * 1e6,
                t * 1e6
            );
            let marked = voids.iter().map(|v| (v[0], v[2])).collect();
            map(
                &fig.join(format!("{name}_section_{tag}")),
                &snaps.section(title, t, yc, marked),
            )?;
            out.push(format!("figures/{name}_section_{tag}.png"));
        }
    }
    // Convergence of the verification cases that study their own.
    let conv: Vec<(String, Vec<(f64, f64)>)> = [
        (
            "poiseuille",
            vec![("poiseuille_error", 1.0), ("poiseuille_error_coarse", 2.0)],
        ),
        (
            "conduction_1d",
            vec![
                ("conduction_error", 1.0),
                ("conduction_error_2r", 2.0),
                ("conduction_error_4r", 4.0),
            ],
        ),
    ]
    .into_iter()
    .filter_map(|(case, pts)| {
        let m = verification.get(case)?;
        let r = m.get("particle_radius")?;
        let l: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|(k, f)| Some((r * f, *m.get(*k)?)))
            .collect();
        // Observed order between the two finest radii.
        let order = (l.len() > 1).then(|| (l[1].1 / l[0].1).ln() / (l[1].0 / l[0].0).ln());
        order.map(|o| (format!("{case}: observed order {o:.2}"), l))
    })
    .collect();
    if !conv.is_empty() {
        let c = LineChart {
            title: "Verification: error against particle radius".into(),
            x_label: "r [m]",
            y_label: "relative L2 error [-]",
            lines: conv,
            marks: Vec::new(),
            log: true,
        };
        line_chart(&fig.join("convergence"), &c)?;
        out.push("figures/convergence.png".into());
    }
    Ok(out)
}

/// A number with `sig` significant digits (>= 1).
pub fn num_sig(v: f64, sig: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let sig = sig.max(1) as i32;
    if (1e-3..1e5).contains(&a) {
        let e = a.log10().floor() as i32;
        let digits = (sig - 1 - e).max(0) as usize;
        let step = 10f64.powi(e - sig + 1);
        let r = if step > 1.0 {
            (v / step).round() * step
        } else {
            v
        };
        format!("{r:.digits$}")
    } else {
        format!("{v:.*e}", (sig - 1) as usize)
    }
}

fn verdict(c: &Comparison) -> &'static str {
    match c.pass {
        Some(true) => "pass",
        Some(false) => "FAIL",
        None if c.not_run => "not run",
        None => "-",
    }
}

fn kind(c: &Comparison, sig: usize) -> String {
    let k = match c.kind {
        Kind::Equal => format!("= ± {} %", num_sig(100.0 * c.tolerance, sig)),
        Kind::GreaterThan => ">".into(),
        Kind::LessThan => "<".into(),
        Kind::Estimate => "estimate".into(),
    };
    match &c.than_case {
        Some(o) => format!("{k} {o}"),
        None => k,
    }
}

/// The report in Markdown, numbers to 4 significant digits.
pub fn markdown(s: &Summary, paper: &Paper) -> String {
    let mut md = String::new();
    md.push_str("# splat reproduction of Bobzin et al. 2023\n\n");
    md.push_str(&format!(
        "Commit `{}`, rendered on {}. Overall: **{}**.{}\n\n",
        s.commit,
        s.machine,
        match (s.pass, s.not_run.is_empty()) {
            (false, _) => "some comparisons fail",
            (true, true) => "every comparison passes",
            (true, false) => "every comparison that ran passes",
        },
        not_run_sentence(s)
    ));
    for (case, error) in &s.failed_runs {
        md.push_str(&format!("**{case} failed to run**: {error}\n\n"));
    }
    md.push_str(&tables(s, paper, 4));
    md.push_str(&seed_section(s));
    md
}

/// " Not run here, so N of the seed's rows have no verdict: CASES (run them with ...)." or
/// nothing when every case ran.
fn not_run_sentence(s: &Summary) -> String {
    let rows = s.comparisons.iter().filter(|c| c.not_run).count();
    if rows == 0 {
        return String::new();
    }
    let (rows, have) = if rows == 1 {
        ("1 of the seed's rows has".to_string(), "it")
    } else {
        (format!("{rows} of the seed's rows have"), "them")
    };
    format!(
        " Not run here, so {rows} no verdict: {} (run {have} with `splat reproduce --level {} \
         --only {}`).",
        s.not_run.join(", "),
        s.level.as_deref().unwrap_or("LEVEL"),
        s.not_run.join(",")
    )
}

/// Each figure beside the seed's: its caption, the seed's statement, splat's numbers and the
/// picture.
fn seed_section(s: &Summary) -> String {
    let mut md = String::from("\n## Beside the seed's figures\n\n");
    if s.seed_figures.is_empty() {
        md.push_str("No run in this folder holds the cases of the seed's figures.\n");
    }
    for f in &s.seed_figures {
        md.push_str(&format!(
            "### {}: {}\n\nSeed: {}\n\nsplat: {}\n\n![{}]({})\n\n",
            f.figure, f.caption, f.seed, f.splat, f.figure, f.file
        ));
    }
    md
}

/// The report's tables with numbers to `sig` significant digits (the snapshot tests take
/// them at 2).
pub fn tables(s: &Summary, paper: &Paper, sig: usize) -> String {
    let num = |v: f64| num_sig(v, sig);
    let opt = |v: Option<f64>| v.map_or("missing".into(), num);
    let kind = |c: &Comparison| kind(c, sig);
    let secs = |v: Option<f64>| v.map_or("missing".into(), |t| format!("{} s", num(t)));
    let mut md = String::new();
    md.push_str("## The seed's statements against splat\n\n");
    md.push_str("Calibrated rows are the value a case key was fitted to; every other row is splat's prediction. \"splat\" is this folder's single run. Where a replica study beside this folder holds the case at this level (\"The scatter of a single run\"), \"on the replica means\" gives the mean ± standard error over its runs, or how the seed's ordering reads on the means; when one of those runs is this folder's run, bitwise (the same build and case), the verdict is read on the means: a value as the single run's would be, an ordering passing only where it holds by at least two standard errors of the difference. Elsewhere the verdict is the single run's (\"verdict on\").\n\n");
    md.push_str("| case | metric | seed | splat | comparison | verdict | verdict on | on the replica means | basis | unit | where in the seed |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for c in &s.comparisons {
        // A case not run here has no value, rather than a missing one.
        let value = |v: Option<f64>| match v {
            None if c.not_run => "–".to_string(),
            v => opt(v),
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.case,
            c.metric,
            value(c.reference),
            value(c.value),
            kind(c),
            verdict(c),
            match (&c.verdict_on, c.pass) {
                (Some(on), _) => on.as_str(),
                (None, Some(_)) => "single run",
                (None, None) => "–",
            },
            on_means(s, c, sig),
            c.calibrated_by
                .as_ref()
                .map_or("predicted".to_string(), |k| format!("calibrated ({k})")),
            c.unit,
            c.source
        ));
    }
    md.push_str("\n## Analytic estimates (no verdict)\n\n| case | metric | estimate | splat | unit | source |\n|---|---|---|---|---|---|\n");
    for c in &s.estimates {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            c.case,
            c.metric,
            opt(c.reference),
            opt(c.value),
            c.unit,
            c.source
        ));
    }
    md.push_str("\n## Verification against analytic solutions\n\n");
    if s.verification.is_empty() {
        md.push_str("No verification runs in this folder.\n");
    } else {
        md.push_str("| case | metric | splat | criterion | verdict | against |\n|---|---|---|---|---|---|\n");
        for c in &s.verification {
            md.push_str(&format!(
                "| {} | {} | {} | {} {} | {} | {} |\n",
                c.case,
                c.metric,
                opt(c.value),
                kind(c),
                opt(c.reference),
                verdict(c),
                c.source
            ));
        }
    }
    md.push_str("\n## Convergence: the single-droplet cases at each level\n\n");
    md.push_str("Levels found beside this folder. The spread factor is the splat's (the largest piece on the surface) at the end, the maximum its largest at an output time, the deposit's that of everything on the surface at the end. The splat's share is its mass over everything deposited on the surface.\n\n");
    md.push_str("| case | level | r | spread factor | maximum | deposit | splash | splat's share | end of spreading | from contact |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &s.convergence {
        md.push_str(&format!(
            "| {} | {} | {} m | {} | {} | {} | {} | {} | {} | {} |\n",
            r.case,
            r.level,
            num(r.radius),
            num(r.spread_factor),
            num(r.spread_factor_max),
            num(r.deposit_spread_factor),
            num(r.splash_fraction),
            num(r.splat_share_of_deposit),
            secs(r.spread_end_time),
            secs(r.spread_end_time_from_contact)
        ));
    }
    md.push_str(&replica_section(s, sig));
    md.push_str("\n## Tolerances\n\n| name | relative | reason |\n|---|---|---|\n");
    for (k, t) in &paper.tolerances {
        md.push_str(&format!("| {k} | {} | {} |\n", num(t.relative), t.reason));
    }
    md.push_str("\n## Runs\n\n| case | resolution |\n|---|---|\n");
    for (k, v) in &s.levels {
        md.push_str(&format!("| {k} | {v} |\n"));
    }
    md
}

/// A comparison read on the replica means at the report's level: the case's mean ± its
/// standard error and the runs, or for an ordering between two cases its reading and z;
/// "–" without replicas.
fn on_means(s: &Summary, c: &Comparison, sig: usize) -> String {
    let Some(level) = s.level.as_deref() else {
        return "–".into();
    };
    if c.than_case.is_some() {
        return super::replicas::order_of(&s.replica_orders, level, c)
            .map_or("–".into(), |o| format!("{} (z = {:.1})", o.reading, o.z));
    }
    super::replicas::stat_of(&s.replicas, level, &c.case, &c.metric).map_or("–".into(), |r| {
        format!(
            "{} ± {} ({} runs{})",
            num_sig(r.mean, sig),
            num_sig(r.standard_error, sig),
            r.runs,
            if r.holds_report_run == Some(false) {
                "; none is this folder's run"
            } else {
                ""
            }
        )
    })
}

/// The replica studies' scatter and the seed's orderings on their means; empty without
/// replica studies.
fn replica_section(s: &Summary, sig: usize) -> String {
    if s.replicas.is_empty() {
        return String::new();
    }
    let num = |v: f64| num_sig(v, sig);
    let mut md = String::from(
        "\n## The scatter of a single run: replica studies\n\nEach replica study beside this \
         folder (`../studies/`) runs one case at one level several times with the droplet \
         shifted sideways by a few nanometres; the spread of its runs is the scatter of a \
         single run. These rows read the seed's statements and the change from the coarser \
         level on the means. At this folder's level, a study one of whose runs is this \
         folder's run (\"holds this run\") gives the verdicts above.\n\n\
         | case | level | study | runs | metric | mean | standard deviation | standard error | seed | mean against the seed | from the coarser level | holds this run |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let pct = |v: f64| format!("{:+.1} %", 100.0 * v);
    for r in &s.replicas {
        let (seed, off) = r.seed.map_or(("–".into(), "–".into()), |v| {
            (num(v), pct(r.mean / v - 1.0))
        });
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {seed} | {off} | {} | {} |\n",
            r.case,
            r.level,
            r.study,
            r.runs,
            r.metric,
            num(r.mean),
            num(r.sd),
            num(r.standard_error),
            r.change_from_coarser.map_or("–".into(), pct),
            match r.holds_report_run {
                Some(true) => "yes",
                Some(false) => "no",
                None => "–",
            }
        ));
    }
    if !s.replica_orders.is_empty() {
        md.push_str(&format!(
            "\nThe seed's orderings on the means: z is the difference over its standard error, \
             positive where it agrees with the seed; an ordering holds or is reversed at \
             |z| >= {}.\n\n| case | level | metric | seed | difference of the means | standard error | z | reading |\n|---|---|---|---|---|---|---|---|\n",
            super::replicas::RESOLVED_Z
        ));
        for o in &s.replica_orders {
            let rel = if o.kind == Kind::LessThan { "<" } else { ">" };
            md.push_str(&format!(
                "| {} | {} | {} | {rel} {} | {} | {} | {:.1} | {} |\n",
                o.case,
                o.level,
                o.metric,
                o.than_case,
                num(o.difference),
                num(o.standard_error),
                o.z,
                o.reading
            ));
        }
    }
    md
}

/// Base64 (RFC 4648) of bytes.
fn base64(b: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(b.len().div_ceil(3) * 4);
    for c in b.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Markdown tables to HTML (the subset `markdown` writes: headings, paragraphs, tables).
fn html(md: &str, dir: &Path, figures: &[String]) -> String {
    let mut h = String::from(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>splat reproduction</title>\
         <style>body{font-family:sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:collapse}\
         td,th{border:1px solid #999;padding:3px 6px;font-size:13px}img{max-width:100%}</style></head><body>\n",
    );
    let mut in_table = false;
    for line in md.lines() {
        if let Some(t) = line.strip_prefix("# ") {
            h.push_str(&format!("<h1>{}</h1>\n", html_escape(t)));
        } else if let Some(t) = line.strip_prefix("### ") {
            h.push_str(&format!("<h3>{}</h3>\n", html_escape(t)));
        } else if let Some(img) = line
            .strip_prefix("![")
            .and_then(|l| l.split_once("]("))
            .and_then(|(alt, f)| Some((alt, f.strip_suffix(')')?)))
        {
            if let Ok(bytes) = std::fs::read(dir.join(img.1)) {
                h.push_str(&format!(
                    "<figure><img src=\"data:image/png;base64,{}\" alt=\"{}\"></figure>\n",
                    base64(&bytes),
                    html_escape(img.0)
                ));
            }
        } else if let Some(t) = line.strip_prefix("## ") {
            if in_table {
                h.push_str("</table>\n");
                in_table = false;
            }
            h.push_str(&format!("<h2>{}</h2>\n", html_escape(t)));
        } else if line.starts_with('|') {
            if line.starts_with("|---") {
                continue;
            }
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            let tag = if in_table { "td" } else { "th" };
            if !in_table {
                h.push_str("<table>\n");
                in_table = true;
            }
            h.push_str("<tr>");
            for c in cells {
                let style = match c {
                    "FAIL" => " style=\"background:#fbb\"",
                    "pass" => " style=\"background:#bfb\"",
                    _ => "",
                };
                h.push_str(&format!("<{tag}{style}>{}</{tag}>", html_escape(c)));
            }
            h.push_str("</tr>\n");
        } else {
            if in_table {
                h.push_str("</table>\n");
                in_table = false;
            }
            if !line.is_empty() {
                h.push_str(&format!("<p>{}</p>\n", html_escape(line)));
            }
        }
    }
    if in_table {
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Figures</h2>\n");
    for f in figures {
        if let Ok(bytes) = std::fs::read(dir.join(f)) {
            h.push_str(&format!(
                "<figure><img src=\"data:image/png;base64,{}\" alt=\"{f}\"><figcaption>{f}</figcaption></figure>\n",
                base64(&bytes)
            ));
        }
    }
    h.push_str("</body></html>\n");
    h
}

/// Writes `summary.json`, `index.md` and `index.html` into `dir`.
pub fn documents(dir: &Path, s: &Summary, paper: &Paper) -> Result<(), String> {
    let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    let json = serde_json::to_string_pretty(s).map_err(|e| e.to_string())?;
    let p = dir.join("summary.json");
    write_atomic(&p, json.as_bytes()).map_err(|e| io(&p, e))?;
    let mut md = markdown(s, paper);
    md.push_str("\n## Figures\n\n");
    for f in &s.figures {
        md.push_str(&format!("![{f}]({f}) (SVG beside it)\n\n"));
    }
    let p = dir.join("index.md");
    write_atomic(&p, md.as_bytes()).map_err(|e| io(&p, e))?;
    let p = dir.join("index.html");
    write_atomic(&p, html(&markdown(s, paper), dir, &s.figures).as_bytes())
        .map_err(|e| io(&p, e))?;
    Ok(())
}

/// The README's headline table: every statement of the seed with splat's value in each of
/// the given reports (`summary.json` values, by level name), the verdict of the last report
/// that has a value for the row, and its basis. `tests/docs.rs` checks that the README quotes it as the
/// committed reports give it.
pub fn headline(reports: &[(&str, &serde_json::Value)]) -> String {
    use serde_json::Value;
    let key = |c: &Value| {
        (
            c["case"].as_str().unwrap_or("").to_string(),
            c["metric"].as_str().unwrap_or("").to_string(),
            c["than_case"].as_str().unwrap_or("").to_string(),
        )
    };
    let rows =
        |r: &Value| -> Vec<Value> { r["comparisons"].as_array().cloned().unwrap_or_default() };
    let mut order: Vec<(String, String, String)> = Vec::new();
    for (_, r) in reports {
        for c in rows(r) {
            let k = key(&c);
            if !order.contains(&k) {
                order.push(k);
            }
        }
    }
    let num = |v: &Value| v.as_f64().map_or("–".to_string(), |x| num_sig(x, 3));
    let mut md = String::from("| case | metric | seed |");
    for (level, _) in reports {
        md.push_str(&format!(" {level} |"));
    }
    md.push_str(" verdict | verdict on | basis |\n|---|---|---|");
    for _ in reports {
        md.push_str("---|");
    }
    md.push_str("---|---|---|\n");
    for k in &order {
        let found: Vec<Option<Value>> = reports
            .iter()
            .map(|(_, r)| rows(r).into_iter().find(|c| &key(c) == k))
            .collect();
        // The verdict of the last report with a value for the row (else of the last one).
        let Some(any) = found
            .iter()
            .flatten()
            .rfind(|c| c["value"].is_number())
            .or_else(|| found.iter().flatten().next_back())
        else {
            continue;
        };
        let seed = if k.2.is_empty() {
            num(&any["reference"])
        } else {
            let op = if any["kind"] == "greater_than" {
                ">"
            } else {
                "<"
            };
            format!("{op} {}", k.2)
        };
        md.push_str(&format!("| {} | {} | {} |", k.0, k.1, seed));
        for f in &found {
            md.push_str(&format!(
                " {} |",
                f.as_ref().map_or("–".to_string(), |c| num(&c["value"]))
            ));
        }
        let verdict = match any["pass"].as_bool() {
            Some(true) => "pass",
            Some(false) => "FAIL",
            None => "–",
        };
        let basis = if any["calibrated_by"].is_string() {
            "calibrated"
        } else {
            "predicted"
        };
        let on = match (any["verdict_on"].as_str(), any["pass"].is_boolean()) {
            (Some(on), _) => on,
            (None, true) => "single run",
            (None, false) => "–",
        };
        md.push_str(&format!(" {verdict} | {on} | {basis} |\n"));
    }
    md
}

/// The verification cases of a report (`summary.json`) as the table `docs/verification.md`
/// quotes: case, metric, splat's value, the criterion and the verdict.
pub fn verification_table(report: &serde_json::Value) -> String {
    let mut md =
        String::from("| case | metric | splat | criterion | verdict |\n|---|---|---|---|---|\n");
    for c in report["verification"].as_array().into_iter().flatten() {
        let op = if c["kind"] == "greater_than" {
            ">"
        } else {
            "<"
        };
        let num =
            |v: &serde_json::Value| v.as_f64().map_or("missing".to_string(), |x| num_sig(x, 3));
        md.push_str(&format!(
            "| {} | {} | {} | {op} {} | {} |\n",
            c["case"].as_str().unwrap_or(""),
            c["metric"].as_str().unwrap_or(""),
            num(&c["value"]),
            num(&c["reference"]),
            match c["pass"].as_bool() {
                Some(true) => "pass",
                Some(false) => "FAIL",
                None => "–",
            }
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_numbers() {
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(num_sig(2.0912, 4), "2.091");
        assert_eq!(num_sig(1100.04, 4), "1100");
        assert_eq!(num_sig(9.4e-5, 4), "9.400e-5");
        assert_eq!(num_sig(0.0, 4), "0");
        assert_eq!(num_sig(2.0912, 2), "2.1");
        assert_eq!(num_sig(1371.3, 2), "1400");
        assert_eq!(num_sig(0.0076, 2), "0.0076");
    }

    /// A comparison reads on the replica means of the report's own level: a case's mean or
    /// an ordering's reading; "–" at another level, for another metric or without a level.
    #[test]
    fn comparisons_read_on_the_replica_means_of_their_level() {
        use super::super::replicas::{ReplicaOrder, ReplicaStat};
        let stat = |level: &str, mean: f64| ReplicaStat {
            case: "hot".into(),
            study: "s".into(),
            level: level.into(),
            metric: "spread_factor".into(),
            runs: 12,
            mean,
            sd: 0.04,
            standard_error: 0.0115,
            seed: Some(2.18),
            change_from_coarser: None,
            holds_report_run: None,
        };
        let comparison = |than: Option<&str>, metric: &str| Comparison {
            case: "hot".into(),
            metric: metric.into(),
            value: Some(2.2),
            reference: Some(2.18),
            tolerance: 0.1,
            kind: if than.is_some() {
                Kind::GreaterThan
            } else {
                Kind::Equal
            },
            pass: Some(true),
            not_run: false,
            verdict_on: None,
            single_run_pass: None,
            unit: "1".into(),
            source: "s".into(),
            than_case: than.map(String::from),
            calibrated_by: None,
        };
        let mut s = Summary {
            commit: "c".into(),
            machine: "m".into(),
            levels: Default::default(),
            comparisons: Vec::new(),
            estimates: Vec::new(),
            verification: Vec::new(),
            convergence: Vec::new(),
            replicas: vec![stat("coarse", 2.1), stat("paper", 2.257)],
            replica_orders: vec![ReplicaOrder {
                level: "paper".into(),
                case: "hot".into(),
                than_case: "cold".into(),
                metric: "spread_factor".into(),
                kind: Kind::GreaterThan,
                difference: 0.064,
                standard_error: 0.0178,
                z: 3.6,
                reading: "holds".into(),
            }],
            level: Some("paper".into()),
            figures: Vec::new(),
            seed_figures: Vec::new(),
            not_run: Vec::new(),
            failed_runs: Vec::new(),
            pass: true,
        };
        let xi = comparison(None, "spread_factor");
        assert_eq!(on_means(&s, &xi, 4), "2.257 ± 0.01150 (12 runs)");
        assert_eq!(
            on_means(&s, &comparison(Some("cold"), "spread_factor"), 4),
            "holds (z = 3.6)"
        );
        assert_eq!(
            on_means(&s, &comparison(Some("warm"), "spread_factor"), 4),
            "–"
        );
        assert_eq!(on_means(&s, &comparison(None, "splash_fraction"), 4), "–");
        s.level = Some("coarse".into());
        assert_eq!(on_means(&s, &xi, 4), "2.100 ± 0.01150 (12 runs)");
        s.level = None;
        assert_eq!(on_means(&s, &xi, 4), "–");
    }
}
