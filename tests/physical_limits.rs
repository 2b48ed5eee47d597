//! Physically absurd inputs (issue 20, items 8 and 11) on the real binary: a run that leaves
//! its model's range of validity stops with exit 1 naming the bound; a design that cannot
//! carry a climber is refused (exit 2) with its taper; `bubble` refuses a bubble beyond its
//! small-displacement range; a climber too fast for the atmosphere is warned about; every
//! number printed is short (no 100–300 digit runs) and values are shown as given; the
//! output times are k × the output interval.

mod common;
use common::bin;

use serde_json::Value;

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

fn stdout_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stdout).into_owned()
}

/// The longest run of decimal digits in `s`.
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

const FIG_4_2: &str = "scenarios/thesis-fig4-2.toml";
const STEEL: [&str; 4] = [
    "--set",
    "ribbon.stress_pa=1e9",
    "--set",
    "ribbon.density_kg_m3=7800",
];

#[test]
fn a_run_leaving_the_small_angle_range_stops_with_exit_1_naming_it() {
    // A 1,000 t climber drove α to 82 rad (13 turns) and the base 814 km, with exit 0.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let a = bin()
        .args(["run", FIG_4_2, "--set", "climbers[0].mass_kg=1e6", "--out"])
        .arg(&out)
        .assert()
        .code(1);
    let e = stderr_of(&a);
    assert!(
        e.contains("range of validity") && e.contains("|α| ≤ 0.5 rad"),
        "{e}"
    );
    assert!(e.contains("stopped early"), "{e}");
    // The outputs up to the stop are written, and end there.
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let stop = summary["stopped_at_s"].as_f64().expect("a stop time");
    assert!(stop > 0.0 && stop < 2.592e6, "{stop}");
    let events = summary["events"].as_array().unwrap();
    let last = events.last().expect("the validity event");
    assert_eq!(last["kind"], "validity");
    assert_eq!(last["stopped_run"], true);
    assert!(summary["max_abs_libration_rad"].as_f64().unwrap() < 0.6);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last_t, stop);
}

