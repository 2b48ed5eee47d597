//! Method names in scenarios and on the command line (issue 10 item 2): every ARKODE DIRK
//! table and IMEX pair by ARKODE's name, `auto` as the default, methods that do not fit the
//! model refused with exit 2; IMEX through the run path (the root wrapper forwards the split).
mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;

fn run_json(args: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let a = bin()
        .args(args)
        .arg("--json")
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .success();
    serde_json::from_slice(&a.get_output().stdout).unwrap()
}

#[test]
fn imex_runs_the_elastic_model_through_the_run_path_and_agrees_with_bdf() {
    let common = [
        "run",
        "scenarios/thesis-fig5-5.toml",
        "--set",
        "run.duration_s=4.0e5",
        "--set",
        "run.rtol=1e-8",
    ];
    let mut imex = common.to_vec();
    imex.extend(["--method", "ARKODE_ARK436L2SA_6_3_4"]);
    let mut bdf = common.to_vec();
    bdf.extend(["--method", "bdf"]);
    let (vi, vb) = (run_json(&imex), run_json(&bdf));
    assert_eq!(vi["run_method"], "ARKODE_ARK436L2SA_6_3_4");
    assert_eq!(vi["method"], "ARKODE ARKStep, IMEX");
    assert_eq!(vb["method"], "CVODE BDF");
    // ARKStep counted its steps and the implicit part's Jacobians.
    assert!(
        vi["solver"]["steps"].as_u64().unwrap() > 0,
        "{}",
        vi["solver"]
    );
    let (ai, ab) = (
        vi["max_abs_libration_rad"].as_f64().unwrap(),
        vb["max_abs_libration_rad"].as_f64().unwrap(),
    );
    assert!(((ai - ab) / ab).abs() < 1e-4, "IMEX {ai:e} vs BDF {ab:e}");
}

#[test]
fn dirk_tables_are_selected_by_arkode_names_in_scenarios() {
    let v = run_json(&[
        "run",
        "scenarios/thesis-fig5-5.toml",
        "--set",
        "run.duration_s=2.0e5",
        "--set",
        "run.method=\"ARKODE_ESDIRK547L2SA2_7_4_5\"",
    ]);
    assert_eq!(v["run_method"], "ARKODE_ESDIRK547L2SA2_7_4_5");
    assert_eq!(v["method"], "ARKODE ARKStep, implicit");
}

#[test]
fn auto_is_the_default_and_keeps_bdf_for_the_thesis_figures() {
    let v = run_json(&[
        "run",
        "scenarios/thesis-fig5-5.toml",
        "--set",
        "run.duration_s=2.0e5",
    ]);
    assert_eq!(v["run_method"], "bdf");
    assert_eq!(v["method"], "CVODE BDF");
}

