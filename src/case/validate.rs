//! Semantic validation of a parsed case; stops at the first failing field.
//!
//! Also normalises values the loader owns (plane normals become unit vectors).

use std::collections::HashSet;

use super::schema::{Analysis, Case, FluidBody, Roughness, Vec3, Wall};

/// A failing field: its key path and what is wrong with it.
#[derive(Debug)]
pub(super) struct Bad {
    pub field: String,
    pub message: String,
}

type V = Result<(), Bad>;

fn bad(field: impl Into<String>, message: impl Into<String>) -> V {
    Err(Bad {
        field: field.into(),
        message: message.into(),
    })
}

fn finite(field: &str, v: f64) -> V {
    if v.is_finite() {
        Ok(())
    } else {
        bad(field, format!("expected a finite number, got {v}"))
    }
}

/// `{p}.temperature` in K, > 0.
fn temperature(p: &str, t: f64) -> V {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        bad(
            format!("{p}.temperature"),
            format!("expected a temperature in K > 0, got {t}"),
        )
    }
}

fn positive(field: &str, v: f64) -> V {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        bad(field, format!("expected a finite number > 0, got {v}"))
    }
}

/// `v` in the half-open interval `(0, hi]`.
fn in_unit(field: &str, v: f64, hi: f64) -> V {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        bad(field, format!("expected a number in (0, {hi}], got {v}"))
    }
}

fn finite_all(field: &str, v: &[f64]) -> V {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        bad(field, format!("expected finite components, got {v:?}"))
    }
}

fn positive_all(field: &str, v: &[f64]) -> V {
    if v.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(())
    } else {
        bad(field, format!("expected finite components > 0, got {v:?}"))
    }
}

/// `min` and `max` finite with `max > min` on every axis (reported on `max`).
fn corners(prefix: &str, min: &Vec3, max: &Vec3) -> V {
    finite_all(&format!("{prefix}.min"), min)?;
    finite_all(&format!("{prefix}.max"), max)?;
    if (0..3).all(|i| max[i] > min[i]) {
        Ok(())
    } else {
        bad(
            format!("{prefix}.max"),
            format!("expected > min on every axis, got min = {min:?}, max = {max:?}"),
        )
    }
}

fn integer_at_least(field: &str, v: u32, lo: u32) -> V {
    if v >= lo {
        Ok(())
    } else {
        bad(field, format!("expected an integer >= {lo}, got {v}"))
    }
}

/// Checks the whole case, normalising plane normals in place.
pub(super) fn validate(case: &mut Case) -> V {
    let name_ok = (1..=64).contains(&case.name.chars().count())
        && case
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !name_ok {
        bad(
            "name",
            format!(
                "expected 1 to 64 characters of [A-Za-z0-9_-], got {:?}",
                case.name
            ),
        )?;
    }
    positive("end_time", case.end_time)?;
    positive("output_interval", case.output_interval)?;
    if case.output_interval > case.end_time {
        bad(
            "output_interval",
            format!(
                "expected a number in (0, end_time = {}], got {}",
                case.end_time, case.output_interval
            ),
        )?;
    }
    levels(case)?;
    finite_all("physics.gravity", &case.physics.gravity)?;
    if !(0.0..=1.0).contains(&case.physics.xsph) {
        bad(
            "physics.xsph",
            format!("expected a number in [0, 1], got {}", case.physics.xsph),
        )?;
    }
    solver(case)?;
    if case.physics.solidification && !case.materials.iter().any(|m| m.file.is_some()) {
        bad(
            "physics.solidification",
            "solidification needs a material from a material file (`materials[].file`: \
             liquidus, mushy range, latent heat)",
        )?;
    }
    if case.physics.contact_freezing && !case.physics.solidification {
        bad(
            "physics.contact_freezing",
            "contact freezing needs `physics.solidification = true`",
        )?;
    }
    let f = case.physics.crust_growth_factor;
    if !(f > 0.0 && f <= 100.0) {
        bad(
            "physics.crust_growth_factor",
            format!("expected a number in (0, 100], got {f}"),
        )?;
    }
    corners("domain", &case.domain.min, &case.domain.max)?;
    materials(case)?;
    fluid(case)?;
    let domain = case.domain.clone();
    for (i, wall) in case.walls.iter_mut().enumerate() {
        self::wall(&format!("walls[{i}]"), wall, &domain)?;
    }
    substrates(case)?;
    analysis(case)
}

