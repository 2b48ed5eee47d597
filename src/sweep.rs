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

/// How a sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Independent uniform draws.
    Random,
    /// One draw in each of N equal strata of every range, the strata shuffled per parameter.
    LatinHypercube,
}

/// A sampled parameter: real values uniform in [lo, hi) (`key=lo..hi`), or integers uniform
/// in lo..=hi (`key=lo..=hi`, integer bounds).
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
    pub integer: bool,
}

/// The cases of a study.
#[derive(Debug, Clone, PartialEq)]
pub enum Design {
    /// (key, values as written): the Cartesian product, the last key varying fastest.
    Grid(Vec<(String, Vec<String>)>),
    Sample {
        sampling: Sampling,
        n: usize,
        seed: u64,
        ranges: Vec<Range>,
    },
}

impl Design {
    /// The design from `--param` texts: `key=v1,v2,…` for a grid (`sample` None), `key=lo..hi`
    /// or `key=lo..=hi` for a sample of `sample = Some((sampling, n, seed))`.
    pub fn parse(
        params: &[String],
        sample: Option<(Sampling, usize, u64)>,
    ) -> Result<Self, SweepError> {
        if params.is_empty() {
            return Err(bad(
                "--param: give at least one parameter (key=v1,v2,… for a grid, key=lo..hi with --sample)".into(),
            ));
        }
        let mut keys: Vec<String> = Vec::new();
        let mut pairs = Vec::new();
        for p in params {
            let (key, values) = p.split_once('=').ok_or_else(|| {
                bad(format!(
                    "--param {p}: expected key.path=v1,v2,… (or key.path=lo..hi with --sample)"
                ))
            })?;
            let key = key.trim().to_string();
            if key.is_empty() {
                return Err(bad(format!("--param {p}: empty key")));
            }
            if keys.contains(&key) {
                return Err(bad(format!(
                    "--param {key} is given twice: give each key once, with all its values \
                     (--param {key}=v1,v2,…)"
                )));
            }
            keys.push(key.clone());
            pairs.push((key, values.trim().to_string()));
        }
        match sample {
            None => {
                let mut axes = Vec::new();
                for (key, values) in pairs {
                    if values.contains("..") {
                        return Err(bad(format!(
                            "--param {key}={values}: a range is sampled, not listed: add --sample N \
                             (and --seed S), or list values key=v1,v2,…"
                        )));
                    }
                    let values: Vec<String> =
                        values.split(',').map(|v| v.trim().to_string()).collect();
                    if values.iter().any(String::is_empty) {
                        return Err(bad(format!("--param {key}: empty value")));
                    }
                    axes.push((key, values));
                }
                let n = axes
                    .iter()
                    .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
                    .filter(|&n| n <= MAX_CASES);
                if n.is_none() {
                    return Err(bad(format!(
                        "--param: the product of the value counts ({}) exceeds {MAX_CASES} cases",
                        axes.iter()
                            .map(|(_, v)| v.len().to_string())
                            .collect::<Vec<_>>()
                            .join(" × ")
                    )));
                }
                Ok(Design::Grid(axes))
            }
            Some((sampling, n, seed)) => {
                if !(1..=MAX_CASES).contains(&n) {
                    return Err(bad(format!(
                        "--sample must be in [1, {MAX_CASES}] (cases), found {n}"
                    )));
                }
                let ranges = pairs
                    .into_iter()
                    .map(|(key, text)| parse_range(&key, &text))
                    .collect::<Result<_, _>>()?;
                Ok(Design::Sample {
                    sampling,
                    n,
                    seed,
                    ranges,
                })
            }
        }
    }

    /// The parameter keys, in column order.
    pub fn keys(&self) -> Vec<String> {
        match self {
            Design::Grid(axes) => axes.iter().map(|(k, _)| k.clone()).collect(),
            Design::Sample { ranges, .. } => ranges.iter().map(|r| r.key.clone()).collect(),
        }
    }

    /// Number of cases.
    pub fn len(&self) -> usize {
        match self {
            Design::Grid(axes) => axes.iter().map(|(_, v)| v.len()).product(),
            Design::Sample { n, .. } => *n,
        }
    }