#[test]
fn the_base_beyond_its_range_stops_the_rigid_run() {
    // Ch. 3's base slides along the local horizontal: |d_b| ≤ 0.01 R (63.8 km). A start
    // beyond it is bad input (exit 2); a base driven across it stops the run at the crossing
    // (a stopping root, between output rows), exit 1.
    let dir = tempfile::tempdir().unwrap();
    let a = bin()
        .args([
            "run",
            FIG_4_2,
            "--set",
            "initial.base_displacement_m=7e4",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .assert()
        .code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("initial.base_displacement_m") && e.contains("[-63781.37, 63781.37] (m"),
        "{e}"
    );
    let out = dir.path().join("p");
    let a = bin()
        .args([
            "run",
            FIG_4_2,
            "--set",
            "initial.base_displacement_m=6e4",
            "--set",
            "initial.base_velocity_m_s=40",
            "--set",
            "run.duration_s=86400",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(1);
    let e = stderr_of(&a);
    assert!(
        e.contains("base displacement |d_b| = 63.8 km") && e.contains("0.01 R = 63.8 km"),
        "{e}"
    );
    // Stopped at the crossing, within the first output interval (an hour).
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let stop = summary["stopped_at_s"].as_f64().expect("a stop time");
    assert!(stop > 0.0 && stop < 3600.0, "{stop}");
}

#[test]
fn a_ribbon_that_cannot_carry_a_climber_is_refused_by_every_model_and_design() {
    // Steel-like: h̄ = 13 km, taper exp(335), m_e,max = 1e-144 kg (was: overstress factor
    // 1.3e162 in a run, pendulum frequency −0.0005, a 146-digit taper in `design`).
    for args in [
        vec!["design"],
        vec!["run", FIG_4_2],
        vec!["run", "scenarios/thesis-fig5-5.toml"],
        vec!["run", "scenarios/fem-fig4-2.toml"],
        vec!["stability", FIG_4_2],
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = bin();
        cmd.args(&args).args(STEEL);
        if args[0] == "run" {
            cmd.arg("--out").arg(dir.path().join("o"));
        }
        let a = cmd.assert().code(2);
        let e = stderr_of(&a);
        assert!(
            e.contains("cannot carry a climber") && e.contains("taper ratio A_m/A0 = exp("),
            "{args:?}: {e}"
        );
        assert!(e.contains("ribbon.stress_pa"), "{args:?}: {e}");
        assert!(longest_digit_run(&e) < 20, "{args:?}: {e}");
        assert!(!dir.path().join("o").exists(), "{args:?}: an output folder");
    }
}

#[test]
fn bubble_refuses_winds_and_widths_beyond_small_displacement() {
    // Was: −45,869 km (seven Earth radii) with exit 0.
    let a = bin()
        .args(["bubble", "--wind-m-s", "340", "--width-m", "1000"])
        .assert()
        .code(2);
    let e = stderr_of(&a);
    assert!(e.contains("--wind-m-s") && e.contains("--width-m"), "{e}");
    assert!(
        e.contains("range of validity") && e.contains("C_ss ≪ R_L"),
        "{e}"
    );
    assert!(
        e.contains("winds up to") && e.contains("widths up to"),
        "{e}"
    );
    // The thesis's Fig. 5.4 range, and the fastest accepted wind at 5 cm, still run.
    let a = bin()
        .args(["bubble", "--wind-m-s", "0.5,60,340"])
        .assert()
        .success();
    assert!(stdout_of(&a).contains("Wind bubble"));
}

#[test]
fn a_climber_faster_than_sound_in_the_atmosphere_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let a = bin()
        .args([
            "run",
            FIG_4_2,
            "--set",
            "climbers[0].speed_km_h=36000",
            "--set",
            "climbers[0].time_ratio=0",
            "--set",
            "run.duration_s=86400",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .assert();
    let e = stderr_of(&a);
    assert!(
        e.contains("warning: climbers[0] moves at 36000 km/h") && e.contains("atmosphere"),
        "{e}"
    );
    // The thesis's climber is not warned about.
    let a = bin()
        .args(["run", FIG_4_2, "--set", "run.duration_s=86400", "--out"])
        .arg(dir.path().join("p"))
        .assert()
        .success();
    assert!(!stderr_of(&a).contains("atmosphere"), "{}", stderr_of(&a));
}

#[test]
fn output_times_are_multiples_of_the_interval() {
    // τ/Ω of τ = k Δτ gave 53999.99999999999 in 231 of 721 hourly rows.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    bin()
        .args(["run", FIG_4_2, "--out"])
        .arg(&out)
        .assert()
        .success();
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times.len(), 721);
    for (k, t) in times.iter().enumerate() {
        assert_eq!(*t, format!("{}", k as f64 * 3600.0), "row {k}");
    }
}

#[test]
fn numbers_are_printed_short_and_as_given() {
    // Huge values: never 100–300 digits.
    for args in [
        vec!["stability", FIG_4_2, "--climber-kg", "1e300"],
        vec!["design", "--climber-kg", "1e300"],
        vec!["design", "--length-km", "1e290"],
        vec!["design", "--max-area-mm2", "1e300"],
    ] {
        let a = bin().args(&args).assert();
        let text = format!("{}{}", stdout_of(&a), stderr_of(&a));
        assert!(longest_digit_run(&text) < 20, "{args:?}: {text}");
    }
    let dir = tempfile::tempdir().unwrap();
    let a = bin()
        .args([
            "run",
            FIG_4_2,
            "--set",
            "climbers[0].start_s=1e300",
            "--set",
            "run.duration_s=86400",
            "--out",
        ])
        .arg(dir.path().join("o"))
        .assert();
    let text = format!("{}{}", stdout_of(&a), stderr_of(&a));
    assert!(longest_digit_run(&text) < 20, "{text}");
    // Error values as given.
    let a = bin().args(["design", "--nu", "200.0001"]).assert().code(2);
    assert!(
        stderr_of(&a).contains("found 200.0001"),
        "{}",
        stderr_of(&a)
    );
    let a = bin()
        .args(["design", "--efficiency", "1.0000001"])
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("found 1.0000001"),
        "{}",
        stderr_of(&a)
    );
}
