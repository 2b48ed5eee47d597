//! The command line on the finite-element ribbon (issue 11): `modes` against the library and
//! the thesis's assumed-modes values, and bad flags.

use space_elevator::fem::modes::ModePlane;
use space_elevator::fem::FemModel;
use space_elevator::scenario::{Override, Scenario};

fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_space-elevator"))
}

fn sets(list: &[&str]) -> Vec<String> {
    list.iter()
        .flat_map(|s| ["--set".into(), s.to_string()])
        .collect()
}

/// 60 uniform elements, fixed base, thesis baseline (sidereal Ω): the cheapest mesh with
/// every thesis frequency below within 0.5 % is 59 elements (pendulum 0.468 %, with Coriolis
/// 0.494 %); 58 misses the Coriolis pendulum (0.511 %). 60 keeps a little margin.
const BASELINE: [&str; 3] = [
    "model=finite-element",
    "finite_element.elements=60",
    "base.fixed=true",
];

fn json(args: &[String]) -> serde_json::Value {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn frequencies(v: &serde_json::Value, problem: &str) -> Vec<f64> {
    v["problems"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["problem"] == problem)
        .unwrap_or_else(|| panic!("no {problem} in {v}"))["frequencies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_f64().unwrap())
        .collect()
}

#[test]
fn fem_modes_print_the_library_frequencies_and_the_thesis_values_at_60_elements() {
    let mut args = vec!["modes".to_string()];
    args.extend(sets(&BASELINE));
    args.extend(["--count".into(), "12".into(), "--json".into()]);
    let v = json(&args);
    let plain = frequencies(&v, "in_plane");
    let cor = frequencies(&v, "in_plane_coriolis");
    assert_eq!(plain.len(), 12);
    // The library on the same scenario.
    let o: Vec<Override> = BASELINE
        .iter()
        .map(|s| Override::parse(s).unwrap())
        .collect();
    let s = Scenario::default_with(&o).unwrap();
    let mut m = FemModel::from_scenario(&s).unwrap();
    let eq = m.equilibrium_state().to_vec();
    let lib = m.modes(&eq, ModePlane::InPlane, false, 12).unwrap();
    let lib_cor = m.modes(&eq, ModePlane::InPlane, true, 12).unwrap();
    for (a, b) in plain.iter().zip(&lib.frequencies) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
    for (a, b) in cor.iter().zip(&lib_cor.frequencies) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
    let near = |f: &[f64], target: f64| {
        f.iter()
            .map(|w| ((w - target) / target).abs())
            .fold(f64::INFINITY, f64::min)
    };
    // Pendulum, lateral 1 and 2, longitudinal 1 and 2 (per Ω); with Coriolis the two lowest.
    for target in [0.15926, 2.42894, 4.65628, 4.35672, 12.60993] {
        let e = near(&plain, target);
        assert!(e < 0.005, "{target}: {e:e} in {plain:?}");
    }
    for target in [0.14489, 2.39502] {
        let e = near(&cor, target);
        assert!(e < 0.005, "{target}: {e:e} in {cor:?}");
    }
    // Periods (h) are 2π/(ω Ω).
    let omega = v["rotation_rate_rad_s"].as_f64().unwrap();
    let p0 = v["problems"][0]["periods_h"][0].as_f64().unwrap();
    assert!((p0 - 2.0 * std::f64::consts::PI / (plain[0] * omega) / 3600.0).abs() < 1e-9);
    // The shapes: one value per free in-plane coordinate (60 free nodes × 2).
    assert_eq!(v["problems"][0]["shapes"][0].as_array().unwrap().len(), 120);
    // The table prints the same frequencies.
    let mut text_args = vec!["modes".to_string()];
    text_args.extend(sets(&BASELINE));
    let out = bin().args(&text_args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        text.contains(&format!("{:.6}", plain[0])) && text.contains(&format!("{:.6}", cor[1])),
        "{text}"
    );
}

#[test]
fn fem_modes_out_of_plane_in_3d_with_shapes_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("shapes.csv");
    let mut args = vec!["modes".to_string()];
    args.extend(sets(&[
        "model=finite-element",
        "finite_element.elements=20",
        "finite_element.out_of_plane=true",
        "base.fixed=true",
    ]));
    args.extend(["--count".into(), "3".into(), "--json".into()]);
    args.extend(["--shapes-csv".into(), csv.display().to_string()]);
    let v = json(&args);
    let oop = frequencies(&v, "out_of_plane");
    assert_eq!(oop.len(), 3);
    // Out of plane the lowest mode is the ribbon swinging about its base across the
    // equatorial plane, near one per Ω.
    assert!((oop[0] - 1.0).abs() < 0.05, "{oop:?}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("problem,mode,node,altitude_m,component,shape")
    );
    // (in plane + Coriolis) × 3 modes × 40 coordinates + out of plane 3 × 20.
    assert_eq!(lines.count(), 2 * 3 * 40 + 3 * 20);
}

#[test]
fn fem_modes_bad_flags_exit_2() {
    for extra in [
        vec!["--count", "0"],
        vec!["--lateral-modes", "10"],
        vec!["--set", "finite_element.elements=5"],
    ] {
        let mut args = vec!["modes".to_string()];
        args.extend(sets(&["model=finite-element"]));
        args.extend(extra.iter().map(|s| s.to_string()));
        let out = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
    }
    // --count on the elastic model's modes.
    let out = bin().args(["modes", "--count", "3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("finite-element"));
}

/// `run` into a temporary folder: (exit code, stdout, stderr, folder).
fn run_cli(args: &[&str]) -> (Option<i32>, String, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
        dir,
    )
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// (t_s, column) of timeseries.csv.
fn series(dir: &std::path::Path, column: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = head.iter().position(|c| *c == column).unwrap();
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[i])
        })
        .collect()
}

