//! Parameter studies: a grid (the Cartesian product of listed values) or a random or
//! Latin-hypercube sample of ranges, run by any model through [`crate::run::Runner`],
//! one summary row per case; shards of a study (the cases i ≡ k mod N) and the merge of their
//! part files. Case i is a pure function of the study and i, so shards run anywhere (a Slurm
//! job array, GNU parallel) merge into the file one unsharded run writes, byte for byte.
//!
//! How to use it from the command line: docs/sweeps.md.

use crate::run::{RunSummary, Runner};
use crate::scenario::{Override, Scenario, ScenarioError};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Most cases one study runs (grid product or sample size).
pub const MAX_CASES: usize = 100_000;

/// The columns every row has (after `case` and the parameters): entries of `summary.json`
/// that every model reports, and three derived from the climbers. More with
/// [`Study::columns`] (any numeric key of a model's summary.json, `solver.*` included).
pub const DEFAULT_COLUMNS: [&str; 10] = [
    "residual_libration_rad",
    "post_arrival_max_abs_libration_rad",
    "max_abs_libration_rad",
    "max_abs_libration_in_transit_rad",
    "first_departure_days",
    "last_arrival_days",
    "transit_days",
    "duration_days",
    "solver.steps",
    "solver.rhs_evals",
];

/// Why a study cannot be set up or merged (bad input: the message names the flag).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepError(pub String);

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SweepError {}

fn bad(message: String) -> SweepError {
    SweepError(message)
}

mod design;
mod merge;

pub use design::*;
pub use merge::*;
/// A study: a scenario (its TOML text), overrides for every case, the design and the extra
/// summary columns.
#[derive(Debug, Clone)]
pub struct Study {
    pub scenario_text: String,
    /// Names the scenario in error messages (a path, or "(string)").
    pub origin: String,
    /// `key.path=value` overrides applied to every case, before the case's parameters.
    pub set: Vec<String>,
    pub design: Design,
    /// Columns after [`DEFAULT_COLUMNS`]: numeric keys of summary.json (a dotted path for
    /// nested entries, e.g. `solver.jac_evals`; a model's own keys such as
    /// `max_abs_base_displacement_m` for the rigid model).
    pub columns: Vec<String>,
}

/// One case's failure.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseError {
    /// A requested column is not a numeric entry of the case's summary (bad input).
    Column(String),
    /// The run failed.
    Run(String),
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CaseError::Column(m) | CaseError::Run(m) => f.write_str(m),
        }
    }
}

