//! Brookshaw 1985 conduction on enthalpy: the decay rate of a Fourier mode, conservation of
//! enthalpy, and the exact inverse of the enthalpy table.

mod common;
use proptest::prelude::*;
use splat_solver::Vec3;
use splat_solver::domain::Domain;
use splat_solver::model::heat::brookshaw1985::{Brookshaw1985, HeatMaterial};
use splat_solver::pipeline::{Solver, WallParticles};
use splat_solver::sampling;
use splat_solver::stage::{Stage, StageContext};
use splat_solver::state::ParticleSet;
use splat_solver::substrate::{SubstrateHeat, SubstrateSpec};
use splat_solver::table::{Extend, Table};

const R: f64 = 0.005;

/// Runs the stage `steps` times on a copy of the solver's particles (fixed positions).
fn run(solver: &Solver, stage: &mut Brookshaw1985, dt: f64, steps: usize) -> Vec<ParticleSet> {
    let mut p = solver.particles.clone();
    let mut accel = vec![Vec3::zeros(); p.len()];
    let mut out = vec![p.clone()];
    for _ in 0..steps {
        common::apply_on(solver, stage, &mut p, &mut accel, dt);
        out.push(p.clone());
    }
    out
}

/// Constant properties: h = c (T - 0 K), lambda constant.
fn constant(c: f64, lambda: f64) -> HeatMaterial {
    HeatMaterial::new(
        Table::monotone(vec![0.0, 1.0], vec![0.0, c]).unwrap(),
        Table::constant(lambda),
    )
}

/// The periodic test lattice: spacing 2R, 20 spacings per edge l, at T = 500 K + 100 K
/// sin(k z) with k = 2 pi / l. Returns (particles, l, k).
fn sine_lattice() -> (ParticleSet, f64, f64) {
    let s = 2.0 * R;
    let l = 20.0 * s;
    let k = 2.0 * std::f64::consts::PI / l;
    let mut p = ParticleSet::default();
    for x in sampling::block(Vec3::zeros(), Vec3::repeat(l), s) {
        p.push_fluid(x, Vec3::zeros(), s * s * s, 1000.0, 0);
    }
    for i in 0..p.len() {
        p.temperature[i] = 500.0 + 100.0 * (k * p.x[i].z).sin();
    }
    (p, l, k)
}

/// A fully periodic lattice with T = T0 + dT sin(2 pi z / L) decays at alpha k^2 within 2 %
/// (Brookshaw's Laplacian with the moment normalisation, 20 lattice spacings per
/// wavelength: measured 0.988; 0.968 at 10 and 0.993 at 40 spacings, and 1.008 at 20
/// without the normalisation).
#[test]
fn fourier_mode_decays_at_alpha_k_squared() {
    let (p, l, k) = sine_lattice();
    let mut solver = common::periodic_solver(R, l, p);
    let (c, lambda) = (1000.0, 50.0);
    let alpha = lambda / (1000.0 * c);
    let mut stage = Brookshaw1985::new(vec![constant(c, lambda)], vec![]);
    stage.init_enthalpy(&mut solver.particles);
    let dt = 0.01 / (alpha * k * k);
    let out = run(&solver, &mut stage, dt, 1);
    let rate = mode_rate(&out[0], &out[1], dt);
    let exact = alpha * k * k;
    assert!(
        (rate / exact - 1.0).abs() < 0.02,
        "decay rate {rate} against alpha k^2 = {exact} (ratio {})",
        rate / exact
    );
    assert!(stage.substeps >= 1);
}

/// Decay rate [1/s] of the mode sin(k z) of the temperatures about T0 = 500 K from `a` to
/// `b` over `dt`.
fn mode_rate(a: &ParticleSet, b: &ParticleSet, dt: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..a.len() {
        let f = a.temperature[i] - 500.0;
        num += (b.temperature[i] - a.temperature[i]) * f;
        den += f * f;
    }
    -num / den / dt
}

