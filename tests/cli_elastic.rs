//! The elastic-model commands from the command line: run, modes, bubble, bad inputs.
mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;

#[test]
fn elastic_run_writes_modal_and_physical_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let a = bin()
        .args([
            "run",
            "scenarios/thesis-fig5-5.toml",
            "--json",
            "--set",
            "run.duration_s=4.0e5",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert_eq!(v["model"], "elastic");
    assert!(v["axial_frequency_ratio"].as_f64().unwrap() > 3.0);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "t_days",
        "alpha_rad",
        "alpha_rigid_rad",
        "A1",
        "A3",
        "A1_bar",
        "B1",
        "B3",
        "tip_extension_m",
        "lateral_displacement_at_100_km_m",
        "tension_base_n",
        "tension_geo_n",
        "climber0_thrust_n",
    ] {
        assert!(
            header.split(',').any(|h| h == col),
            "missing column {col} in {header}"
        );
    }
    assert!(std::fs::read_to_string(out.join("plot.svg"))
        .unwrap()
        .contains("libration"));
}

#[test]
fn modes_reports_table_5_2_and_the_pendulum_mode() {
    let a = bin()
        .args([
            "modes",
            "scenarios/thesis-fig5-5.toml",
            "--lateral-modes",
            "40",
            "--convergence",
            "--json",
        ])
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let lon = v["longitudinal_frequencies"].as_array().unwrap();
    assert!((lon[0].as_f64().unwrap() - 4.52).abs() < 0.006);
    let lat = v["lateral_frequencies"].as_array().unwrap();
    assert_eq!(lat.len(), 41);
    assert!((lat[0].as_f64().unwrap() - 0.16).abs() < 0.002);
    let gyro = v["linearised_frequencies_with_gyroscopic"]
        .as_array()
        .unwrap();
    assert!(gyro[0].as_f64().unwrap() < lat[0].as_f64().unwrap());
    // Monomials beyond N ≈ 10 lose positive definiteness even with accurate integrals.
    let t52 = v["table_5_2_monomials"].as_array().unwrap();
    assert!(t52.iter().any(|r| r[1].is_null()));
    bin()
        .args(["modes", "--longitudinal-modes", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("longitudinal-modes"));
}

#[test]
fn bubble_is_tens_of_kilometres_in_a_strong_wind() {
    let a = bin()
        .args([
            "bubble",
            "scenarios/thesis-baseline.toml",
            "--wind-m-s",
            "5,30",
            "--json",
        ])
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let d30 = v[1]["bubble_displacement_m"].as_f64().unwrap();
    assert!(d30 < -10e3 && d30 > -100e3, "{d30}");
    assert!((v[0]["bubble_position_m"].as_f64().unwrap() - 67.4e3).abs() < 1e3);
}

#[test]
fn bad_elastic_inputs_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let base = "model = \"elastic\"\n[run]\nduration_s = 1.0e5\n";
    for (extra, needle) in [
        (
            "[elastic]\nlongitudinal_modes = 0\n",
            "elastic.longitudinal_modes",
        ),
        ("[elastic]\nlongitudinal_modes = 99\n", "[1, 60]"),
        ("[elastic]\nlateral_modes = 1000\n", "elastic.lateral_modes"),
        ("[elastic]\ndamping_ratio = 1.0\n", "elastic.damping_ratio"),
        (
            "[elastic]\naerodynamic_mode = true\n",
            "needs an [aerodynamics] table",
        ),
        ("[elastic]\nbasis = \"chebyshev\"\n", "elastic.basis"),
    ] {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, format!("{base}{extra}")).unwrap();
        bin()
            .args(["run", "--out"])
            .arg(dir.path().join("o"))
            .arg(&p)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
}

#[test]
fn releases_from_the_elastic_ribbon_report_orbits() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("scenarios/release-at-geo.toml").unwrap();
    let text = base.replace("model = \"rigid\"", "model = \"elastic\"")
        + "\n[elastic]\nlongitudinal_modes = 3\nlateral_modes = 3\n";
    let p = dir.path().join("r.toml");
    std::fs::write(&p, text).unwrap();
    let a = bin()
        .args(["run", "--json", "--out"])
        .arg(dir.path().join("o"))
        .arg(&p)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let r = &v["releases"][0];
    assert!(
        r["alpha_rad"].as_f64().unwrap().abs() < 1e-9,
        "released while vertical"
    );
    let a_km = r["orbit"]["semi_major_axis_m"].as_f64().unwrap() / 1e3;
    let e = r["orbit"]["eccentricity"].as_f64().unwrap();
    // Near-geosynchronous: tens of metres to km from R_G, small eccentricity.
    assert!(
        (a_km - 42_241.1).abs() < 100.0 && e < 5e-3,
        "a = {a_km} km, e = {e}"
    );
    assert!(r["correction_impulse_m_s"].as_f64().unwrap() < 5.0);
}

#[test]
fn plan_uses_the_pendulum_mode() {
    // §5.6: the phasing uses the elastic ribbon's own libration frequency, not the rigid W:
    // the coupled pendulum mode about the parked state (0.1593 at N = M = 3; the modal
    // problem (5.43) without gyroscopic coupling gives 0.1740, the rigid W 0.1833).
    bin()
        .args([
            "plan",
            "phase",
            "scenarios/thesis-fig5-5.toml",
            "--climbers",
            "3",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("W = 0.1593"));
}