/// A shard: the cases i with i mod `count` = `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `k/N` (0 ≤ k < N).
    pub fn parse(text: &str) -> Result<Self, SweepError> {
        let shape = || {
            bad(format!(
                "--shard {text}: expected k/N, shard k (counted from 0) of N, e.g. --shard 0/4"
            ))
        };
        let (k, n) = text.split_once('/').ok_or_else(shape)?;
        let (k, n) = match (k.trim().parse::<usize>(), n.trim().parse::<usize>()) {
            (Ok(k), Ok(n)) => (k, n),
            _ => return Err(shape()),
        };
        if n == 0 {
            return Err(bad(format!(
                "--shard {text}: N must be ≥ 1 (the number of shards), found 0"
            )));
        }
        if k >= n {
            return Err(bad(format!(
                "--shard {text}: k must be in [0, {}] (shards are counted from 0 to N − 1), found {k}",
                n - 1
            )));
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether case `i` belongs to this shard.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl Study {
    /// Refuses a `--column` that is a default column, a parameter or given twice: a CSV
    /// header names each column once.
    pub fn check_columns(&self) -> Result<(), SweepError> {
        let keys = self.design.keys();
        for (k, c) in self.columns.iter().enumerate() {
            if DEFAULT_COLUMNS.contains(&c.as_str()) {
                return Err(bad(format!(
                    "--column {c}: a default column, always written (the defaults: {})",
                    DEFAULT_COLUMNS.join(", ")
                )));
            }
            if keys.contains(c) || c == "case" {
                return Err(bad(format!(
                    "--column {c}: already a column of the CSV (case and the --param keys)"
                )));
            }
            if self.columns[..k].contains(c) {
                return Err(bad(format!("--column {c} is given twice")));
            }
        }
        Ok(())
    }

    /// The columns of a row after `case` and the parameters.
    pub fn summary_columns(&self) -> Vec<String> {
        DEFAULT_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .chain(self.columns.iter().cloned())
            .collect()
    }

    /// The CSV header: `case`, the parameter keys, the summary columns.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["case".to_string()];
        h.extend(self.design.keys());
        h.extend(self.summary_columns());
        h
    }

    /// A hash of everything that decides the cases and their columns (scenario text,
    /// overrides, design, columns), in hexadecimal: part files of one study share it.
    pub fn fingerprint(&self) -> String {
        let text = format!(
            "{}\u{0}{}\u{0}{}\u{0}{}",
            self.scenario_text,
            self.set.join("\u{1}"),
            self.design.canonical(),
            self.columns.join("\u{1}")
        );
        format!("{:016x}", fnv1a(text.as_bytes()))
    }

    /// The cases of `shard` (every case without one) as (index, parameter values), in case
    /// order.
    pub fn cases(&self, shard: Option<Shard>) -> Vec<(usize, Vec<String>)> {
        self.design
            .cases()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.is_none_or(|s| s.has(*i)))
            .collect()
    }

    /// Runs the cases of `shard` (every case without one) on `jobs` threads, each validated and
    /// its model built before any runs: the rows in case order, or why not all are there.
    pub fn run(&self, shard: Option<Shard>, jobs: usize) -> Result<Vec<Row>, StudyFailure> {
        let cases = self.cases(shard);
        let scenarios = self.scenarios(&cases).map_err(StudyFailure::Scenario)?;
        let results = run_cases(&scenarios, &self.summary_columns(), jobs);
        rows(cases, results)
    }

    /// The CSV of `rows`: the file an unsharded sweep writes, or with `shard` its part file
    /// (the first line records the study for `sweep merge`).
    pub fn csv(&self, rows: &[Row], shard: Option<Shard>) -> Vec<u8> {
        let fingerprint = self.fingerprint();
        to_csv(
            &self.header(),
            rows,
            shard.map(|s| (fingerprint.as_str(), &self.design, s)),
        )
    }

    /// The scenario of each case in `cases` (index, parameter values), validated and its model
    /// built, before any is run.
    pub fn scenarios(
        &self,
        cases: &[(usize, Vec<String>)],
    ) -> Result<Vec<Scenario>, ScenarioError> {
        let base: Vec<Override> = self
            .set
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<_, _>>()?;
        let keys = self.design.keys();
        cases
            .iter()
            .map(|(_, values)| {
                let mut o = base.clone();
                for (key, v) in keys.iter().zip(values) {
                    o.push(Override::parse(&format!("{key}={v}"))?);
                }
                let s = Scenario::from_toml(&self.scenario_text, &self.origin, &o)?;
                crate::model::build(&s)?;
                Ok(s)
            })
            .collect()
    }
}

/// The value of summary column `name` (a [`DEFAULT_COLUMNS`] entry or a dotted path into
/// summary.json); `null` reads as NaN.
fn column(summary: &RunSummary, json: &serde_json::Value, name: &str) -> Result<f64, CaseError> {
    let first = summary
        .climbers
        .iter()
        .map(|c| c.departure_days)
        .fold(f64::INFINITY, f64::min);
    let last = summary.last_arrival_days.unwrap_or(f64::NAN);
    match name {
        "first_departure_days" => return Ok(if first.is_finite() { first } else { f64::NAN }),
        "transit_days" => return Ok(last - first),
        _ => {}
    }
    let mut v = json;
    for part in name.split('.') {
        v = v.get(part).unwrap_or(&serde_json::Value::Bool(false));
    }
    match v {
        serde_json::Value::Null => Ok(f64::NAN),
        serde_json::Value::Number(x) => Ok(x.as_f64().unwrap_or(f64::NAN)),
        _ => {
            let mut numeric: Vec<String> = Vec::new();
            numeric_keys(json, "", &mut numeric);
            Err(CaseError::Column(format!(
                "--column {name}: not a numeric entry of this model's summary.json (model {}); \
                 numeric entries: {}",
                summary.model,
                numeric.join(", ")
            )))
        }
    }
}