    /// Whether the design has no case (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every case's parameter values as override literals, case i at index i: a pure function
    /// of the design (and, for a sample, its seed).
    pub fn cases(&self) -> Vec<Vec<String>> {
        self.cases_at(&(0..self.len()).collect::<Vec<_>>())
    }

    /// The parameter values of the cases `indices` (each below [`Design::len`]), as
    /// [`Design::cases`] has them.
    pub fn cases_at(&self, indices: &[usize]) -> Vec<Vec<String>> {
        match self {
            Design::Grid(axes) => indices
                .iter()
                .map(|&i| {
                    let mut rest = i;
                    let mut values = vec![String::new(); axes.len()];
                    for (j, (_, v)) in axes.iter().enumerate().rev() {
                        values[j] = v[rest % v.len()].clone();
                        rest /= v.len();
                    }
                    values
                })
                .collect(),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => {
                let strata: Vec<Vec<usize>> = match sampling {
                    Sampling::Random => Vec::new(),
                    Sampling::LatinHypercube => (0..ranges.len())
                        .map(|j| permutation(*n, mix(*seed, u64::MAX, j as u64)))
                        .collect(),
                };
                indices
                    .iter()
                    .map(|&i| {
                        ranges
                            .iter()
                            .enumerate()
                            .map(|(j, r)| {
                                let u = unit(mix(*seed, i as u64, j as u64));
                                let x = match sampling {
                                    Sampling::Random => u,
                                    Sampling::LatinHypercube => {
                                        (strata[j][i] as f64 + u) / *n as f64
                                    }
                                };
                                r.value(x)
                            })
                            .collect()
                    })
                    .collect()
            }
        }
    }

    /// The design as `--param` texts and the sample (sampling, n, seed), which
    /// [`Design::parse`] reads back into this design: real bounds as `{:e}` writes them (the
    /// shortest text that reads back as the same number).
    fn params(&self) -> (Vec<String>, Option<(Sampling, usize, u64)>) {
        match self {
            Design::Grid(axes) => (
                axes.iter()
                    .map(|(k, v)| format!("{k}={}", v.join(",")))
                    .collect(),
                None,
            ),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => (
                ranges
                    .iter()
                    .map(|r| {
                        if r.integer {
                            format!("{}={}..={}", r.key, r.lo as i64, r.hi as i64)
                        } else {
                            format!("{}={:e}..{:e}", r.key, r.lo, r.hi)
                        }
                    })
                    .collect(),
                Some((*sampling, *n, *seed)),
            ),
        }
    }

    /// The design as one line of JSON, recorded in a part file's first line so that
    /// `sweep merge` regenerates every case's parameter values ([`Design::from_json`]).
    pub fn to_json(&self) -> String {
        let (params, sample) = self.params();
        let sample = sample.map(|(sampling, n, seed)| {
            serde_json::json!({
                "sampling": match sampling {
                    Sampling::Random => "random",
                    Sampling::LatinHypercube => "latin-hypercube",
                },
                "n": n,
                "seed": seed,
            })
        });
        serde_json::json!({ "params": params, "sample": sample }).to_string()
    }

    /// The design [`Design::to_json`] wrote, checked as `--param` is (None: not one).
    pub fn from_json(text: &str) -> Option<Self> {
        let v: serde_json::Value = serde_json::from_str(text).ok()?;
        let params: Vec<String> = v
            .get("params")?
            .as_array()?
            .iter()
            .map(|p| p.as_str().map(str::to_string))
            .collect::<Option<_>>()?;
        let sample = match v.get("sample")? {
            serde_json::Value::Null => None,
            s => {
                let sampling = match s.get("sampling")?.as_str()? {
                    "random" => Sampling::Random,
                    "latin-hypercube" => Sampling::LatinHypercube,
                    _ => return None,
                };
                let n = usize::try_from(s.get("n")?.as_u64()?).ok()?;
                Some((sampling, n, s.get("seed")?.as_u64()?))
            }
        };
        let d = Design::parse(&params, sample).ok()?;
        // Only a design's own text: what reads back must write the same.
        (d.params() == (params, sample)).then_some(d)
    }