/// Fig. 4.2's climber at 500 kg (within m_e,max) on 20 elements: the largest stress rises
/// to 35.04 GPa over 10 days; a rupture stress of 35.02 GPa is reached on day 6.3.
const RUPTURE: [&str; 10] = [
    "scenarios/fem-fig4-2.toml",
    "--set",
    "finite_element.elements=20",
    "--set",
    "climbers[0].mass_kg=500",
    "--set",
    "finite_element.rupture_stress_pa=35.02e9",
    "--set",
    "run.duration_s=864000",
    "--set=run.output_interval_s=3600",
];

#[test]
fn a_rupture_stops_the_run_with_exit_1_at_the_root_of_the_largest_stress() {
    let mut args = RUPTURE.to_vec();
    args.extend(["--set", "run.accept_overstress=false"]);
    let (code, stdout, err, dir) = run_cli(&args);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("rupture_stress_pa") && err.contains("element") && err.contains("t = "),
        "{err}"
    );
    assert!(stdout.contains("STOPPED"), "{stdout}");
    // The outputs up to the rupture are written; the last row is the event's state.
    let s = summary(dir.path());
    let ev = &s["events"][0];
    assert_eq!(ev["kind"], "rupture");
    assert_eq!(ev["stopped_run"], true);
    let t_ev = ev["t_s"].as_f64().unwrap();
    assert_eq!(s["stopped_at_s"].as_f64().unwrap(), t_ev);
    let smax = series(dir.path(), "max_stress_pa");
    let (t_last, s_last) = *smax.last().unwrap();
    assert_eq!(t_last, t_ev);
    assert!((s_last - 35.02e9).abs() < 35.02e9 * 1e-6, "{s_last}");
    // Below the rupture stress at every earlier row, within one output interval before.
    let (t_prev, s_prev) = smax[smax.len() - 2];
    assert!(
        s_prev < 35.02e9 && t_ev - t_prev <= 3600.0,
        "{t_prev} {s_prev}"
    );
    assert!(smax.iter().rev().skip(1).all(|(_, s)| *s < 35.02e9));
    let e = ev["element"].as_u64().unwrap() as usize;
    assert!(e < 20);
    assert!((ev["stress_pa"].as_f64().unwrap() - 35.02e9).abs() < 35.02e9 * 1e-6);

    // Accepted: the same event, and the run goes on to its end.
    let mut args = RUPTURE.to_vec();
    args.extend(["--set", "run.accept_overstress=true"]);
    let (code, _, err, dir2) = run_cli(&args);
    assert_eq!(code, Some(0), "{err}");
    let s2 = summary(dir2.path());
    let ev2 = &s2["events"][0];
    assert_eq!(ev2["kind"], "rupture");
    assert_eq!(ev2["stopped_run"], false);
    assert!(s2["stopped_at_s"].is_null());
    assert!((ev2["t_s"].as_f64().unwrap() - t_ev).abs() < 1e-6 * t_ev);
    assert_eq!(series(dir2.path(), "t_s").last().unwrap().0, 864000.0);
}

