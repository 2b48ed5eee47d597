//! Smoke test of `space-elevator bench` (CI): it asserts errors and counts, never times.
use assert_cmd::Command;

#[test]
fn bench_smoke_reports_errors_and_counts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b");
    Command::cargo_bin("space-elevator")
        .unwrap()
        .args([
            "bench",
            "scenarios/bench/rigid-fig4-2.toml",
            "--rtol",
            "1e-5,1e-7",
            "--methods",
            "bdf,bdf-dq,erk-dp,auto",
            "--repeat",
            "1",
            "--reference-rtol",
            "1e-11",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("erk-dp/bdf"));
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 8);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    let jacobian_cost = json["jacobian_cost_rhs"].as_f64().unwrap();
    assert!(jacobian_cost > 1.0, "{jacobian_cost}");
    let row = |method: &str, rtol: f64| {
        rows.iter()
            .find(|r| &r[col("method")] == method && r[col("rtol")].parse::<f64>().unwrap() == rtol)
            .unwrap()
    };
    for r in &rows {
        let method = &r[col("method")];
        let rtol: f64 = r[col("rtol")].parse().unwrap();
        let err: f64 = r[col("error_alpha_rad")].parse().unwrap();
        let steps: u64 = r[col("steps")].parse().unwrap();
        let jac: u64 = r[col("jac_evals")].parse().unwrap();
        let rhs_jac: u64 = r[col("rhs_evals_jacobian")].parse().unwrap();
        // Libration ~1e-3 rad: a global error within a few hundred rtol of it.
        assert!(
            err < 300.0 * rtol * 1e-3,
            "{method} rtol {rtol}: error {err:e}"
        );
        // (the L-stable ESDIRK of `auto` at 1e-5 steps over the base mode: ~10² steps fewer)
        assert!(
            steps > if method == "auto" { 20 } else { 100 },
            "{method}: {steps}"
        );
        match method {
            "bdf" => assert!(jac > 0 && rhs_jac == 0),
            "bdf-dq" => assert!(jac > 0 && rhs_jac == 4 * jac),
            "erk-dp" => assert_eq!(jac, 0),
            // `auto`: the ESDIRK 4(3) at 1e-5, BDF at 1e-7 (the rigid ribbon's `auto` rule,
            // src/rigid/policy.rs).
            "auto" => assert!(jac > 0 && rhs_jac == 0),
            other => panic!("unexpected method {other}"),
        }
        // RHS-equivalent work: RHS (difference quotients' included) + exact Jacobians × their
        // cost, for every method that evaluates them, `auto` included.
        let rhs: f64 = r[col("rhs_evals")].parse().unwrap();
        let work: f64 = r[col("rhs_equivalent_work")].parse().unwrap();
        let exact = if method == "bdf-dq" { 0.0 } else { jac as f64 };
        let expected = rhs + rhs_jac as f64 + exact * jacobian_cost;
        assert!(
            (work - expected).abs() <= 1e-9 * expected,
            "{method} rtol {rtol}: work {work} vs {expected}"
        );
    }
    // `auto` at rtol 1e-7 is BDF: the same run, the same counts.
    let (auto, bdf) = (row("auto", 1e-7), row("bdf", 1e-7));
    for c in [
        "steps",
        "rhs_evals",
        "jac_evals",
        "rhs_equivalent_work",
        "error_alpha_rad",
    ] {
        assert_eq!(auto[col(c)], bdf[col(c)], "{c}");
    }
    assert_ne!(
        row("auto", 1e-5)[col("steps")],
        row("bdf", 1e-5)[col("steps")]
    );
    assert!(json["reference_check_alpha_rad"].as_f64().unwrap() < 1e-9);
    assert!(std::fs::read_to_string(out.join("work-precision.svg"))
        .unwrap()
        .contains("Work"));
}

