//! `space-elevator launch` and payload releases in runs (thesis Ch. 6).
mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;

#[test]
fn launch_reports_the_chapter_6_figures() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("launch.svg");
    let out = bin()
        .args([
            "launch",
            "scenarios/thesis-baseline.toml",
            "--json",
            "--plot",
        ])
        .arg(&plot)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let f = |k: &str| v[k].as_f64().unwrap();
    // Parabolic release: thesis 7.345 R ≈ 46,850 km; lowest release for a 100 km perigee:
    // thesis 23,500 km.
    assert!((f("parabolic_release_altitude_m") - 46_850e3).abs() < 20e3);
    assert!((f("parabolic_release_altitude_over_earth_radius") - 7.345).abs() < 2e-3);
    assert!((f("lowest_release_altitude_100km_perigee_m") - 23_500e3).abs() < 100e3);
    // < 100 m/s: thesis "30,300 < r_c < 43,500 km" matches altitudes, not radii.
    let alt = v["cheap_circular_altitude_range_m"].as_array().unwrap();
    assert!((alt[0].as_f64().unwrap() - 30_300e3).abs() < 200e3);
    assert!((alt[1].as_f64().unwrap() - 43_500e3).abs() < 300e3);
    let rad = v["cheap_circular_radius_range_m"].as_array().unwrap();
    assert!(rad[0].as_f64().unwrap() > 36_000e3);
    // The circularisation table: zero at GEO, best never below the opposite apsis.
    for c in v["circularisation"].as_array().unwrap() {
        let apsis = c["delta_v_opposite_apsis_m_s"].as_f64().unwrap();
        let best = c["delta_v_best_m_s"].as_f64().unwrap();
        assert!(best.is_finite() && (best - apsis).abs() <= 1e-3 * apsis.max(1.0));
    }
    // Libration at GEO: Eq. (6.3) and tens of km of semi-major axis for milliradians.
    let lib = v["libration_at_geo"].as_array().unwrap();
    let one = lib
        .iter()
        .find(|l| l["alpha_res_rad"].as_f64() == Some(1e-3))
        .unwrap();
    let da = one["delta_semi_major_axis_m"].as_f64().unwrap();
    assert!(da > 5e3 && da < 50e3, "Δa = {da}");
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("Fig. 6.1"));
}

#[test]
fn release_events_report_orbits_and_reduce_to_the_static_release() {
    let dir = tempfile::tempdir().unwrap();
    let text = "model = \"rigid\"\n[earth]\nrotation_rate_rad_s = 7.27220521664304e-5\n[base]\nfixed = true\n[initial]\nalpha_rad = ALPHA\n[[climbers]]\nmass_kg = 500.0\nfrom_fraction = 0.3\nto_altitude_m = 3.5863e7\nspeed_km_h = 100.0\ntime_ratio = 0.1\n[[releases]]\nclimber = 0\ntrigger = \"vertical\"\ntime_s = 3.0e5\n[[releases]]\nclimber = 0\ntrigger = \"altitude\"\naltitude_m = 3.2e7\n[[releases]]\nclimber = 0\ntrigger = \"time\"\ntime_s = 0.0\n[run]\nduration_s = 1.5e6\n";
    let mut res = Vec::new();
    for alpha in ["1.0e-3", "1.0e-7"] {
        let p = dir.path().join(format!("r{alpha}.toml"));
        std::fs::write(&p, text.replace("ALPHA", alpha)).unwrap();
        let out = bin()
            .args(["run", "--json", "--out"])
            .arg(dir.path().join("o"))
            .arg(&p)
            .assert()
            .success();
        res.push(serde_json::from_slice::<Value>(&out.get_output().stdout).unwrap());
    }
    let rel = res[0]["releases"].as_array().unwrap();
    assert_eq!(rel.len(), 3);
    // A release at t = 0 happens at the initial state.
    assert_eq!(rel[2]["t_s"].as_f64().unwrap(), 0.0);
    assert_eq!(rel[2]["alpha_rad"].as_f64().unwrap(), 1.0e-3);
    let vertical = &rel[0];
    assert!(
        vertical["alpha_rad"].as_f64().unwrap().abs() < 1e-9,
        "released while vertical"
    );
    assert!(vertical["t_s"].as_f64().unwrap() >= 3.0e5);
    let altitude = &rel[1];
    assert!((altitude["altitude_m"].as_f64().unwrap() - 3.2e7).abs() < 1.0);
    // Small libration: the orbit tends to the static ribbon's.
    let small = &res[1]["releases"][1];
    let (a, a0) = (
        small["orbit"]["semi_major_axis_m"].as_f64().unwrap(),
        small["static_orbit"]["semi_major_axis_m"].as_f64().unwrap(),
    );
    let climb = small["climber_speed_m_s"].as_f64().unwrap();
    assert!(climb > 0.0);
    // What remains is the climber's own radial speed (100 km/h), not libration.
    assert!(((a - a0) / a0).abs() < 1e-3, "{a} vs {a0}");
}

#[test]
fn bad_launch_inputs_exit_2() {
    bin()
        .args(["launch", "--altitude-km", "200000"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("outside the ribbon"));
    let dir = tempfile::tempdir().unwrap();
    let base = "model = \"rigid\"\n[[climbers]]\nmass_kg = 500.0\nto_fraction = 0.5\nspeed_km_h = 200.0\ntime_ratio = 0.1\n[run]\nduration_s = 1.0e6\n";
    for (extra, needle) in [
        (
            "[[releases]]\nclimber = 0\ntrigger = \"time\"\ntime_s = 5.0e6\n",
            "releases[0].time_s",
        ),
        (
            "[[releases]]\nclimber = 0\ntrigger = \"altitude\"\naltitude_m = 2.0e8\n",
            "outside the ribbon",
        ),
        (
            "[[releases]]\nclimber = 3\ntrigger = \"vertical\"\n",
            "releases[0].climber",
        ),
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
