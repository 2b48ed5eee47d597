//! `plan cancel` and `plan phase` on every model (issue 19, item 2): timed by the model's own
//! libration mode, checked (and corrected) on the plan's own simulation; `--write` validates
//! before it replaces a file and an overstress is never accepted silently (issue 20, item 5).
use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

fn bin() -> Command {
    Command::cargo_bin("space-elevator").unwrap()
}

/// The plan's stdout.
fn plan(args: &[&str]) -> String {
    let a = bin().arg("plan").args(args).assert().success();
    String::from_utf8_lossy(&a.get_output().stdout).into_owned()
}

/// The residual (rad) of the plan's last simulation line.
fn left(out: &str) -> f64 {
    let line = out
        .lines()
        .rev()
        .find(|l| l.contains("simulated: residual libration"))
        .unwrap_or_else(|| panic!("no simulation line: {out}"));
    let tail = line.split("residual libration ").nth(1).unwrap();
    tail.split(' ').next().unwrap().parse().unwrap()
}

/// What one climber alone leaves (rad), as `plan phase` prints it.
fn alone(out: &str) -> f64 {
    let tail = out.split("one climber alone leaves ").nth(1).unwrap();
    tail.split(' ').next().unwrap().parse().unwrap()
}

const FEM20: [&str; 2] = ["--set", "finite_element.elements=20"];

#[test]
fn cancel_on_the_elastic_ribbon() {
    // Before: W = 0.18331 of Eq. (4.16) left 4.69e-4 of 5e-4.
    let out = plan(&[
        "cancel",
        "scenarios/thesis-fig5-5.toml",
        "--alpha-res-rad",
        "5e-4",
    ]);
    assert!(out.contains("libration frequency ω = 0.159"), "{out}");
    assert!(
        out.contains("gyroscopic (Coriolis) coupling included"),
        "{out}"
    );
    let r = left(&out);
    println!("{out}");
    assert!(r <= 0.05 * 5e-4, "leaves {r:e} of 5e-4");
}

#[test]
fn cancel_on_the_finite_element_ribbon() {
    // Before: 7.78e-4, worse than doing nothing.
    let mut args = vec![
        "cancel",
        "scenarios/fem-fig4-2.toml",
        "--alpha-res-rad",
        "5e-4",
    ];
    args.extend(FEM20);
    let out = plan(&args);
    assert!(out.contains("finite-element ribbon"), "{out}");
    let r = left(&out);
    println!("{out}");
    assert!(r <= 0.05 * 5e-4, "leaves {r:e} of 5e-4");
}

#[test]
fn phase_on_the_finite_element_ribbon() {
    // Before: 5.95e-5 against 8.43e-5 for one climber alone (W = 0.18331; the ribbon's own
    // lowest frequency is 0.149).
    let mut args = vec!["phase", "scenarios/fem-fig4-2.toml", "--climbers", "3"];
    args.extend(FEM20);
    args.extend(["--set", "climbers[0].mass_kg=200"]);
    let out = plan(&args);
    assert!(out.contains("W = 0.149"), "{out}");
    let (r, one) = (left(&out), alone(&out));
    println!("{out}");
    assert!(r <= 0.05 * one, "leaves {r:e}, one climber alone {one:e}");
}

#[test]
fn the_rigid_ribbon_stays_within_one_percent() {
    let out = plan(&[
        "cancel",
        "scenarios/thesis-fig4-2.toml",
        "--alpha-res-rad",
        "5e-4",
    ]);
    assert!(out.contains("W of Eq. (4.16)"), "{out}");
    assert!(!out.contains("corrected"), "{out}");
    assert!(left(&out) <= 0.01 * 5e-4, "{out}");
    let out = plan(&["phase", "scenarios/thesis-fig4-2.toml", "--climbers", "3"]);
    assert!(left(&out) <= 0.01 * alone(&out), "{out}");
}

#[test]
fn a_written_plan_runs_to_what_the_plan_printed() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("cancel.toml");
    let mut args = vec![
        "cancel",
        "scenarios/fem-fig4-2.toml",
        "--alpha-res-rad",
        "5e-4",
    ];
    args.extend(FEM20);
    args.push("--write");
    args.push(file.to_str().unwrap());
    let out = plan(&args);
    let printed = left(&out);
    let run = bin()
        .args(["run", "--json", "--out"])
        .arg(dir.path().join("o"))
        .arg(&file)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    let r = v["residual_libration_rad"].as_f64().unwrap();
    assert!(
        (r - printed).abs() <= 1e-3 * printed,
        "{r:e} against {printed:e}"
    );
}

#[test]
fn write_validates_before_it_replaces_the_file() {
    // Issue 20, item 5: the plan is refused (exit 2) and the file is left as it was.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    std::fs::write(&file, "x\n").unwrap();
    bin()
        .args([
            "plan",
            "cancel",
            "scenarios/thesis-fig4-2.toml",
            "--alpha-res-rad",
            "8e-4",
            "--n",
            "1000000000",
            "--simulate",
            "--write",
        ])
        .arg(&file)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("nothing written"))
        .stderr(predicate::str::contains("run.duration_s"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x\n");
}

#[test]
fn an_overstressed_plan_is_refused_or_carries_the_inputs_setting() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.toml");
    bin()
        .args([
            "plan",
            "cancel",
            "--alpha-res-rad",
            "0.05",
            "--n",
            "3",
            "--write",
        ])
        .arg(&file)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("above m_e,max"))
        .stderr(predicate::str::contains("run.accept_overstress = false"));
    assert!(!file.exists());
    let out = plan(&[
        "cancel",
        "--alpha-res-rad",
        "0.05",
        "--n",
        "3",
        "--set",
        "run.accept_overstress=true",
    ]);
    assert!(
        out.contains("run.accept_overstress = true is carried"),
        "{out}"
    );
}

/// The 1,000-element targets (slow: `cargo test --release --test plans -- --ignored`).
#[test]
#[ignore = "1,000-element runs of 16 days, several per plan"]
fn cancel_on_the_finite_element_ribbon_at_1000_elements() {
    let out = plan(&[
        "cancel",
        "scenarios/fem-fig4-2.toml",
        "--alpha-res-rad",
        "5e-4",
    ]);
    println!("{out}");
    assert!(out.contains("band shift-invert"), "{out}");
    assert!(left(&out) <= 0.05 * 5e-4, "{out}");
}
