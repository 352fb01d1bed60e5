//! Rough (grit-blasted) surfaces of a case: measured height maps read from CSV, generated
//! Gaussian surfaces, undercut pockets, built once when the case is loaded.

use std::path::Path;
use std::sync::Arc;

use crate::case::{Case, Roughness, Wall};
use splat_solver::Vec3;
use splat_solver::rough_surface::{GaussianSpec, RoughSurface, UndercutSpec};
use splat_solver::sampling::HeightField;

/// Largest relative difference between `ra` and the Ra of the generated surface.
pub const GENERATED_RA_TOLERANCE: f64 = 0.05;

/// Largest height map read [bytes].
const MAX_MAP_BYTES: u64 = 256 << 20;

/// Reads a height map: one `x, y, z` line per grid node (metres; `#` comments and one
/// header line of non-numbers allowed), nodes on a uniform x-y grid, each exactly once.
/// Errors name the line and what was expected.
pub fn read_height_map(path: &Path) -> Result<HeightField, String> {
    let len = std::fs::metadata(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?
        .len();
    if len > MAX_MAP_BYTES {
        return Err(format!("{len} bytes, more than the {MAX_MAP_BYTES} read"));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_height_map(&text)
}

/// [`read_height_map`] on text.
pub fn parse_height_map(text: &str) -> Result<HeightField, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    for (n, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| format!("record {}: {e}", n + 1))?;
        let line = rec.position().map_or(n as u64 + 1, |p| p.line());
        if rec.len() != 3 {
            return Err(format!(
                "line {line}: expected 3 fields (x, y, z in m), got {}",
                rec.len()
            ));
        }
        let vals: Vec<Result<f64, _>> = rec.iter().map(str::parse::<f64>).collect();
        if nodes.is_empty() && vals.iter().all(Result::is_err) {
            continue; // a header line
        }
        let mut v = [0.0; 3];
        for (k, (val, name)) in vals.into_iter().zip(["x", "y", "z"]).enumerate() {
            v[k] = match val {
                Ok(x) if x.is_finite() => x,
                Ok(x) => {
                    return Err(format!(
                        "line {line}: {name} is {x}, expected a finite value in m"
                    ));
                }
                Err(_) => {
                    return Err(format!(
                        "line {line}: {name} = {:?} is not a number (expected m)",
                        &rec[k]
                    ));
                }
            };
        }
        nodes.push(v);
    }
    if nodes.is_empty() {
        return Err("no nodes: expected lines of x, y, z in m".into());
    }
    let axis = |k: usize, name: &str| -> Result<(f64, f64, usize), String> {
        let mut c: Vec<f64> = nodes.iter().map(|n| n[k]).collect();
        c.sort_by(f64::total_cmp);
        c.dedup();
        if c.len() < 2 {
            return Err(format!(
                "expected at least 2 distinct {name} values, got {}",
                c.len()
            ));
        }
        let d = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
        for (i, w) in c.windows(2).enumerate() {
            if ((w[1] - w[0]) / d - 1.0).abs() > 1e-6 {
                return Err(format!(
                    "{name} is not uniformly spaced: step {:e} m between {name} = {:e} and {:e} \
                     (node {i}), expected {d:e} m",
                    w[1] - w[0],
                    w[0],
                    w[1]
                ));
            }
        }
        Ok((c[0], d, c.len()))
    };
    let (x0, dx, nx) = axis(0, "x")?;
    let (y0, dy, ny) = axis(1, "y")?;
    let mut heights = vec![vec![f64::NAN; nx]; ny];
    for n in &nodes {
        let i = (((n[0] - x0) / dx).round() as usize).min(nx - 1);
        let j = (((n[1] - y0) / dy).round() as usize).min(ny - 1);
        if !heights[j][i].is_nan() {
            return Err(format!("node x = {:e}, y = {:e} appears twice", n[0], n[1]));
        }
        heights[j][i] = n[2];
    }
    for (j, row) in heights.iter().enumerate() {
        if let Some(i) = row.iter().position(|z| z.is_nan()) {
            return Err(format!(
                "no height at x = {:e}, y = {:e}: expected every node of the {nx} x {ny} grid",
                x0 + i as f64 * dx,
                y0 + j as f64 * dy
            ));
        }
    }
    Ok(HeightField {
        origin: [x0, y0],
        spacing: [dx, dy],
        heights,
    })
}

