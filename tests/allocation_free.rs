//! Right-hand sides and Jacobians allocate nothing (allocation-counter's counting allocator).
use space_elevator::scenario::Scenario;
use space_elevator::solver::{JacobianMatrix, OdeSystem};
use std::path::Path;

fn count(f: &mut dyn FnMut()) -> u64 {
    f(); // warm-up: the first call may size buffers
    allocation_counter::measure(|| {
        for _ in 0..5 {
            f();
        }
    })
    .count_total
}

fn check(label: &str, sys: &mut dyn OdeSystem, y: &[f64]) {
    let n = sys.dim();
    let mut f = vec![0.0; n];
    let mut data = vec![0.0; n * n];
    let rhs = count(&mut || sys.rhs(30.0, y, &mut f).unwrap());
    assert_eq!(
        rhs, 0,
        "{label}: the right-hand side allocated {rhs} times in 5 calls"
    );
    let fy = f.clone();
    let jac = count(&mut || {
        let mut j = JacobianMatrix::dense(&mut data, n);
        let jacobian = sys.analytic_jacobian().expect("an analytic Jacobian");
        jacobian.jacobian(30.0, y, &fy, &mut j).unwrap();
    });
    assert_eq!(
        jac, 0,
        "{label}: the Jacobian allocated {jac} times in 5 calls"
    );
}

#[test]
fn rhs_and_jacobians_allocate_nothing() {
    // The counter sees allocations (so zero below means none).
    let seen = count(&mut || {
        std::hint::black_box(vec![0u8; 16]);
    });
    assert_eq!(seen, 5);
    for name in ["rigid-fig4-2", "rigid-stiff-anchor"] {
        let s = Scenario::load(Path::new(&format!("scenarios/bench/{name}.toml")), &[]).unwrap();
        let mut model = space_elevator::rigid::RigidModel::from_scenario(&s).unwrap();
        let y = vec![-3e-4, -1e-5, 0.1, 0.01];
        check(name, &mut model, &y);
    }
    for name in ["elastic-n3-m3", "elastic-n5-m20"] {
        let s = Scenario::load(Path::new(&format!("scenarios/bench/{name}.toml")), &[]).unwrap();
        let mut model = space_elevator::elastic::ElasticModel::from_scenario(&s).unwrap();
        let mut y = space_elevator::model::Model::initial_state(&model).to_vec();
        y[0] = -3e-4;
        check(name, &mut model, &y);
    }
}
