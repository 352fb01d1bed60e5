//! The stored references: every analytic estimate follows from its stated inputs, and the
//! inputs are those of the material files and the seed's Table 1.

use std::path::Path;

use splat::report::reference::{Analytic, Kind, Paper, load, recompute};

#[test]
fn every_estimate_follows_from_its_inputs() {
    let a: Analytic = load(Path::new("reference/analytic.toml")).unwrap();
    assert!(!a.estimate.is_empty());
    for e in &a.estimate {
        let v = recompute(e).unwrap_or_else(|| panic!("no formula for {}", e.metric));
        assert!(
            (v / e.value - 1.0).abs() < 1e-3,
            "{} {}: {v} vs {}",
            e.case,
            e.metric,
            e.value
        );
    }
    // The contact estimates use the liquid Al2O3 of the material file.
    let al: toml::Table =
        toml::from_str(&std::fs::read_to_string("reference/materials/al2o3.toml").unwrap())
            .unwrap();
    for e in a
        .estimate
        .iter()
        .filter(|e| e.metric == "max_interface_temperature")
    {
        assert_eq!(e.inputs["rho_a"], al["density"].as_float().unwrap());
        assert_eq!(
            e.inputs["c_a"],
            al["liquid_specific_heat"].as_float().unwrap()
        );
        let k = al["conductivity"]["value"].as_array().unwrap();
        assert_eq!(e.inputs["k_a"], k.last().unwrap().as_float().unwrap());
    }
}

/// Every paper entry names a known tolerance no looser than the floors, and every
/// comparison is well formed.
#[test]
fn paper_entries_are_well_formed() {
    let p: Paper = load(Path::new("reference/paper.toml")).unwrap();
    for e in &p.entry {
        let t = p
            .tolerances
            .get(&e.tolerance)
            .unwrap_or_else(|| panic!("{}", e.tolerance));
        let floor = match e.metric.as_str() {
            "spread_factor" | "splat_diameter" => 0.10,
            "max_interface_temperature" => 0.10,
            "spread_end_time" => 0.25,
            "particles" | "fluid_particles" => 0.02,
            _ => f64::INFINITY,
        };
        if e.kind == Kind::Equal {
            assert!(
                t.relative <= floor,
                "{} {}: {}",
                e.case,
                e.metric,
                t.relative
            );
            assert!(e.value.is_some(), "{} {}", e.case, e.metric);
        } else {
            assert!(
                e.value.is_some() != e.than_case.is_some(),
                "{} {}",
                e.case,
                e.metric
            );
        }
        assert!(
            Path::new(&format!("cases/paper/{}.toml", e.case)).exists(),
            "{}",
            e.case
        );
    }
}
