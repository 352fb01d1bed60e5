//! The contact layer: the droplet particles within one lattice spacing of the surface,
//! binned by their distance from the splat's axis, at every output time (`contact.csv`).
//! It shows where the layer on the substrate is liquid, mushy or frozen while the lamella
//! runs out, and how fast it moves there.

use splat_solver::Vec3;
use splat_solver::pipeline::Solver;
use splat_solver::state::Phase;

/// Width of a radial bin in droplet diameters.
pub const BIN: f64 = 0.1;

/// One radial bin of the contact layer at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactBin {
    /// Output time \[s\].
    pub t: f64,
    /// Inner radius of the bin \[m\] (from the splat's axis).
    pub r: f64,
    /// Droplet particles in the bin.
    pub particles: f64,
    /// Of those, the fraction that is rigid (frozen) [-].
    pub rigid_fraction: f64,
    /// Mean temperature \[K\].
    pub temperature: f64,
    /// Mean radial velocity of the fluid ones [m/s] (0 without fluid).
    pub radial_velocity: f64,
    /// Largest speed of a fluid one [m/s].
    pub speed_max: f64,
}

/// The contact layer's bins at time `t`: droplet particles (fluid or rigid) whose height
/// `height(x)` above the surface is below one spacing `s`, binned by their horizontal
/// distance from `axis` in bins of `BIN` droplet diameters `d0`.
pub fn bins(
    solver: &Solver,
    t: f64,
    axis: (f64, f64),
    height: impl Fn(&Vec3) -> f64,
    s: f64,
    d0: f64,
) -> Vec<ContactBin> {
    let p = &solver.particles;
    let width = BIN * d0;
    // (count, rigid, sum T, fluid count, sum v_r, max speed)
    let mut acc: Vec<[f64; 6]> = Vec::new();
    for i in 0..p.len() {
        if p.phase[i] == Phase::Escaped || height(&p.x[i]) >= s {
            continue;
        }
        let (dx, dy) = (p.x[i].x - axis.0, p.x[i].y - axis.1);
        let r = (dx * dx + dy * dy).sqrt();
        let b = (r / width) as usize;
        if acc.len() <= b {
            acc.resize(b + 1, [0.0; 6]);
        }
        let a = &mut acc[b];
        a[0] += 1.0;
        a[2] += p.temperature[i];
        if p.phase[i] == Phase::Rigid {
            a[1] += 1.0;
        } else {
            a[3] += 1.0;
            let v = p.v[i];
            if r > 0.0 {
                a[4] += (v.x * dx + v.y * dy) / r;
            }
            a[5] = a[5].max(v.norm());
        }
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a[0] > 0.0)
        .map(|(b, a)| ContactBin {
            t,
            r: b as f64 * width,
            particles: a[0],
            rigid_fraction: a[1] / a[0],
            temperature: a[2] / a[0],
            radial_velocity: if a[3] > 0.0 { a[4] / a[3] } else { 0.0 },
            speed_max: a[5],
        })
        .collect()
}

/// `contact.csv`'s text.
pub fn csv(rows: &[ContactBin]) -> String {
    let mut text =
        String::from("t,r,particles,rigid_fraction,temperature,radial_velocity,speed_max\n");
    for b in rows {
        text.push_str(&format!(
            "{:e},{:e},{},{:.4},{:.1},{:.3},{:.3}\n",
            b.t, b.r, b.particles, b.rigid_fraction, b.temperature, b.radial_velocity, b.speed_max
        ));
    }
    text
}
