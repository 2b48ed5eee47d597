//! `space-elevator reproduce`: the whole command once (a few seconds), its numbers against the
//! same runs through the library and against the thesis, its files (SVG parsed as XML with
//! the expected series, PNG signature and size), `--only`, `--force` and bad input.
mod common;
use common::bin;

use predicates::prelude::*;
use serde_json::Value;
use space_elevator::design::DesignReport;
use space_elevator::launch::{lowest_release_altitude_m, parabolic_release_altitude_m};
use space_elevator::run::run_scenario;
use space_elevator::scenario::{Override, Scenario};
use std::path::Path;

/// The figures of every part (file stems).
const FIGURES: [&str; 21] = [
    "fig2-1",
    "fig2-3",
    "fig2-4",
    "stability",
    "fig4-2",
    "fig4-3",
    "fig4-4",
    "fig4-5",
    "fig4-6",
    "table5-2",
    "table5-3",
    "fig5-4",
    "fig5-5",
    "fig5-6",
    "lateral-displacement",
    "fig6-1",
    "fig6-2",
    "fig6-3",
    "fig6-4",
    "fig6-5",
    "work-precision",
];

/// The report's quantity named `name` (exactly one).
fn quantity<'a>(report: &'a Value, name: &str) -> &'a Value {
    let found: Vec<&Value> = report["items"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|i| i["quantities"].as_array().unwrap())
        .filter(|q| q["name"] == name)
        .collect();
    assert_eq!(found.len(), 1, "one quantity named {name:?}");
    found[0]
}

fn value(report: &Value, name: &str) -> f64 {
    quantity(report, name)["value"].as_f64().unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

fn load(path: &str, set: &[Override]) -> Scenario {
    Scenario::load(Path::new(path), set).unwrap()
}

/// Whether a quantity satisfies its check, recomputed here from the thesis value and the
/// tolerance (not read from the report's own verdict).
fn satisfies(q: &Value) -> Option<bool> {
    let v = q["value"].as_f64().unwrap();
    let t = q["thesis_value"].as_f64();
    let c = &q["check"];
    let x = c["value"].as_f64();
    match (c["kind"].as_str().unwrap(), t, x) {
        ("relative", Some(t), Some(f)) => Some((v - t).abs() <= f * t.abs()),
        ("absolute", Some(t), Some(a)) => Some((v - t).abs() <= a),
        ("below", _, Some(x)) => Some(v < x),
        ("above", _, Some(x)) => Some(v > x),
        ("none", _, _) => None,
        other => panic!("unexpected check {other:?} in {q}"),
    }
}

/// Series drawn in an SVG written by the plots here: polylines through more than two points
/// (grid lines, axes and legend samples have two).
fn svg_series(svg: &str) -> (roxmltree::Document<'_>, usize) {
    let doc = roxmltree::Document::parse(svg).expect("the SVG parses as XML");
    let n = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .count()
                > 2
        })
        .count();
    (doc, n)
}

fn svg_texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

