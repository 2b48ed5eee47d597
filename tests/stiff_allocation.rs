//! The structured elastic evaluations allocate nothing per call (allocation-counter's counting
//! allocator): right-hand side, Jacobian and both halves of the IMEX split with their
//! Jacobian, and IDA's residual form with its iteration matrix, at the benchmark size N = 5,
//! M = 50 with a climber and damping.
use space_elevator::scenario::Scenario;
use space_elevator::solver::SplitRhs;
use space_elevator::solver::{ImplicitJacobian, Jacobian, JacobianMatrix, NewtonSolver, OdeSystem};
use std::path::Path;

fn count(f: &mut dyn FnMut()) -> u64 {
    f(); // warm-up
    allocation_counter::measure(|| {
        for _ in 0..3 {
            f();
        }
    })
    .count_total
}

#[test]
fn structured_elastic_evaluations_allocate_nothing() {
    let s = Scenario::load(Path::new("scenarios/bench/elastic-n5-m50.toml"), &[]).unwrap();
    let mut m = space_elevator::elastic::ElasticModel::from_scenario(&s).unwrap();
    let mut y = space_elevator::model::Model::initial_state(&m).to_vec();
    y[0] = -3e-4;
    let n = y.len();
    let (mut f, mut fe, mut fi) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut data = vec![0.0; n * n];
    let tau = 30.0;
    m.rhs(tau, &y, &mut f).unwrap();
    m.rhs_implicit(tau, &y, &mut fi).unwrap();
    let (f0, fi0) = (f.clone(), fi.clone());
    let counts = [
        ("rhs", count(&mut || m.rhs(tau, &y, &mut f).unwrap())),
        (
            "rhs_explicit",
            count(&mut || m.rhs_explicit(tau, &y, &mut fe).unwrap()),
        ),
        (
            "rhs_implicit",
            count(&mut || m.rhs_implicit(tau, &y, &mut fi).unwrap()),
        ),
        (
            "jacobian",
            count(&mut || {
                let mut j = JacobianMatrix::dense(&mut data, n);
                m.jacobian(tau, &y, &f0, &mut j).unwrap();
            }),
        ),
        (
            "jacobian_implicit",
            count(&mut || {
                let mut j = JacobianMatrix::dense(&mut data, n);
                m.jacobian_implicit(tau, &y, &fi0, &mut j).unwrap();
            }),
        ),
    ];
    for (name, c) in counts {
        assert_eq!(c, 0, "{name} allocated {c} times in 3 calls");
    }
    // IDA's residual form F(τ, y, y') and its iteration matrix ∂F/∂y + c_j ∂F/∂y', at y' of the
    // ODE form (F = 0 there).
    let (mut r, yp) = (vec![0.0; n], f0.clone());
    space_elevator::solver::DaeSystem::residual(&mut m, tau, &y, &yp, &mut r).unwrap();
    let r0 = r.clone();
    let dae = [
        (
            "dae residual",
            count(&mut || {
                space_elevator::solver::DaeSystem::residual(&mut m, tau, &y, &yp, &mut r).unwrap()
            }),
        ),
        (
            "dae jacobian",
            count(&mut || {
                let mut j = JacobianMatrix::dense(&mut data, n);
                space_elevator::solver::DaeJacobian::iteration_matrix(
                    &mut m, tau, 40.0, &y, &yp, &r0, &mut j,
                )
                .unwrap();
            }),
        ),
    ];
    for (name, c) in dae {
        assert_eq!(c, 0, "{name} allocated {c} times in 3 calls");
    }
}

#[test]
fn finite_element_evaluations_with_aerodynamics_allocate_nothing() {
    // Fig. 4.6's wind on the finite-element ribbon, in plane and in 3-D: the right-hand side,
    // the band Jacobian with the aerodynamic loads (dual numbers on the stack) and the
    // model's own Newton setup and solve.
    for oop in ["false", "true"] {
        let o = [
            space_elevator::scenario::Override::parse("finite_element.elements=50").unwrap(),
            space_elevator::scenario::Override::parse(&format!(
                "finite_element.out_of_plane={oop}"
            ))
            .unwrap(),
        ];
        let s = Scenario::load(Path::new("scenarios/fem-fig4-6.toml"), &o).unwrap();
        let mut m = space_elevator::fem::FemModel::from_scenario(&s).unwrap();
        let y = space_elevator::model::Model::initial_state(&m).to_vec();
        let n = y.len();
        let mut f = vec![0.0; n];
        let space_elevator::solver::JacobianStructure::Band { upper, lower } =
            m.jacobian_structure()
        else {
            panic!("band expected")
        };
        let (smu, ldim) = (upper + lower, 2 * lower + upper + 1);
        let mut data = vec![0.0; n * ldim];
        m.rhs(0.5, &y, &mut f).unwrap();
        let f0 = f.clone();
        let rhs = count(&mut || m.rhs(0.5, &y, &mut f).unwrap());
        let jac = count(&mut || {
            let mut j = JacobianMatrix::band(&mut data, n, upper, lower, smu, ldim);
            m.jacobian(0.5, &y, &f0, &mut j).unwrap();
        });
        // The model's own Newton solver: its setup (Jacobian, reduced band matrix, LU) and
        // solve, after the first setup has made the buffers (`count` warms up once).
        let mut b = f0.clone();
        let setup = count(&mut || m.newton_setup(0.5, &y, 0.3).unwrap());
        let solve = count(&mut || m.newton_solve(&mut b).unwrap());
        assert_eq!(
            (rhs, jac, setup, solve),
            (0, 0, 0, 0),
            "out_of_plane {oop}: rhs, jacobian, Newton setup and solve allocations"
        );
    }
}
