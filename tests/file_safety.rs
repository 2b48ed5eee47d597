//! Output files under faults (issue 20, items 1–4 and 9): a stderr that cannot be written,
//! SIGINT/SIGTERM at random points of the write phase, two runs into one folder, stale files
//! of an earlier run, and releases at low altitude on every model.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_space-elevator"))
}

fn sets(list: &[&str]) -> Vec<String> {
    list.iter()
        .flat_map(|s| ["--set".into(), s.to_string()])
        .collect()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The hidden files a writer leaves only while it runs: temporary files and folders, the
/// old folder of a replacement, lock files.
fn temporaries(dirs: &[&Path]) -> Vec<String> {
    dirs.iter()
        .flat_map(|d| names(d))
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// A folder's files by name; manifest.json without its command line (which names the
/// folder), so that two folders written by the same arguments compare equal.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    names(dir)
        .into_iter()
        .map(|n| {
            let mut bytes = std::fs::read(dir.join(&n)).unwrap();
            if n == "manifest.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                v["command_line"] = serde_json::Value::Null;
                bytes = serde_json::to_vec(&v).unwrap();
            }
            (n, bytes)
        })
        .collect()
}

fn dev_full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

/// Item 1: with stderr on /dev/full every command does and exits as without it.
#[test]
fn a_stderr_that_cannot_be_written_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "run",
            vec!["run".into(), "scenarios/thesis-fig4-2.toml".into()],
        ),
        (
            "bench",
            [
                "bench",
                "scenarios/bench/rigid-fig4-2.toml",
                "--rtol",
                "1e-5",
                "--methods",
                "bdf",
                "--repeat",
                "1",
                "--reference-rtol",
                "1e-8",
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "reproduce",
            ["reproduce", "--only", "ch2"].map(String::from).to_vec(),
        ),
    ];
    for (name, args) in cases {
        let (a, b) = (d.join(format!("{name}-a")), d.join(format!("{name}-b")));
        let plain = bin().args(&args).arg("--out").arg(&a).output().unwrap();
        assert!(
            !plain.stderr.is_empty(),
            "{name} writes on stderr (the case tested)"
        );
        let full = bin()
            .args(&args)
            .arg("--out")
            .arg(&b)
            .stderr(dev_full())
            .output()
            .unwrap();
        assert_eq!(full.status.code(), plain.status.code(), "{name}");
        assert_eq!(full.status.code(), Some(0), "{name}");
        assert_eq!(names(&a), names(&b), "{name}");
        assert!(!names(&b).is_empty(), "{name}");
    }
    let plain = bin()
        .args(["design", "--length-km", "-1"])
        .output()
        .unwrap();
    let full = bin()
        .args(["design", "--length-km", "-1"])
        .stderr(dev_full())
        .output()
        .unwrap();
    assert_eq!(plain.status.code(), Some(2));
    assert_eq!(full.status.code(), Some(2));
}

/// The warnings of a command-line method that clears the file's keys went to `eprintln!`,
/// which panicked (exit 101) on a stderr that cannot be written; they go through the one
/// tolerant writer now (and clippy's print_stderr lint keeps it so).
#[test]
fn a_command_line_methods_warnings_on_a_full_stderr_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "run",
        "scenarios/fem-fig4-2.toml",
        "--method",
        "erk-dp",
        "--set",
        "finite_element.elements=20",
        "--set",
        "run.duration_s=3600",
        "--out",
    ];
    let plain = bin().args(args).arg(dir.path().join("a")).output().unwrap();
    assert!(String::from_utf8_lossy(&plain.stderr).contains("cleared"));
    let full = bin()
        .args(args)
        .arg(dir.path().join("b"))
        .stderr(dev_full())
        .output()
        .unwrap();
    assert_eq!(plain.status.code(), Some(0));
    assert_eq!(full.status.code(), Some(0));
    assert_eq!(names(&dir.path().join("a")), names(&dir.path().join("b")));
}

/// A stdout that cannot be written fails the command (exit 1, the reason on stderr), `--help`
/// and `--version` too (they exited 0 with nothing printed); a usage error stays exit 2.
#[test]
fn a_stdout_that_cannot_be_written_fails_every_command_with_exit_1() {
    for args in [
        vec!["--help"],
        vec!["--version"],
        vec!["run", "--help"],
        vec!["design"],
        vec!["stability", "scenarios/thesis-fig4-2.toml"],
    ] {
        let out = bin().args(&args).stdout(dev_full()).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("cannot write to stdout"), "{args:?}: {err}");
        let ok = bin().args(&args).output().unwrap();
        assert_eq!(ok.status.code(), Some(0), "{args:?}");
        assert!(!ok.stdout.is_empty(), "{args:?}");
    }
    let usage = bin()
        .args(["run", "--no-such-flag"])
        .stdout(dev_full())
        .stderr(dev_full())
        .output()
        .unwrap();
    assert_eq!(usage.status.code(), Some(2));
}

