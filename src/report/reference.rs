//! The stored references (`reference/paper.toml`, `reference/analytic.toml`) and the
//! comparison of splat's metrics with them.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// A named tolerance with its reason.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Relative tolerance [-].
    pub relative: f64,
    /// Why this tolerance.
    pub reason: String,
}

/// One quantitative statement of the seed.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperEntry {
    pub case: String,
    pub metric: String,
    #[serde(default)]
    pub value: Option<f64>,
    #[serde(default)]
    pub than_case: Option<String>,
    pub unit: String,
    #[serde(rename = "where")]
    pub location: String,
    pub tolerance: String,
    pub kind: Kind,
    /// Level the entry applies to (`paper` for particle counts); none: the report's.
    #[serde(default)]
    pub level: Option<String>,
    /// The case key calibrated against this statement (none: splat predicts it).
    #[serde(default)]
    pub calibrated_by: Option<String>,
}

/// How a value is compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Equal,
    GreaterThan,
    LessThan,
    /// Shown beside the others, no verdict.
    Estimate,
}

/// `reference/paper.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paper {
    pub tolerances: BTreeMap<String, Tolerance>,
    pub entry: Vec<PaperEntry>,
}

/// An analytic estimate (no verdict).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimate {
    pub case: String,
    pub metric: String,
    pub value: f64,
    pub unit: String,
    pub source: String,
    pub formula: String,
    pub inputs: BTreeMap<String, f64>,
    pub assumes: String,
}

/// An analytic criterion of a verification case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    pub case: String,
    pub metric: String,
    pub value: f64,
    pub kind: Kind,
    pub against: String,
}

/// `reference/analytic.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Analytic {
    pub estimate: Vec<Estimate>,
    pub verification: Vec<Criterion>,
}

/// Reads and parses a TOML reference file; errors name the file.
pub fn load<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.to_string().trim_end()))
}

/// One comparison of the report (`summary.json`'s `comparisons`).
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub case: String,
    pub metric: String,
    /// splat's value (None: the metric or the case's run is missing).
    pub value: Option<f64>,
    /// The reference value (for `than_case` comparisons, that case's splat value).
    pub reference: Option<f64>,
    /// Relative tolerance.
    pub tolerance: f64,
    pub kind: Kind,
    /// None for estimates and for rows whose case did not run here.
    pub pass: Option<bool>,
    /// The case (or the other case of a `than_case` comparison) has no run folder here: it
    /// was left out of this reproduction (`--only`, `--shard`), so the row has no verdict.
    /// A folder without the metric (a failed or unfinished run) fails instead.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub not_run: bool,
    /// What the verdict was read on when not the single run: "mean of N runs" or "means of
    /// N and M runs" (the replica studies that hold this report's run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verdict_on: Option<String>,
    /// The single run's verdict, where the verdict was read on the replica means.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub single_run_pass: Option<bool>,
    pub unit: String,
    /// Where the reference stands (seed section, or the analytic source).
    pub source: String,
    /// The other case of a `than_case` comparison.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub than_case: Option<String>,
    /// The case key calibrated against this value (None: predicted).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibrated_by: Option<String>,
}

/// Verdict of `value` against `reference` for `kind` with relative tolerance `tol`.
pub fn verdict(kind: Kind, value: f64, reference: f64, tol: f64) -> Option<bool> {
    match kind {
        Kind::Equal => Some(if reference == 0.0 {
            value.abs() <= tol
        } else {
            (value / reference - 1.0).abs() <= tol
        }),
        Kind::GreaterThan => Some(value > reference),
        Kind::LessThan => Some(value < reference),
        Kind::Estimate => None,
    }
}

/// Metric lookup: `get(case, metric, level)`.
pub type Lookup<'a> = dyn Fn(&str, &str, Option<&str>) -> Option<f64> + 'a;

/// Every paper entry compared; `ran(case)` says whether the case has a run folder (rows
/// counted from the case files, `level = "paper"`, need none).
pub fn compare_paper(paper: &Paper, get: &Lookup, ran: &dyn Fn(&str) -> bool) -> Vec<Comparison> {
    paper
        .entry
        .iter()
        .map(|e| {
            let tol = paper
                .tolerances
                .get(&e.tolerance)
                .map_or(0.0, |t| t.relative);
            let value = get(&e.case, &e.metric, e.level.as_deref());
            let reference = match &e.than_case {
                Some(c) => get(c, &e.metric, e.level.as_deref()),
                None => e.value,
            };
            let counted = e.level.as_deref() == Some("paper");
            let not_run =
                !counted && (!ran(&e.case) || e.than_case.as_deref().is_some_and(|c| !ran(c)));
            let pass = match (value, reference) {
                _ if not_run => None,
                (Some(v), Some(r)) if v.is_finite() && r.is_finite() => verdict(e.kind, v, r, tol),
                _ => Some(false),
            };
            Comparison {
                case: e.case.clone(),
                metric: e.metric.clone(),
                value,
                reference,
                tolerance: tol,
                kind: e.kind,
                pass,
                not_run,
                verdict_on: counted.then(|| "the case file (splat check)".to_string()),
                single_run_pass: None,
                unit: e.unit.clone(),
                source: e.location.clone(),
                than_case: e.than_case.clone(),
                calibrated_by: e.calibrated_by.clone(),
            }
        })
        .collect()
}