fn numeric_keys(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    if let serde_json::Value::Object(map) = v {
        for (k, x) in map {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match x {
                serde_json::Value::Number(_) | serde_json::Value::Null => out.push(path),
                serde_json::Value::Object(_) => numeric_keys(x, &path, out),
                _ => {}
            }
        }
    }
}

/// Runs one case and reads its row.
pub fn run_case(scenario: &Scenario, columns: &[String]) -> CaseResult {
    let r = Runner::new(scenario)
        .run()
        .map_err(|e| CaseError::Run(e.to_string()))?;
    let json = serde_json::to_value(&r.summary).map_err(|e| CaseError::Run(e.to_string()))?;
    columns
        .iter()
        .map(|c| column(&r.summary, &json, c))
        .collect()
}

/// One case's row or why it failed.
pub type CaseResult = Result<Vec<f64>, CaseError>;

/// Runs every scenario on `jobs` threads; results in the order of `scenarios`.
pub fn run_cases(scenarios: &[Scenario], columns: &[String], jobs: usize) -> Vec<CaseResult> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; scenarios.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, scenarios.len().max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= scenarios.len() {
                    break;
                }
                let row = run_case(&scenarios[i], columns);
                results.lock().expect("no panics while locked")[i] = Some(row);
            });
        }
    });
    results
        .into_inner()
        .expect("threads joined")
        .into_iter()
        .map(|r| r.expect("every case ran"))
        .collect()
}

/// A case's row: index, parameter values, summary values.
pub type Row = (usize, Vec<String>, Vec<f64>);

/// Why a study's rows are not all there.
#[derive(Debug)]
pub enum StudyFailure {
    /// A case's scenario is not valid (bad input), found before any case runs.
    Scenario(ScenarioError),
    /// A requested column is not in the summary (bad input).
    Column(String),
    /// `failed` of `total` cases failed, each (i, "case i (values): error") in case order.
    Runs {
        failed: Vec<(usize, String)>,
        total: usize,
    },
}

/// The failed cases' messages, one a line, in the order given.
pub fn named(failed: &[(usize, String)]) -> String {
    let lines: Vec<&str> = failed.iter().map(|(_, m)| m.as_str()).collect();
    lines.join("\n")
}