fn levels(case: &Case) -> V {
    if case.levels.iter().next().is_none() {
        bad(
            "levels",
            "define at least one of [levels.smoke], [levels.coarse], [levels.paper]",
        )?;
    }
    for (level, spec) in case.levels.iter() {
        positive(
            &format!("levels.{level}.particle_radius"),
            spec.particle_radius,
        )?;
    }
    Ok(())
}

fn solver(case: &Case) -> V {
    let s = &case.solver;
    in_unit("solver.cfl_factor", s.cfl_factor, 1.0)?;
    positive("solver.dt_min", s.dt_min)?;
    finite("solver.dt_max", s.dt_max)?;
    if s.dt_max < s.dt_min {
        bad(
            "solver.dt_max",
            format!("expected >= dt_min = {}, got {}", s.dt_min, s.dt_max),
        )?;
    }
    if let Some(dt) = s.dt_initial
        && !(dt >= s.dt_min && dt <= s.dt_max)
    {
        bad(
            "solver.dt_initial",
            format!(
                "expected a number in [dt_min, dt_max] = [{}, {}], got {dt}",
                s.dt_min, s.dt_max
            ),
        )?;
    }
    in_unit("solver.density_tolerance", s.density_tolerance, 0.1)?;
    in_unit("solver.divergence_tolerance", s.divergence_tolerance, 1.0)?;
    integer_at_least("solver.max_iterations", s.max_iterations, 1)?;
    integer_at_least("solver.min_density_iterations", s.min_density_iterations, 1)?;
    if s.min_density_iterations > s.max_iterations {
        bad(
            "solver.min_density_iterations",
            format!(
                "expected <= max_iterations = {}, got {}",
                s.max_iterations, s.min_density_iterations
            ),
        )?;
    }
    integer_at_least(
        "solver.viscosity_max_iterations",
        s.viscosity_max_iterations,
        1,
    )?;
    if !(s.viscosity_tolerance > 0.0 && s.viscosity_tolerance <= 0.1) {
        bad(
            "solver.viscosity_tolerance",
            format!(
                "expected a number in (0, 0.1], got {}",
                s.viscosity_tolerance
            ),
        )?;
    }
    if !(s.max_escaped_fraction > 0.0 && s.max_escaped_fraction <= 1.0) {
        bad(
            "solver.max_escaped_fraction",
            format!(
                "expected a number in (0, 1], got {}",
                s.max_escaped_fraction
            ),
        )?;
    }
    integer_at_least("solver.reorder_interval", s.reorder_interval, 1)
}

fn materials(case: &Case) -> V {
    if case.materials.is_empty() {
        bad("materials", "define at least one [[materials]] entry")?;
    }
    let mut seen = HashSet::new();
    for (i, m) in case.materials.iter().enumerate() {
        if m.name.is_empty() {
            bad(format!("materials[{i}].name"), "expected a non-empty name")?;
        }
        if !seen.insert(m.name.as_str()) {
            bad(
                format!("materials[{i}].name"),
                format!("duplicate material name {:?}", m.name),
            )?;
        }
        positive(&format!("materials[{i}].density"), m.density)?;
        for (key, v) in [
            ("viscosity", m.viscosity),
            ("surface_tension", m.surface_tension),
            ("cohesion", m.cohesion),
            ("adhesion", m.adhesion),
            ("darcy_constant", m.darcy_constant),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bad(
                    format!("materials[{i}].{key}"),
                    format!("expected a number >= 0, got {v}"),
                )?;
            }
        }
        thermal(case, i, m)?;
    }
    Ok(())
}

/// Thermal keys of material `i`: inline constants together, or a file, not both; and
/// either every material has thermal properties or none has.
fn thermal(case: &Case, i: usize, m: &crate::case::Material) -> V {
    let p = format!("materials[{i}]");
    for (key, v) in [
        ("specific_heat", m.specific_heat),
        ("conductivity", m.conductivity),
        ("mushy_range", m.mushy_range),
    ] {
        if let Some(v) = v {
            positive(&format!("{p}.{key}"), v)?;
        }
    }
    let inline = m.specific_heat.is_some() || m.conductivity.is_some();
    if inline && m.file.is_some() {
        bad(
            format!("{p}.file"),
            "give either a material file or specific_heat and conductivity, not both",
        )?;
    }
    if inline && (m.specific_heat.is_none() || m.conductivity.is_none()) {
        let missing = if m.specific_heat.is_none() {
            "specific_heat"
        } else {
            "conductivity"
        };
        bad(
            format!("{p}.{missing}"),
            "specific_heat and conductivity go together (J/(kg K) and W/(m K))",
        )?;
    }
    if m.mushy_range.is_some() && m.file.is_none() {
        bad(
            format!("{p}.mushy_range"),
            "a mushy range needs a material file (`file`) with a latent heat",
        )?;
    }
    if case.materials.iter().any(|o| o.has_thermal()) && !m.has_thermal() {
        bad(
            format!("{p}.conductivity"),
            "another material has thermal properties, so this one needs them too \
             (specific_heat and conductivity, or file)",
        )?;
    }
    Ok(())
}

