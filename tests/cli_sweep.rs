//! `space-elevator sweep` from the command line: grids, samples, every model, shards run by
//! GNU parallel (or `xargs -P`) merged into the unsharded CSV byte for byte, and the bad inputs
//! (exit 2 with the reason, nothing written).

mod common;
use common::bin;

use predicates::prelude::*;
use std::path::{Path, PathBuf};

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

/// Rows of a sweep CSV (header excluded).
fn rows(text: &str) -> Vec<csv::StringRecord> {
    csv::Reader::from_reader(text.as_bytes())
        .records()
        .map(|r| r.unwrap())
        .collect()
}

/// A shortened Fig. 4.2 (10 days, 6 h outputs): cases of a fraction of a second.
const SHORT: [&str; 4] = [
    "--set",
    "run.duration_s=8.64e5",
    "--set",
    "run.output_interval_s=21600",
];

#[test]
fn sweep_runs_the_cartesian_product_in_parallel_like_serial() {
    let dir = tempfile::tempdir().unwrap();
    let (par, ser) = (dir.path().join("par.csv"), dir.path().join("ser.csv"));
    for (out, jobs) in [(&par, "2"), (&ser, "1")] {
        bin()
            .args([
                "sweep",
                "scenarios/thesis-fig4-2.toml",
                "--param",
                "climbers[0].time_ratio=0.001,1.5",
                "--param",
                "climbers[0].speed_km_h=200,280",
                "--jobs",
                jobs,
                "--out",
            ])
            .arg(out)
            .assert()
            .success();
    }
    let a = std::fs::read_to_string(&par).unwrap();
    assert_eq!(a, std::fs::read_to_string(&ser).unwrap());
    assert!(
        a.starts_with("case,climbers[0].time_ratio,climbers[0].speed_km_h,residual_libration_rad,")
    );
    let rows = rows(&a);
    assert_eq!(rows.len(), 4);
    assert_eq!(
        (&rows[1][0], &rows[1][1], &rows[1][2]),
        ("1", "0.001", "280")
    );
    // Fig. 4.4: at 280 km/h the residual at T_R = 1.5 is about 30× lower than at 0.001.
    let res = |r: &csv::StringRecord| r[3].parse::<f64>().unwrap();
    let ratio = res(&rows[1]) / res(&rows[3]);
    assert!(ratio > 25.0 && ratio < 35.0, "ratio {ratio}");
}