/// A small deterministic generator (xorshift64*) for the delays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// The finite-element run whose write phase the signals hit: 200 elements, 1 day, an output
/// row every 60 s (tension.csv is 1,441 rows of 201 values), with snapshots (9 files).
fn fem_args(mass_kg: u32, out: &Path) -> Vec<String> {
    let mut a = vec!["run".to_string(), "scenarios/fem-fig4-2.toml".into()];
    a.extend(sets(&[
        "finite_element.elements=200",
        "run.duration_s=86400",
        "run.output_interval_s=60",
        &format!("climbers[0].mass_kg={mass_kg}"),
    ]));
    a.push("--out".into());
    a.push(out.display().to_string());
    a
}

fn send(signal: &str, pid: u32) {
    let _ = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status();
}

/// Item 2: SIGINT or SIGTERM at random points of the write phase (from the moment the first
/// temporary file appears) leaves nothing temporary, and the folder holds either the
/// previous set intact or the new one whole; the exit code is 130/143 (0 when the run had
/// ended first).
#[test]
fn signals_in_the_write_phase_leave_the_previous_set_or_the_new_one_whole() {
    let dir = tempfile::tempdir().unwrap();
    let (out, r1, r2) = (
        dir.path().join("out"),
        dir.path().join("r1"),
        dir.path().join("r2"),
    );
    let masses = [700, 800];
    let mut reference = Vec::new();
    for (m, r) in masses.iter().zip([&r1, &r2]) {
        let s = bin()
            .args(fem_args(*m, r))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert!(s.success());
        reference.push(contents(r));
    }
    assert_ne!(reference[0], reference[1]);
    // The first set, and how long its write phase lasts here (from the first temporary file
    // to the exit): the signals fall at uniformly random points of that span, whatever the
    // machine's speed.
    let mut child = bin()
        .args(fem_args(masses[0], &out))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while !names(&out).iter().any(|n| n.contains(".tmp-")) && child.try_wait().unwrap().is_none() {
        std::thread::sleep(Duration::from_micros(200));
    }
    let write_started = Instant::now();
    assert!(child.wait().unwrap().success());
    let write_us = (write_started.elapsed().as_micros() as u64).max(1_000);
    let mut current = 0;
    let mut rng = Rng(0x5eed_1234_abcd_0042);
    let (mut interrupted, mut finished) = (0, 0);
    let started = Instant::now();
    // At least 50 signals inside the write phase; a run that ends first does not count (at
    // most 150 tries in all).
    let (wanted, most) = (50, 150);
    let mut tries = 0;
    while interrupted < wanted && tries < most {
        let k = tries;
        tries += 1;
        let next = 1 - current;
        let mut child = bin()
            .args(fem_args(masses[next], &out))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Until the write phase begins (a temporary file appears) or the run ends.
        let t0 = Instant::now();
        while !names(&out).iter().any(|n| n.contains(".tmp-"))
            && child.try_wait().unwrap().is_none()
            && t0.elapsed() < Duration::from_secs(30)
        {
            std::thread::sleep(Duration::from_micros(200));
        }
        std::thread::sleep(Duration::from_micros(rng.below(write_us * 9 / 10)));
        let (signal, code) = if k % 2 == 0 {
            ("-INT", 130)
        } else {
            ("-TERM", 143)
        };
        send(signal, child.id());
        let status = child.wait().unwrap();
        match status.code() {
            Some(0) => finished += 1,
            Some(c) if c == code => interrupted += 1,
            other => panic!("try {k}: exit {other:?} after {signal}"),
        }
        assert_eq!(
            temporaries(&[&out, dir.path()]),
            Vec::<String>::new(),
            "try {k}"
        );
        let now = contents(&out);
        if now == reference[next] {
            current = next;
        } else {
            assert!(
                now == reference[current],
                "try {k}: the folder is neither the previous set nor the new one: {:?}",
                now.keys().collect::<Vec<_>>()
            );
        }
    }
    eprintln!(
        "{tries} tries in {:.1} s: {interrupted} interrupted, {finished} finished first",
        started.elapsed().as_secs_f64()
    );
    assert!(
        interrupted >= wanted,
        "{interrupted} of {tries} tries fell inside the write phase"
    );
}