fn fluid(case: &Case) -> V {
    if case.fluid.is_empty() {
        bad("fluid", "define at least one [[fluid]] body")?;
    }
    let (dmin, dmax) = (case.domain.min, case.domain.max);
    for (i, body) in case.fluid.iter().enumerate() {
        let p = format!("fluid[{i}]");
        if case.material(body.material()).is_none() {
            let known: Vec<&str> = case.materials.iter().map(|m| m.name.as_str()).collect();
            bad(
                format!("{p}.material"),
                format!(
                    "unknown material {:?}, defined: {}",
                    body.material(),
                    known.join(", ")
                ),
            )?;
        }
        let rt = body.release_time();
        if !(rt.is_finite() && rt >= 0.0 && rt < case.end_time) {
            bad(
                format!("{p}.release_time"),
                format!(
                    "expected a time in [0, end_time = {}) s, got {rt}",
                    case.end_time
                ),
            )?;
        }
        temperature(&p, body.temperature())?;
        let (smallest, field, radii) = match body {
            FluidBody::Block {
                min, max, velocity, ..
            } => {
                corners(&p, min, max)?;
                finite_all(&format!("{p}.velocity"), velocity)?;
                if (0..3).any(|a| min[a] < dmin[a]) {
                    bad(format!("{p}.min"), format!("{min:?} is outside the domain"))?;
                }
                if (0..3).any(|a| max[a] > dmax[a]) {
                    bad(format!("{p}.max"), format!("{max:?} is outside the domain"))?;
                }
                let side = (0..3)
                    .map(|a| max[a] - min[a])
                    .fold(f64::INFINITY, f64::min);
                (side, format!("{p}.max"), 4.0)
            }
            FluidBody::Sphere {
                center,
                diameter,
                stretch,
                velocity,
                surface_inset,
                ..
            } => {
                if !(0.0..=2.0).contains(surface_inset) {
                    bad(
                        format!("{p}.surface_inset"),
                        format!(
                            "expected a number of particle radii in [0, 2], got {surface_inset}"
                        ),
                    )?;
                }
                finite_all(&format!("{p}.center"), center)?;
                positive(&format!("{p}.diameter"), *diameter)?;
                finite_all(&format!("{p}.velocity"), velocity)?;
                if !stretch.iter().all(|&v| v.is_finite() && v > 0.0) {
                    bad(
                        format!("{p}.stretch"),
                        format!("expected three factors > 0, got {stretch:?}"),
                    )?;
                }
                let r = diameter / 2.0;
                let ext = |a: usize| r * stretch[a];
                if (0..3).any(|a| center[a] - ext(a) < dmin[a] || center[a] + ext(a) > dmax[a]) {
                    bad(
                        format!("{p}.center"),
                        format!(
                            "sphere of diameter {diameter} at {center:?} is outside the domain"
                        ),
                    )?;
                }
                let smallest = stretch.iter().fold(f64::INFINITY, |m, &v| m.min(v));
                (diameter * smallest, format!("{p}.diameter"), 10.0)
            }
        };
        for (level, spec) in case.levels.iter() {
            let need = radii * spec.particle_radius;
            if smallest < need {
                bad(
                    &field,
                    format!(
                        "smallest extent {smallest} m is below {radii} particle radii \
                         ({need} m) at level {level}"
                    ),
                )?;
            }
        }
    }
    Ok(())
}