/// Rigidified particles conduct through the partners recorded when they froze (the search
/// lists none of them here: it lists only fluid partners), with the same moment
/// normalisation: the frozen periodic lattice decays at the fluid lattice's rate times the
/// squared ratio of their volumes (rest volume against m / rho). Measured: equal to 1.2e-13;
/// with gamma = 1 for rigid particles it is 2.0 % faster.
#[test]
fn frozen_lattice_conducts_like_the_fluid_one() {
    let (p, l, k) = sine_lattice();
    let s = 2.0 * R;
    let mut fluid = common::periodic_solver(R, l, p);
    let (c, lambda) = (1000.0, 50.0);
    let dt = 0.01 / (lambda / (1000.0 * c) * k * k);
    let mut stage = Brookshaw1985::new(vec![constant(c, lambda)], vec![]);
    stage.init_enthalpy(&mut fluid.particles);
    // Everything is below this solidus: the first step freezes the whole lattice.
    stage.solidus = Some(vec![Some(1e4)]);
    let out = run(&fluid, &mut stage, dt, 1);
    assert_eq!(stage.frozen, fluid.particles.len());
    let fluid_rate = mode_rate(&out[0], &out[1], dt);
    let volume_ratio = fluid.particles.mass[0] / fluid.particles.density[0] / (s * s * s);
    // A new search over the frozen lattice lists no partners at all.
    let frozen = common::periodic_solver(R, l, out[1].clone());
    assert_eq!(frozen.neighbours().fluid.pairs(), 0);
    // Its density sums and traces are whole all the same: the static rigid parts recorded
    // at freezing stand for the partners the search no longer lists.
    let (a, b) = (fluid.neighbours(), frozen.neighbours());
    let mut index_of = vec![0; fluid.particles.len()];
    for (i, &id) in fluid.particles.id.iter().enumerate() {
        index_of[id as usize] = i;
    }
    for (i, &id) in frozen.particles.id.iter().enumerate() {
        let j = index_of[id as usize];
        for (got, want) in [
            (b.kernel_sum[i], a.kernel_sum[j]),
            (b.gradient_trace[i], a.gradient_trace[j]),
        ] {
            assert!(
                (got / want - 1.0).abs() < 1e-12,
                "particle {id}: {got} against {want} before it froze"
            );
        }
    }
    let after = run(&frozen, &mut stage, dt, 1);
    let frozen_rate = mode_rate(&after[0], &after[1], dt);
    // dT_i = V_i V_j ... / m_i: V^2 / m either way, V = m / rho for fluid particles. The
    // rigid contacts keep gf in single precision (6e-8 per pair, the same on both sides);
    // the long wave's pair differences cancel to a thousandth of their size, so the rate
    // moves by 5.5e-5 (within 1e-9 with gf in double precision): 1e-4 still fails a lost
    // partner or a doubled one by orders of magnitude.
    let want = fluid_rate / (volume_ratio * volume_ratio);
    assert!(
        (frozen_rate / want - 1.0).abs() < 1e-4,
        "frozen lattice decays at {frozen_rate}, the fluid one at {fluid_rate} (volume ratio {volume_ratio})"
    );
}

/// An isolated jittered blob of two materials with temperature-dependent conductivities, a
/// latent-heat segment and temperatures from 300 K to 2500 K conserves its total enthalpy to
/// 1e-10 relative per step, and no wall exchanges heat.
#[test]
fn isolated_blob_conserves_enthalpy() {
    let s = 2.0 * R;
    let mut p = ParticleSet::default();
    let mut seed = 11u64;
    for x in sampling::sphere(Vec3::zeros(), 0.1, s) {
        let j = common::lcg_vec(&mut seed);
        let m = (common::lcg(&mut seed) > 0.0) as u16;
        let rho = if m == 0 { 3950.0 } else { 7850.0 };
        p.push_fluid(x + j * (0.3 * s), Vec3::zeros(), s * s * s, rho, m);
    }
    for i in 0..p.len() {
        p.temperature[i] = 1400.0 + 2200.0 * common::lcg(&mut seed);
    }
    let domain = Domain {
        min: Vec3::repeat(-0.2),
        max: Vec3::repeat(0.2),
        periodic: [false; 3],
    };
    let mut solver = Solver::new(
        common::params(R, Vec3::zeros()),
        domain,
        p,
        WallParticles::default(),
    )
    .unwrap();
    let latent = HeatMaterial::new(
        Table::monotone(
            vec![0.0, 2300.0, 2330.0, 4000.0],
            vec![0.0, 2.9e6, 4.0e6, 7.2e6],
        )
        .unwrap(),
        Table::new(vec![300.0, 2000.0], vec![30.0, 6.0], Extend::Constant).unwrap(),
    );
    let steel = HeatMaterial::new(
        Table::monotone(vec![0.0, 1000.0, 3000.0], vec![0.0, 5e5, 1.6e6]).unwrap(),
        Table::new(vec![300.0, 1500.0], vec![20.0, 30.0], Extend::Constant).unwrap(),
    );
    let mut stage = Brookshaw1985::new(vec![latent, steel], vec![]);
    stage.init_enthalpy(&mut solver.particles);
    let out = run(&solver, &mut stage, 2.0, 5);
    for w in out.windows(2) {
        let (h0, h1) = (w[0].total_enthalpy(), w[1].total_enthalpy());
        assert!(((h1 - h0) / h0).abs() < 1e-10, "enthalpy {h0} -> {h1}");
    }
    // Heat did flow: the temperature spread narrows.
    let spread = |p: &ParticleSet| {
        let m = p.temperature.iter().sum::<f64>() / p.len() as f64;
        p.temperature.iter().map(|t| (t - m).powi(2)).sum::<f64>()
    };
    assert!(spread(&out[5]) < 0.9 * spread(&out[0]));
    assert_eq!(stage.wall_heat, 0.0);
}

