//! Criterion benchmarks of the step's hot phases on the benchmark block
//! (`splat bench`'s scene, 30^3 = 27,000 fluid particles after 5 steps of fall):
//! neighbour search, one DFSPH density iteration, the Weiler 2018 solve with 1 and with 5
//! CG iterations (their difference over 4 is one iteration), and one Brookshaw heat step.
//!
//! `cargo bench --bench phases` (add `-- --quick` for a short pass).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use splat::bench::{BENCH_VISCOSITY, BenchOptions, scene};
use splat_solver::Vec3;
use splat_solver::linsolve::CgParams;
use splat_solver::model::heat::brookshaw1985::{Brookshaw1985, HeatMaterial};
use splat_solver::model::pressure::dfsph_bender2015::{self as dfsph, DfsphParams};
use splat_solver::model::viscosity::weiler2018::Weiler2018;
use splat_solver::neighbour::{GridSpec, Neighbours};
use splat_solver::pipeline::Solver;
use splat_solver::stage::{Stage, StageContext};
use splat_solver::state::ParticleSet;
use splat_solver::table::Table;

const N: usize = 30;
const DT: f64 = 1e-3;

/// The block after a few steps, so that the lists and warm starts are those of a run.
fn block(heat: bool) -> Solver {
    let mut s = scene(&BenchOptions {
        n: N,
        steps: 0,
        dt: DT,
        gradient_correction: false,
        viscosity: false,
        xsph: false,
        surface_tension: false,
        heat,
        substrate: false,
    })
    .expect("bench scene");
    for _ in 0..5 {
        s.step().expect("step");
    }
    s
}

macro_rules! view {
    ($s:expr) => {
        dfsph::View {
            x: &$s.particles.x,
            rest_volume: &$s.particles.rest_volume,
            phase: &$s.particles.phase,
            nb: $s.neighbours(),
            bx: $s.boundary.x(),
            bvol: &$s.boundary.volume,
            domain: $s.domain(),
            kernel: $s.kernel(),
        }
    };
}

/// Runs `stage` once on `particles` with the solver's lists, walls and domain.
fn apply(solver: &Solver, stage: &mut dyn Stage, particles: &mut ParticleSet, accel: &mut [Vec3]) {
    let mut ctx = StageContext {
        particles,
        accel,
        boundary: &solver.boundary,
        substrate: None,
        neighbours: solver.neighbours(),
        kernel: solver.kernel(),
        domain: solver.domain(),
        scratch: &mut Default::default(),
        dt: DT,
        time: solver.time(),
    };
    stage.apply(&mut ctx).expect("stage");
}

fn phases(c: &mut Criterion) {
    let mut g = c.benchmark_group("phases_27k");
    g.sample_size(10);
    let s = block(false);
    let p = &s.particles;

    let spec = GridSpec::new(s.domain(), s.kernel().support_radius()).expect("grid");
    let mut nb = Neighbours::default();
    g.bench_function("neighbour_search", |b| {
        b.iter(|| {
            nb.search(
                &spec,
                s.domain(),
                s.kernel(),
                &p.x,
                &p.phase,
                &p.id,
                &p.rest_volume,
                &s.boundary.volume,
                s.boundary.grid(),
            )
        })
    });

    let mut scratch = dfsph::Scratch::default();
    scratch.resize(p.len());
    let mut gradient = vec![Vec3::zeros(); p.len()];
    dfsph::compute_factor(&view!(s), &mut scratch.alpha, &mut gradient);
    let one = DfsphParams {
        density_tolerance: 1e-12,
        max_iterations: 1,
        min_density_iterations: 1,
        ..Default::default()
    };
    g.bench_function("dfsph_density_iteration", |b| {
        b.iter_batched(
            || (p.v.clone(), p.kappa.clone()),
            |(mut v, mut kappa)| {
                dfsph::density_solve(
                    &view!(s),
                    &one,
                    DT,
                    1.0,
                    &p.density,
                    &p.rest_density,
                    &mut v,
                    &mut kappa,
                    &mut scratch,
                )
            },
            BatchSize::LargeInput,
        )
    });

    // A sheared, wavy velocity field: the falling block's uniform one is already the
    // solution (the warm start), and the CG would stop before its first iteration.
    let mut sheared = p.clone();
    for (v, x) in sheared.v.iter_mut().zip(&p.x) {
        *v += Vec3::new((7.0 * x.z).sin(), (5.0 * x.x).cos(), (3.0 * x.y).sin());
    }
    for iterations in [1, 5] {
        let mut stage = Weiler2018::new(
            vec![BENCH_VISCOSITY],
            CgParams {
                tolerance: 1e-30,
                max_iterations: iterations,
            },
        );
        let mut accel = vec![Vec3::zeros(); p.len()];
        g.bench_function(format!("weiler2018_{iterations}_cg_iterations"), |b| {
            b.iter_batched(
                || sheared.clone(),
                |mut q| {
                    apply(&s, &mut stage, &mut q, &mut accel);
                    assert_eq!(stage.last.iterations, iterations);
                },
                BatchSize::LargeInput,
            )
        });
    }

    let s = block(true);
    let constant = |c: f64, l: f64| {
        HeatMaterial::new(
            Table::monotone(vec![0.0, 1.0], vec![0.0, c]).expect("c > 0"),
            Table::constant(l),
        )
    };
    let mut heat = Brookshaw1985::new(vec![constant(4180.0, 0.6)], vec![Some(300.0)]);
    let mut accel = vec![Vec3::zeros(); s.particles.len()];
    g.bench_function("brookshaw1985_heat_step", |b| {
        b.iter_batched(
            || s.particles.clone(),
            |mut q| apply(&s, &mut heat, &mut q, &mut accel),
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, phases);
criterion_main!(benches);