#[test]
fn imex_on_the_rigid_model_is_refused_naming_run_method_and_the_methods_that_fit() {
    let dir = tempfile::tempdir().unwrap();
    bin()
        .args([
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--method",
            "ARKODE_ARK548L2SA_8_4_5",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("run.method")
                .and(predicate::str::contains("Methods that fit"))
                .and(predicate::str::contains("ARKODE_KVAERNO_7_4_5"))
                .and(predicate::str::contains("ARKODE_ARK548L2SA_8_4_5, ").not()),
        );
    // Refused before anything is written: no output folder is left behind.
    assert!(!dir.path().join("o").exists());
}

#[test]
fn unknown_method_names_are_refused_with_the_list() {
    bin()
        .args(["run", "--method", "rk4"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("rk4").and(predicate::str::contains("ARKODE_TRBDF2_3_3_2")),
        );
    bin()
        .args(["run", "--set", "run.method=\"rk4\""])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("run.method").and(predicate::str::contains("auto")));
}

#[test]
fn elastic_absolute_tolerances_in_metres_convert_once_to_modal_units() {
    // Issue 10 item 4: run.atol_elastic_m (m) and run.atol_elastic_velocity_m_s (m/s) replace
    // the dimensionless atol_modal: a modal coordinate of 1 moves the ribbon by at most L0.
    use space_elevator::model::Model;
    use space_elevator::scenario::{Override, Scenario};
    let o: Vec<Override> = [
        "run.atol_elastic_m=0.5",
        "run.atol_elastic_velocity_m_s=2e-3",
    ]
    .iter()
    .map(|s| Override::parse(s).unwrap())
    .collect();
    let s = Scenario::load(std::path::Path::new("scenarios/thesis-fig5-5.toml"), &o).unwrap();
    let m = space_elevator::elastic::ElasticModel::from_scenario(&s).unwrap();
    let atol = m.absolute_tolerances(&s.run);
    let n = m.n;
    assert_eq!(atol[0], s.run.atol_alpha_rad);
    for k in 1..n {
        assert!((atol[k] * m.l0 - 0.5).abs() < 1e-12, "{k}: {}", atol[k]);
        assert!((atol[n + k] * m.l0 * m.omega - 2e-3).abs() < 1e-15);
    }
    bin()
        .args(["run", "--set", "run.atol_elastic_m=-1"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("run.atol_elastic_m").and(predicate::str::contains("m")));
}

#[test]
fn auto_steps_over_the_rigid_base_mode_at_loose_tolerance_and_keeps_bdf_for_the_thesis() {
    // Fig. 4.2 at rtol 1e-6: `auto` takes the L-stable ESDIRK 4(3) with the maximum-order
    // predictor, which damps the 84-minute base mode instead of following it (BDF: 7,212
    // steps; docs/benchmarks.md "rigid-fig4-2"). At the scenario's rtol 1e-9 it is BDF, and the
    // thesis's residual libration is the same.
    let fast = run_json(&[
        "run",
        "scenarios/thesis-fig4-2.toml",
        "--set",
        "run.rtol=1e-6",
    ]);
    assert_eq!(fast["run_method"], "ARKODE_ESDIRK436L2SA_6_3_4");
    let steps = fast["solver"]["steps"].as_u64().unwrap();
    assert!(steps > 100 && steps < 1000, "{}", fast["solver"]);
    let thesis = run_json(&["run", "scenarios/thesis-fig4-2.toml"]);
    assert_eq!(thesis["run_method"], "bdf");
    let (a, b) = (
        fast["residual_libration_rad"].as_f64().unwrap(),
        thesis["residual_libration_rad"].as_f64().unwrap(),
    );
    assert!((b - 0.80897e-3).abs() < 5e-9, "thesis residual {b:e}");
    assert!(((a - b) / b).abs() < 1e-4, "ESDIRK {a:e} vs BDF {b:e}");
    let (da, db) = (
        fast["max_abs_base_displacement_m"].as_f64().unwrap(),
        thesis["max_abs_base_displacement_m"].as_f64().unwrap(),
    );
    assert!((da - db).abs() < 1e-3, "max |d_b| {da} vs {db}");
}

#[test]
fn newton_keys_are_range_checked_and_refused_where_they_do_not_fit() {
    for (set, words) in [
        (
            "run.newton_max_iters=0",
            &["run.newton_max_iters", "[1, 100]"][..],
        ),
        (
            "run.implicit_predictor=7",
            &["run.implicit_predictor", "[0, 4]"],
        ),
        ("run.newton_conv_coef=2.0", &["run.newton_conv_coef"]),
    ] {
        let mut p = predicate::str::contains(words[0]).boxed();
        for w in &words[1..] {
            p = p.and(predicate::str::contains(*w)).boxed();
        }
        bin()
            .args(["run", "scenarios/thesis-fig4-2.toml", "--set", set])
            .assert()
            .code(2)
            .stderr(p);
    }
    bin()
        .args([
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "run.method=\"bdf\"",
            "--set",
            "run.implicit_predictor=1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("run.method").and(predicate::str::contains("ARKODE")));
}

#[test]
fn keys_are_checked_against_the_method_given_on_the_command_line() {
    // `--method` is applied before the scenario is validated: a clash with a run key is bad
    // input naming that method (it was a solver failure, or named the file's method), and
    // nothing is written.
    let dir = tempfile::tempdir().unwrap();
    let refused = |out: &str, args: &[&str], needles: &[&str]| {
        let stderr = needles
            .iter()
            .fold(predicate::str::contains("error").boxed(), |p, n| {
                p.and(predicate::str::contains(*n)).boxed()
            });
        bin()
            .arg("run")
            .args(args)
            .arg("--out")
            .arg(dir.path().join(out))
            .assert()
            .code(2)
            .stderr(stderr);
        assert!(!dir.path().join(out).exists(), "{out}: folder left behind");
    };
    let fig55 = "scenarios/thesis-fig5-5.toml";
    refused(
        "a",
        &[fig55, "--method", "ida", "--set", "run.max_order=0"],
        &["run.max_order", "method = \"ida\""],
    );
    refused(
        "b",
        &[
            "scenarios/thesis-fig4-2.toml",
            "--method",
            "erk-dp",
            "--set",
            "run.newton_max_iters=4",
        ],
        &["run.newton_"],
    );
    // IDA has its own Newton settings: the keys would be ignored, so they are refused.
    refused(
        "c",
        &[
            fig55,
            "--method",
            "ida",
            "--set",
            "run.newton_setup_frequency=3",
        ],
        &["not to run.method = \"ida\""],
    );
}

#[test]
fn auto_on_the_elastic_ribbon_resolves_by_the_measured_rule_and_never_to_ida() {
    // docs/benchmarks.md, "IDA and `auto`": IDA was faster than CVODE BDF at the same rtol
    // (1.3–1.7× over the 30-day transit at 1e-6) but less accurate in α there (1.6–105×), and
    // slower than the ESDIRK 5(4) at 1e-4 over the transit in three of four cases; so `auto`
    // keeps BDF below rtol 1e-7 and the ESDIRK 4(3) from there up (≥ 40 states: issue 21's
    // measurements, docs/benchmarks.md "`auto`: the rule"), IDA by name only.
    use space_elevator::run::{integrator, resolved_method, Integrator};
    use space_elevator::scenario::{MethodName, Override, Scenario};
    let scenario = |sets: &[&str]| {
        let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
        Scenario::load(
            std::path::Path::new("scenarios/bench/elastic-n5-m20.toml"),
            &o,
        )
        .unwrap()
    };
    let resolve = |sets: &[&str]| {
        let s = scenario(sets);
        let mut model = space_elevator::model::build(&s).unwrap();
        assert_eq!(model.dim(), 52);
        let dae = matches!(integrator(model.as_mut(), &s.run), Integrator::Dae(_));
        (resolved_method(model.as_mut(), &s.run).name(), dae)
    };
    let esdirk = "ARKODE_ESDIRK436L2SA_6_3_4";
    assert_eq!(resolve(&["run.rtol=1e-4"]), (esdirk, false));
    assert_eq!(resolve(&["run.rtol=1e-6"]), (esdirk, false));
    assert_eq!(resolve(&["run.rtol=1e-7"]), (esdirk, false));
    assert_eq!(resolve(&["run.rtol=1e-8"]), ("bdf", false));
    // BDF-only settings given with `auto` keep it on CVODE; the Newton keys fit CVODE and
    // ARKODE alike and leave the rule as it is.
    assert_eq!(
        resolve(&["run.rtol=1e-4", "run.max_order=2"]),
        ("bdf", false)
    );
    assert_eq!(
        resolve(&["run.rtol=1e-8", "run.newton_setup_frequency=3"]),
        ("bdf", false)
    );
    assert_eq!(
        resolve(&["run.rtol=1e-6", "run.newton_setup_frequency=3"]),
        (esdirk, false)
    );
    // Every method by name, IDA on the residual form.
    assert_eq!(resolve(&["run.method=\"ida\""]), ("ida", true));
    for m in MethodName::all() {
        if m != MethodName::Auto {
            let set = format!("run.method=\"{}\"", m.name());
            assert_eq!(resolve(&[&set]), (m.name(), m == MethodName::Ida));
        }
    }
}

#[test]
fn auto_on_the_elastic_ribbon_runs_exactly_as_the_method_it_names() {
    // `auto` goes through the same run path as the method it resolves to: the same counts
    // (the runs are deterministic) and the same libration; the summary names the method.
    let run = |rtol: &str, method: &str| {
        run_json(&[
            "run",
            "scenarios/bench/elastic-n5-m20.toml",
            "--set",
            "run.duration_s=1.0e5",
            "--set",
            rtol,
            "--method",
            method,
        ])
    };
    for (rtol, name, integrator) in [
        ("run.rtol=1e-8", "bdf", "CVODE BDF"),
        (
            "run.rtol=1e-4",
            "ARKODE_ESDIRK436L2SA_6_3_4",
            "ARKODE ARKStep, implicit",
        ),
    ] {
        let (auto, named) = (run(rtol, "auto"), run(rtol, name));
        assert_eq!(auto["run_method"], name, "{rtol}");
        assert_eq!(auto["method"], integrator, "{rtol}");
        assert_eq!(auto["solver"], named["solver"], "{rtol}");
        let (a, b) = (
            auto["max_abs_libration_rad"].as_f64().unwrap(),
            named["max_abs_libration_rad"].as_f64().unwrap(),
        );
        assert!(a > 0.0 && a == b, "{rtol}: auto {a:e} vs {name} {b:e}");
    }
}