fn wall(p: &str, wall: &mut Wall, domain: &super::schema::Domain) -> V {
    if let Some(t) = wall.temperature() {
        temperature(p, t)?;
    }
    if !(1..=4).contains(&wall.layers()) {
        bad(
            format!("{p}.layers"),
            format!("expected an integer in 1..=4, got {}", wall.layers()),
        )?;
    }
    match wall {
        Wall::Box { min, max, .. } => corners(p, min, max),
        Wall::Plane {
            point,
            normal,
            size,
            ..
        } => {
            finite_all(&format!("{p}.point"), point)?;
            *normal = unit(&format!("{p}.normal"), normal)?;
            positive_all(&format!("{p}.size"), size)
        }
        Wall::Rough {
            point,
            size,
            roughness: r,
            ..
        } => {
            finite_all(&format!("{p}.point"), point)?;
            if !(0..3).all(|k| domain.min[k] <= point[k] && point[k] <= domain.max[k]) {
                bad(
                    format!("{p}.point"),
                    format!("{point:?} is outside the domain"),
                )?;
            }
            positive_all(&format!("{p}.size"), size)?;
            roughness(&format!("{p}.roughness"), r, [size[0], size[1]])
        }
        Wall::HeightField {
            origin,
            spacing,
            heights,
            ..
        } => {
            finite_all(&format!("{p}.origin"), origin)?;
            positive_all(&format!("{p}.spacing"), spacing)?;
            let field = format!("{p}.heights");
            let cols = heights.first().map_or(0, Vec::len);
            if heights.len() < 2 || cols < 2 {
                bad(&field, "expected at least 2 x 2 heights")?;
            }
            for (j, row) in heights.iter().enumerate() {
                if row.len() != cols {
                    bad(
                        &field,
                        format!("row {j} has {} values, row 0 has {cols}", row.len()),
                    )?;
                }
                finite_all(&format!("{field}[{j}]"), row)?;
            }
            Ok(())
        }
    }
}

/// A rough surface over a square of side at least `side` \[m\].
fn roughness(p: &str, r: &Roughness, sides: [f64; 2]) -> V {
    let side = sides[0].min(sides[1]);
    match &r.height_map {
        Some(_) => {
            for (k, set) in [
                ("ra", r.ra.is_some()),
                ("correlation_length", r.correlation_length.is_some()),
            ] {
                if set {
                    bad(
                        format!("{p}.{k}"),
                        "only for a generated surface: a height_map brings its own heights",
                    )?;
                }
            }
        }
        None => {
            let (Some(ra), Some(l)) = (r.ra, r.correlation_length) else {
                let k = if r.ra.is_none() {
                    "ra"
                } else {
                    "correlation_length"
                };
                return bad(
                    format!("{p}.{k}"),
                    "required for a generated surface (or give height_map)",
                );
            };
            positive(&format!("{p}.ra"), ra)?;
            positive(&format!("{p}.correlation_length"), l)?;
            // The generator's nodes lie a quarter of a correlation length apart.
            let nodes = sides.iter().map(|s| s / (0.25 * l) + 2.0).product::<f64>();
            if nodes > MAX_GENERATED_NODES {
                bad(
                    format!("{p}.correlation_length"),
                    format!(
                        "{nodes:e} height nodes over the surface, more than \
                         {MAX_GENERATED_NODES:e}: expected at least {:e} m",
                        l * (nodes / MAX_GENERATED_NODES).sqrt()
                    ),
                )?;
            }
            if l > 0.25 * side {
                bad(
                    format!("{p}.correlation_length"),
                    format!(
                        "expected at most a quarter of the surface's side {side:e} m, got {l:e} m"
                    ),
                )?;
            }
        }
    }
    let n = r.undercuts_per_area;
    if !(n.is_finite() && n >= 0.0) {
        bad(
            format!("{p}.undercuts_per_area"),
            format!("expected a number of pockets per m^2 >= 0, got {n}"),
        )?;
    }
    positive_all(&format!("{p}.undercut_semi_axes"), &r.undercut_semi_axes)?;
    let d = r.undercut_depth;
    if !(d.is_finite() && d >= 0.0 && d < r.undercut_semi_axes[2]) {
        bad(
            format!("{p}.undercut_depth"),
            format!(
                "expected a depth in [0, {:e}) m (below the pocket's z semi-axis, so it opens \
                 to the surface), got {d}",
                r.undercut_semi_axes[2]
            ),
        )?;
    }
    Ok(())
}

/// Most nodes of a generated height field (about 0.5 GB of working arrays).
const MAX_GENERATED_NODES: f64 = 2e7;

