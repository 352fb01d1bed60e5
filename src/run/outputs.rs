//! The files a run writes: frames, substrate and wall VTUs, series and profile tables.

use crate::RunError;
use crate::io::atomic::write_atomic;
use crate::io::vtk::{Field, FieldData, write_vtu, write_vtu_subset};
use serde::{Deserialize, Serialize};
use splat_solver::pipeline::Solver;
use std::fmt::Write as _;
use std::path::Path;

/// The files and folders a run writes into its output folder.
pub(super) const OUTPUTS: [&str; 12] = [
    "metrics.json",
    "contact.csv",
    "checkpoints",
    "series.csv",
    "profiles.csv",
    "snapshots.csv",
    "voids.csv",
    "boundary.vtu",
    "frames.pvd",
    "substrate.pvd",
    "frames",
    "substrate",
];

/// Refuses a folder holding another run's outputs unless `force`, in which case they are
/// removed first (so no stale frame of a longer run survives).
pub(super) fn prepare_out(out: &Path, force: bool) -> Result<(), RunError> {
    let present: Vec<&str> = OUTPUTS
        .iter()
        .copied()
        .filter(|f| out.join(f).exists())
        .collect();
    if present.is_empty() {
        return Ok(());
    }
    if !force {
        return Err(RunError::Setup(format!(
            "{}: holds the outputs of another run ({}); pass --force to replace them",
            out.display(),
            present.join(", ")
        )));
    }
    for f in present {
        let p = out.join(f);
        let r = if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        r.map_err(|e| RunError::io(&p, e))?;
    }
    crate::io::atomic::remove_stale_temps(out).map_err(|e| RunError::io(out, e))?;
    Ok(())
}

/// Series columns: one row per output time.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct Series {
    pub(super) header: Vec<String>,
    pub(super) text: String,
}

impl Series {
    pub(super) fn row(&mut self, values: &[f64]) {
        let cells: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
        let _ = writeln!(self.text, "{}", cells.join(","));
    }

    /// (t, value) of the column named `name` over the rows written (none if absent).
    pub(super) fn column(&self, name: &str) -> Vec<(f64, f64)> {
        let Some(k) = self.header.iter().position(|h| h == name) else {
            return Vec::new();
        };
        self.text
            .lines()
            .filter_map(|line| {
                let cells: Vec<&str> = line.split(',').collect();
                Some((cells.first()?.parse().ok()?, cells.get(k)?.parse().ok()?))
            })
            .collect()
    }
}

pub(super) fn write_frame(solver: &Solver, path: &Path, heat: bool) -> Result<(), RunError> {
    let p = &solver.particles;
    let phase: Vec<u8> = p.phase.iter().map(|&ph| ph as u8).collect();
    let material: Vec<u32> = p.material.iter().map(|&m| m as u32).collect();
    let mut fields = vec![
        Field {
            name: "velocity",
            data: FieldData::Vec3(&p.v),
        },
        Field {
            name: "density",
            data: FieldData::F64(&p.density),
        },
        Field {
            name: "pressure",
            data: FieldData::F64(&p.pressure),
        },
        Field {
            name: "mass",
            data: FieldData::F64(&p.mass),
        },
        Field {
            name: "phase",
            data: FieldData::U8(&phase),
        },
        Field {
            name: "material",
            data: FieldData::U32(&material),
        },
        Field {
            name: "id",
            data: FieldData::U32(&p.id),
        },
    ];
    if heat {
        fields.push(Field {
            name: "temperature",
            data: FieldData::F64(&p.temperature),
        });
        fields.push(Field {
            name: "enthalpy",
            data: FieldData::F64(&p.enthalpy),
        });
    }
    write_vtu(path, &p.x, &fields).map_err(|e| RunError::io(path, e))
}

/// Enthalpy of the fluid and of every substrate particle \[J\].
pub(super) fn total_enthalpy(solver: &Solver) -> f64 {
    solver.particles.total_enthalpy()
        + solver
            .substrate
            .as_ref()
            .map_or(0.0, |s| s.total_enthalpy())
}

/// The substrate particles with their temperature and enthalpy.
pub(super) fn write_substrate(solver: &Solver, path: &Path) -> Result<(), RunError> {
    let Some(s) = &solver.substrate else {
        return Ok(());
    };
    // Streamed from the solver's arrays: the 145 MB frame of a paper-level substrate is never
    // held, nor copies of its fields (only the indices, where some particles do not conduct).
    let n = s.substrate.len();
    let all = (0..n).all(|k| s.conducts(k));
    let keep: Vec<u32> = if all {
        Vec::new()
    } else {
        (0..n as u32).filter(|&k| s.conducts(k as usize)).collect()
    };
    let subset = (!all).then_some(&keep[..]);
    let held: Vec<u8> = s.held.iter().map(|&b| b as u8).collect();
    let fields = [
        Field {
            name: "temperature",
            data: FieldData::F64(&s.temperature),
        },
        Field {
            name: "enthalpy",
            data: FieldData::F64(&s.enthalpy),
        },
        Field {
            name: "held",
            data: FieldData::U8(&held),
        },
    ];
    write_vtu_subset(path, &solver.boundary.x()[..n], &fields, subset)
        .map_err(|e| RunError::io(path, e))
}

pub(super) fn write_boundary(solver: &Solver, path: &Path) -> Result<(), RunError> {
    let b = &solver.boundary;
    let wall: Vec<u32> = b.wall.iter().map(|&w| w as u32).collect();
    let fields = [
        Field {
            name: "volume",
            data: FieldData::F64(&b.volume),
        },
        Field {
            name: "wall",
            data: FieldData::U32(&wall),
        },
    ];
    write_vtu(path, b.x(), &fields).map_err(|e| RunError::io(path, e))
}

/// `profiles.csv`: t \[s\], z \[m\], mean temperature \[K\] and particle count per layer of the
/// vertical profiles through the splat centre.
pub(super) fn write_profiles(path: &Path, rows: &[[f64; 4]]) -> Result<(), RunError> {
    let mut text = String::from("t,z,temperature,particles\n");
    for r in rows {
        text.push_str(&format!("{:e},{:e},{:e},{}\n", r[0], r[1], r[2], r[3]));
    }
    write_atomic(path, text.as_bytes()).map_err(|e| RunError::io(path, e))
}

/// `snapshots.csv`: t \[s\], x, y, z \[m\], temperature \[K\], kind (0 splat, 1 other deposit,
/// 2 in flight, 3 substrate section) of the particles at the profile times and the end.
pub(super) fn write_snapshots(path: &Path, rows: &[[f64; 6]]) -> Result<(), RunError> {
    let mut text = String::from("t,x,y,z,temperature,kind\n");
    for r in rows {
        text.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:.1},{}\n",
            r[0], r[1], r[2], r[3], r[4], r[5]
        ));
    }
    write_atomic(path, text.as_bytes()).map_err(|e| RunError::io(path, e))
}