/// The analytic estimates beside splat's values.
pub fn compare_estimates(analytic: &Analytic, get: &Lookup) -> Vec<Comparison> {
    analytic
        .estimate
        .iter()
        .map(|e| Comparison {
            case: e.case.clone(),
            metric: e.metric.clone(),
            value: get(&e.case, &e.metric, None),
            reference: Some(e.value),
            tolerance: 0.0,
            kind: Kind::Estimate,
            pass: None,
            not_run: false,
            verdict_on: None,
            single_run_pass: None,
            unit: e.unit.clone(),
            source: format!("{} (assumes {})", e.source, e.assumes),
            than_case: None,
            calibrated_by: None,
        })
        .collect()
}

/// The verification criteria, against the verification runs' metrics.
pub fn compare_verification(analytic: &Analytic, get: &Lookup) -> Vec<Comparison> {
    analytic
        .verification
        .iter()
        .map(|c| {
            let value = get(&c.case, &c.metric, None);
            Comparison {
                case: c.case.clone(),
                metric: c.metric.clone(),
                value,
                reference: Some(c.value),
                tolerance: 0.0,
                kind: c.kind,
                pass: Some(value.is_some_and(|v| verdict(c.kind, v, c.value, 0.0) == Some(true))),
                not_run: false,
                verdict_on: None,
                single_run_pass: None,
                unit: "1".into(),
                source: c.against.clone(),
                than_case: None,
                calibrated_by: None,
            }
        })
        .collect()
}

/// Recomputes an estimate from its inputs (the formulas of `analytic.toml`).
pub fn recompute(e: &Estimate) -> Option<f64> {
    let i = |k: &str| e.inputs.get(k).copied();
    match e.metric.as_str() {
        "spread_factor_max" => {
            let impact = crate::correlations::Impact {
                diameter: i("diameter")?,
                velocity: i("velocity")?,
                density: i("density")?,
                viscosity: i("viscosity")?,
                surface_tension: i("surface_tension")?,
                contact_angle: i("contact_angle_deg")?.to_radians(),
                // The isothermal estimate needs no thermal numbers.
                specific_heat: 1.0,
                conductivity: 1.0,
                latent_heat: 1.0,
                melting_point: 0.0,
                substrate_temperature: 0.0,
            };
            crate::correlations::pasandideh_fard1996::spread_factor(&impact)
        }
        "max_interface_temperature" => {
            let ea = (i("k_a")? * i("rho_a")? * i("c_a")?).sqrt();
            let eb = (i("k_b")? * i("rho_b")? * i("c_b")?).sqrt();
            Some((ea * i("t_a")? + eb * i("t_b")?) / (ea + eb))
        }
        _ => None,
    }
}

/// A paper reference for tests: "hot" equal to 2.2 within 10 %, above "cold" in spread
/// factor and below it in splash.
#[cfg(test)]
pub(crate) fn fixture_paper() -> Paper {
    toml::from_str(
        r#"
[tolerances.spread]
relative = 0.1
reason = "r"
[[entry]]
case = "hot"
metric = "spread_factor"
value = 2.2
unit = "1"
where = "w"
tolerance = "spread"
kind = "equal"
[[entry]]
case = "hot"
metric = "spread_factor"
than_case = "cold"
unit = "1"
where = "w"
tolerance = "spread"
kind = "greater_than"
[[entry]]
case = "hot"
metric = "splash_fraction"
than_case = "cold"
unit = "1"
where = "w"
tolerance = "spread"
kind = "less_than"
"#,
    )
    .unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts() {
        assert_eq!(verdict(Kind::Equal, 2.2, 2.09, 0.10), Some(true));
        assert_eq!(verdict(Kind::Equal, 2.4, 2.09, 0.10), Some(false));
        assert_eq!(verdict(Kind::GreaterThan, 2.2, 2.1, 0.0), Some(true));
        assert_eq!(verdict(Kind::LessThan, 2.2, 2.1, 0.0), Some(false));
        assert_eq!(verdict(Kind::Estimate, 2.2, 2.1, 0.0), None);
    }

    /// A row whose case (or other case) has no run folder has no verdict; a folder
    /// without the metric fails; counted rows need no run.
    #[test]
    fn rows_of_cases_not_run_have_no_verdict() {
        let mut paper = fixture_paper();
        let mut counted = paper.entry[0].clone();
        (counted.case, counted.metric) = ("many".into(), "particles".into());
        (counted.value, counted.level) = (Some(100.0), Some("paper".into()));
        paper.entry.push(counted);
        let get = |case: &str, _: &str, level: Option<&str>| match (case, level) {
            ("hot", _) => Some(2.3),
            ("many", Some("paper")) => Some(101.0),
            _ => None,
        };
        // Only "hot" ran: its own row passes, the row against "cold" has no verdict.
        let rows = compare_paper(&paper, &get, &|c| c == "hot");
        let verdicts: Vec<_> = rows.iter().map(|c| (c.pass, c.not_run)).collect();
        assert_eq!(
            verdicts,
            [
                (Some(true), false),
                (None, true),
                (None, true),
                (Some(true), false)
            ]
        );
        // "cold" ran and left no metric (a failed run): the row fails.
        let rows = compare_paper(&paper, &get, &|_| true);
        assert_eq!((rows[1].pass, rows[1].not_run), (Some(false), false));
        assert_eq!(
            rows[3].verdict_on.as_deref(),
            Some("the case file (splat check)")
        );
        // Nothing ran: both run rows have no verdict, the counted row still has one.
        let rows = compare_paper(&paper, &get, &|_| false);
        let verdicts: Vec<_> = rows.iter().map(|c| c.pass).collect();
        assert_eq!(verdicts, [None, None, None, Some(true)]);
    }
}