#[test]
fn reproduce_regenerates_every_item_and_its_numbers_match_the_library_and_the_thesis() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("thesis");
    let a = bin()
        .args(["reproduce", "--png", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    // One progress line per item.
    assert_eq!(
        stderr
            .lines()
            .filter(|l| l.trim_start().starts_with('['))
            .count(),
        15,
        "{stderr}"
    );
    // The set: every figure as SVG and PNG, the two reports, nothing else (no temporary folder
    // left beside it).
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected: Vec<String> = FIGURES
        .iter()
        .flat_map(|f| [format!("{f}.svg"), format!("{f}.png")])
        .chain(["report.md".into(), "report.json".into()])
        .collect();
    expected.sort();
    assert_eq!(names, expected);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);

    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let quantities: Vec<&Value> = report["items"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|i| i["quantities"].as_array().unwrap())
        .collect();
    assert!(quantities.len() >= 60, "{}", quantities.len());
    let mut seen = std::collections::HashSet::new();
    for q in &quantities {
        assert!(
            seen.insert(q["name"].as_str().unwrap()),
            "two quantities named {}",
            q["name"]
        );
    }
    // Against the thesis, within each quantity's stated tolerance; the verdict the report
    // prints is the one recomputed here.
    let mut compared = 0;
    for q in &quantities {
        let ok = satisfies(q);
        assert_eq!(q["agrees"].as_bool(), ok, "{q}");
        if let Some(ok) = ok {
            assert!(ok, "disagrees with the thesis: {q}");
            compared += 1;
        }
        assert!(q["command"]
            .as_str()
            .unwrap()
            .starts_with("space-elevator "));
        assert!(q["value"].as_f64().unwrap().is_finite(), "{q}");
    }
    assert!(compared >= 45, "{compared}");
    // Every quantity whose check is `none` says why, unless the thesis gives no number.
    for q in &quantities {
        if q["check"]["kind"] == "none" && q["thesis_value"].is_number() {
            assert!(!q["note"].as_str().unwrap().is_empty(), "{q}");
        }
    }

    // Against the same runs through the library.
    let base = load("scenarios/thesis-baseline.toml", &[]);
    let d = DesignReport::new(base.earth, base.ribbon, base.operations).unwrap();
    assert!(close(
        value(&report, "ribbon mass, Eq. (2.25)"),
        d.ribbon_mass_kg / 1e3,
        1e-12
    ));
    assert!(close(
        value(&report, "self-balanced L, Eq. (2.3)"),
        d.self_balanced_length_m / 1e3,
        1e-12
    ));
    let r = run_scenario(&load("scenarios/thesis-fig4-2.toml", &[]), &mut |_| {}).unwrap();
    let fig42 = r.summary.residual_libration_rad.unwrap() * 1e3;
    assert!(close(
        value(&report, "residual libration, Eq. (4.23)"),
        fig42,
        1e-9
    ));
    let sweep = |tr: f64| {
        let s = load(
            "scenarios/thesis-fig4-2.toml",
            &[
                Override::number("climbers[0].time_ratio", tr),
                Override::number("run.duration_s", 3.5e6),
            ],
        );
        run_scenario(&s, &mut |_| {})
            .unwrap()
            .summary
            .residual_libration_rad
            .unwrap()
    };
    assert!(close(
        value(&report, "residual ratio, T_R = 0.001 over T_R = 1.5"),
        sweep(0.001) / sweep(1.5),
        1e-9
    ));
    let e = run_scenario(&load("scenarios/thesis-fig5-5.toml", &[]), &mut |_| {}).unwrap();
    assert!(close(
        value(&report, "residual libration, elastic"),
        e.summary.residual_libration_rad.unwrap() * 1e3,
        1e-9
    ));
    assert!(close(
        value(&report, "parabolic release altitude"),
        parabolic_release_altitude_m(&base.earth) / 1e3,
        1e-12
    ));
    assert!(close(
        value(&report, "lowest release, perigee 100 km"),
        lowest_release_altitude_m(&base.earth, 100e3) / 1e3,
        1e-12
    ));
    // Table 5.2 against the `modes` command's own table.
    let m = bin()
        .args([
            "modes",
            "scenarios/thesis-fig5-5.toml",
            "--convergence",
            "--json",
        ])
        .assert()
        .success();
    let modes: Value = serde_json::from_slice(&m.get_output().stdout).unwrap();
    for row in modes["table_5_2_monomials"].as_array().unwrap() {
        let n = row[0].as_u64().unwrap();
        if (3..=5).contains(&n) {
            for (k, f) in row[1][0].as_array().unwrap().iter().enumerate() {
                let name = format!("N = {n}, mode {}", k + 1);
                assert!(
                    close(value(&report, &name), f.as_f64().unwrap(), 1e-12),
                    "{name}"
                );
            }
        }
    }
    // The README's "here" column, to its printed digits.
    for (name, readme, digits) in [
        ("self-balanced L, Eq. (2.3)", 144_200.2, 0.05),
        ("residual libration, Eq. (4.23)", 0.8090, 5e-5),
        ("residual libration, elastic", 0.733, 5e-4),
        ("parabolic release altitude", 46_842.0, 0.5),
        ("lowest release, perigee 100 km", 23_555.0, 0.5),
        ("coefficient of Eq. (4.43)", 3.42e-5, 5e-8),
        ("mode 99", 225.84, 5e-3),
    ] {
        let v = value(&report, name);
        assert!(
            (v - readme).abs() <= digits,
            "{name}: {v} against the README's {readme}"
        );
    }

    // report.md: every item's command, every figure linked, every quantity's row.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for f in FIGURES {
        assert!(md.contains(&format!("]({f}.svg)")), "{f}");
    }
    for it in report["items"].as_array().unwrap() {
        assert!(md.contains(it["command"].as_str().unwrap()));
    }
    let rows = md
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| figure") && !l.starts_with("| ---"))
        .count();
    assert_eq!(rows, quantities.len());

    // Figures: XML with the expected series; PNG of the SVG's size.
    let expect: [(&str, usize, &[&str]); 5] = [
        (
            "fig4-2",
            6,
            &[
                "climber 0",
                "numerical α",
                "envelope (min)",
                "closed form, Eq. (4.24)",
                "base",
            ],
        ),
        ("fig4-6", 2, &["numerical |α|", "closed form, Eq. (4.42)"]),
        (
            "work-precision",
            8,
            &[
                "bdf",
                "bdf-dq",
                "bdf2-sld",
                "adams",
                "erk-dp",
                "erk-default",
                "ARKODE_ESDIRK547L2SA2_7_4_5",
                "ARKODE_TRBDF2_3_3_2",
            ],
        ),
        ("lateral-displacement", 5, &["t = 2.0 d", "t = 16.0 d"]),
        ("fig6-4", 2, &["opposite apsis", "at release"]),
    ];
    for (stem, series, labels) in expect {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        let (doc, n) = svg_series(&svg);
        assert_eq!(n, series, "{stem}");
        let texts = svg_texts(&doc);
        for l in labels {
            assert!(
                texts.iter().any(|t| t == l),
                "{stem}: no legend {l:?} in {texts:?}"
            );
        }
    }
    for stem in FIGURES {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        let (doc, n) = svg_series(&svg);
        assert!(n >= 1, "{stem} draws no series");
        let root = doc.root_element();
        let size = |a: &str| root.attribute(a).unwrap().parse::<u32>().unwrap();
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}");
        assert_eq!(&png[12..16], b"IHDR");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!(
            (be(&png[16..20]), be(&png[20..24])),
            (size("width"), size("height")),
            "{stem}"
        );
    }
}

