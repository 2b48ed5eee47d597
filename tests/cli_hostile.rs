//! Hostile inputs to the tool commands (issue 9, part C), on the real binary: each case exits
//! with the documented code (2 bad input, 1 run failed) and a message that names the key or
//! flag, the range and the unit — never a panic, a silent non-answer or a replaced device.

mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;
use std::os::unix::fs::FileTypeExt;

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

fn json(args: &[&str]) -> Value {
    let out = bin().args(args).arg("--json").assert().success();
    serde_json::from_slice(&out.get_output().stdout).expect("valid JSON")
}

#[test]
fn plots_never_replace_devices_fifos_or_directories() {
    // /dev/null must stay the character device it is (as root, a rename would replace it).
    let null = std::path::Path::new("/dev/null");
    assert!(std::fs::metadata(null)
        .unwrap()
        .file_type()
        .is_char_device());
    bin()
        .args(["bubble", "--plot", "/dev/null"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "/dev/null is a device, not a regular file",
        ));
    assert!(std::fs::metadata(null)
        .unwrap()
        .file_type()
        .is_char_device());

    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for (cmd, path, what) in [
        ("launch", &fifo, "a fifo"),
        ("bubble", &fifo, "a fifo"),
        ("launch", &sub, "a directory"),
    ] {
        bin()
            .arg(cmd)
            .arg("--plot")
            .arg(path)
            .assert()
            .code(2)
            .stdout(predicate::str::is_empty())
            .stderr(predicate::str::contains(format!(
                "{} is {what}, not a regular file",
                path.display()
            )));
    }
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(sub.is_dir() && std::fs::read_dir(&sub).unwrap().next().is_none());
    // Nothing else (no temporary file) was left in the folder.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    // A symbolic link to a regular file is followed: the file is replaced, the link kept.
    let file = dir.path().join("plot.svg");
    std::fs::write(&file, "old").unwrap();
    let link = dir.path().join("link.svg");
    std::os::unix::fs::symlink(&file, &link).unwrap();
    bin()
        .arg("bubble")
        .arg("--plot")
        .arg(&link)
        .assert()
        .success();
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&file).unwrap().starts_with("<svg"));
}

#[test]
fn monomials_beyond_ten_modes_are_refused_naming_the_keys() {
    // Used to panic (exit 101) in the time-domain Cholesky at N = 13.
    let a = bin()
        .args([
            "modes",
            "scenarios/thesis-fig5-5.toml",
            "--basis",
            "monomial",
            "--longitudinal-modes",
            "13",
        ])
        .assert()
        .code(2);
    let e = stderr_of(&a);
    for needle in [
        "elastic.longitudinal_modes",
        "elastic.basis",
        "ill-conditioned beyond N = 10",
        "--basis",
        "elastic.basis = \"legendre\"",
    ] {
        assert!(e.contains(needle), "{needle} missing from: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
    // Up to ten monomials still work.
    let v = json(&[
        "modes",
        "scenarios/thesis-fig5-5.toml",
        "--basis",
        "monomial",
        "--longitudinal-modes",
        "10",
    ]);
    assert!(v["longitudinal_frequencies"][0].as_f64().unwrap() > 0.0);
}

#[test]
fn bubble_refuses_winds_outside_the_subsonic_range() {
    // 1e5 m/s used to return C_ss = 3.1e-61 (a bracket |C| ≤ 1 that held no root).
    bin()
        .args(["bubble", "--wind-m-s", "7e4,1e5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--wind-m-s must be in [0, 340] (m/s",
        ))
        .stderr(predicate::str::contains("found 70000"));
    for bad in ["NaN", "-1", "inf"] {
        bin()
            .args(["bubble", "--wind-m-s", bad])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--wind-m-s"));
    }
    // An absurd width makes Eq. (5.52)'s factor infinite: refused naming the keys.
    bin()
        .args(["bubble", "--width-m", "1e300"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "aerodynamics.effective_width_m = 1e300 m",
        ));
    // Within the range the bubble grows with the wind, up to the limit.
    let v = json(&["bubble", "--wind-m-s", "60,200,340"]);
    let c: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["c_ss"].as_f64().unwrap())
        .collect();
    assert!(c[0] > 0.0 && c[1] > c[0] && c[2] > c[1], "{c:?}");
}

#[test]
fn very_long_ribbons_have_converged_masses_or_are_refused() {
    let mass = |l: &str| {
        json(&["design", "--set", &format!("ribbon.length_m={l}")])["ribbon_mass_kg"]
            .as_f64()
            .unwrap()
    };
    // Beyond a few R_G the section is e^-100 of A_m: the mass no longer changes with L
    // (the 64 panels over the whole span used to miss the mass near R_G).
    let (a, b) = (mass("1e9"), mass("2.5e9"));
    assert!(((a - b) / a).abs() < 1e-12, "{a} vs {b}");
    assert!(a > mass("1e8"));
    for l in ["1e12", "1e14"] {
        bin()
            .args(["design", "--set", &format!("ribbon.length_m={l}")])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("`ribbon.length_m`"))
            .stderr(predicate::str::contains("counterweight of Eq. (2.27)"))
            .stderr(predicate::str::contains("lengths up to about"));
    }
}