/// Random strictly increasing tables with a steep (latent-heat) segment: T(h(T)) = T to
/// 1e-9 relative, on the table, beyond it and across the steep segment.
fn monotone_table() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec((1.0f64..500.0, 1e2f64..1e6), 2..8),
        0usize..8,
    )
        .prop_map(|(steps, latent)| {
            let (mut t, mut h) = (vec![200.0], vec![1e5]);
            for (k, (dt, dh)) in steps.into_iter().enumerate() {
                let (dt, dh) = if k == latent { (1e-3, 1e6) } else { (dt, dh) };
                t.push(t.last().unwrap() + dt);
                h.push(h.last().unwrap() + dh);
            }
            (t, h)
        })
}

proptest! {
    #[test]
    fn enthalpy_table_round_trips((t, h) in monotone_table(), u in 0.0f64..1.0) {
        let table = Table::monotone(t.clone(), h).unwrap();
        let inverse = table.inverse();
        let (lo, hi) = (t[0] - 100.0, t[t.len() - 1] + 100.0);
        let temp = lo + u * (hi - lo);
        let back = inverse.eval(table.eval(temp));
        prop_assert!(((back - temp) / temp).abs() < 1e-9, "{temp} -> {back}");
        for &tk in &t {
            let back = inverse.eval(table.eval(tk));
            prop_assert!(((back - tk) / tk).abs() < 1e-9, "{tk} -> {back}");
        }
    }
}

/// A substrate block alone (no fluid), hot above and cold below: its static half lists hold
/// each pair once (13 per interior particle on the lattice), interior gamma is below 1 and
/// surface gamma 1; adiabatic, it conserves enthalpy to 1e-10 and equalises; with a held
/// bottom, the enthalpy it loses equals the heat the held layer took (`wall_heat`).
/// A solver without fluid whose one wall is a lattice block from 0 to `size` (spacing 2R),
/// in a box up to `top` \[m\]; and the block's particle count.
fn substrate_block(size: Vec3, top: f64) -> (Solver, usize) {
    let s = 2.0 * R;
    let x = sampling::block(Vec3::zeros(), size, s);
    let n = x.len();
    let mut walls = WallParticles::default();
    walls.push(
        0,
        sampling::WallSample {
            volume: vec![s * s * s; n],
            x,
        },
        false,
    );
    let domain = Domain {
        min: Vec3::repeat(-0.1),
        max: Vec3::repeat(top),
        periodic: [false; 3],
    };
    let solver = Solver::new(
        common::params(R, Vec3::zeros()),
        domain,
        ParticleSet::default(),
        walls,
    )
    .unwrap();
    (solver, n)
}

/// The block's wall as one substrate of density `rho` at 300 K, held below `held`, in
/// perfect contact.
fn block_substrate(solver: &Solver, rho: f64, held: Option<f64>) -> SubstrateHeat {
    let spec = SubstrateSpec {
        wall: 0,
        material: 0,
        density: rho,
        temperature: 300.0,
        held_below: held,
        contact_conductance: None,
    };
    SubstrateHeat::build(&solver.boundary, &[spec], solver.kernel(), solver.domain())
}