#[test]
fn reproduce_only_writes_the_parts_asked_and_replaces_a_folder_only_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    bin()
        .args(["reproduce", "--only", "ch2", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("ch2-design"));
    let list = |p: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        list(&out),
        [
            "fig2-1.svg",
            "fig2-3.svg",
            "fig2-4.svg",
            "report.json",
            "report.md"
        ]
    );
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["parts"], serde_json::json!(["ch2"]));
    // A non-empty folder is refused before anything is computed, and left as it was.
    bin()
        .args(["reproduce", "--only", "ch6", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not empty").and(predicate::str::contains("--force")));
    assert!(out.join("fig2-1.svg").exists());
    // --force replaces the set whole: the old part's files are gone.
    std::fs::write(out.join("stray.txt"), "x").unwrap();
    bin()
        .args(["reproduce", "--only", "ch6", "--force", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert_eq!(
        list(&out),
        [
            "fig6-1.svg",
            "fig6-2.svg",
            "fig6-3.svg",
            "fig6-4.svg",
            "fig6-5.svg",
            "report.json",
            "report.md"
        ]
    );
    assert_eq!(list(dir.path()), ["o"], "no temporary folder left behind");
}

#[test]
fn reproduce_refuses_bad_input_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    bin()
        .args(["reproduce", "--only", "ch3", "--out"])
        .arg(dir.path().join("a"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("--only")
                .and(predicate::str::contains("ch2, ch4, ch5, ch6, bench")),
        );
    bin()
        .args(["reproduce", "--only", "ch2", "--out"])
        .arg(&file)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("is not a folder"));
    bin()
        .args(["reproduce", "--jobs", "0", "--out"])
        .arg(dir.path().join("b"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--jobs"));
    bin().args(["reproduce"]).assert().code(2);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
