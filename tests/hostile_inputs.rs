//! The regression corpus of hostile inputs (issue 20, items 6, 7, 10 and 12), on the real
//! binary: each reproducer of the issue exits with the documented code (2 bad input, before
//! anything is computed or written) and a message naming the key or flag, its range and unit.
//!
//! The earlier hardening issue's reproducers (issue 9) stay where they were written and run
//! with the suite: tests/cli_hostile.rs (devices, fifos and folders as outputs, monomial
//! bases, subsonic winds, very long ribbons, weak materials, plan advice, number formatting,
//! libration amplitudes, a solver failure printed once), tests/cli_inputs.rs (max_order per
//! method, speed and wind limits, numbers beyond f64, tolerances, scenario size, memory
//! limits, name keys) and tests/proptest_inputs.rs (generated scenarios, overrides, designs,
//! finite-element tables, method names and `sweep merge` parts).

mod common;
use common::bin;

use std::path::{Path, PathBuf};

/// Runs `args` in `dir` and returns (exit code, stderr).
fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The repository's scenario `name` as an absolute path (the commands run in a temporary
/// folder).
fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
        .display()
        .to_string()
}

/// Asserts exit 2 with every needle in stderr, and that nothing was left in `dir` but
/// `keep` (the command wrote nothing).
fn refused_in(dir: &Path, args: &[&str], needles: &[&str], keep: &[&str]) {
    let (code, err) = run_in(dir, args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr lacks {n:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

fn refused(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    refused_in(dir.path(), args, needles, &[]);
}

/// A short rigid Fig. 4.2 (one day): cases of a few milliseconds.
const SHORT: [&str; 4] = [
    "--set",
    "run.duration_s=86400",
    "--set",
    "run.output_interval_s=21600",
];

/// Two part files of a two-case study (shards 0/2 and 1/2) in `dir`.
fn parts(dir: &Path) -> (PathBuf, PathBuf) {
    let fig = scenario("thesis-fig4-2.toml");
    for k in 0..2 {
        let shard = format!("{k}/2");
        let out = format!("part-{k}.csv");
        let mut args = vec!["sweep", fig.as_str()];
        args.extend(SHORT);
        args.extend([
            "--param",
            "climbers[0].mass_kg=500,550",
            "--shard",
            &shard,
            "--out",
            &out,
            "--jobs",
            "1",
        ]);
        let (code, err) = run_in(dir, &args);
        assert_eq!(code, Some(0), "{err}");
    }
    (dir.join("part-0.csv"), dir.join("part-1.csv"))
}

// ---------------------------------------------------------------------------------------------
// Item 6: `sweep merge` trusts its input.

#[test]
fn sweep_merge_reads_every_value_and_never_replaces_a_part() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (p0, p1) = parts(d);
    let (ok, err) = run_in(
        d,
        &[
            "sweep",
            "merge",
            "part-0.csv",
            "part-1.csv",
            "--out",
            "all.csv",
        ],
    );
    assert_eq!(ok, Some(0), "{err}");
    let original = std::fs::read(&p1).unwrap();
    let keep = ["part-0.csv", "part-1.csv", "all.csv", "bad.csv"];
    // `head -c -4 part-1.csv`: cut mid-value.
    std::fs::write(d.join("bad.csv"), &original[..original.len() - 4]).unwrap();
    let merge_bad = ["sweep", "merge", "part-0.csv", "bad.csv", "--out", "m.csv"];
    refused_in(
        d,
        &merge_bad,
        &["bad.csv: the last line has no newline"],
        &keep,
    );
    // `abc` in a numeric column.
    let text = String::from_utf8(original.clone()).unwrap();
    let last = text.trim_end().rsplit(',').next().unwrap().to_string();
    let abc = text.replacen(&format!(",{last}\n"), ",abc\n", 1);
    std::fs::write(d.join("bad.csv"), abc).unwrap();
    refused_in(
        d,
        &merge_bad,
        &[
            "bad.csv, line 3, column 12 (solver.rhs_evals)",
            "found \"abc\"",
        ],
        &keep,
    );
    // --out equal to one of the parts (by another name, too): refused, the part intact.
    for out in ["part-1.csv", "./part-1.csv"] {
        refused_in(
            d,
            &["sweep", "merge", "part-0.csv", "part-1.csv", "--out", out],
            &["is the part file part-1.csv"],
            &keep,
        );
    }
    std::os::unix::fs::symlink(&p0, d.join("link.csv")).unwrap();
    refused_in(
        d,
        &[
            "sweep",
            "merge",
            "part-0.csv",
            "part-1.csv",
            "--out",
            "link.csv",
        ],
        &["is the part file part-0.csv"],
        &["part-0.csv", "part-1.csv", "all.csv", "bad.csv", "link.csv"],
    );
    assert_eq!(std::fs::read(&p1).unwrap(), original);
    // /dev/zero as a part: refused at its first line, without reading it all.
    refused_in(
        d,
        &[
            "sweep",
            "merge",
            "/dev/zero",
            "part-1.csv",
            "--out",
            "m.csv",
        ],
        &["/dev/zero: not a sweep part file"],
        &["part-0.csv", "part-1.csv", "all.csv", "bad.csv", "link.csv"],
    );
}

// ---------------------------------------------------------------------------------------------
// Item 7: bad input found late, or reported as a run failure.

#[test]
fn output_locations_are_checked_before_computing() {
    let fig = scenario("thesis-fig4-2.toml");
    // sweep --out in a missing folder.
    refused(
        &[
            "sweep",
            &fig,
            "--param",
            "climbers[0].mass_kg=500",
            "--out",
            "nodir/x.csv",
        ],
        &["--out nodir/x.csv", "its folder nodir cannot be used"],
    );
    // bench --out a file.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let bench = scenario("bench/rigid-fig4-2.toml");
    refused_in(
        dir.path(),
        &[
            "bench", &bench, "--rtol", "1e-5", "--repeat", "1", "--out", "afile",
        ],
        &["--out afile", "exists and is not a folder"],
        &["afile"],
    );
    // reproduce --out . --force: the current folder cannot be replaced whole.
    refused_in(
        dir.path(),
        &["reproduce", "--only", "ch2", "--out", ".", "--force"],
        &["--out .", "is the current folder"],
        &["afile"],
    );
    // A read-only folder: /sys takes no new file, even for root.
    if Path::new("/sys/kernel").is_dir() {
        refused(
            &[
                "bench",
                &bench,
                "--rtol",
                "1e-5",
                "--repeat",
                "1",
                "--out",
                "/sys/kernel",
            ],
            &["--out /sys/kernel", "cannot write in the folder"],
        );
        refused(
            &[
                "sweep",
                &fig,
                "--param",
                "climbers[0].mass_kg=500",
                "--out",
                "/sys/kernel/x.csv",
            ],
            &["cannot write in the folder /sys/kernel"],
        );
        refused(
            &["run", &fig, "--out", "/sys/kernel/o"],
            &[
                "--out /sys/kernel/o",
                "cannot write in the folder /sys/kernel",
            ],
        );
    }
}

#[test]
fn values_that_failed_inside_the_solver_are_refused_up_front() {
    let fig42 = scenario("thesis-fig4-2.toml");
    let fig55 = scenario("thesis-fig5-5.toml");
    let fem = scenario("fem-fig4-2.toml");
    for (file, set, needles) in [
        (
            &fig55,
            "elastic.kelvin_voigt_time_s=1e300",
            &["elastic.kelvin_voigt_time_s", "[0, 1000000] (s)", "1e300"][..],
        ),
        (
            &fem,
            "finite_element.kelvin_voigt_time_s=1e300",
            &["finite_element.kelvin_voigt_time_s", "[0, 1000000] (s)"][..],
        ),
        (
            &fig42,
            "run.atol_alpha_rad=1e-320",
            &["run.atol_alpha_rad", "[1e-21, 0.1] (rad)"][..],
        ),
        (
            &fig42,
            "base.mass_kg=1e-320",
            &["base.mass_kg", "[1, 1e15] (kg)"][..],
        ),
        (
            &fig42,
            "initial.alpha_rate_rad_s=1",
            &["initial.alpha_rate_rad_s", "rad/s", "found 1"][..],
        ),
        // Silently ignored before.
        (
            &fig42,
            "finite_element.elements=100",
            &[
                "finite_element.elements",
                "applies to model = \"finite-element\" only",
            ][..],
        ),
        (
            &fig42,
            "pendulum.damping_ratio=0.5",
            &[
                "pendulum.damping_ratio",
                "applies to model = \"pendulum\" only",
                "this scenario's model is \"rigid\"",
            ][..],
        ),
        (
            &fem,
            "finite_element.grading_ratio=5",
            &[
                "finite_element.grading_ratio",
                "applies to mesh = \"graded\" only",
            ][..],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        refused_in(
            dir.path(),
            &["run", file, "--set", set, "--out", "o"],
            needles,
            &[],
        );
    }
    let bench = scenario("bench/rigid-fig4-2.toml");
    refused(
        &[
            "bench",
            &bench,
            "--rtol",
            "1e-5",
            "--reference-rtol",
            "1e-20",
            "--out",
            "b",
        ],
        &[
            "--reference-rtol",
            "must be in [1e-14, 1e-5]",
            "found 1e-20",
        ],
    );
    refused(
        &[
            "bench", &bench, "--rtol", "1e-5", "--repeat", "0", "--out", "b",
        ],
        &["--repeat must be in [1, 1000] (runs per cell), found 0"],
    );
    refused(
        &["launch", "--circular-radius-km", "1e6"],
        &["--circular-radius-km must be in (", "found 1000000"],
    );
}

// ---------------------------------------------------------------------------------------------
// Item 10: a command-line method wins over the file's method-specific keys; --unset.

#[test]
fn a_command_line_method_clears_the_files_method_specific_keys_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let fem = scenario("fem-fig4-2.toml");
    let (code, err) = run_in(
        dir.path(),
        &[
            "run",
            &fem,
            "--method",
            "erk-dp",
            "--set",
            "finite_element.elements=10",
            "--set",
            "run.duration_s=3600",
            "--set",
            "run.output_interval_s=1800",
            "--out",
            "o",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: --method erk-dp: run.max_order = 2 applies to bdf, ida and adams only; cleared"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["run_method"], "erk-dp");
}

#[test]
fn unset_clears_a_key_on_every_command_that_takes_set() {
    let dir = tempfile::tempdir().unwrap();
    let fem = scenario("fem-fig4-2.toml");
    let fig = scenario("thesis-fig4-2.toml");
    // run: the file's max_order cleared, so an ARKODE method in the file is accepted.
    let (code, err) = run_in(
        dir.path(),
        &[
            "run",
            &fem,
            "--unset",
            "run.max_order",
            "--set",
            "run.method=ARKODE_ESDIRK547L2SA2_7_4_5",
            "--set",
            "finite_element.elements=10",
            "--set",
            "run.duration_s=3600",
            "--set",
            "run.output_interval_s=1800",
            "--out",
            "o",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    // design, through the shared scenario flags; a key the file does not set is named.
    let (code, err) = run_in(dir.path(), &["design", &fig, "--unset", "ribbon.colour"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`ribbon.colour`: is not set in this scenario"),
        "{err}"
    );
    let (code, err) = run_in(dir.path(), &["design", &fig, "--unset", "description"]);
    assert_eq!(code, Some(0), "{err}");
    // sweep and bench take it too.
    let mut sweep = vec!["sweep", fig.as_str(), "--unset", "run.zz"];
    sweep.extend(["--param", "climbers[0].mass_kg=500", "--out", "s.csv"]);
    let (code, err) = run_in(dir.path(), &sweep);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`run.zz`: is not set"), "{err}");
    let bench = scenario("bench/rigid-fig4-2.toml");
    let (code, err) = run_in(
        dir.path(),
        &[
            "bench", &bench, "--unset", "run.zz", "--rtol", "1e-5", "--out", "b",
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`run.zz`: is not set"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Item 12: unclear errors.

#[test]
fn errors_name_the_range_and_the_key_given() {
    let fig = scenario("thesis-fig4-2.toml");
    let fem = scenario("fem-fig4-2.toml");
    for (file, set, needles) in [
        (
            &fig,
            "run.max_order=-1",
            &["run.max_order", "a whole number in [1, 5]", "found -1"][..],
        ),
        (
            &fem,
            "finite_element.elements=1e20",
            &[
                "finite_element.elements",
                "a whole number in [10, 20000]",
                "found 1e20",
            ][..],
        ),
        (
            &fig,
            "climbers[99999999999999999999].mass_kg=1",
            &["climbers[99999999999999999999]", "beyond any array"][..],
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        refused_in(
            dir.path(),
            &["run", file, "--set", set, "--out", "o"],
            needles,
            &[],
        );
    }
    // implicit_predictor with bdf names the key given, not run.method.
    refused(
        &[
            "run",
            &fig,
            "--set",
            "run.method=bdf",
            "--set",
            "run.implicit_predictor=1",
            "--out",
            "o",
        ],
        &["`run.implicit_predictor`", "ARKODE"],
    );
    refused(
        &[
            "sweep",
            &fig,
            "--param",
            "climbers[0].mass_kg=nan..400",
            "--sample",
            "2",
            "--out",
            "s.csv",
        ],
        &["lower bound must be a finite number, found nan"],
    );
    refused(
        &[
            "sweep",
            &fig,
            "--param",
            "climbers[0].mass_kg=500",
            "--column",
            "residual_libration_rad",
            "--out",
            "s.csv",
        ],
        &["--column residual_libration_rad: a default column"],
    );
    // One range for --alpha-res-rad, 0 below it.
    for bad in ["0", "1"] {
        refused(
            &["plan", "cancel", "--alpha-res-rad", bad, "--n", "3"],
            &["--alpha-res-rad must be in [1e-9, 0.1] (rad"],
        );
    }
    // A symbolic link to a folder as reproduce's --out says what it is.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("real")).unwrap();
    std::os::unix::fs::symlink(dir.path().join("real"), dir.path().join("link")).unwrap();
    refused_in(
        dir.path(),
        &["reproduce", "--only", "ch2", "--out", "link"],
        &[
            "--out link is a symbolic link to",
            "give the folder's own path",
        ],
        &["real", "link"],
    );
}

// ---------------------------------------------------------------------------------------------
// `sweep merge` regenerates each case's parameter values from the study the part records.

#[test]
fn merge_refuses_parameter_values_and_cases_that_are_not_the_studys() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (_, p1) = parts(d);
    let text = std::fs::read_to_string(&p1).unwrap();
    assert!(text.contains("\n1,550,"), "{text}");
    let keep = ["part-0.csv", "part-1.csv", "bad.csv"];
    let merge_bad = ["sweep", "merge", "part-0.csv", "bad.csv", "--out", "m.csv"];
    for (to, needles) in [
        (
            "\n1,abc,",
            &[
                "bad.csv, line 3, column 2 (climbers[0].mass_kg)",
                "expected case 1's value of the study, \"550\", found \"abc\"",
            ][..],
        ),
        ("\n1,551,", &["column 2", "found \"551\""][..]),
        ("\n1,inf,", &["column 2", "found \"inf\""][..]),
        ("\n1,5.5e2,", &["column 2", "found \"5.5e2\""][..]),
        (
            "\n3,550,",
            &["line 3, column 1 (case): expected a case of the study's 2"][..],
        ),
        (
            "\n0,500,",
            &["line 3, column 1 (case): expected a case of shard 1/2"][..],
        ),
    ] {
        std::fs::write(d.join("bad.csv"), text.replacen("\n1,550,", to, 1)).unwrap();
        refused_in(d, &merge_bad, needles, &keep);
    }
}

// ---------------------------------------------------------------------------------------------
// bench: each method and tolerance once; the rigid model's report has no modal column.

#[test]
fn bench_refuses_a_method_or_rtol_given_twice() {
    let bench = scenario("bench/rigid-fig4-2.toml");
    refused(
        &[
            "bench",
            &bench,
            "--methods",
            "bdf,bdf",
            "--rtol",
            "1e-5",
            "--out",
            "b",
        ],
        &["--methods bdf is given twice"],
    );
    refused(
        &[
            "bench",
            &bench,
            "--methods",
            "bdf",
            "--rtol",
            "1e-4,1e-4",
            "--out",
            "b",
        ],
        &["--rtol 1e-4 is given twice"],
    );
}

#[test]
fn bench_rigid_report_shows_figures_and_leaves_out_what_it_lacks() {
    let dir = tempfile::tempdir().unwrap();
    let bench = scenario("bench/rigid-fig4-2.toml");
    let out = bin()
        .current_dir(dir.path())
        .args([
            "bench",
            &bench,
            "--methods",
            "bdf",
            "--rtol",
            "1e-4",
            "--repeat",
            "1",
            "--out",
            "b",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The computed reference tolerance (1e-4 × 1e-3) to 6 significant digits.
    assert!(stdout.contains("reference: bdf at rtol 1e-7,"), "{stdout}");
    assert!(!stdout.contains("00000001"), "{stdout}");
    // No modal coordinates, no explicit method: no column or section for them.
    for absent in ["error_modal", "(modal", "explicit RK's wall time"] {
        assert!(!stdout.contains(absent), "{absent}: {stdout}");
    }
    let csv = std::fs::read_to_string(dir.path().join("b/bench.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("method,rtol,error_alpha_rad,wall_median_s"),
        "{header}"
    );
    assert_eq!(csv.lines().count(), 2, "{csv}");
}

#[test]
fn inputs_absurd_values_are_refused_with_one_range() {
    let fig = scenario("thesis-fig4-2.toml");
    let pendulum = scenario("pendulum.toml");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["stability", &fig, "--climber-kg", "1e300"],
            vec!["--climber-kg", "[1, 1000000] (kg)", "found 1e300"],
        ),
        (
            vec!["stability", &fig, "--climber-kg", "1e30"],
            vec!["--climber-kg", "[1, 1000000] (kg)"],
        ),
        (
            vec!["design", "--max-area-mm2", "1e300"],
            vec!["ribbon.max_area_m2", "(0, 1] (m²"],
        ),
        (
            vec!["run", &pendulum, "--set", "pendulum.tip_mass_kg=1e300"],
            vec!["pendulum.tip_mass_kg", "[1, 1e12] (kg)"],
        ),
        (
            vec!["run", &pendulum, "--set", "pendulum.tip_mass_kg=1e-320"],
            vec!["pendulum.tip_mass_kg", "[1, 1e12] (kg)"],
        ),
        (
            vec!["run", &fig, "--set", "climbers[0].mass_kg=1e-320"],
            vec!["climbers[0].mass_kg", "[1, 1000000] (kg)"],
        ),
        (
            vec!["run", &fig, "--set", "climbers[0].mass_kg=-0"],
            vec!["climbers[0].mass_kg", "[1, 1000000] (kg)", "found 0"],
        ),
        (
            vec!["bubble", "--width-m", "1e-320"],
            vec!["--width-m", "≥ 1e-6 (m"],
        ),
        (
            vec!["plan", "cancel", &fig, "--alpha-res-rad", "1e-320"],
            vec!["--alpha-res-rad", "[1e-9, "],
        ),
        (
            vec!["run", &fig, "--set", "run.output_interval_s=1e-320"],
            vec!["run.output_interval_s", "[1e-6, 1e12] (s)"],
        ),
        (
            vec!["run", &fig, "--set", "run.max_step_s=1e-320"],
            vec!["run.max_step_s", "[1e-6, 1e12] (s)"],
        ),
    ];
    for (args, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut args = args.clone();
        if args[0] == "run" {
            args.extend(["--out", "o"]);
        }
        refused_in(dir.path(), &args, &needles, &[]);
        let (_, err) = run_in(dir.path(), &args);
        assert!(!err.contains("must be > 0"), "{args:?}: two ranges: {err}");
    }
}

#[test]
fn inputs_computed_numbers_in_messages_have_six_digits() {
    let fig = scenario("thesis-fig4-2.toml");
    refused(&["design", "--length-km", "1e-320"], &["L > 35786 km"]);
    refused(
        &["run", &fig, "--set", "run.duration_s=1e300", "--out", "o"],
        &["2.77778e296 output rows"],
    );
}

#[test]
fn inputs_negative_zero_is_printed_as_zero() {
    let out = bin().args(["bubble", "--wind-m-s", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("-0.0"), "{text}");
}

#[test]
fn inputs_output_folders_are_checked_before_computing() {
    refused(
        &[
            "plan",
            "cancel",
            &scenario("thesis-fig4-2.toml"),
            "--alpha-res-rad",
            "5e-4",
            "--write",
            "nodir/p.toml",
        ],
        &["--write nodir/p.toml", "create it first"],
    );
    refused(
        &[
            "modes",
            &scenario("fem-fig4-2.toml"),
            "--set",
            "finite_element.elements=20",
            "--shapes-csv",
            "nodir/s.csv",
        ],
        &["--shapes-csv nodir/s.csv", "create it first"],
    );
}

#[test]
fn inputs_an_output_that_is_an_input_is_refused() {
    let cases: [(&str, &[&str]); 4] = [
        (
            "thesis-fig4-2.toml",
            &[
                "sweep",
                "X.toml",
                "--param",
                "climbers[0].mass_kg=500,600",
                "--out",
                "X.toml",
            ],
        ),
        (
            "fem-fig4-2.toml",
            &[
                "modes",
                "X.toml",
                "--set",
                "finite_element.elements=20",
                "--shapes-csv",
                "X.toml",
            ],
        ),
        (
            "thesis-fig4-2.toml",
            &[
                "plan",
                "cancel",
                "X.toml",
                "--alpha-res-rad",
                "5e-4",
                "--write",
                "./X.toml",
            ],
        ),
        (
            "thesis-fig4-2.toml",
            &["launch", "X.toml", "--plot", "X.toml"],
        ),
    ];
    for (name, args) in cases {
        let dir = tempfile::tempdir().unwrap();
        let x = dir.path().join("X.toml");
        std::fs::copy(scenario(name), &x).unwrap();
        let before = std::fs::read(&x).unwrap();
        refused_in(
            dir.path(),
            args,
            &["is the scenario file X.toml"],
            &["X.toml"],
        );
        assert_eq!(
            std::fs::read(&x).unwrap(),
            before,
            "{args:?} changed X.toml"
        );
    }
}

#[test]
fn inputs_force_replaces_only_a_previous_report() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("d")).unwrap();
    std::fs::write(dir.path().join("d/notes.txt"), "mine").unwrap();
    let (code, err) = run_in(
        dir.path(),
        &["reproduce", "--only", "ch2", "--out", "d", "--force"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no previous report"), "{err}");
    assert_eq!(
        std::fs::read(dir.path().join("d/notes.txt")).unwrap(),
        b"mine"
    );
}

/// A number key given a boolean, a string or a table states its range and unit, as for a
/// number out of range (it said toml's "invalid type: boolean `true`, expected f64").
#[test]
fn a_number_key_given_another_type_states_its_range_and_unit() {
    let fig = scenario("thesis-fig4-2.toml");
    for (set, needles) in [
        (
            "run.rtol=true",
            vec!["`run.rtol`", "[1e-14, 0.1]", "found boolean `true`"],
        ),
        (
            "climbers[0].mass_kg=\"abc\"",
            vec!["`climbers[0].mass_kg`", "[1, 1000000] (kg)", "found string"],
        ),
        (
            "ribbon.length_m={a=1}",
            vec!["`ribbon.length_m`", "> 0 (m", "found map"],
        ),
    ] {
        refused(&["run", &fig, "--set", set], &needles);
        let (_, err) = run_in(
            tempfile::tempdir().unwrap().path(),
            &["run", &fig, "--set", set],
        );
        assert!(!err.contains("expected f64"), "{set}: {err}");
    }
}

/// `[elastic]` keys on a model that never reads them (finite element, pendulum) are refused
/// like the other models' own sections; a rigid scenario keeps them (`modes` reports the
/// elastic ribbon of its design with them).
#[test]
fn elastic_keys_on_a_model_that_ignores_them_are_refused() {
    for (file, set) in [
        ("fem-fig4-2.toml", "elastic.longitudinal_modes=4"),
        ("pendulum.toml", "elastic.damping_ratio=0.1"),
    ] {
        refused(
            &["run", &scenario(file), "--set", set],
            &[
                "applies to model = \"rigid\" or \"elastic\" only",
                "would ignore [elastic]",
            ],
        );
    }
    let (code, err) = run_in(
        tempfile::tempdir().unwrap().path(),
        &[
            "modes",
            &scenario("thesis-fig4-2.toml"),
            "--set",
            "elastic.lateral_modes=4",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
}