#[test]
fn substrate_conducts_conserves_and_accounts_a_held_bottom() {
    let s = 2.0 * R;
    let l = 8.0 * s;
    let (solver, n) = substrate_block(Vec3::repeat(l), 0.2);
    let (c, lambda, rho) = (500.0, 20.0, 7850.0);
    for held in [None, Some(0.5 * s + 1e-9)] {
        let mut sub = block_substrate(&solver, rho, held);
        assert_eq!(sub.count(), n);
        let interior = (0..n)
            .filter(|&k| {
                let p = solver.boundary.x()[k];
                (0..3).all(|a| p[a] > 2.0 * s && p[a] < l - 2.0 * s)
            })
            .collect::<Vec<_>>();
        // Every interior particle has 26 partners, each pair stored once: 13 on average.
        let total: usize = (0..n)
            .map(|k| (sub.offsets[k + 1] - sub.offsets[k]) as usize)
            .sum();
        let full: usize = (0..n)
            .map(|k| {
                let p = solver.boundary.x()[k];
                (0..n)
                    .filter(|&j| j != k && (solver.boundary.x()[j] - p).norm() < 4.0 * R - 1e-12)
                    .count()
            })
            .sum();
        assert_eq!(2 * total, full);
        for &k in &interior {
            assert!(
                sub.gamma[k] < 1.0 && sub.gamma[k] > 0.95,
                "gamma {}",
                sub.gamma[k]
            );
        }
        assert!((0..n).any(|k| sub.gamma[k] == 1.0));
        for k in 0..n {
            if solver.boundary.x()[k].z > 0.5 * l {
                sub.temperature[k] = 900.0;
            }
        }
        let mut stage = Brookshaw1985::new(vec![constant(c, lambda)], vec![None]);
        stage.init_substrate_enthalpy(&mut sub);
        let h0 = sub.total_enthalpy();
        let spread = |s: &SubstrateHeat| {
            let m = s.temperature.iter().sum::<f64>() / n as f64;
            s.temperature.iter().map(|t| (t - m).powi(2)).sum::<f64>()
        };
        let s0 = spread(&sub);
        let mut p = ParticleSet::default();
        let mut accel = Vec::new();
        for _ in 0..5 {
            let mut ctx = StageContext {
                particles: &mut p,
                accel: &mut accel,
                boundary: &solver.boundary,
                substrate: Some(&mut sub),
                neighbours: solver.neighbours(),
                kernel: solver.kernel(),
                domain: solver.domain(),
                scratch: &mut Default::default(),
                dt: 100.0,
                time: 0.0,
            };
            stage.apply(&mut ctx).unwrap();
        }
        let h1 = sub.total_enthalpy();
        assert!(spread(&sub) < 0.5 * s0, "the block equalises");
        match held {
            None => {
                assert!(((h1 - h0) / h0).abs() < 1e-10, "enthalpy {h0} -> {h1}");
                assert_eq!(stage.wall_heat, 0.0);
            }
            Some(_) => {
                assert!(stage.wall_heat > 0.0);
                let balance = (h1 + stage.wall_heat - h0) / h0;
                assert!(balance.abs() < 1e-10, "balance {balance}");
                assert!(
                    (0..n)
                        .filter(|&k| sub.held[k])
                        .all(|k| sub.temperature[k] == 300.0)
                );
            }
        }
    }
}

/// The Darcy sink (seed Eq. 5, implicit) scales the velocity of mushy particles by exactly
/// 1 / (1 + dt nu C), leaves liquid and solid-range particles alone, and stays monotone for
/// any C (no sign flip at nu C dt = 1e9).
#[test]
fn darcy_sink_is_implicit_and_only_in_the_mushy_range() {
    use splat_solver::model::solidification::darcy_bobzin2023::{Darcy, MushyZone};
    let s = 2.0 * R;
    let mut p = ParticleSet::default();
    for (k, t) in [2400.0, 2340.0, 2300.0].into_iter().enumerate() {
        p.push_fluid(
            Vec3::new(k as f64 * 5.0 * s, 0.0, 0.0),
            Vec3::new(1.0, -2.0, 0.5),
            s * s * s,
            3950.0,
            0,
        );
        p.temperature[k] = t;
    }
    let solver = common::periodic_solver(R, 0.5, p);
    for rate in [10.0, 1e9] {
        let mut stage = Darcy {
            zones: vec![Some(MushyZone {
                solidus: 2325.0,
                liquidus: 2345.0,
                rate,
            })],
        };
        let dt = 1e-3;
        let (_, out) = common::apply_stage(&solver, &mut stage, dt);
        let v0 = Vec3::new(1.0, -2.0, 0.5);
        let at = |t: f64| out.v[out.temperature.iter().position(|&x| x == t).unwrap()];
        assert_eq!(at(2400.0), v0, "liquid untouched");
        assert_eq!(
            at(2300.0),
            v0,
            "below the solidus untouched (rigidification's business)"
        );
        let want = v0 / (1.0 + dt * rate);
        assert!((at(2340.0) - want).norm() <= 1e-15 * v0.norm());
        assert!(at(2340.0).dot(&v0) > 0.0, "no sign flip");
    }
}

