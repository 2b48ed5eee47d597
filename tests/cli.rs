//! The real binary, driven as a user would (assert_cmd): exit codes and messages that name
//! the field, the range and the unit. Figures: thesis Ch. 2 (values quoted in the README).

mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;

fn design_json(args: &[&str]) -> Value {
    let out = bin()
        .arg("design")
        .args(args)
        .arg("--json")
        .assert()
        .success();
    serde_json::from_slice(&out.get_output().stdout).expect("valid JSON")
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn no_arguments_runs_the_default_design() {
    bin()
        .assert()
        .success()
        .stdout(predicate::str::contains("ribbon mass m_t"))
        .stdout(predicate::str::contains("Eq. (2.27)"));
}

#[test]
fn thesis_baseline_reproduces_chapter_2_figures() {
    let v = design_json(&["scenarios/thesis-baseline.toml"]);
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("key {k} missing"));
    // Thesis: L = 144,206 km, (L + R)/R_G = 3.565 (Ω = 2π/86400 s).
    assert!(rel(f("self_balanced_length_m"), 144_206e3) < 1e-4);
    assert!((f("self_balanced_radius_over_geosynchronous") - 3.565).abs() < 5e-4);
    assert!((f("nominal_strain") - 0.035).abs() < 1e-12);
    assert!(rel(f("characteristic_height_m"), 2_750e3) < 2e-3);
    // Thesis "about 6" is Pearson's form; Eq. (2.22) with (1 + ε0) is lower.
    assert!((f("taper_ratio_pearson") - 6.0).abs() < 0.06);
    assert!(f("taper_ratio") < f("taper_ratio_pearson"));
    assert!(rel(f("taper_ratio"), f("taper_ratio_pearson").powf(1.0 / 1.035)) < 1e-12);
    // 990 t of ribbon and 330 t of counterweight.
    assert!(rel(f("ribbon_mass_kg"), 990e3) < 2e-3);
    assert!(rel(f("counterweight_mass_kg"), 330e3) < 2e-3);
    // 48.5 and 57.7 MJ/kg; about 3 USD/kg.
    assert!(rel(f("work_to_geo_j_per_kg"), 48.5e6) < 2e-3);
    assert!(rel(f("energy_gain_to_geo_j_per_kg"), 57.7e6) < 1e-3);
    assert!((f("cost_to_geo_usd_per_kg") - 3.0).abs() < 0.05);
    // m_e,max/ν: 6.30 t with the design's taper; the thesis's 5.9 t is Pearson's taper.
    let per_nu = f("max_climber_mass_per_nu_kg");
    assert!(rel(per_nu * f("taper_ratio") / f("taper_ratio_pearson"), 5.9e3) < 5e-3);
    assert!(rel(f("max_climber_mass_kg"), 0.1 * per_nu) < 1e-12);
    for key in [
        "geosynchronous_radius_m",
        "unstretched_length_m",
        "counterweight_mass_kg",
    ] {
        assert!(v[key].is_f64(), "{key}");
    }
}

#[test]
fn default_earth_rate_is_sidereal_and_moves_the_figures() {
    let sidereal = design_json(&[]);
    let thesis = design_json(&["scenarios/thesis-baseline.toml"]);
    let w = sidereal["earth"]["rotation_rate_rad_s"].as_f64().unwrap();
    assert_eq!(w, 7.2921159e-5);
    let a = sidereal["self_balanced_length_m"].as_f64().unwrap();
    let b = thesis["self_balanced_length_m"].as_f64().unwrap();
    assert!(b - a > 400e3, "sidereal {a} vs thesis day {b}");
}

#[test]
fn flags_convert_units_and_set_overrides_last() {
    let v = design_json(&["--length-km", "120000", "--max-area-mm2", "20"]);
    assert_eq!(v["stretched_length_m"].as_f64().unwrap(), 1.2e8);
    assert!((v["ribbon"]["max_area_m2"].as_f64().unwrap() - 2e-5).abs() < 1e-18);
    let v = design_json(&["--length-km", "120000", "--set", "ribbon.length_m=1.1e8"]);
    assert_eq!(v["stretched_length_m"].as_f64().unwrap(), 1.1e8);
    let v = design_json(&["--climber-kg", "800"]);
    assert!(v["climber_stress_increase_fraction"].as_f64().unwrap() > 0.1);
}

#[test]
fn impossible_designs_exit_2_with_the_reason() {
    let cases: [(&[&str], &[&str]); 7] = [
        (
            &["--length-km", "30000"],
            &["ribbon.length_m", "L + R > R_G", "km"],
        ),
        (&["--stress-gpa", "0"], &["ribbon.stress_pa", "> 0", "Pa"]),
        (
            &["--density-kg-m3", "-5"],
            &["ribbon.density_kg_m3", "kg/m³"],
        ),
        (&["--max-area-mm2", "0"], &["ribbon.max_area_m2", "m²"]),
        (&["--modulus-gpa", "0"], &["ribbon.modulus_pa", "Pa"]),
        (
            &["--nu", "1.5"],
            &["max_stress_increase_fraction", "(0, 1]"],
        ),
        (
            &["--stress-gpa", "150"],
            &["nominal strain", "small-strain", "0.1"],
        ),
    ];
    for (args, needles) in cases {
        let mut assert = bin().arg("design").args(args).assert().code(2);
        for n in needles {
            assert = assert.stderr(predicate::str::contains(*n));
        }
    }
}

#[test]
fn bad_scenario_files_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let unknown = write("unknown.toml", "[ribbon]\nlength_km = 100000\n");
    bin()
        .arg("design")
        .arg(&unknown)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("ribbon.length_km"))
        .stderr(predicate::str::contains("length_m"));
    let typed = write("typed.toml", "[earth]\nradius_m = \"big\"\n");
    bin()
        .arg("design")
        .arg(&typed)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("earth.radius_m"));
    let syntax = write("syntax.toml", "[ribbon\n");
    bin()
        .arg("design")
        .arg(&syntax)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not valid TOML"));
    bin()
        .args(["design", "does-not-exist.toml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("cannot read scenario"));
    bin()
        .args(["design", "--set", "ribbon"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("key.path=value"));
}

#[test]
fn usage_errors_exit_2_and_help_is_complete() {
    bin().arg("--no-such-flag").assert().code(2);
    bin().args(["design", "--length-km", "x"]).assert().code(2);
    bin()
        .arg("--help")
        .assert()
        .success()
        .stdout(predicate::str::contains("design"))
        .stdout(predicate::str::contains("Exit codes"));
    let help = bin().args(["design", "--help"]).assert().success();
    let text = String::from_utf8_lossy(&help.get_output().stdout).to_string();
    for flag in [
        "--length-km",
        "--stress-gpa",
        "--density-kg-m3",
        "--modulus-gpa",
        "--max-area-mm2",
        "--climber-kg",
        "--nu",
        "--electricity-usd-per-mj",
        "--efficiency",
        "--payload-fraction",
        "--json",
        "--set",
    ] {
        assert!(text.contains(flag), "design --help lacks {flag}");
    }
}

#[test]
fn selftest_reproduces_sundials_goldens() {
    bin()
        .arg("selftest")
        .assert()
        .success()
        .stdout(predicate::str::contains("SUNDIALS 6."))
        .stdout(predicate::str::contains("cvRoberts_dns"))
        .stdout(predicate::str::contains("FAIL").not());
}
