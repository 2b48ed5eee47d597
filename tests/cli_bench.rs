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
            "bdf,bdf-dq,erk-dp",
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
    assert_eq!(rows.len(), 6);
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
        assert!(steps > 100);
        match method {
            "bdf" => assert!(jac > 0 && rhs_jac == 0),
            "bdf-dq" => assert!(jac > 0 && rhs_jac == 4 * jac),
            "erk-dp" => assert_eq!(jac, 0),
            other => panic!("unexpected method {other}"),
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    assert!(json["reference_check_alpha_rad"].as_f64().unwrap() < 1e-9);
    assert!(std::fs::read_to_string(out.join("work-precision.svg"))
        .unwrap()
        .contains("Work"));
}