fn rigid_args(mass_kg: u32, out: &Path) -> Vec<String> {
    let mut a = vec!["run".to_string(), "scenarios/thesis-fig4-2.toml".into()];
    a.extend(sets(&[
        "run.output_interval_s=60",
        &format!("climbers[0].mass_kg={mass_kg}"),
    ]));
    a.push("--out".into());
    a.push(out.display().to_string());
    a
}

/// Item 3: two runs started together into one folder leave one whole set (each waits for the
/// other's write); a folder whose lock another process holds is refused with exit 2 naming
/// the holder, and left as it was.
#[test]
fn two_runs_into_one_folder_never_mix_and_a_held_folder_names_its_holder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let masses = [600, 700];
    let reference: Vec<_> = masses
        .iter()
        .map(|m| {
            let r = dir.path().join(format!("r{m}"));
            assert!(bin()
                .args(rigid_args(*m, &r))
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .unwrap()
                .success());
            contents(&r)
        })
        .collect();
    for k in 0..6 {
        let children: Vec<_> = masses
            .iter()
            .map(|m| {
                bin()
                    .args(rigid_args(*m, &out))
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for mut c in children {
            assert_eq!(c.wait().unwrap().code(), Some(0), "try {k}");
        }
        let now = contents(&out);
        assert!(
            now == reference[0] || now == reference[1],
            "try {k}: a mixed set"
        );
        assert_eq!(temporaries(&[&out, dir.path()]), Vec::<String>::new());
    }
    // A lock held by another process (this test) on the folder's lock file.
    let held = dir.path().join("held");
    std::fs::create_dir(&held).unwrap();
    let lock_path = std::fs::canonicalize(dir.path())
        .unwrap()
        .join(".held.lock");
    let mut lock = std::fs::File::create(&lock_path).unwrap();
    lock.lock().unwrap();
    use std::io::Write;
    writeln!(lock, "process 4242 (a test)").unwrap();
    let o = bin().args(rigid_args(600, &held)).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("process 4242 (a test)") && err.contains("being written"),
        "{err}"
    );
    assert_eq!(names(&held), Vec::<String>::new());
    drop(lock);
    std::fs::remove_file(&lock_path).unwrap();
}

