//! The rigid-model commands from the command line (assert_cmd): run, stability, plan,
//! and the bad inputs of issue §7, each refused with exit code 2 and the key.

mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;
use std::path::Path;

fn scenario(dir: &Path, name: &str, body: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

const BASE: &str = "model = \"rigid\"\n[earth]\nrotation_rate_rad_s = 7.27220521664304e-5\n[run]\nduration_s = 1.0e6\noutput_interval_s = 7200.0\n";

#[test]
fn run_writes_every_output_with_units_in_the_headers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    bin()
        .args(["run", "scenarios/thesis-fig4-2.toml", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("residual libration"))
        .stderr(predicate::str::contains("overstress accepted"))
        .stderr(predicate::str::contains("1.350"));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "t_days",
        "alpha_rad",
        "alpha_rate_rad_s",
        "base_displacement_m",
        "base_velocity_m_s",
        "climber0_position_m",
        "climber0_altitude_m",
        "climber0_speed_m_s",
        "climber0_thrust_n",
        "alpha_closed_form_rad",
    ] {
        assert!(header.split(',').any(|h| h == col), "missing column {col}");
    }
    assert_eq!(
        csv.lines().count(),
        1 + 721,
        "30 days of hourly rows plus t = 0"
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "residual_libration_rad",
        "residual_phase_rad",
        "max_abs_libration_rad",
        "max_abs_base_displacement_m",
        "last_arrival_days",
        "closed_form",
        "solver",
    ] {
        assert!(!summary[key].is_null(), "summary lacks {key}");
    }
    assert_eq!(summary["arrivals"].as_array().unwrap().len(), 1);
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert!(manifest["scenario_resolved_toml"]
        .as_str()
        .unwrap()
        .contains("speed_km_h = 280.0"));
    let svg = std::fs::read_to_string(out.join("plot.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("libration angle"));
    // Nothing half-written is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn the_same_scenario_gives_byte_identical_summaries() {
    let dir = tempfile::tempdir().unwrap();
    let mut texts = Vec::new();
    for k in 0..2 {
        let out = dir.path().join(format!("o{k}"));
        bin()
            .args(["run", "scenarios/thesis-fig4-6.toml", "--out"])
            .arg(&out)
            .assert()
            .success();
        texts.push(std::fs::read(out.join("summary.json")).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
}

#[test]
fn stop_and_go_climbers_record_each_arrival() {
    let dir = tempfile::tempdir().unwrap();
    let body = format!(
        "{BASE}[[climbers]]\nmass_kg = 400.0\nfrom_fraction = 0.0\nlegs = [\n  {{ to_fraction = 0.2, speed_km_h = 200.0, time_ratio = 0.2 }},\n  {{ to_fraction = 0.4, speed_km_h = 200.0, time_ratio = 0.2, dwell_s = 86400.0 }},\n  {{ to_altitude_m = 1.0e7, speed_km_h = 150.0, time_ratio = 0.0, dwell_s = 3600.0 }},\n]\n"
    );
    let p = scenario(dir.path(), "legs.toml", &body);
    // The 11.6-day run ends before the third arrival, and says so.
    bin()
        .args(["run", "--out"])
        .arg(dir.path().join("o"))
        .arg(&p)
        .assert()
        .success()
        .stderr(predicate::str::contains("before the last arrival"));
    let out = bin()
        .args(["run", "--json", "--set", "run.duration_s=2.5e6", "--out"])
        .arg(dir.path().join("o"))
        .arg(&p)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let arrivals = v["arrivals"].as_array().unwrap();
    assert_eq!(arrivals.len(), 3);
    let t: Vec<f64> = arrivals
        .iter()
        .map(|a| a["t_s"].as_f64().unwrap())
        .collect();
    assert!(t[0] < t[1] && t[1] < t[2]);
    assert!(
        v["closed_form"].is_null(),
        "no closed form for a multi-leg climber"
    );
}

#[test]
fn stability_prints_the_figures_of_chapter_4() {
    let out = bin()
        .args(["stability", "scenarios/thesis-fig4-2.toml", "--json"])
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert!((v["libration_frequency_w"].as_f64().unwrap() - 0.183).abs() < 5e-4);
    let eig = v["eigenvalues_per_tau"].as_array().unwrap();
    assert!((eig[0][0].as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-3);
    assert!((eig[1][1].as_f64().unwrap().abs() - 0.183).abs() < 1e-3);
    for c in v["c_by_length_m"].as_array().unwrap() {
        let c = c[1].as_f64().unwrap();
        assert!(c < -0.031 && c > -0.038, "C = {c}");
    }
}

#[test]
fn plans_are_runnable_scenarios_that_leave_little_residual() {
    let dir = tempfile::tempdir().unwrap();
    let cancel = dir.path().join("cancel.toml");
    bin()
        .args([
            "plan",
            "cancel",
            "scenarios/thesis-fig4-2.toml",
            "--alpha-res-rad",
            "5e-4",
            "--n",
            "2",
            "--simulate",
            "--write",
        ])
        .arg(&cancel)
        .assert()
        .success()
        .stdout(predicate::str::contains("Eq. 4.34"));
    let out = bin()
        .args(["run", "--json", "--out"])
        .arg(dir.path().join("o"))
        .arg(&cancel)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let left = v["residual_libration_rad"].as_f64().unwrap();
    assert!(left < 0.05 * 5e-4, "cancellation leaves {left:e} of 5e-4");
    let phase = dir.path().join("phase.toml");
    bin()
        .args([
            "plan",
            "phase",
            "scenarios/thesis-fig4-2.toml",
            "--climbers",
            "3",
            "--write",
        ])
        .arg(&phase)
        .assert()
        .success();
    let out = bin()
        .args(["run", "--json", "--out"])
        .arg(dir.path().join("p"))
        .arg(&phase)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert!(v["residual_libration_rad"].as_f64().unwrap() < 0.01 * 0.81e-3);
}

#[test]
fn bad_climbers_and_winds_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let climber = |extra: &str| format!("{BASE}[[climbers]]\n{extra}\n");
    let cases: Vec<(String, Vec<&str>)> = vec![
        (climber("mass_kg = 800.0\nto_fraction = 1.0\nspeed_km_h = 280.0\ntime_ratio = 0.1"), vec!["climbers[0].mass_kg", "m_e,max", "1.350", "accept_overstress"]),
        (climber("mass_kg = -1.0\nto_fraction = 1.0\nspeed_km_h = 280.0\ntime_ratio = 0.1"), vec!["climbers[0].mass_kg", "[1, 1000000] (kg)"]),
        (climber("mass_kg = 500.0\nto_fraction = 1.2\nspeed_km_h = 280.0\ntime_ratio = 0.1"), vec!["climbers[0].to_fraction", "[0, 1]"]),
        (climber("mass_kg = 500.0\nfrom_altitude_m = -5.0\nto_fraction = 1.0\nspeed_km_h = 280.0\ntime_ratio = 0.1"), vec!["climbers[0].from_altitude_m"]),
        (climber("mass_kg = 500.0\nto_fraction = 1.0\nspeed_km_h = 0.0\ntime_ratio = 0.1"), vec!["climbers[0].speed_km_h", "km/h"]),
        (climber("mass_kg = 500.0\nto_fraction = 1.0\nspeed_km_h = 280.0\ntime_ratio = -0.1"), vec!["climbers[0].time_ratio", "≥ 0"]),
        (climber("mass_kg = 500.0\nlegs = [ { to_fraction = 0.5, speed_km_h = 200.0, time_ratio = 0.1 }, { to_fraction = 0.8, speed_km_h = 200.0, time_ratio = 0.1, start_s = 10.0 } ]"), vec!["climbers[0].legs[1].start_s", "overlaps"]),
        (format!("{BASE}[aerodynamics]\nwind_table = [[0.0, 0.0], [100.0, -10.0], [50.0, -20.0]]\n"), vec!["aerodynamics.wind_table[2][0]", "increase"]),
        (format!("{BASE}[aerodynamics]\neffective_width_m = 0.05\n"), vec!["needs wind data"]),
        (format!("{BASE}[base]\nmass_kg = 0.0\n"), vec!["base.mass_kg", "kg"]),
    ];
    for (i, (body, needles)) in cases.iter().enumerate() {
        let p = scenario(dir.path(), &format!("bad{i}.toml"), body);
        let mut a = bin()
            .args(["run", "--out"])
            .arg(dir.path().join("o"))
            .arg(&p)
            .assert()
            .code(2);
        for n in needles {
            a = a.stderr(predicate::str::contains(*n));
        }
    }
    // No output folder is written for a refused run.
    assert!(!dir.path().join("o").exists());
}

#[test]
fn a_run_that_ends_before_the_arrival_says_no_arrival() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    bin()
        .args([
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "run.duration_s=86400",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "residual libration (lowest mode at the last arrival) no arrival   numerical \
             amplitude after arrival no arrival",
        ))
        .stdout(predicate::str::contains(
            "(not reached: the run ended first)",
        ));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "last_arrival_days",
        "post_arrival_max_abs_libration_rad",
        "residual_libration_rad",
    ] {
        assert!(summary[key].is_null(), "{key}: {}", summary[key]);
    }
    // A sweep's row has NaN there.
    let csv = dir.path().join("sweep.csv");
    bin()
        .args([
            "sweep",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "run.duration_s=86400",
            "--param",
            "climbers[0].mass_kg=400,800",
            "--out",
        ])
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        for key in [
            "residual_libration_rad",
            "post_arrival_max_abs_libration_rad",
            "last_arrival_days",
        ] {
            let i = header.iter().position(|h| *h == key).unwrap();
            assert_eq!(row[i], "NaN", "{key} in {line}");
        }
    }
}