/// The lattice contact sum S of the cubic spline at support 2 spacings, independent of the
/// spacing (pinned: a change of kernel or lattice shows here before in the contact case).
#[test]
fn contact_lattice_sum_is_a_kernel_constant() {
    use splat_solver::kernel::{Kernel, KernelKind};
    use splat_solver::substrate::contact_lattice_sum;
    let a = contact_lattice_sum(&Kernel::new(KernelKind::CubicSpline, 4.0 * R));
    let b = contact_lattice_sum(&Kernel::new(KernelKind::CubicSpline, 4.0 * 1e-6));
    assert!((a / b - 1.0).abs() < 1e-12, "{a} {b}");
    assert!((a - 0.634973).abs() < 1e-6, "S = {a}");
}

/// A substrate of 77,440 particles (several chunks of the parallel pair pass, in both
/// colours): one heat step gives bitwise the same temperatures on 1 and 2 threads, and the
/// same as the plain serial scatter over the half lists to rounding (within 1e-9 of the
/// step's temperature change, or of 1e-3 K where it is smaller).
#[test]
fn substrate_pair_pass_is_parallel_and_exact() {
    let s = 2.0 * R;
    let (solver, n) = substrate_block(Vec3::new(44.0 * s, 44.0 * s, 40.0 * s), 0.6);
    assert_eq!(n, 77_440);
    let (c, lambda, rho) = (500.0, 20.0, 7850.0);
    let mut sub0 = block_substrate(&solver, rho, None);
    // Three chunks; some pairs reach beyond the next chunk (the serial rest), most do not.
    let pairs = sub0.pairs.len();
    println!(
        "{} of {pairs} pairs reach beyond the next chunk",
        sub0.far_pairs.len()
    );
    assert!(!sub0.far_pairs.is_empty() && sub0.far_pairs.len() < pairs / 10);
    for k in 0..n {
        let p = solver.boundary.x()[k];
        sub0.temperature[k] = 300.0 + 600.0 * (p.x / 0.1).sin().powi(2) + 2.0 * (k % 13) as f64;
    }
    let stage0 = Brookshaw1985::new(vec![constant(c, lambda)], vec![None]);
    stage0.init_substrate_enthalpy(&mut sub0);
    // A step well inside one substep's stability bound.
    let dt = 1e-3 * rho * c * s * s / lambda;
    let (boundary, neighbours) = (&solver.boundary, solver.neighbours());
    let (kernel, dom) = (solver.kernel(), solver.domain());
    let step = |threads: usize| {
        let mut sub = sub0.clone();
        let mut stage = Brookshaw1985::new(vec![constant(c, lambda)], vec![None]);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (mut p, mut accel) = (ParticleSet::default(), Vec::new());
        let report = pool.install(|| {
            let mut ctx = StageContext {
                particles: &mut p,
                accel: &mut accel,
                boundary,
                substrate: Some(&mut sub),
                neighbours,
                kernel,
                domain: dom,
                scratch: &mut Default::default(),
                dt,
                time: 0.0,
            };
            stage.apply(&mut ctx).unwrap()
        });
        assert_eq!(report.iterations, 1, "one substep");
        sub
    };
    let (one, two) = (step(1), step(2));
    assert!(
        (0..n).all(|k| one.temperature[k].to_bits() == two.temperature[k].to_bits()),
        "1 and 2 threads differ"
    );
    // The serial scatter: q_k += heat, q_l -= heat over the half lists in index order.
    let mut q = vec![0.0; n];
    for k in 0..n {
        for &(l, coef) in &sub0.pairs[sub0.offsets[k] as usize..sub0.offsets[k + 1] as usize] {
            let l = l as usize;
            let heat =
                coef as f64 * (2.0 * lambda) * (sub0.temperature[k] - sub0.temperature[l]) * dt;
            q[k] += heat;
            q[l] -= heat;
        }
    }
    let mut worst: f64 = 0.0;
    for (k, qk) in q.iter().enumerate() {
        let expected = sub0.temperature[k] + qk / sub0.mass[k] / c;
        let change = (expected - sub0.temperature[k]).abs().max(1e-3);
        worst = worst.max((one.temperature[k] - expected).abs() / change);
    }
    println!("worst relative deviation from the serial scatter {worst:e}");
    assert!(
        worst < 1e-9,
        "worst relative deviation from the serial scatter {worst:e}"
    );
}