/// The rows of `cases` from their results (the order of `cases`), or every failure.
pub fn rows(
    cases: Vec<(usize, Vec<String>)>,
    results: Vec<CaseResult>,
) -> Result<Vec<Row>, StudyFailure> {
    let total = cases.len();
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    for ((i, values), r) in cases.into_iter().zip(results) {
        match r {
            Ok(row) => rows.push((i, values, row)),
            Err(CaseError::Column(m)) => return Err(StudyFailure::Column(m)),
            Err(CaseError::Run(e)) => {
                failed.push((i, format!("case {i} ({}): {e}", values.join(", "))))
            }
        }
    }
    if failed.is_empty() {
        Ok(rows)
    } else {
        Err(StudyFailure::Runs { failed, total })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(p: &[&str]) -> Vec<String> {
        p.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn grid_cases_are_the_product_with_the_last_key_fastest() {
        let d = Design::parse(&params(&["a=1,2", "b=x,y,z"]), None).unwrap();
        let c = d.cases();
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], ["1", "x"]);
        assert_eq!(c[2], ["1", "z"]);
        assert_eq!(c[3], ["2", "x"]);
    }

    #[test]
    fn samples_stay_in_range_and_latin_hypercube_fills_every_stratum() {
        let n = 50;
        let d = Design::parse(
            &params(&["a=2..4", "b=3..=7"]),
            Some((Sampling::LatinHypercube, n, 11)),
        )
        .unwrap();
        let c = d.cases();
        assert_eq!(c, d.cases(), "a pure function of the design");
        let mut strata = vec![0; n];
        for v in &c {
            let a: f64 = v[0].parse().unwrap();
            assert!((2.0..4.0).contains(&a), "{a}");
            strata[((a - 2.0) / 2.0 * n as f64) as usize] += 1;
            let b: i64 = v[1].parse().unwrap();
            assert!((3..=7).contains(&b), "{b}");
        }
        assert!(strata.iter().all(|&k| k == 1), "{strata:?}");
        // Every integer of 3..=7 drawn (10 strata each).
        for k in 3..=7 {
            assert_eq!(c.iter().filter(|v| v[1] == k.to_string()).count(), 10);
        }
        let r = Design::parse(&params(&["a=2..4"]), Some((Sampling::Random, n, 11))).unwrap();
        let other = Design::parse(&params(&["a=2..4"]), Some((Sampling::Random, n, 12))).unwrap();
        assert_ne!(r.cases(), other.cases(), "the seed matters");
        // A part file's record of the design reads back as the design, case for case.
        for design in [&d, &r] {
            let back = Design::from_json(&design.to_json()).unwrap();
            assert_eq!(&back, design);
            assert_eq!(back.cases(), design.cases());
        }
        let g = Design::parse(&params(&["a=1,2", "b=x,y,z"]), None).unwrap();
        assert_eq!(Design::from_json(&g.to_json()), Some(g));
    }

    #[test]
    fn bad_shards_and_ranges_are_refused_with_the_reason() {
        assert!(Shard::parse("1/0").unwrap_err().0.contains("N must be ≥ 1"));
        assert!(Shard::parse("3/3").unwrap_err().0.contains("[0, 2]"));
        assert!(Shard::parse("x").unwrap_err().0.contains("expected k/N"));
        let e = Design::parse(&params(&["a=1,2"]), Some((Sampling::Random, 4, 0))).unwrap_err();
        assert!(e.0.contains("--sample needs a range"), "{e}");
        let e = Design::parse(&params(&["a=1..2"]), None).unwrap_err();
        assert!(e.0.contains("add --sample"), "{e}");
        let e = Design::parse(&params(&["a=2..1"]), Some((Sampling::Random, 4, 0))).unwrap_err();
        assert!(e.0.contains("lo must be < hi"), "{e}");
    }

    #[test]
    fn merge_refuses_missing_duplicate_and_foreign_cases() {
        let mut h: Vec<String> = params(&["case", "a"]);
        h.extend(DEFAULT_COLUMNS.iter().map(|c| c.to_string()));
        let shard = |k| Shard { index: k, count: 2 };
        let design = Design::parse(&params(&["a=1,2"]), None).unwrap();
        let p0 = to_csv(
            &h,
            &[(0, params(&["1"]), vec![1.0; 10])],
            Some(("000000000000000f", &design, shard(0))),
        );
        let p1 = to_csv(
            &h,
            &[(1, params(&["2"]), vec![2.0; 10])],
            Some(("000000000000000f", &design, shard(1))),
        );
        let whole = to_csv(
            &h,
            &[
                (0, params(&["1"]), vec![1.0; 10]),
                (1, params(&["2"]), vec![2.0; 10]),
            ],
            None,
        );
        let part = |n: &str, b: &Vec<u8>| (n.to_string(), b.clone());
        assert_eq!(merge(&[part("b", &p1), part("a", &p0)]).unwrap(), whole);
        let e = merge(&[part("a", &p0)]).unwrap_err();
        assert!(e.0.contains("1 of 2 case(s) missing (1)"), "{e}");
        let e = merge(&[part("a", &p0), part("a2", &p0), part("b", &p1)]).unwrap_err();
        assert!(e.0.contains("case 0 is present twice (a and a2)"), "{e}");
        let foreign = to_csv(
            &h,
            &[(1, params(&["2"]), vec![2.0; 10])],
            Some(("000000000000000a", &design, shard(1))),
        );
        let e = merge(&[part("a", &p0), part("c", &foreign)]).unwrap_err();
        assert!(e.0.contains("another study"), "{e}");
        let e = merge(&[part("w", &whole)]).unwrap_err();
        assert!(e.0.contains("not a sweep part file"), "{e}");
    }

    /// A two-case study's parts (case 0, case 1) with every default column.
    fn two_parts() -> (Vec<u8>, Vec<u8>) {
        let mut h: Vec<String> = params(&["case", "climbers[0].mass_kg"]);
        h.extend(DEFAULT_COLUMNS.iter().map(|c| c.to_string()));
        let row = |v: f64| vec![v; DEFAULT_COLUMNS.len()];
        let shard = |k| Shard { index: k, count: 2 };
        let fp = "0123456789abcdef";
        let design = Design::parse(&params(&["climbers[0].mass_kg=600,700"]), None).unwrap();
        (
            to_csv(
                &h,
                &[(0, params(&["600"]), row(1.0665e4))],
                Some((fp, &design, shard(0))),
            ),
            to_csv(
                &h,
                &[(1, params(&["700"]), row(f64::NAN))],
                Some((fp, &design, shard(1))),
            ),
        )
    }

    #[test]
    fn merge_parses_every_value_by_its_column() {
        let (p0, p1) = two_parts();
        let part = |n: &str, b: &[u8]| (n.to_string(), b.to_vec());
        assert!(merge(&[part("a", &p0), part("b", &p1)]).is_ok());
        // Cut mid-value (`head -c -4`): the last line has no newline.
        let cut = &p1[..p1.len() - 4];
        let e = merge(&[part("a", &p0), part("b", cut)]).unwrap_err();
        assert!(e.0.contains("b: the last line has no newline"), "{e}");
        let text = String::from_utf8(p0.clone()).unwrap();
        for (from, to, needle) in [
            (",1.0665e4\n", ",abc\n", "column 12 (solver.rhs_evals)"),
            (",1.0665e4\n", ",1.066\n", "found \"1.066\""),
            (
                ",1.0665e4,",
                ",1.0665E4,",
                "expected a number as sweep writes it",
            ),
            ("\n0,", "\n00,", "column 1 (case): expected a case index"),
            ("0,600,", "0,,", "column 2 (climbers[0].mass_kg)"),
            (
                ",1.0665e4\n",
                "\n",
                "line 3: 11 field(s), but the header has 12 columns",
            ),
            (
                "cases 2,",
                "cases 99999999999999,",
                "line 1: a study has 1 to 100000 cases",
            ),
            ("case,", "kase,", "line 2: not a sweep part's header"),
            // Parameter values are the study's, exactly: another value, another spelling of
            // the same number or a case of another shard is refused.
            (
                "0,600,",
                "0,abc,",
                "line 3, column 2 (climbers[0].mass_kg): expected case 0's value of the study, \"600\", found \"abc\"",
            ),
            ("0,600,", "0,601,", "found \"601\""),
            ("0,600,", "0,6e2,", "found \"6e2\""),
            ("0,600,", "0,inf,", "found \"inf\""),
            ("\n0,600,", "\n1,700,", "column 1 (case): expected a case of shard 0/2"),
            ("\"params\"", "\"parms\"", "line 1: the study's design is not one"),
        ] {
            let bad = text.replacen(from, to, 1);
            assert_ne!(bad, text, "{from}");
            let e = merge(&[part("a", bad.as_bytes()), part("b", &p1)]).unwrap_err();
            assert!(e.0.contains(needle), "{from} → {to}: {e}");
        }
        let e = merge(&[part("z", &vec![0u8; 1 << 20])]).unwrap_err();
        assert!(e.0.contains("z: not a sweep part file"), "{e}");
        let huge = vec![b'\n'; MAX_PART_BYTES as usize + 1];
        let e = merge(&[part("big", &huge)]).unwrap_err();
        assert!(e.0.contains("larger than the limit of 256 MiB"), "{e}");
    }

    #[test]
    fn columns_are_named_once_and_ranges_name_a_bad_bound() {
        let study = |columns: &[&str]| Study {
            scenario_text: String::new(),
            origin: "t".into(),
            set: Vec::new(),
            design: Design::parse(&params(&["a=1,2"]), None).unwrap(),
            columns: params(columns),
        };
        assert!(study(&["solver.jac_evals"]).check_columns().is_ok());
        let e = study(&["residual_libration_rad"])
            .check_columns()
            .unwrap_err();
        assert!(e.0.contains("a default column"), "{e}");
        let e = study(&["x", "x"]).check_columns().unwrap_err();
        assert!(e.0.contains("given twice"), "{e}");
        let e = study(&["a"]).check_columns().unwrap_err();
        assert!(e.0.contains("already a column"), "{e}");
        let e =
            Design::parse(&params(&["a=nan..400"]), Some((Sampling::Random, 4, 0))).unwrap_err();
        assert!(
            e.0.contains("lower bound must be a finite number, found nan"),
            "{e}"
        );
        let e = Design::parse(&params(&["a=1..x"]), Some((Sampling::Random, 4, 0))).unwrap_err();
        assert!(e.0.contains("upper bound \"x\" is not a number"), "{e}");
    }
}