/// Item 3 for `reproduce`: two runs without --force into one absent folder: one writes it,
/// the other is refused (exit 2, not empty) without replacing it.
#[test]
fn two_reproduce_runs_without_force_never_replace_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let children: Vec<_> = (0..2)
        .map(|_| {
            bin()
                .args(["reproduce", "--only", "ch2", "--out"])
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut codes: Vec<Option<i32>> = Vec::new();
    for c in children {
        let o = c.wait_with_output().unwrap();
        if o.status.code() == Some(2) {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(err.contains("not empty"), "{err}");
        }
        codes.push(o.status.code());
    }
    codes.sort();
    assert_eq!(codes, [Some(0), Some(2)]);
    assert_eq!(
        names(&out),
        [
            "fig2-1.svg",
            "fig2-3.svg",
            "fig2-4.svg",
            "report.json",
            "report.md"
        ]
    );
    assert_eq!(names(dir.path()), ["o"], "nothing temporary");
}

/// Item 4: a rigid run after a finite-element one into the same folder removes the
/// finite-element files; a rerun without snapshots removes the old shapes.
#[test]
fn files_of_an_earlier_run_that_the_new_set_does_not_write_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    let fem = |snapshots: &str| -> PathBuf {
        let mut a = vec!["run".to_string(), "scenarios/fem-fig4-2.toml".into()];
        a.extend(sets(&[
            "finite_element.elements=20",
            "run.duration_s=86400",
            &format!("finite_element.snapshots={snapshots}"),
        ]));
        let o = bin().args(&a).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.clone()
    };
    fem("4");
    let all = names(&out);
    for f in ["tension.csv", "shapes.csv", "shapes.svg"] {
        assert!(all.contains(&f.to_string()), "{all:?}");
    }
    fem("0");
    let now = names(&out);
    assert!(
        !now.iter().any(|n| n.starts_with("shapes")),
        "old snapshots removed: {now:?}"
    );
    assert!(now.contains(&"tension.csv".to_string()));
    let o = bin()
        .args(["run", "scenarios/thesis-fig4-2.toml", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        names(&out),
        [
            "manifest.json",
            "plot.svg",
            "summary.json",
            "timeseries.csv"
        ]
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("removed") && err.contains("tension.csv"),
        "{err}"
    );
    // A file the manifest never listed is the user's: kept.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    fem("0");
    assert!(out.join("notes.txt").exists());
    assert_eq!(temporaries(&[&out, dir.path()]), Vec::<String>::new());
}

/// Item 9: a release triggered at 100 m, 1 km, 5 km and 10 km happens on every model and
/// with CVODE and ARKODE (the altitude root is exactly zero over an interval there, which
/// SUNDIALS refused), at the altitude asked.
#[test]
fn releases_at_low_altitude_happen_on_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let fem = dir.path().join("fem-release.toml");
    let text = std::fs::read_to_string("scenarios/fem-fig4-2.toml").unwrap();
    std::fs::write(
        &fem,
        format!("{text}\n[[releases]]\nclimber = 0\ntrigger = \"altitude\"\naltitude_m = 1.0\n"),
    )
    .unwrap();
    let fem = fem.display().to_string();
    let rigid = "scenarios/release-at-geo.toml".to_string();
    let cases: [(&str, &String, &[&str]); 5] = [
        ("rigid bdf", &rigid, &[]),
        ("rigid erk-dp", &rigid, &["run.method=erk-dp"]),
        (
            "rigid esdirk",
            &rigid,
            &["run.method=ARKODE_ESDIRK547L2SA2_7_4_5"],
        ),
        ("elastic", &rigid, &["model=elastic"]),
        ("finite-element", &fem, &["finite_element.elements=20"]),
    ];
    for (name, scenario, extra) in cases {
        for altitude in [100.0, 1e3, 5e3, 1e4] {
            let out = dir.path().join("out");
            let mut keys = vec![
                "releases[0].trigger=altitude".to_string(),
                "releases[0].time_s=0".into(),
                format!("releases[0].altitude_m={altitude}"),
                "run.duration_s=20000".into(),
            ];
            keys.extend(extra.iter().map(|s| s.to_string()));
            let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
            let o = bin()
                .arg("run")
                .arg(scenario)
                .args(sets(&keys))
                .args(["--json", "--out"])
                .arg(&out)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{name} at {altitude} m: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let releases = summary["releases"].as_array().unwrap();
            assert_eq!(releases.len(), 1, "{name} at {altitude} m");
            let got = releases[0]["altitude_m"].as_f64().unwrap();
            assert!(
                (got - altitude).abs() < 1e-3,
                "{name}: released at {got} m, asked {altitude} m"
            );
        }
    }
}

/// Item 2 for `reproduce --png --force`: SIGINT/SIGTERM at random points leave no temporary
/// or old folder beside --out, and --out holds the previous report or the new one whole.
#[test]
fn signals_during_reproduce_leave_no_temporary_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let run = |force: bool| {
        let mut c = bin();
        c.args([
            "reproduce",
            "--only",
            "ch2",
            "--png",
            "--jobs",
            "1",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        if force {
            c.arg("--force");
        }
        c
    };
    let t0 = Instant::now();
    assert!(run(false).status().unwrap().success());
    let whole = names(&out);
    let full = t0.elapsed();
    assert!(whole.contains(&"fig2-1.png".to_string()), "{whole:?}");
    let mut rng = Rng(0x0dd_ba11_cafe_f00d);
    for k in 0..12 {
        let mut child = run(true).spawn().unwrap();
        let delay = rng.below(full.as_micros() as u64 * 6 / 5);
        std::thread::sleep(Duration::from_micros(delay));
        let (signal, code) = if k % 2 == 0 {
            ("-INT", 130)
        } else {
            ("-TERM", 143)
        };
        send(signal, child.id());
        let status = child.wait().unwrap();
        // A signal that lands before the process has installed its handlers (the first
        // milliseconds, before anything is written) ends it by the signal's default action.
        let killed_at_start = {
            use std::os::unix::process::ExitStatusExt;
            matches!(status.signal(), Some(2) | Some(15))
        };
        assert!(
            matches!(status.code(), Some(0)) || status.code() == Some(code) || killed_at_start,
            "try {k}: {status:?}"
        );
        assert_eq!(names(dir.path()), ["o"], "try {k}: nothing beside --out");
        assert_eq!(names(&out), whole, "try {k}: the report whole");
    }
}