#[test]
fn sweep_refuses_repeated_keys_and_zero_jobs_and_writes_nothing_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep.csv");
    let sweep = |extra: &[&str]| {
        let mut c = bin();
        c.args(["sweep", "scenarios/thesis-fig4-2.toml", "--out"])
            .arg(&out)
            .args(extra);
        c
    };
    sweep(&[
        "--param",
        "climbers[0].time_ratio=0.001",
        "--param",
        "climbers[0].time_ratio=1.5",
    ])
    .assert()
    .code(2)
    .stderr(predicate::str::contains(
        "--param climbers[0].time_ratio is given twice",
    ));
    bin()
        .args(["sweep", "scenarios/thesis-fig4-2.toml", "--out"])
        .arg(dir.path())
        .args(["--param", "climbers[0].time_ratio=0.001,1.5"])
        .assert()
        .code(2)
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::contains(
            "is a directory, not a regular file",
        ));
    sweep(&["--param", "climbers[0].time_ratio=0.001", "--jobs", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--jobs must be ≥ 1"));
    let a = sweep(&["--param", "run.max_steps=1,100000", "--jobs", "1"])
        .assert()
        .code(1)
        .stdout(predicate::str::contains("wrote").not());
    let e = stderr_of(&a);
    assert!(e.contains("1 of 2 case(s) failed"), "{e}");
    assert!(e.contains("was not written"), "{e}");
    assert!(
        e.contains("case 0 (1)") && e.contains("CV_TOO_MUCH_WORK"),
        "{e}"
    );
    assert!(!out.exists(), "a partial CSV was written");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn bad_shards_samples_and_columns_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let cases: [(&[&str], &str); 7] = [
        (&["--shard", "3/3"], "k must be in [0, 2]"),
        (&["--shard", "0/0"], "N must be ≥ 1"),
        (&["--shard", "two"], "expected k/N"),
        (
            &["--sample", "4"],
            "--sample needs a range for every parameter",
        ),
        (&["--sample", "0"], "--sample must be in [1, 100000]"),
        (
            &["--column", "no_such_key"],
            "--column no_such_key: not a numeric entry",
        ),
        (&["--param", "run.rtol=1e-6..1e-5"], "add --sample N"),
    ];
    for (extra, needle) in cases {
        bin()
            .args(["sweep", "scenarios/thesis-fig4-2.toml", "--out"])
            .arg(&out)
            .args(SHORT)
            .args(["--param", "climbers[0].speed_km_h=200,280"])
            .args(extra)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
    assert!(!out.exists());
}

/// Runs `line` with `sh -c` (a GNU parallel or xargs command line).
fn shell(line: &str) {
    let status = std::process::Command::new("sh")
        .args(["-c", line])
        .status()
        .unwrap();
    assert!(status.success(), "{line}");
}

fn have(program: &str) -> bool {
    std::process::Command::new("sh")
        .args(["-c", &format!("command -v {program} >/dev/null")])
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn shards_run_by_gnu_parallel_or_xargs_merge_into_the_unsharded_csv_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let exe = assert_cmd::cargo::cargo_bin("space-elevator");
    let d = dir.path().display();
    // A Latin-hypercube sample over a real and an integer range: 7 cases in 3 shards.
    let study = format!(
        "scenarios/thesis-fig4-2.toml --sample 7 --seed 42 \
         --param climbers[0].speed_km_h=150..300 --param climbers[0].mass_kg=300..=800 \
         --column max_abs_base_displacement_m {} --jobs 1",
        SHORT.join(" ")
    );
    let whole = dir.path().join("whole.csv");
    shell(&format!(
        "{} sweep {study} --out {}",
        exe.display(),
        whole.display()
    ));
    let line = if have("parallel") {
        format!(
            "parallel -j 2 {} sweep {study} --shard {{}}/3 --out {d}/part-{{}}.csv ::: 0 1 2",
            exe.display()
        )
    } else {
        // The placeholder cannot occur in a temporary folder's name (a single letter such as
        // K did, now and then, and xargs replaced it there too).
        format!(
            "printf '%s\\n' 0 1 2 | xargs -P 2 -I @SHARD@ {} sweep {study} --shard @SHARD@/3 --out {d}/part-@SHARD@.csv",
            exe.display()
        )
    };
    shell(&line);
    let parts: Vec<PathBuf> = (0..3)
        .map(|k| dir.path().join(format!("part-{k}.csv")))
        .collect();
    let merged = dir.path().join("all.csv");
    bin()
        .args(["sweep", "merge"])
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success()
        .stdout(predicate::str::contains("7 cases from 3 part(s)"));
    let w = std::fs::read(&whole).unwrap();
    assert_eq!(std::fs::read(&merged).unwrap(), w, "merged ≠ unsharded");
    let text = String::from_utf8(w).unwrap();
    let rows = rows(&text);
    assert_eq!(rows.len(), 7);
    for r in &rows {
        let v: f64 = r[1].parse().unwrap();
        let m: i64 = r[2].parse().unwrap();
        assert!(
            (150.0..300.0).contains(&v) && (300..=800).contains(&m),
            "{r:?}"
        );
    }
    // One speed per seventh of the range (Latin hypercube).
    let mut strata: Vec<usize> = rows
        .iter()
        .map(|r| ((r[1].parse::<f64>().unwrap() - 150.0) / 150.0 * 7.0) as usize)
        .collect();
    strata.sort();
    assert_eq!(strata, (0..7).collect::<Vec<_>>());
    // Part 1 holds cases 1 and 4 only, under the study's fingerprint.
    let p1 = std::fs::read_to_string(&parts[1]).unwrap();
    assert!(p1.starts_with("# space-elevator sweep part: grid "), "{p1}");
    let cases: Vec<String> = p1
        .lines()
        .skip(2)
        .map(|l| l.split(',').next().unwrap().into())
        .collect();
    assert_eq!(cases, ["1", "4"]);
    merge_refusals(dir.path(), &parts, &exe);
}

/// Missing, duplicate and foreign parts: exit 2, the reason, nothing written.
fn merge_refusals(dir: &Path, parts: &[PathBuf], exe: &Path) {
    let out = dir.join("refused.csv");
    let merge = |files: &[&PathBuf], needle: &str| {
        bin()
            .args(["sweep", "merge"])
            .args(files)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
        assert!(!out.exists());
    };
    merge(&[&parts[0], &parts[2]], "2 of 7 case(s) missing (1, 4)");
    merge(
        &[&parts[0], &parts[1], &parts[2], &parts[1]],
        "case 1 is present twice",
    );
    let other = dir.join("other.csv");
    shell(&format!(
        "{} sweep scenarios/thesis-fig4-2.toml --sample 7 --seed 43 \
         --param climbers[0].speed_km_h=150..300 --param climbers[0].mass_kg=300..=800 \
         --column max_abs_base_displacement_m {} --shard 1/3 --out {}",
        exe.display(),
        SHORT.join(" "),
        other.display()
    ));
    merge(&[&parts[0], &other, &parts[2]], "is from another study");
    merge(&[&dir.join("whole.csv")], "not a sweep part file");
}

#[test]
fn elastic_scenarios_sweep_too() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("e.csv");
    bin()
        .args([
            "sweep",
            "scenarios/thesis-fig5-5.toml",
            "--set",
            "run.duration_s=1e5",
            "--param",
            "elastic.lateral_modes=3,4",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let rows = rows(&text);
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let steps: f64 = r[10].parse().unwrap();
        assert!(steps > 0.0, "{r:?}");
    }
}

#[test]
fn finite_element_scenarios_sweep_and_shard_too() {
    let dir = tempfile::tempdir().unwrap();
    let common = [
        "scenarios/fem-fig4-2.toml",
        "--set",
        "finite_element.elements=10",
        "--set",
        "run.duration_s=2e5",
        "--param",
        "climbers[0].mass_kg=400..800",
        "--sample",
        "3",
        "--seed",
        "7",
    ];
    let whole = dir.path().join("whole.csv");
    bin()
        .arg("sweep")
        .args(common)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success();
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.path().join(format!("part{k}.csv"));
        bin()
            .arg("sweep")
            .args(common)
            .args(["--shard", &format!("{k}/2"), "--out"])
            .arg(&part)
            .assert()
            .success();
        parts.push(part);
    }
    let merged = dir.path().join("merged.csv");
    bin()
        .args(["sweep", "merge"])
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    let text = std::fs::read_to_string(&whole).unwrap();
    assert_eq!(text, std::fs::read_to_string(&merged).unwrap());
    let rows = rows(&text);
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let mass: f64 = r[1].parse().unwrap();
        assert!((400.0..800.0).contains(&mass), "{r:?}");
        let max_alpha: f64 = r[4].parse().unwrap();
        assert!(max_alpha > 0.0 && max_alpha.is_finite(), "{r:?}");
    }
}