/// The streams, checked before they are expanded into droplets (a count beyond the bound
/// is refused before anything is allocated for it).
pub(super) fn streams(case: &Case) -> V {
    for (i, st) in case.streams.iter().enumerate() {
        let p = format!("streams[{i}]");
        if !(1..=10_000).contains(&st.count) {
            bad(
                format!("{p}.count"),
                format!("expected 1..=10000 droplets, got {}", st.count),
            )?;
        }
        positive(&format!("{p}.interval"), st.interval)?;
        positive(&format!("{p}.diameter"), st.diameter)?;
        if !(0..2).all(|a| st.region_min[a] < st.region_max[a]) {
            bad(
                format!("{p}.region_max"),
                format!("expected > region_min per axis, got {:?}", st.region_max),
            )?;
        }
        // Checked here too, so that the message names the stream, not a droplet of it.
        temperature(&p, st.temperature)?;
        let inset = st.surface_inset;
        if !(0.0..=2.0).contains(&inset) {
            bad(
                format!("{p}.surface_inset"),
                format!("expected a number of particle radii in [0, 2], got {inset}"),
            )?;
        }
    }
    Ok(())
}

fn substrates(case: &Case) -> V {
    for (i, sub) in case.substrates.iter().enumerate() {
        let p = format!("substrates[{i}]");
        match case.material(&sub.material) {
            None => bad(
                format!("{p}.material"),
                format!("unknown material {:?}", sub.material),
            )?,
            Some(m) if !m.has_thermal() => bad(
                format!("{p}.material"),
                format!(
                    "material {:?} has no thermal properties (specific_heat and \
                     conductivity, or file)",
                    sub.material
                ),
            )?,
            Some(_) => {}
        }
        corners(&p, &sub.min, &sub.max)?;
        temperature(&p, sub.temperature)?;
        if let Some(hc) = sub.contact_conductance {
            positive(&format!("{p}.contact_conductance"), hc)?;
        }
        if let Some(r) = &sub.roughness {
            let sides = [sub.max[0] - sub.min[0], sub.max[1] - sub.min[1]];
            roughness(&format!("{p}.roughness"), r, sides)?;
        }
        let side = (0..3)
            .map(|a| sub.max[a] - sub.min[a])
            .fold(f64::INFINITY, f64::min);
        for (level, spec) in case.levels.iter() {
            if side < 4.0 * spec.particle_radius {
                bad(
                    format!("{p}.max"),
                    format!(
                        "smallest side {side} m is below 2 lattice spacings ({} m) at level \
                         {level}",
                        4.0 * spec.particle_radius
                    ),
                )?;
            }
        }
    }
    Ok(())
}

/// `v` scaled to unit length; rejects zero and non-finite vectors.
fn unit(field: &str, v: &Vec3) -> Result<Vec3, Bad> {
    finite_all(field, v)?;
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        bad(field, "expected a non-zero vector, got [0, 0, 0]")?;
    }
    let s = v.map(|x| x / m);
    let n = s.iter().map(|x| x * x).sum::<f64>().sqrt();
    Ok(s.map(|x| x / n))
}