/// `bench` on the finite-element ribbon (20 elements, the 1-day window of
/// scenarios/bench/fem-fig4-2-1000.toml): an ESDIRK 5(4) reference (BDF of order 5 and
/// Adams crawl on the undamped element modes), the band Jacobian's cost, and error_modal =
/// the node-position outputs in metres.
#[test]
fn bench_runs_on_the_finite_element_ribbon() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    Command::cargo_bin("space-elevator")
        .unwrap()
        .args([
            "bench",
            "scenarios/bench/fem-fig4-2-1000.toml",
            "--set",
            "finite_element.elements=20",
            "--rtol",
            "1e-5",
            "--methods",
            "bdf2,erk-dp",
            "--repeat",
            "1",
            "--reference-rtol",
            "1e-8",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("ARKODE_ESDIRK547L2SA2_7_4_5"))
        .stdout(predicates::str::contains(
            "error_modal: max |Δ| of base displacement",
        ));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert_eq!(json["model"], "finite-element");
    assert!(json["reference_check_alpha_rad"].as_f64().unwrap() < 1e-8);
    assert!(json["jacobian_cost_rhs"].as_f64().unwrap().is_finite());
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for r in rows {
        let (ea, em) = (
            r["error_alpha_rad"].as_f64().unwrap(),
            r["error_modal"].as_f64().unwrap(),
        );
        // α ~ 0.5 mrad, positions ~ metres to kilometres: errors measured, and small.
        assert!(ea > 0.0 && ea < 1e-6, "{}: α error {ea:e}", r["method"]);
        assert!(
            em > 0.0 && em < 100.0,
            "{}: position error {em:e} m",
            r["method"]
        );
        assert!(r["steps"].as_u64().unwrap() > 10);
    }
}

/// The columns of the time's split and of the work per step, in the printed table, bench.csv
/// and bench.json: `rhs_equiv_per_step` is `rhs_equivalent_work / steps`, and the setup and
/// the integration are parts of the cell's wall time (two repeats: the median is the mean of
/// both runs, parts included). Consistency only, no time asserted.
#[test]
fn bench_splits_setup_from_integration_and_reports_work_per_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let assert = Command::cargo_bin("space-elevator")
        .unwrap()
        .args([
            "bench",
            "scenarios/bench/rigid-fig4-2.toml",
            "--rtol",
            "1e-5",
            "--methods",
            "bdf,erk-dp",
            "--repeat",
            "2",
            "--reference-rtol",
            "1e-9",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("  model setup: "), "{stdout}");
    assert!(stdout.contains(" ms, once per design"), "{stdout}");
    let header = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("method "))
        .unwrap();
    for c in [
        "wall_s",
        "setup_s",
        "integrate_s",
        "rhs_equiv",
        "rhs_equiv_per_step",
    ] {
        assert!(header.split_whitespace().any(|h| h == c), "{c}: {header}");
    }
    let csv = std::fs::read_to_string(out.join("bench.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(csv.as_bytes());
    let headers = rdr.headers().unwrap().clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {headers:?}"))
    };
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    let model_setup = json["model_setup_s"].as_f64().unwrap();
    assert!(model_setup > 0.0, "{model_setup}");
    let json_rows = json["rows"].as_array().unwrap();
    assert_eq!(json_rows.len(), rows.len());
    for (r, j) in rows.iter().zip(json_rows) {
        let f = |c: &str| -> f64 { r[col(c)].parse().unwrap() };
        let method = &r[col("method")];
        assert_eq!(j["method"], method);
        let (steps, work, per_step) = (
            f("steps"),
            f("rhs_equivalent_work"),
            f("rhs_equiv_per_step"),
        );
        assert!(steps > 0.0, "{method}");
        let expected = work / steps;
        assert!(
            (per_step - expected).abs() <= 1e-12 * expected,
            "{method}: rhs_equiv_per_step {per_step} vs {work} / {steps}"
        );
        // (serde_json's parser may round the last digit differently from csv's)
        let same = |json: &serde_json::Value, v: f64| {
            (json.as_f64().unwrap() - v).abs() <= 1e-12 * v.abs()
        };
        assert!(same(&j["rhs_equiv_per_step"], per_step), "{method}");
        let (wall, setup, integrate) = (f("wall_median_s"), f("setup_s"), f("integrate_s"));
        assert!(
            setup > 0.0 && integrate > 0.0,
            "{method}: {setup} {integrate}"
        );
        assert!(
            setup + integrate <= wall * (1.0 + 1e-12),
            "{method}: setup {setup} + integrate {integrate} > wall {wall}"
        );
        assert!(
            f("wall_min_s") <= wall && wall <= f("wall_max_s"),
            "{method}"
        );
        assert!(same(&j["setup_s"], setup) && same(&j["integrate_s"], integrate));
    }
}