/// `map` levelled to zero mean, centred on the centre of [min, max] and resampled (bilinear,
/// at its own spacing) onto that extent, raised to `mean_z`. The map must cover the extent.
fn fit_map(
    map: &HeightField,
    min: [f64; 2],
    max: [f64; 2],
    mean_z: f64,
) -> Result<HeightField, String> {
    let (mo, mm) = (map.origin, map.max());
    for k in 0..2 {
        if mm[k] - mo[k] < max[k] - min[k] - 1e-12 {
            return Err(format!(
                "the map spans {:e} m along {}, less than the surface's {:e} m",
                mm[k] - mo[k],
                ["x", "y"][k],
                max[k] - min[k]
            ));
        }
    }
    let all: Vec<f64> = map.heights.iter().flatten().copied().collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    let n = [0, 1].map(|k| ((max[k] - min[k]) / map.spacing[k]).ceil().max(1.0) as usize);
    let step = [0, 1].map(|k| (max[k] - min[k]) / n[k] as f64);
    let shift = [0, 1].map(|k| 0.5 * (mo[k] + mm[k]) - 0.5 * (min[k] + max[k]));
    let heights = (0..=n[1])
        .map(|j| {
            (0..=n[0])
                .map(|i| {
                    let x = min[0] + i as f64 * step[0] + shift[0];
                    let y = min[1] + j as f64 * step[1] + shift[1];
                    map.height(x, y) - mean + mean_z
                })
                .collect()
        })
        .collect();
    Ok(HeightField {
        origin: min,
        spacing: step,
        heights,
    })
}

/// The surface of `r` over [min, max] with its mean at `mean_z`.
fn build(
    case: &Case,
    r: &Roughness,
    min: [f64; 2],
    max: [f64; 2],
    mean_z: f64,
) -> Result<RoughSurface, (String, String)> {
    let surface = match &r.height_map {
        Some(file) => {
            let path = case.resolve_path(file);
            let map = read_height_map(&path)
                .and_then(|m| fit_map(&m, min, max, mean_z))
                .map_err(|e| ("height_map".to_string(), format!("{}: {e}", path.display())))?;
            RoughSurface::from_field(map)
        }
        None => RoughSurface::gaussian(&GaussianSpec {
            min,
            max,
            mean_z,
            ra: r.ra.unwrap_or(0.0),
            correlation_length: r.correlation_length.unwrap_or(1.0),
            seed: r.seed,
        }),
    };
    if let Some(target) = r.ra {
        let got = surface.ra(surface.field.spacing[0]);
        if (got / target - 1.0).abs() > GENERATED_RA_TOLERANCE {
            return Err((
                "ra".into(),
                format!(
                    "the generated surface has Ra = {got:e} m, {:.1} % off the {target:e} m \
                     asked for (at most 5 %): this seed and extent hold too few correlation \
                     lengths; try another seed or a shorter correlation_length",
                    100.0 * (got / target - 1.0)
                ),
            ));
        }
    }
    let pockets = surface.pocket_count(r.undercuts_per_area);
    if pockets > MAX_POCKETS as f64 {
        return Err((
            "undercuts_per_area".into(),
            format!(
                "{pockets:e} pockets over the surface, more than {MAX_POCKETS}: expected a \
                 number per m^2 of at most {:e}",
                r.undercuts_per_area * MAX_POCKETS as f64 / pockets
            ),
        ));
    }
    Ok(surface.with_undercuts(&UndercutSpec {
        per_area: r.undercuts_per_area,
        semi_axes: Vec3::from(r.undercut_semi_axes),
        depth: r.undercut_depth,
        seed: r.seed,
    }))
}

/// Most undercut pockets on one rough surface (the seed's grit-blasted surfaces have about
/// ten under the droplet).
pub const MAX_POCKETS: usize = 100_000;