fn analysis(case: &Case) -> V {
    if let Some(Analysis::Hydrostatic { settle_time }) = case.analysis {
        let t = settle_time;
        if !(t.is_finite() && t >= 0.0 && t < case.end_time) {
            bad(
                "analysis.settle_time",
                format!(
                    "expected a number in [0, end_time = {}), got {t}",
                    case.end_time
                ),
            )?;
        }
    }
    if let Some(Analysis::Spread {
        diameter,
        surface_z,
        ref profile_times,
    }) = case.analysis
    {
        positive("analysis.diameter", diameter)?;
        if !surface_z.is_finite() {
            bad(
                "analysis.surface_z",
                format!("expected a finite z in m, got {surface_z}"),
            )?;
        }
        if let Some(t) = profile_times
            .iter()
            .find(|t| !(t.is_finite() && **t >= 0.0 && **t <= case.end_time))
        {
            bad(
                "analysis.profile_times",
                format!(
                    "expected times in [0, end_time = {}] s, got {t}",
                    case.end_time
                ),
            )?;
        }
    }
    if let Some(Analysis::OscillatingDroplet {}) = case.analysis
        && !case
            .materials
            .first()
            .is_some_and(|m| m.surface_tension > 0.0)
    {
        bad(
            "analysis.kind",
            "an oscillating_droplet analysis needs materials[0].surface_tension > 0",
        )?;
    }
    if let Some(Analysis::SheetRetraction {}) = case.analysis {
        if !case
            .materials
            .first()
            .is_some_and(|m| m.surface_tension > 0.0)
        {
            bad(
                "analysis.kind",
                "a sheet_retraction analysis needs materials[0].surface_tension > 0",
            )?;
        }
        if !matches!(case.fluid.first(), Some(FluidBody::Block { .. })) {
            bad(
                "analysis.kind",
                "a sheet_retraction analysis needs fluid[0] to be a block (the sheet)",
            )?;
        }
        if case.domain.periodic[0] {
            bad(
                "domain.periodic",
                "a sheet_retraction analysis needs x not periodic (the free edges)",
            )?;
        }
    }
    if let Some(Analysis::Stefan { surface_z }) = case.analysis {
        if !surface_z.is_finite() {
            bad(
                "analysis.surface_z",
                format!("expected a finite z in m, got {surface_z}"),
            )?;
        }
        let held = case.walls.first().and_then(|w| w.temperature());
        // Without walls: fluid[0] is the frozen material below the surface, fluid[1] the
        // melt above it, both of materials[0].
        let frozen = case.walls.is_empty()
            && case.fluid.len() == 2
            && case
                .fluid
                .iter()
                .all(|b| b.material() == case.materials[0].name)
            && matches!(case.fluid[0], FluidBody::Block { max, .. } if max[2] <= surface_z)
            && matches!(case.fluid[1], FluidBody::Block { min, .. } if min[2] >= surface_z)
            && case.fluid[0].temperature() < case.fluid[1].temperature();
        if (held.is_none() && !frozen) || case.materials[0].file.is_none() {
            bad(
                "analysis.kind",
                "a stefan analysis needs materials[0] from a material file (liquidus, latent \
                 heat) and walls[0] with a temperature, or no walls and two blocks of \
                 materials[0]: fluid[0] colder, below analysis.surface_z, fluid[1] above it",
            )?;
        }
    }
    if let Some(Analysis::ContactTemperature { interface_z }) = case.analysis {
        if !interface_z.is_finite() {
            bad(
                "analysis.interface_z",
                format!("expected a finite z in m, got {interface_z}"),
            )?;
        }
        let constant = |name: Option<&str>| {
            name.and_then(|n| case.material(n))
                .is_some_and(|m| m.specific_heat.is_some())
        };
        let fluid = |k: usize| case.fluid.get(k).map(|b| b.material());
        let below = match case.substrates.first() {
            Some(s) => Some(s.material.as_str()),
            None => fluid(1),
        };
        if !(constant(fluid(0)) && constant(below)) {
            bad(
                "analysis.kind",
                "a contact_temperature analysis needs two bodies of constant-property \
                 materials (specific_heat and conductivity): substrates[0] and fluid[0], \
                 or fluid[0] and fluid[1]",
            )?;
        }
    }
    if let Some(Analysis::Conduction1d { channel: [lo, hi] }) = case.analysis {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            bad(
                "analysis.channel",
                format!("expected [lower z, upper z] in m with lower < upper, got [{lo}, {hi}]"),
            )?;
        }
        let held = case
            .walls
            .iter()
            .filter(|w| w.temperature().is_some())
            .count();
        if case.walls.len() < 2 || held < 2 || case.walls[0].temperature().is_none() {
            bad(
                "analysis.kind",
                "a conduction_1d analysis needs walls[0] (lower) and walls[1] (upper) \
                 with a temperature each",
            )?;
        }
        if !case.materials.iter().all(|m| m.specific_heat.is_some()) {
            bad(
                "analysis.kind",
                "a conduction_1d analysis needs constant properties (specific_heat and \
                 conductivity) in every material",
            )?;
        }
    }
    if let Some(Analysis::SlidingFilm { surface_z }) = case.analysis {
        let ok = match case.fluid.first() {
            Some(FluidBody::Block { max, velocity, .. }) => {
                surface_z.is_finite() && max[2] > surface_z && velocity[0] != 0.0
            }
            _ => false,
        };
        if !ok {
            bad(
                "analysis.kind",
                "a sliding_film analysis needs fluid[0] to be a block moving along x \
                 (velocity[0] != 0) whose top is above analysis.surface_z",
            )?;
        }
    }
    if let Some(Analysis::Poiseuille { channel: [lo, hi] }) = case.analysis
        && !(lo.is_finite() && hi.is_finite() && lo < hi)
    {
        bad(
            "analysis.channel",
            format!("expected [lower z, upper z] in m with lower < upper, got [{lo}, {hi}]"),
        )?;
    }
    Ok(())
}