    /// The design as one line of text (part of the study's fingerprint).
    fn canonical(&self) -> String {
        match self {
            Design::Grid(axes) => axes
                .iter()
                .map(|(k, v)| format!("{k}={}", v.join(",")))
                .collect::<Vec<_>>()
                .join(";"),
            Design::Sample {
                sampling,
                n,
                seed,
                ranges,
            } => format!(
                "{sampling:?} n={n} seed={seed} {}",
                ranges
                    .iter()
                    .map(|r| format!(
                        "{}={:e}..{}{:e}",
                        r.key,
                        r.lo,
                        if r.integer { "=" } else { "" },
                        r.hi
                    ))
                    .collect::<Vec<_>>()
                    .join(";")
            ),
        }
    }
}

fn parse_range(key: &str, text: &str) -> Result<Range, SweepError> {
    let need = || {
        bad(format!(
            "--param {key}={text}: --sample needs a range for every parameter, key=lo..hi \
             (real, uniform in [lo, hi)) or key=lo..=hi (integers, uniform in lo..=hi)"
        ))
    };
    let (lo, hi, integer) = match text.split_once("..") {
        Some((lo, hi)) => match hi.strip_prefix('=') {
            Some(hi) => (lo.trim(), hi.trim(), true),
            None => (lo.trim(), hi.trim(), false),
        },
        None => return Err(need()),
    };
    if integer {
        let (a, b) = match (lo.parse::<i64>(), hi.parse::<i64>()) {
            (Ok(a), Ok(b)) => (a, b),
            _ => {
                return Err(bad(format!(
                    "--param {key}={text}: lo..=hi is an integer range, found bounds that are not \
                     integers (write lo..hi for real values)"
                )))
            }
        };
        if a > b {
            return Err(bad(format!(
                "--param {key}={text}: lo must be ≤ hi, found {a} > {b}"
            )));
        }
        return Ok(Range {
            key: key.into(),
            lo: a as f64,
            hi: b as f64,
            integer: true,
        });
    }
    let bound = |which: &str, t: &str| match t.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(bad(format!(
            "--param {key}={text}: the range's {which} bound must be a finite number, found {t}"
        ))),
        Err(_) => Err(bad(format!(
            "--param {key}={text}: the range's {which} bound {t:?} is not a number (key=lo..hi, \
             real, uniform in [lo, hi))"
        ))),
    };
    let (a, b) = (bound("lower", lo)?, bound("upper", hi)?);
    if a >= b {
        return Err(bad(format!(
            "--param {key}={text}: lo must be < hi, found {} ≥ {}",
            crate::check::show(a),
            crate::check::show(b)
        )));
    }
    Ok(Range {
        key: key.into(),
        lo: a,
        hi: b,
        integer: false,
    })
}

impl Range {
    /// The value at x in [0, 1) of the range, as an override literal.
    fn value(&self, x: f64) -> String {
        if self.integer {
            let span = self.hi - self.lo + 1.0;
            let v = (self.lo + (x * span).floor()).min(self.hi);
            format!("{}", v as i64)
        } else {
            format!("{:e}", self.lo + (self.hi - self.lo) * x)
        }
    }
}

/// SplitMix64's output function.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit hash of (seed, case, parameter).
fn mix(seed: u64, i: u64, j: u64) -> u64 {
    splitmix(splitmix(splitmix(seed) ^ i) ^ j.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// The top 53 bits as a float in [0, 1).
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A Fisher–Yates shuffle of 0..n driven by SplitMix64 from `state`.
fn permutation(n: usize, mut state: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        state = splitmix(state);
        let j = ((state as u128 * (i as u128 + 1)) >> 64) as usize;
        p.swap(i, j);
    }
    p
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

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
#[derive(Debug, Clone, PartialEq)]
pub enum StudyFailure {
    /// A requested column is not in the summary (bad input).
    Column(String),
    /// `failed` of `total` cases failed, each "case i (values): error".
    Runs { failed: Vec<String>, total: usize },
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
            Err(CaseError::Run(e)) => failed.push(format!("case {i} ({}): {e}", values.join(", "))),
        }
    }
    if failed.is_empty() {
        Ok(rows)
    } else {
        Err(StudyFailure::Runs { failed, total })
    }
}

