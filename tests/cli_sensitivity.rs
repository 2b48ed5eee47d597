//! `space-elevator sensitivity` from the command line: the JSON's shape and its elasticities,
//! the table, and the refusals (exit 2 with the reason).

mod common;
use common::bin;

const SHORT: [&str; 4] = [
    "--set",
    "run.duration_s=1.728e6",
    "--set",
    "run.output_interval_s=21600",
];

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

#[test]
fn json_has_outputs_sensitivities_and_elasticities_in_si() {
    let out = bin()
        .args(["sensitivity", "scenarios/thesis-fig4-2.toml"])
        .args(SHORT)
        .args([
            "--param",
            "climbers[0].mass_kg",
            "--param",
            "base.mass_kg",
            "--json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert!(v["method"].as_str().unwrap().starts_with("forward"), "{v}");
    let res = v["outputs"]["residual_libration_rad"].as_f64().unwrap();
    let d = v["sensitivities"]["residual_libration_rad"]["climbers[0].mass_kg"]
        .as_f64()
        .unwrap();
    let e = v["elasticities"]["residual_libration_rad"]["climbers[0].mass_kg"]
        .as_f64()
        .unwrap();
    assert!((e - d * 800.0 / res).abs() <= 1e-12 * e.abs(), "{e} vs {d}");
    // The residual libration of one climber grows with its mass about proportionally.
    assert!((0.9..1.1).contains(&e), "elasticity {e}");
    for name in ["max_abs_libration_rad", "max_abs_base_displacement_m"] {
        assert!(v["outputs"][name].as_f64().unwrap() > 0.0, "{name}");
        assert!(
            v["sensitivities"][name]["base.mass_kg"].is_number(),
            "{name}"
        );
    }
    assert_eq!(v["parameters"]["base.mass_kg"].as_f64(), Some(5.0e7));
    assert!(v["counts"]["sens_rhs_evals"].as_u64().unwrap() > 0);
    // --output keeps the named ones; the table names each parameter.
    let out = bin()
        .args(["sensitivity", "scenarios/thesis-fig4-2.toml"])
        .args(SHORT)
        .args([
            "--param",
            "climbers[0].mass_kg",
            "--output",
            "max_abs_libration_rad",
        ])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(
        text.contains("max_abs_libration_rad = ") && text.contains("climbers[0].mass_kg"),
        "{text}"
    );
    assert!(!text.contains("residual_libration_rad"), "{text}");
}

#[test]
fn bad_requests_are_refused_with_the_reason() {
    let cases: [(&[&str], &str); 8] = [
        (&["--param", "run.rtol"], "not parameters of the model"),
        (&["--param", "climbers[0].color"], "has no value for it"),
        (
            &["--param", "climbers[3].mass_kg"],
            "climbers has 1 entries",
        ),
        (
            &["--param", "base.mass_kg", "--param", "base.mass_kg"],
            "given twice",
        ),
        (
            &["--param", "base.mass_kg", "--method", "adjoint"],
            "only \"forward\"",
        ),
        (
            &["--param", "base.mass_kg", "--output", "tip_speed"],
            "--output tip_speed",
        ),
        // A key the rigid model does not differentiate goes to rebuilt models, whose step is
        // relative: a value of 0 cannot move.
        (
            &[
                "--param",
                "base.anchor_damping_n_s_m",
                "--param",
                "ribbon.stress_pa",
            ],
            "value of 0",
        ),
        (&[], "--param"),
    ];
    for (args, want) in cases {
        let a = bin()
            .args(["sensitivity", "scenarios/thesis-fig4-2.toml"])
            .args(SHORT)
            .args(args)
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains(want), "{args:?}: {e}");
    }
}