#[test]
fn an_element_going_slack_is_an_event_at_the_zero_of_its_tension() {
    // A westward swing (α' = −1e-5 rad/s about the base, fixed base): the Coriolis force
    // −2Ω×v points down, the lowest element loses its tension at about 4,580 s.
    let (code, stdout, err, dir) = run_cli(&[
        "scenarios/fem-fig4-2.toml",
        "--set",
        "finite_element.elements=20",
        "--set",
        "finite_element.damping_ratio=0.05",
        "--set",
        "base.fixed=true",
        "--set",
        "initial.alpha_rate_rad_s=-1e-5",
        "--set",
        "run.duration_s=6000",
        "--set",
        "run.output_interval_s=200",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(stdout.contains("went slack"), "{stdout}");
    let s = summary(dir.path());
    let ev = s["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "slack")
        .unwrap()
        .clone();
    let (t_ev, e) = (
        ev["t_s"].as_f64().unwrap(),
        ev["element"].as_u64().unwrap() as usize,
    );
    // tension.csv: element e carries tension at the last row before the event, none at the
    // first row after (tension-only, so exactly 0).
    let text = std::fs::read_to_string(dir.path().join("tension.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .filter(|r: &Vec<f64>| r[1] as usize == e)
        .collect();
    let before = rows.iter().rev().find(|r| r[0] < t_ev).unwrap();
    let after = rows.iter().find(|r| r[0] > t_ev).unwrap();
    assert!(before[4] > 0.0 && after[4] == 0.0, "{before:?} {after:?}");
    assert!(after[0] - before[0] <= 200.0 + 1e-9);
    // slack_elements: none before the event, at least one at the first row after.
    let slack = series(dir.path(), "slack_elements");
    assert!(slack
        .iter()
        .filter(|(t, _)| *t < t_ev)
        .all(|(_, n)| *n == 0.0));
    assert!(slack.iter().find(|(t, _)| *t > t_ev).unwrap().1 >= 1.0);
}

#[test]
fn shape_snapshots_and_the_tension_envelope_are_written_with_the_run() {
    let (code, stdout, err, dir) = run_cli(&[
        "scenarios/fem-fig4-2.toml",
        "--set",
        "finite_element.elements=10",
        "--set",
        "finite_element.out_of_plane=true",
        "--set",
        "finite_element.snapshots=3",
        "--set",
        "run.duration_s=86400",
        "--set",
        "run.output_interval_s=21600",
    ]);
    assert_eq!(code, Some(0), "{err}");
    // The digest names the method as run.method spells it.
    assert!(
        stdout.contains("finite-element ribbon, bdf rtol"),
        "{stdout}"
    );
    for f in [
        "shapes.csv",
        "shapes.svg",
        "tension_envelope.csv",
        "tension_envelope.svg",
        "tension.csv",
    ] {
        assert!(dir.path().join(f).exists(), "{f}");
        assert!(stdout.contains(f), "{stdout}");
    }
    // 3 snapshots (0, 12 h, 24 h) × 11 nodes.
    let text = std::fs::read_to_string(dir.path().join("shapes.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,node,altitude_m,lateral_m,out_of_plane_m")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 33);
    let times: Vec<f64> = rows.iter().step_by(11).map(|r| r[0]).collect();
    assert_eq!(times, [0.0, 43200.0, 86400.0]);
    // At t = 0 the ribbon is the equilibrium: no displacement; in-plane loading keeps z = 0.
    assert!(rows[..11].iter().all(|r| r[3] == 0.0 && r[4] == 0.0));
    assert!(rows.iter().all(|r| r[4] == 0.0));
    // The last snapshot's lateral displacement of the tip is the table's at that time.
    let lat = series(dir.path(), "max_lateral_displacement_m");
    let tip_max = rows[22..].iter().map(|r| r[3].abs()).fold(0.0, f64::max);
    assert!((tip_max - lat.last().unwrap().1).abs() <= 1e-9 * tip_max.max(1.0));
    // The envelope: min ≤ final ≤ max per element, and its stresses bound the table's.
    let env = std::fs::read_to_string(dir.path().join("tension_envelope.csv")).unwrap();
    let mut lines = env.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("element,altitude_m,min_tension_n"));
    let env: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(env.len(), 10);
    for r in &env {
        assert!(r[2] <= r[4] && r[4] <= r[3], "{r:?}");
    }
    let smax = env.iter().map(|r| r[7]).fold(f64::NEG_INFINITY, f64::max);
    let table_max = series(dir.path(), "max_stress_pa")
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((smax - table_max).abs() <= 1e-9 * table_max);
}