/// Builds every rough surface of `case` (after validation); errors as (field, message).
pub fn resolve(case: &mut Case) -> Result<(), (String, String)> {
    let snapshot = case.clone();
    for (i, w) in case.walls.iter_mut().enumerate() {
        if let Wall::Rough {
            point,
            size,
            roughness,
            ..
        } = w
        {
            let min = [point[0] - 0.5 * size[0], point[1] - 0.5 * size[1]];
            let max = [point[0] + 0.5 * size[0], point[1] + 0.5 * size[1]];
            let s = build(&snapshot, roughness, min, max, point[2])
                .map_err(|(k, m)| (format!("walls[{i}].roughness.{k}"), m))?;
            roughness.surface = Some(Arc::new(s));
        }
    }
    for (j, sub) in case.substrates.iter_mut().enumerate() {
        if let Some(r) = &mut sub.roughness {
            let (min, max) = ([sub.min[0], sub.min[1]], [sub.max[0], sub.max[1]]);
            let s = build(&snapshot, r, min, max, sub.max[2])
                .map_err(|(k, m)| (format!("substrates[{j}].roughness.{k}"), m))?;
            let (lo, _) = s.height_range();
            let deepest = s
                .pockets
                .iter()
                .map(|p| p.centre.z - p.semi_axes.z)
                .fold(lo, f64::min);
            if deepest <= sub.min[2] {
                return Err((
                    format!("substrates[{j}].min"),
                    format!(
                        "the rough surface reaches down to z = {deepest:e} m, expected the \
                         bottom below it (got {:e} m)",
                        sub.min[2]
                    ),
                ));
            }
            r.surface = Some(Arc::new(s));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_grid_in_any_order_with_a_header() {
        let f = parse_height_map("x,y,z\n0,0,1\n1e-6,0,2\n0,1e-6,3\n1e-6,1e-6,4\n").unwrap();
        assert_eq!(f.heights, vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
        assert_eq!(f.spacing, [1e-6, 1e-6]);
        let g = parse_height_map("# map\n1e-6,1e-6,4\n0,0,1\n0,1e-6,3\n1e-6,0,2\n").unwrap();
        assert_eq!(g.heights, f.heights);
    }

    #[test]
    fn rejects_bad_maps_with_the_reason() {
        let cases = [
            ("0,0,1\n1,0\n", "line 2: expected 3 fields"),
            ("0,0,1\n1,0,NaN\n0,1,1\n1,1,1\n", "line 2: z is NaN"),
            ("0,0,1\n1,0,x\n", "line 2: z = \"x\" is not a number"),
            (
                "0,0,1\n1,0,1\n3,0,1\n0,1,1\n1,1,1\n3,1,1\n",
                "x is not uniformly spaced",
            ),
            ("0,0,1\n1,0,1\n0,1,1\n", "no height at x = 1e0, y = 1e0"),
            ("0,0,1\n1,0,1\n0,1,1\n1,1,1\n1,1,2\n", "appears twice"),
            ("", "no nodes"),
            ("0,0,1\n0,1,1\n", "at least 2 distinct x"),
        ];
        for (text, want) in cases {
            let e = parse_height_map(text).unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(512))]
        /// No input makes the height-map reader panic; it returns a field or a
        /// message.
        #[test]
        fn height_map_reader_never_panics(text in "[0-9eE.,+\\-\n #xyzNaIf]{0,200}") {
            let _ = parse_height_map(&text);
        }

        /// Grids of any size and spacing read back exactly, in any line order.
        #[test]
        fn grids_round_trip(nx in 2usize..6, ny in 2usize..6, dx in 1e-7f64..1e-3, rev in proptest::bool::ANY) {
            let mut lines: Vec<String> = (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| format!("{:e},{:e},{:e}", i as f64 * dx, j as f64 * dx, (i * 10 + j) as f64))
                .collect();
            if rev {
                lines.reverse();
            }
            let f = parse_height_map(&lines.join("\n")).unwrap();
            proptest::prop_assert_eq!(f.heights.len(), ny);
            for j in 0..ny {
                for i in 0..nx {
                    proptest::prop_assert_eq!(f.heights[j][i], (i * 10 + j) as f64);
                }
            }
        }
    }
}
