//! Cost per call of the right-hand sides and Jacobians of every benchmark model, and a short
//! full run of each (`cargo bench`). Reported by criterion; tests never time anything.
use criterion::{criterion_group, criterion_main, Criterion};
use space_elevator::bench::trajectory;
use space_elevator::scenario::{Override, Scenario};
use space_elevator::solver::{JacobianMatrix, OdeSystem};
use std::hint::black_box;
use std::path::Path;

fn scenario(name: &str, extra: &[&str]) -> Scenario {
    let o: Vec<Override> = extra.iter().map(|s| Override::parse(s).unwrap()).collect();
    Scenario::load(Path::new(&format!("scenarios/bench/{name}.toml")), &o).unwrap()
}

fn per_call(c: &mut Criterion, label: &str, sys: &mut dyn OdeSystem, y: &[f64], tau: f64) {
    let n = sys.dim();
    let mut f = vec![0.0; n];
    c.bench_function(&format!("{label}/rhs"), |b| {
        b.iter(|| sys.rhs(black_box(tau), black_box(y), &mut f).unwrap())
    });
    sys.rhs(tau, y, &mut f).unwrap();
    let mut data = vec![0.0; n * n];
    let jac = sys.analytic_jacobian().expect("an analytic Jacobian");
    c.bench_function(&format!("{label}/jacobian"), |b| {
        b.iter(|| {
            let mut j = JacobianMatrix::dense(&mut data, n);
            jac.jacobian(black_box(tau), black_box(y), &f, &mut j)
                .unwrap()
        })
    });
}

fn models(c: &mut Criterion) {
    // Mid-transit states: τ = 30 (about 4 days in).
    for name in ["rigid-fig4-2", "rigid-stiff-anchor"] {
        let rigid = scenario(name, &[]);
        let mut model = space_elevator::rigid::RigidModel::from_scenario(&rigid).unwrap();
        let y = vec![-3e-4, -1e-5, 0.1, 0.01];
        per_call(c, name, &mut model, &y, 30.0);
    }
    for name in [
        "elastic-n3-m3",
        "elastic-n5-m20",
        "elastic-n5-m50",
        "elastic-n5-m100",
        "elastic-n5-m50-e10",
        "elastic-n5-m50-e100",
        "elastic-n5-m50-undamped",
    ] {
        let s = scenario(name, &[]);
        let mut model = space_elevator::elastic::ElasticModel::from_scenario(&s).unwrap();
        let mut y = space_elevator::model::Model::initial_state(&model).to_vec();
        y[0] = -3e-4;
        per_call(c, name, &mut model, &y, 30.0);
    }
    // Issue 21 item 2: the elastic right-hand side's cost over N × M (the n5-m50 design and
    // climber, its modes changed): `cargo bench --bench models -- elastic-rhs-grid`.
    let mut g = c.benchmark_group("elastic-rhs-grid");
    for n in [3, 5, 10, 20] {
        for m in [10, 50, 100] {
            let s = scenario(
                "elastic-n5-m50",
                &[
                    &format!("elastic.longitudinal_modes={n}"),
                    &format!("elastic.lateral_modes={m}"),
                ],
            );
            let mut model = space_elevator::elastic::ElasticModel::from_scenario(&s).unwrap();
            let mut y = space_elevator::model::Model::initial_state(&model).to_vec();
            y[0] = -3e-4;
            let mut f = vec![0.0; y.len()];
            g.bench_function(format!("n{n}-m{m}/rhs"), |b| {
                b.iter(|| model.rhs(black_box(30.0), black_box(&y), &mut f).unwrap())
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("full-run");
    g.sample_size(10);
    let short = scenario("rigid-fig4-2", &["run.duration_s=2.6e5"]);
    g.bench_function("rigid-fig4-2/3-days", |b| {
        b.iter(|| trajectory(&short).unwrap())
    });
    let short = scenario("elastic-n3-m3", &["run.duration_s=8.64e4"]);
    g.bench_function("elastic-n3-m3/1-day", |b| {
        b.iter(|| trajectory(&short).unwrap())
    });
    g.finish();
}

criterion_group!(benches, models);
criterion_main!(benches);