/// The first line of a part file:
/// `# space-elevator sweep part: grid FP, cases TOTAL, shard k/N, design JSON`
/// ([`Design::to_json`]).
const PART_TAG: &str = "# space-elevator sweep part: grid ";

/// A CSV of rows (case index, parameter values, summary values), rows in the order given;
/// with `part` = (fingerprint, design, shard) the first line records them (and the design's
/// case count), so that a merge regenerates each case's parameter values.
pub fn to_csv(header: &[String], rows: &[Row], part: Option<(&str, &Design, Shard)>) -> Vec<u8> {
    let mut out = Vec::new();
    if let Some((fp, design, shard)) = part {
        out.extend_from_slice(
            format!(
                "{PART_TAG}{fp}, cases {}, shard {}/{}, design {}\n",
                design.len(),
                shard.index,
                shard.count,
                design.to_json()
            )
            .as_bytes(),
        );
    }
    let mut w = csv::Writer::from_writer(out);
    w.write_record(header).expect("in-memory CSV");
    for (i, values, row) in rows {
        let mut rec = vec![i.to_string()];
        rec.extend(values.iter().cloned());
        rec.extend(row.iter().map(|v| format!("{v:e}")));
        w.write_record(&rec).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

/// Largest part file `sweep merge` reads (bytes): 256 MiB, far above the 100,000 rows of
/// the largest study (a few hundred bytes each); `/dev/zero` or a mistyped path to a data
/// file is refused instead of filling memory.
pub const MAX_PART_BYTES: u64 = 256 << 20;

/// Bytes of a part file's first line read before the rest ([`check_part_head`]).
pub const PART_HEAD_BYTES: usize = 4096;

/// Whether the first [`PART_HEAD_BYTES`] of a file can start a part file (its first line is
/// the part tag), so that a file that is not one (`/dev/zero`, a data file) is refused before
/// the rest of it is read.
pub fn check_part_head(name: &str, head: &[u8]) -> Result<(), SweepError> {
    // The first line records the study's design and may be longer than the head.
    if head.starts_with(PART_TAG.as_bytes()) {
        return Ok(());
    }
    Err(bad(format!(
        "{name}: not a sweep part file (its first line should be \"{PART_TAG}…\", written by \
         `space-elevator sweep --shard k/N`)"
    )))
}

/// One part file read for a merge.
struct Part {
    fingerprint: String,
    total: usize,
    /// The design's JSON as the first line records it.
    design: String,
    header: csv::StringRecord,
    rows: Vec<(usize, csv::StringRecord)>,
}

/// Where the summary columns of a part's header start: the parameters come between `case`
/// and the [`DEFAULT_COLUMNS`], which every header has in order.
fn summary_start(header: &csv::StringRecord) -> Option<usize> {
    let names: Vec<&str> = header.iter().collect();
    (1..names.len()).find(|&j| {
        names.len() >= j + DEFAULT_COLUMNS.len()
            && names[j..j + DEFAULT_COLUMNS.len()] == DEFAULT_COLUMNS
    })
}

/// A summary value as [`to_csv`] writes it (`{:e}`: `1.0665e4`, `NaN`, `inf`): the text must
/// be exactly what the number it reads as is written as, so that a value cut short
/// (`1.066`), padded or of another format is refused, not merged as another number.
fn summary_value(text: &str) -> Option<f64> {
    let v: f64 = text.parse().ok()?;
    (format!("{v:e}") == text).then_some(v)
}

/// A case index as [`to_csv`] writes it: decimal digits, no sign, no leading zero.
fn case_index(text: &str) -> Option<usize> {
    let i: usize = text.parse().ok()?;
    (i.to_string() == text).then_some(i)
}

/// Reads one part file, every value by its column: the case index, each parameter value (an
/// override literal of its key) and each summary value (a number as `sweep` writes it). Refused
/// with the file, line and column named: a last line without its newline (a part cut short),
/// a row of another width, a header that is not a part's.
fn read_part(name: &str, bytes: &[u8]) -> Result<Part, SweepError> {
    if bytes.len() as u64 > MAX_PART_BYTES {
        return Err(bad(format!(
            "{name}: larger than the limit of {} MiB for a sweep part file",
            MAX_PART_BYTES >> 20
        )));
    }
    let not_part = || {
        bad(format!(
            "{name}: not a sweep part file (its first line should be \"{PART_TAG}…\", written by \
             `space-elevator sweep --shard k/N`)"
        ))
    };
    // The first line is checked before the rest is read as text.
    let first_end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(not_part)?;
    let first = std::str::from_utf8(&bytes[..first_end]).map_err(|_| not_part())?;
    let rest = first.strip_prefix(PART_TAG).ok_or_else(not_part)?;
    let fields: Vec<&str> = rest.splitn(4, ", ").collect();
    let (fingerprint, total, shard, design_text) = match fields.as_slice() {
        [fp, cases, shard, design]
            if fp.len() == 16 && fp.bytes().all(|b| b.is_ascii_hexdigit()) =>
        {
            let total = cases
                .strip_prefix("cases ")
                .and_then(case_index)
                .ok_or_else(not_part)?;
            let shard = shard
                .strip_prefix("shard ")
                .and_then(|s| Shard::parse(s).ok())
                .ok_or_else(not_part)?;
            let design = design.strip_prefix("design ").ok_or_else(|| {
                bad(format!(
                    "{name}, line 1: the part does not record its study's design (written by an \
                     older space-elevator?): write the part again with `sweep --shard`"
                ))
            })?;
            (fp.to_string(), total, shard, design)
        }
        _ => return Err(not_part()),
    };
    if !(1..=MAX_CASES).contains(&total) {
        return Err(bad(format!(
            "{name}, line 1: a study has 1 to {MAX_CASES} cases, found {total}"
        )));
    }
    let design = Design::from_json(design_text).ok_or_else(|| {
        bad(format!(
            "{name}, line 1: the study's design is not one `sweep` writes (the part was edited \
             or cut?): write the part again with `sweep --shard`"
        ))
    })?;
    if design.len() != total {
        return Err(bad(format!(
            "{name}, line 1: the part's study has {} cases by its design, but the line says \
             cases {total}",
            design.len()
        )));
    }
    let body = std::str::from_utf8(&bytes[first_end + 1..])
        .map_err(|_| bad(format!("{name}: not a sweep part file (not UTF-8 text)")))?;
    if !body.ends_with('\n') {
        return Err(bad(format!(
            "{name}: the last line has no newline: the file was cut short (an interrupted copy \
             or write?); write the part again with `sweep --shard`"
        )));
    }
    // Line numbers of the file (the tag line is line 1).
    let line_of = |pos: Option<&csv::Position>| pos.map_or(0, |p| p.line() + 1);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(body.as_bytes());
    let mut records = rdr.records();
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(bad(format!("{name}, line 2 (the header): {e}"))),
        None => return Err(bad(format!("{name}: no header line after line 1"))),
    };
    let start = match summary_start(&header) {
        Some(j) if header.get(0) == Some("case") => j,
        _ => {
            return Err(bad(format!(
                "{name}, line 2: not a sweep part's header: it should be case, the parameter \
                 keys, then {}…",
                DEFAULT_COLUMNS[..3].join(", ")
            )))
        }
    };
    let keys = design.keys();
    if start != keys.len() + 1 || header.iter().skip(1).take(keys.len()).ne(keys.iter()) {
        return Err(bad(format!(
            "{name}, line 2: the header's parameter columns are not the study's parameters \
             ({})",
            keys.join(", ")
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = header.iter().find(|c| !seen.insert(*c)) {
        return Err(bad(format!(
            "{name}, line 2: the header names the column {dup} twice"
        )));
    }
    let mut rows = Vec::new();
    for r in records {
        let r = r.map_err(|e| {
            let what = match e.kind() {
                csv::ErrorKind::UnequalLengths { len, .. } => format!(
                    "{len} field(s), but the header has {} columns",
                    header.len()
                ),
                other => format!("{other:?}"),
            };
            bad(format!("{name}, line {}: {what}", line_of(e.position())))
        })?;
        let line = line_of(r.position());
        let at = |col: usize, what: &str| {
            bad(format!(
                "{name}, line {line}, column {} ({}): {what}, found {:?}",
                col + 1,
                &header[col],
                &r[col]
            ))
        };
        let i = case_index(&r[0]).ok_or_else(|| at(0, "expected a case index (0, 1, 2, …)"))?;
        if i >= total {
            return Err(at(
                0,
                &format!(
                    "expected a case of the study's {total} (0 to {})",
                    total - 1
                ),
            ));
        }
        if !shard.has(i) {
            return Err(at(
                0,
                &format!(
                    "expected a case of shard {}/{} (i ≡ {} mod {})",
                    shard.index, shard.count, shard.index, shard.count
                ),
            ));
        }
        // The case's parameter values regenerated from the study: exactly these, as written.
        let values = design.cases_at(&[i]).pop().expect("one case");
        for (j, v) in (1..start).zip(&values) {
            if &r[j] != v {
                return Err(at(
                    j,
                    &format!("expected case {i}'s value of the study, {v:?}"),
                ));
            }
        }
        for j in start..r.len() {
            if summary_value(&r[j]).is_none() {
                return Err(at(
                    j,
                    "expected a number as sweep writes it (e.g. 1.0665e4, NaN)",
                ));
            }
        }
        rows.push((i, r));
    }
    Ok(Part {
        fingerprint,
        total,
        design: design.to_json(),
        header,
        rows,
    })
}

/// Merges part files (name, bytes) into the CSV one unsharded run writes: every case of the
/// study exactly once, all parts from one study (same fingerprint, case count and header).
pub fn merge(parts: &[(String, Vec<u8>)]) -> Result<Vec<u8>, SweepError> {
    if parts.is_empty() {
        return Err(bad("sweep merge: give the part files to merge".into()));
    }
    let read: Vec<Part> = parts
        .iter()
        .map(|(n, b)| read_part(n, b))
        .collect::<Result<_, _>>()?;
    let (name0, p0) = (&parts[0].0, &read[0]);
    for ((name, _), p) in parts.iter().zip(&read).skip(1) {
        if p.fingerprint != p0.fingerprint
            || p.total != p0.total
            || p.header != p0.header
            || p.design != p0.design
        {
            return Err(bad(format!(
                "sweep merge: {name} is from another study than {name0} (grid {} with {} cases, \
                 against grid {} with {} cases): merge the parts of one sweep only",
                p.fingerprint, p.total, p0.fingerprint, p0.total
            )));
        }
    }
    let mut by_case: BTreeMap<usize, (&str, &csv::StringRecord)> = BTreeMap::new();
    for ((name, _), p) in parts.iter().zip(&read) {
        for (i, r) in &p.rows {
            if *i >= p0.total {
                return Err(bad(format!(
                    "sweep merge: {name} has case {i}, beyond the study's {} cases",
                    p0.total
                )));
            }
            if let Some((other, _)) = by_case.insert(*i, (name, r)) {
                return Err(bad(format!(
                    "sweep merge: case {i} is present twice ({other} and {name}): each case must \
                     be in exactly one part"
                )));
            }
        }
    }
    let missing: Vec<usize> = (0..p0.total).filter(|i| !by_case.contains_key(i)).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        return Err(bad(format!(
            "sweep merge: {} of {} case(s) missing ({}{}): merge every shard's part",
            missing.len(),
            p0.total,
            shown.join(", "),
            if missing.len() > 20 { ", …" } else { "" }
        )));
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&p0.header).expect("in-memory CSV");
    for (_, r) in by_case.values() {
        w.write_record(*r).expect("in-memory CSV");
    }
    Ok(w.into_inner().expect("in-memory CSV"))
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
