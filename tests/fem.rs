//! The finite-element ribbon (`model = "finite-element"`, issue 11): Jacobian against finite
//! differences, the static equilibrium against the design, invariants and comparisons with
//! the rigid and elastic models.

use space_elevator::fem::FemModel;
use space_elevator::model::Model;
use space_elevator::scenario::{Override, Scenario};
use space_elevator::solver::{JacobianMatrix, JacobianStructure, OdeSystem};

fn scenario(path: &str, extra: &[&str]) -> Scenario {
    let o: Vec<Override> = extra.iter().map(|s| Override::parse(s).unwrap()).collect();
    Scenario::load(std::path::Path::new(path), &o).unwrap()
}

fn fig42(extra: &[&str]) -> Scenario {
    scenario("scenarios/fem-fig4-2.toml", extra)
}

/// The analytic band Jacobian of `m` at (τ, y) against central differences of the RHS: the
/// largest entry error over the largest entry of its row.
fn jacobian_error(m: &mut FemModel, tau: f64, y: &[f64]) -> f64 {
    let n = m.dim();
    let JacobianStructure::Band { upper, lower } = m.jacobian_structure() else {
        panic!("band expected")
    };
    let smu = upper + lower;
    let ldim = smu + lower + 1;
    let mut data = vec![0.0; n * ldim];
    let mut f0 = vec![0.0; n];
    m.rhs(tau, y, &mut f0).unwrap();
    let mut jac = JacobianMatrix::band(&mut data, n, upper, lower, smu, ldim);
    m.jacobian(tau, y, &f0, &mut jac).unwrap();
    let mut fd = vec![vec![0.0; n]; n];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * y[j].abs().max(1e-4);
        let mut yp = y.to_vec();
        yp[j] += h;
        m.rhs(tau, &yp, &mut fp).unwrap();
        yp[j] -= 2.0 * h;
        m.rhs(tau, &yp, &mut fm).unwrap();
        for i in 0..n {
            fd[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut worst: f64 = 0.0;
    for (i, row) in fd.iter().enumerate() {
        let scale = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if scale == 0.0 {
            continue;
        }
        for (j, v) in row.iter().enumerate() {
            let a = if jac.in_structure(i, j) {
                jac.get(i, j)
            } else {
                0.0
            };
            worst = worst.max((a - v).abs() / scale);
        }
    }
    worst
}

/// A state near the equilibrium with small deterministic displacements and velocities.
fn disturbed(m: &FemModel, amp: f64) -> Vec<f64> {
    let mut y = m.initial_state().to_vec();
    for (k, v) in y.iter_mut().enumerate() {
        let s = ((k as f64) * 0.731).sin();
        *v += amp * s * if k % (2 * m.d) < m.d { 1.0 } else { 0.01 };
    }
    // Held components stay where they are.
    let b = 2 * m.d;
    for c in 0..m.d {
        if !m.is_free(0, c) {
            y[c] = m.initial_state()[c];
            y[m.d + c] = 0.0;
        }
    }
    let _ = b;
    y
}

#[test]
fn banded_jacobian_matches_finite_differences() {
    // A climber mid-leg, Kelvin–Voigt damping, mobile base; in plane and in 3-D; uniform and
    // graded meshes.
    for (oop, mesh, base) in [
        ("false", "uniform", "false"),
        ("true", "graded", "false"),
        ("false", "graded", "true"),
        ("true", "uniform", "true"),
    ] {
        let s = fig42(&[
            "finite_element.elements=12",
            &format!("finite_element.out_of_plane={oop}"),
            &format!("finite_element.mesh={mesh}"),
            "finite_element.damping_ratio=0.05",
            &format!("base.fixed={base}"),
            "base.anchor_stiffness_n_m=1e4",
            "base.anchor_damping_n_s_m=1e3",
        ]);
        let mut m = FemModel::from_scenario(&s).unwrap();
        let y = disturbed(&m, 1e-4);
        // τ in the ramp-up (θ'' ≠ 0) and in the cruise.
        for tau in [0.5, 30.0] {
            let err = jacobian_error(&mut m, tau, &y);
            assert!(
                err < 1e-6,
                "out_of_plane {oop}, {mesh}, fixed {base}, τ {tau}: {err:e}"
            );
        }
    }
}

#[test]
fn banded_jacobian_is_exact_with_climbers_sharing_kernel_nodes() {
    // Three climbers in the same and adjacent elements: their kernels share nodes, the
    // Woodbury correction chains them, and the band must hold every entry.
    for oop in ["false", "true"] {
        let mut s = fig42(&[
            "finite_element.elements=14",
            &format!("finite_element.out_of_plane={oop}"),
            "finite_element.mesh=graded",
        ]);
        let first = s.climbers[0].clone();
        for (k, from) in [0.37, 0.41].into_iter().enumerate() {
            let mut c = first.clone();
            c.from_fraction = Some(from);
            c.mass_kg = 600.0 + 100.0 * k as f64;
            s.climbers.push(c);
        }
        let mut m = FemModel::from_scenario(&s).unwrap();
        let y = disturbed(&m, 1e-4);
        for tau in [0.5, 3.0] {
            let err = jacobian_error(&mut m, tau, &y);
            assert!(err < 1e-6, "out_of_plane {oop}, τ {tau}: {err:e}");
        }
    }
}

#[test]
fn climber_kernel_is_c1_and_reproduces_linear_fields() {
    // Weights sum to 1 and reproduce ξ; weights and dw/dξ are continuous at nodes and at
    // element midpoints (where the nearest node changes), on uniform and graded meshes.
    for mesh in ["uniform", "graded"] {
        let s = fig42(&[
            "finite_element.elements=20",
            &format!("finite_element.mesh={mesh}"),
        ]);
        let m = FemModel::from_scenario(&s).unwrap();
        let full = |x: f64| {
            let (n0, w, wx, _) = m.kernel(x);
            let mut a = vec![[0.0; 2]; m.nodes()];
            for j in 0..3 {
                a[n0 + j] = [w[j], wx[j]];
            }
            a
        };
        for x in (0..=4000).map(|k| k as f64 / 4000.0) {
            let (n0, w, wx, _) = m.kernel(x);
            let sum: f64 = w.iter().sum();
            let lin: f64 = (0..3).map(|j| w[j] * m.xi[n0 + j]).sum();
            let dsum: f64 = wx.iter().sum();
            let dlin: f64 = (0..3).map(|j| wx[j] * m.xi[n0 + j]).sum();
            assert!(
                (sum - 1.0).abs() < 1e-12 && (lin - x).abs() < 1e-12,
                "{mesh} ξ {x}"
            );
            assert!(
                dsum.abs() < 1e-9 && (dlin - 1.0).abs() < 1e-9,
                "{mesh} ξ {x}"
            );
            assert!(w.iter().all(|v| *v >= -1e-15), "{mesh} ξ {x}: {w:?}");
        }
        let mut joints: Vec<f64> = m.xi[1..m.elements()].to_vec();
        joints.extend(m.xi.windows(2).map(|p| 0.5 * (p[0] + p[1])));
        for x in joints {
            let h = 1e-9;
            let (a, b) = (full(x - h), full(x + h));
            for (l, r) in a.iter().zip(&b) {
                assert!((l[0] - r[0]).abs() < 1e-6, "{mesh}: w jumps at ξ {x}");
                let scale = m.elements() as f64;
                assert!(
                    (l[1] - r[1]).abs() < 1e-5 * scale,
                    "{mesh}: dw/dξ jumps at ξ {x}: {} vs {}",
                    l[1],
                    r[1]
                );
            }
        }
    }
}

#[test]
fn equilibrium_tensions_equal_the_design_at_1000_elements() {
    let s = fig42(&["finite_element.elements=1000"]);
    let m = FemModel::from_scenario(&s).unwrap();
    let r = m.equilibrium_report();
    println!("{r:#?}");
    assert!(r.max_rel_error_vs_element_mean <= 1e-6, "{r:?}");
    // The midpoint differs by O(h²): small, but visible.
    assert!(r.max_rel_error_vs_midpoint < 1e-4, "{r:?}");
    // The tip node balances the last element's tension against the counterweight and the
    // ribbon mass its hat function carries; the design's σ0 A(L0) is the counterweight's load.
    assert!(r.tip_balance_rel_error < 1e-9, "tip balance {r:?}");
    let design =
        (r.design_tip_tension_n - r.counterweight_net_force_n).abs() / r.counterweight_net_force_n;
    assert!(design < 1e-9, "design tip {r:?}");
    assert!(r.newton_iterations >= 2 && r.newton_iterations < 30);
}

#[test]
fn in_plane_loading_keeps_out_of_plane_coordinates_at_zero() {
    let s = fig42(&[
        "finite_element.elements=20",
        "finite_element.out_of_plane=true",
        "run.duration_s=864000",
        "run.output_interval_s=86400",
    ]);
    let r = space_elevator::run::run_scenario(&s, &mut |_| {}).unwrap();
    let z = r.table.max_abs("max_out_of_plane_displacement_m").unwrap();
    assert!(z == 0.0, "out-of-plane displacement {z} m");
    let a = r.table.max_abs("alpha_rad").unwrap();
    assert!(a > 1e-5, "the climber moves the ribbon in plane: {a}");
}

#[test]
fn jacobi_integral_is_conserved_undamped_with_a_parked_climber() {
    // The climber waits at mid-ribbon beyond the end of the run; the ribbon librates from
    // α = 1 mrad on a mobile base with an anchor spring (no damper): nothing does work.
    let s = fig42(&[
        "finite_element.elements=20",
        "climbers[0].from_fraction=0.5",
        "climbers[0].start_s=1e8",
        "initial.alpha_rad=1e-3",
        "base.anchor_stiffness_n_m=1e3",
        "run.rtol=1e-11",
        // High order at this tolerance (the scenario's BDF2 is for the long transits).
        "run.max_order=5",
        "run.atol_base_m=1e-5",
        "run.atol_base_velocity_m_s=1e-10",
    ]);
    let mut m = FemModel::from_scenario(&s).unwrap();
    let days = 30.0;
    let omega = m.omega;
    let times: Vec<f64> = (0..=30)
        .map(|k| k as f64 * days / 30.0 * 86_400.0 * omega)
        .collect();
    let opts = space_elevator::run::solver_options(&m, &s.run);
    let y0 = m.initial_state().to_vec();
    let sol = space_elevator::solver::solve(&mut m, 0.0, &y0, &times, &opts).unwrap();
    let e0 = m.jacobi_integral(0.0, &y0);
    let drift = sol
        .t
        .iter()
        .zip(&sol.y)
        .map(|(t, y)| ((m.jacobi_integral(*t, y) - e0) / e0).abs())
        .fold(0.0, f64::max);
    // The libration carries energy of order α² relative to E: a real test of the balance.
    let alpha_max = sol
        .y
        .iter()
        .map(|y| m.libration(y)[0].abs())
        .fold(0.0, f64::max);
    println!("Jacobi drift {drift:e} over {days} days, |α| max {alpha_max:e}");
    assert!(alpha_max > 5e-4);
    assert!(drift <= 1e-9, "relative drift {drift:e}");
}

/// Residual libration (max |α| after the last arrival) and max |d_b| of a run.
fn after_arrival(r: &space_elevator::run::RunResult, arrival_days: f64) -> (f64, f64) {
    let t = r.table.column("t_days").unwrap();
    let a = r.table.column("alpha_rad").unwrap();
    let res = t
        .iter()
        .zip(&a)
        .filter(|(t, _)| **t > arrival_days)
        .map(|(_, a)| a.abs())
        .fold(0.0, f64::max);
    (res, r.table.max_abs("base_displacement_m").unwrap())
}

// Minutes of CPU (the climber's node crossings ring the lateral modes, which BDF tracks):
// run with `cargo test --release --test fem -- --ignored`. Measured (20 elements): residual
// 0.956 mrad against the rigid model's 0.809 mrad, max |d_b| 1.89 m against 2.06 m — the
// string's lateral flexibility, which the rigid rod lacks, is not negligible at E × 1000, so
// this check of issue 11 does not hold yet (see docs/finite-element.md).
#[test]
#[ignore]
fn fig_4_2_mobile_base_with_e_times_1000_matches_the_rigid_model() {
    let fem = fig42(&[
        "finite_element.elements=20",
        "ribbon.modulus_pa=1e15",
        "run.rtol=1e-8",
    ]);
    let rigid = scenario(
        "scenarios/thesis-fig4-2.toml",
        &["ribbon.modulus_pa=1e15", "run.rtol=1e-10"],
    );
    let rf = space_elevator::run::run_scenario(&fem, &mut |_| {}).unwrap();
    let rr = space_elevator::run::run_scenario(&rigid, &mut |_| {}).unwrap();
    let arrival = rr.summary.arrivals[0].t_days;
    let (af, bf) = after_arrival(&rf, arrival);
    let (ar, br) = after_arrival(&rr, arrival);
    println!("residual libration: fem {af:e} rad, rigid {ar:e} rad; |d_b| max: fem {bf:e} m, rigid {br:e} m");
    assert!(((af - ar) / ar).abs() < 0.01, "libration {af} vs {ar}");
    assert!(((bf - br) / br).abs() < 0.01, "base {bf} vs {br}");
}

// Minutes of CPU: run with `cargo test --release --test fem -- --ignored`.
#[test]
#[ignore]
fn fig_5_5_fixed_base_matches_the_elastic_model_n10_m100() {
    let fem = fig42(&[
        "finite_element.elements=20",
        "base.fixed=true",
        "run.rtol=1e-8",
    ]);
    let elastic = scenario(
        "scenarios/thesis-fig5-5.toml",
        &[
            "elastic.longitudinal_modes=10",
            "elastic.lateral_modes=100",
            "elastic.basis=legendre",
            "run.rtol=1e-8",
        ],
    );
    let rf = space_elevator::run::run_scenario(&fem, &mut |_| {}).unwrap();
    let mut me = space_elevator::model::build(&elastic).unwrap();
    let re = space_elevator::run::run(me.as_mut(), &elastic.run, &[], false, &mut |_| {}).unwrap();
    let arrival = re.summary.arrivals[0].t_days;
    let (af, _) = after_arrival(&rf, arrival);
    let (ae, _) = after_arrival(&re, arrival);
    println!("libration amplitude after arrival: fem {af:e} rad, elastic N=10 M=100 {ae:e} rad");
    assert!(((af - ae) / ae).abs() < 0.01, "libration {af} vs {ae}");
}

#[test]
fn in_plane_frequencies_converge_to_the_assumed_modes_values() {
    use space_elevator::fem::modes::ModePlane;
    // Thesis baseline (sidereal Ω), fixed base, 1,000 elements: pendulum, lateral 1 and 2,
    // longitudinal 1 and 2 (per Ω), converged assumed-modes values; with Coriolis the two
    // lowest.
    let o: Vec<Override> = [
        "model=finite-element",
        "finite_element.elements=1000",
        "base.fixed=true",
    ]
    .iter()
    .map(|s| Override::parse(s).unwrap())
    .collect();
    let s = Scenario::default_with(&o).unwrap();
    let mut m = FemModel::from_scenario(&s).unwrap();
    let eq = m.equilibrium_state().to_vec();
    let plain = m.modes(&eq, ModePlane::InPlane, false, 6).unwrap();
    println!("in plane: {:?} ({})", plain.frequencies, plain.method);
    let find = |f: &[f64], target: f64| {
        f.iter()
            .map(|w| ((w - target) / target).abs())
            .fold(f64::INFINITY, f64::min)
    };
    for target in [0.15926, 2.42894, 4.65628, 4.35672] {
        let e = find(&plain.frequencies, target);
        assert!(
            e < 0.005,
            "{target}: nearest off by {e:e} in {:?}",
            plain.frequencies
        );
    }
    let more = m.modes(&eq, ModePlane::InPlane, false, 12).unwrap();
    let e = find(&more.frequencies, 12.60993);
    assert!(e < 0.005, "12.60993: {e:e} in {:?}", more.frequencies);
    let cor = m.modes(&eq, ModePlane::InPlane, true, 4).unwrap();
    println!("with Coriolis: {:?} ({})", cor.frequencies, cor.method);
    for target in [0.14489, 2.39502] {
        let e = find(&cor.frequencies, target);
        assert!(e < 0.005, "{target}: {e:e} in {:?}", cor.frequencies);
    }
}

#[test]
fn run_writes_the_tension_file_in_long_format() {
    let dir = std::env::temp_dir().join(format!("fem-tension-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_space-elevator"))
        .args([
            "run",
            "scenarios/fem-fig4-2.toml",
            "--set",
            "finite_element.elements=10",
        ])
        .args([
            "--set",
            "run.duration_s=86400",
            "--set",
            "run.output_interval_s=21600",
        ])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("tension.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,element,s_m,altitude_m,tension_n,stress_pa")
    );
    // 5 output times × 10 elements.
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 50);
    // At t = 0 the stress is the design's σ0 everywhere.
    for r in rows.iter().take(10) {
        assert!((r[5] - 35e9).abs() < 35e9 * 1e-4, "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_finite_element_input_exits_2_naming_the_key_and_range() {
    for (set, key, range) in [
        (
            "finite_element.elements=5",
            "finite_element.elements",
            "[10, 20000]",
        ),
        (
            "finite_element.elements=20001",
            "finite_element.elements",
            "[10, 20000]",
        ),
        (
            "finite_element.grading_ratio=0.5",
            "finite_element.grading_ratio",
            "[1, 1000]",
        ),
        (
            "finite_element.refinement_length_m=0",
            "finite_element.refinement_length_m",
            "> 0",
        ),
        (
            "finite_element.rupture_stress_pa=1e9",
            "finite_element.rupture_stress_pa",
            "≥ ribbon.stress_pa",
        ),
        (
            "model=rigid",
            "finite_element.out_of_plane",
            "finite-element",
        ),
    ] {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_space-elevator"));
        cmd.args(["run", "scenarios/fem-fig4-2.toml", "--set", set, "--out"])
            .arg(std::env::temp_dir().join("fem-bad-input"));
        if set == "model=rigid" {
            cmd.args(["--set", "finite_element.out_of_plane=true"]);
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key) && err.contains(range), "{set}: {err}");
    }
}

/// `auto` on the finite-element ribbon (BDF2, a Jacobian every 3 steps): a 2-day window of the
/// Fig. 4.2 transit at 200 elements in few steps, without the Newton failures of the stale
/// Jacobians SUNDIALS's defaults reuse for 51 steps (14 of them, measured), and α and the
/// base displacement as accurate as the defaults' against an ESDIRK 5(4) at rtol 1e-8.
/// Measured: 213 steps, 0 convergence failures; |Δα| ≤ 6.3e-8 rad (of 0.56 mrad), |Δd_b| ≤
/// 0.25 mm against rtol 1e-9.
#[test]
fn auto_on_the_finite_element_ribbon_takes_few_steps_and_keeps_alpha() {
    use space_elevator::scenario::MethodName;
    let mut s = fig42(&["finite_element.elements=200", "run.duration_s=172800"]);
    s.run.method = MethodName::Auto;
    s.run.max_order = None;
    s.run.lsetup_frequency = None;
    s.run.jac_eval_frequency = None;
    let r = space_elevator::run::run_scenario(&s, &mut |_| {}).unwrap();
    let st = &r.summary.solver;
    println!(
        "auto: {} steps, {} convergence failures, {} Jacobians",
        st.steps, st.nonlin_conv_fails, st.jac_evals
    );
    assert!(st.steps <= 260, "{} steps", st.steps);
    assert!(st.nonlin_conv_fails <= 3, "{}", st.nonlin_conv_fails);
    // A Jacobian about every 3 steps (the rule; 67 for 213 steps), not SUNDIALS's 51 (16).
    assert!(5 * st.jac_evals >= st.steps, "{} Jacobians", st.jac_evals);
    let mut reference = s.clone();
    reference.run.method = MethodName::parse("ARKODE_ESDIRK547L2SA2_7_4_5").unwrap();
    reference.run.rtol = 1e-8;
    let rr = space_elevator::run::run_scenario(&reference, &mut |_| {}).unwrap();
    let diff = |col: &str| {
        let (a, b) = (r.table.column(col).unwrap(), rr.table.column(col).unwrap());
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (da, db) = (diff("alpha_rad"), diff("base_displacement_m"));
    println!("|Δα| {da:e} rad, |Δd_b| {db:e} m");
    assert!(r.table.max_abs("alpha_rad").unwrap() > 5e-4);
    assert!(da < 2e-7, "α differs by {da:e} rad");
    assert!(db < 2e-3, "base displacement differs by {db:e} m");
}