#[test]
fn weak_materials_are_refused_with_the_physical_reason() {
    for cmd in ["design", "modes", "bubble", "launch"] {
        let a = bin()
            .args([cmd, "--json"])
            .args(if cmd == "launch" {
                vec!["--set", "ribbon.stress_pa=5e7"]
            } else {
                vec!["--stress-gpa", "0.05"]
            })
            .assert()
            .code(2)
            .stdout(predicate::str::is_empty());
        let e = stderr_of(&a);
        assert!(e.contains("`ribbon.stress_pa` = 5e7 Pa"), "{cmd}: {e}");
        assert!(e.contains("cannot hold its own weight"), "{cmd}: {e}");
    }
    // A weak but representable design (σ0 = 0.5 GPa: taper exp(126), m_e,max/ν = 1e-52 kg)
    // cannot carry a climber: refused with its taper (it used to give an unstable
    // longitudinal mode, ω² ≤ 0, with a warning).
    let a = bin()
        .args(["modes", "--stress-gpa", "0.5", "--json"])
        .assert()
        .code(2)
        .stdout(predicate::str::is_empty());
    let e = stderr_of(&a);
    assert!(
        e.contains("cannot carry a climber") && e.contains("A_m/A0 = exp(125.836)"),
        "{e}"
    );
}

#[test]
fn plan_cancel_advice_follows_eq_4_34() {
    // m_e ∝ n α_res/(to − from)²: a larger n makes it heavier, not lighter.
    // Above m_e,max the plan is refused unless the input accepts an overstress (it is never
    // set silently: issue 20), with the advice either way.
    let a = bin()
        .args(["plan", "cancel", "--alpha-res-rad", "0.05", "--n", "3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("run.accept_overstress = false"));
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(!err.contains("larger n lowers"), "{err}");
    assert!(err.contains("a smaller n (n = 1 is the lightest)"), "{err}");
    let a = bin()
        .args(["plan", "cancel", "--alpha-res-rad", "0.05", "--n", "3"])
        .args(["--set", "run.accept_overstress=true"])
        .assert()
        .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    assert!(out.contains("a smaller n (n = 1 is the lightest)"), "{out}");
    assert!(
        out.contains("run.accept_overstress = true is carried"),
        "{out}"
    );
    let mass = |n: &str| {
        let a = bin()
            .args(["plan", "cancel", "--alpha-res-rad", "0.001", "--n", n])
            .args(["--set", "run.accept_overstress=true"])
            .assert()
            .success();
        let out = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
        let tail = out.split("m_e = ").nth(1).expect("mass printed");
        tail.split(' ').next().unwrap().parse::<f64>().unwrap()
    };
    assert!(mass("2") > mass("1"));
    bin()
        .args([
            "plan",
            "phase",
            "scenarios/thesis-fig4-2.toml",
            "--climbers",
            "1000000000",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--climbers must be in [1, 1000]"));
    for (bad, needle) in [
        // One range in every message (issue 20, item 12).
        ("1e300", "[1e-9, 0.1] (rad"),
        ("NaN", "found NaN"),
        ("0", "[1e-9, 0.1] (rad"),
    ] {
        bin()
            .args(["plan", "cancel", "--alpha-res-rad", bad])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--alpha-res-rad"))
            .stderr(predicate::str::contains(needle));
    }
}

#[test]
fn design_messages_print_numbers_as_given_and_name_non_finite_values() {
    bin()
        .args(["design", "--set", "ribbon.stress_pa=100.1e9"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("σ0/E = 0.1001"))
        .stderr(predicate::str::contains("at most 0.1"));
    bin()
        .args(["design", "--set", "ribbon.density_kg_m3=inf"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("ribbon.density_kg_m3"))
        .stderr(predicate::str::contains("found inf (not a finite number)"));
}

#[test]
fn launch_refuses_libration_amplitudes_outside_the_small_angle_range() {
    bin()
        .args(["launch", "--alpha-res-rad", "100"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--alpha-res-rad must be in [0, 0.1] (rad",
        ))
        .stderr(predicate::str::contains("found 100"));
    bin()
        .args(["launch", "--altitude-km", "1e300"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("outside the ribbon"))
        .stderr(predicate::str::contains("found 1e300"));
}

#[test]
fn a_solver_failure_is_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let a = bin()
        .args([
            "run",
            "scenarios/thesis-fig4-2.toml",
            "--set",
            "run.max_steps=1",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .assert()
        .code(1);
    let e = stderr_of(&a);
    assert_eq!(e.matches("CV_TOO_MUCH_WORK").count(), 1, "{e}");
    assert_eq!(e.matches("mxstep steps taken").count(), 1, "{e}");
    assert!(e.contains("error: integration failed at t = "), "{e}");
}
