//! `space_elevator._core`: the library behind the Python package (python/space_elevator/).
//!
//! * `run` is [`space_elevator::run::Runner`] with the GIL released while it integrates
//!   and an optional progress callback (called with the GIL held; an exception in it stops the
//!   run, which is unwound out of the solver layer and freed, and is raised again; so does
//!   Ctrl-C, checked at the same points).
//! * `sweep_study`, `sweep_part` and `sweep_gather` are [`space_elevator::sweep`] (grid or
//!   sample, all models, in parallel): a study read and checked, run in shards (`--shard k/N`;
//!   0/1 is the whole study) and the shards merged (`sweep merge`), on this machine or as Dask
//!   tasks (space_elevator/_dask.py).
//! * `command` runs a command of [`space_elevator::cli`] (the library's `cli` feature) with its
//!   stdout captured: `design`, `modes`, `launch`, `bench` give the CLI's own results and
//!   messages.
//!
//! Errors raise `ScenarioError` (bad input: the CLI's exit 2) or `RunError` (exit 1), both
//! `SpaceElevatorError`s, with the CLI's message, the scenario key or flag (`key`, or None)
//! and `exit_code`.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use space_elevator::cli;
use space_elevator::run::ScenarioRunError;
use space_elevator::scenario::{Override, Scenario};
use space_elevator::sweep::{self as sw, Design, Sampling, Shard, Study, StudyFailure};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

create_exception!(
    _core,
    SpaceElevatorError,
    PyException,
    "A space-elevator call failed (the CLI's message; `key` names the scenario key or flag, \
     `exit_code` is the CLI's)."
);
create_exception!(
    _core,
    ScenarioError,
    SpaceElevatorError,
    "Bad input: a scenario key, an override or an argument (the CLI's exit code 2)."
);
create_exception!(
    _core,
    RunError,
    SpaceElevatorError,
    "A run that failed (the CLI's exit code 1)."
);

/// An exception of the input (`exit_code` 2) or run (1) kind with `key`.
fn error(py: Python<'_>, input: bool, message: String, key: Option<String>) -> PyErr {
    let err = if input {
        ScenarioError::new_err(message)
    } else {
        RunError::new_err(message)
    };
    let value = err.value(py);
    let _ = value.setattr("key", key);
    let _ = value.setattr("exit_code", if input { 2 } else { 1 });
    err
}

/// The scenario key a [`space_elevator::scenario::ScenarioError`] names, if any.
fn scenario_key(e: &space_elevator::scenario::ScenarioError) -> Option<String> {
    use space_elevator::scenario::ScenarioError as E;
    match e {
        E::Key { key, .. } => Some(key.clone()),
        E::OverrideSyntax(text) => Some(text.split('=').next().unwrap_or(text).trim().into()),
        E::Design(d) => Some(d.key.clone()),
        _ => None,
    }
}

/// The key of a CLI failure: the scenario key of a scenario error in its chain, else the
/// `--flag` its message starts with.
fn failure_key(f: &cli::Failure) -> Option<String> {
    f.error
        .chain()
        .find_map(|c| c.downcast_ref::<space_elevator::scenario::ScenarioError>())
        .and_then(scenario_key)
        .or_else(|| {
            let text = f.error.to_string();
            text.starts_with("--")
                .then(|| text.split([' ', ':', '=']).next().unwrap_or("").to_string())
        })
}

fn failure_err(py: Python<'_>, f: &cli::Failure) -> PyErr {
    error(
        py,
        f.kind == cli::FailureKind::Input,
        cli::describe(&f.error),
        failure_key(f),
    )
}

fn scenario_err(py: Python<'_>, e: &space_elevator::scenario::ScenarioError) -> PyErr {
    error(py, true, e.to_string(), scenario_key(e))
}

/// A Python value as a TOML value; `key` names it in errors.
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    let py = v.py();
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            error(
                py,
                true,
                format!("{key}: integer out of the 64-bit range"),
                Some(key.into()),
            )
        })?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                error(
                    py,
                    true,
                    format!("{key}: keys must be strings"),
                    Some(key.into()),
                )
            })?;
            let path = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            t.insert(k, to_toml(&x, &path)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            a.push(to_toml(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    // NumPy scalars and other numbers: integers (with __index__) stay integers.
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(error(
        py,
        true,
        format!(
            "scenario key `{key}`: a {} is not a TOML value (use numbers, strings, booleans, lists and dicts)",
            v.get_type().name()?
        ),
        Some(key.into()),
    ))
}

/// Where a scenario comes from.
#[derive(Debug, Clone)]
enum Source {
    Defaults,
    Path(PathBuf),
    Text(String),
}

/// A scenario given as None (the defaults), a path (str without a newline or `=`, or
/// os.PathLike), TOML text or a dict.
fn source(scenario: Option<&Bound<'_, PyAny>>) -> PyResult<Source> {
    let Some(s) = scenario.filter(|s| !s.is_none()) else {
        return Ok(Source::Defaults);
    };
    if let Ok(d) = s.cast::<PyDict>() {
        let value = to_toml(d.as_any(), "")?;
        return Ok(Source::Text(toml::to_string(&value).map_err(|e| {
            error(
                s.py(),
                true,
                format!("the scenario dict is not a TOML document: {e}"),
                None,
            )
        })?));
    }
    if let Ok(text) = s.extract::<String>() {
        let looks_like_toml = text.contains('\n') || text.contains('=') || text.trim().is_empty();
        return Ok(if looks_like_toml {
            Source::Text(text)
        } else {
            Source::Path(text.into())
        });
    }
    if let Ok(p) = s.extract::<PathBuf>() {
        return Ok(Source::Path(p));
    }
    Err(error(
        s.py(),
        true,
        "scenario: give a path, TOML text or a dict (or None for the defaults)".into(),
        None,
    ))
}

/// The `set={"key.path": value}` overrides as `key.path=value` texts (the CLI's --set).
fn set_texts(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut out = Vec::new();
    if let Some(d) = set {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                error(
                    d.py(),
                    true,
                    "set: keys must be strings such as \"climbers[0].speed_km_h\"".into(),
                    None,
                )
            })?;
            let value = to_toml(&v, &key)?;
            out.push(format!("{key}={value}"));
        }
    }
    Ok(out)
}

fn overrides(py: Python<'_>, set: &[String]) -> PyResult<Vec<Override>> {
    set.iter()
        .map(|s| Override::parse(s).map_err(|e| scenario_err(py, &e)))
        .collect()
}

/// The scenario read with the overrides (the CLI's messages; text is named "(string)").
fn load(
    src: &Source,
    overrides: &[Override],
) -> Result<Scenario, space_elevator::scenario::ScenarioError> {
    match src {
        Source::Defaults => Scenario::default_with(overrides),
        Source::Path(p) => Scenario::load(p, overrides),
        Source::Text(t) => Scenario::from_toml(t, "(string)", overrides),
    }
}

/// Raised by the progress closure to unwind a run out of the solver layer.
struct Cancelled;

/// Leaves the panic hook silent for [`Cancelled`] (an exception in a progress callback, raised
/// again in Python), every other panic printed as before.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !info.payload().is::<Cancelled>() {
                previous(info)
            }
        }));
    });
}

/// Integrates a scenario: returns (summary JSON, column names, row-major f64 bytes, rows).
#[pyfunction]
#[pyo3(signature = (scenario=None, set=None, progress=None))]
fn run<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyDict>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let src = source(scenario)?;
    let o = overrides(py, &set_texts(set)?)?;
    let s = load(&src, &o).map_err(|e| scenario_err(py, &e))?;
    install_quiet_hook();
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let outcome = py.detach(|| {
        let mut last = -1.0f64;
        let mut report = |f: f64| {
            // At most ~1000 calls a run, and always the end.
            if f < 1.0 && f - last < 1e-3 {
                return;
            }
            last = f;
            // Ctrl-C (KeyboardInterrupt) stops a run as an exception in the callback does.
            let result = Python::attach(|py| {
                py.check_signals()?;
                match &progress {
                    Some(cb) => cb.call1(py, (f.min(1.0),)).map(|_| ()),
                    None => Ok(()),
                }
            });
            if let Err(e) = result {
                *raised.lock().expect("no panic while locked") = Some(e);
                std::panic::panic_any(Cancelled);
            }
        };
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            space_elevator::run::Runner::new(&s)
                .progress(&mut report)
                .run()
        }))
    });
    let result = match outcome {
        Ok(r) => r,
        Err(payload) => match raised.into_inner().expect("no panic while locked") {
            Some(e) if payload.is::<Cancelled>() => return Err(e),
            _ => std::panic::resume_unwind(payload),
        },
    };
    let r = result.map_err(|e| match &e {
        ScenarioRunError::Scenario(e) => scenario_err(py, e),
        ScenarioRunError::Run(r) => {
            let input = r.refused
                || (r.t_s == 0.0
                    && matches!(r.source, space_elevator::solver::SolverError::Input(_)));
            error(py, input, r.to_string(), None)
        }
    })?;
    let json = serde_json::to_string(&r.summary)
        .map_err(|e| error(py, false, format!("summary: {e}"), None))?;
    let mut bytes = Vec::with_capacity(r.table.rows.len() * r.table.columns.len() * 8);
    for row in &r.table.rows {
        for v in row {
            bytes.extend_from_slice(&v.to_ne_bytes());
        }
    }
    PyTuple::new(
        py,
        [
            json.into_pyobject(py)?.into_any(),
            r.table.columns.clone().into_pyobject(py)?.into_any(),
            PyBytes::new(py, &bytes).into_any(),
            r.table.rows.len().into_pyobject(py)?.into_any(),
        ],
    )
}

/// An input error naming the flag a message starts with (`--param …`, `--column …`).
fn input_err(py: Python<'_>, m: String) -> PyErr {
    let key = m
        .starts_with("--")
        .then(|| m.split([' ', '=']).next().unwrap_or("").to_string());
    error(py, true, m, key)
}

/// A study from the Python arguments, with the CLI's checks (the design, the columns).
fn study(
    py: Python<'_>,
    (scenario_text, origin): (String, String),
    set: Vec<String>,
    params: &[String],
    (sample, seed, sampling): (Option<usize>, u64, &str),
    columns: Vec<String>,
) -> PyResult<Study> {
    let sampling = match sampling {
        "latin-hypercube" | "lhs" => Sampling::LatinHypercube,
        "random" => Sampling::Random,
        other => {
            return Err(error(
                py,
                true,
                format!("sampling: expected \"latin-hypercube\" or \"random\", found {other:?}"),
                Some("sampling".into()),
            ))
        }
    };
    let design = Design::parse(params, sample.map(|n| (sampling, n, seed)))
        .map_err(|e| input_err(py, e.0))?;
    let study = Study {
        scenario_text,
        origin,
        set,
        design,
        columns,
    };
    study.check_columns().map_err(|e| input_err(py, e.0))?;
    Ok(study)
}

/// The scenario's TOML text and the name errors give it.
fn scenario_text(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<(String, String)> {
    Ok(match source(Some(scenario))? {
        Source::Defaults => (String::new(), "(defaults)".to_string()),
        Source::Text(t) => (t, "(string)".to_string()),
        Source::Path(p) => (
            std::fs::read_to_string(&p)
                .map_err(|e| input_err(py, format!("cannot read scenario {}: {e}", p.display())))?,
            p.display().to_string(),
        ),
    })
}

/// The exception of a study that did not give all its rows (the failed cases named, in case
/// order, as the CLI names them).
fn study_err(py: Python<'_>, f: StudyFailure) -> PyErr {
    match f {
        StudyFailure::Scenario(e) => scenario_err(py, &e),
        StudyFailure::Column(m) => input_err(py, m),
        StudyFailure::Runs { failed, total } => error(
            py,
            false,
            format!(
                "{} of {total} case(s) failed:\n{}",
                failed.len(),
                sw::named(&failed)
            ),
            None,
        ),
    }
}

fn utf8(py: Python<'_>, bytes: Vec<u8>) -> PyResult<String> {
    String::from_utf8(bytes).map_err(|e| error(py, false, e.to_string(), None))
}

/// A sweep's study (grid or sample) from the Python arguments, as [`sweep_part`] takes it:
/// `(scenario_text, origin, set, cases, fingerprint)`, so that workers need no file of the
/// client's. With `check` every case's scenario is validated and its model built (before any
/// task of a distributed sweep; a part checks its own cases before it runs them).
#[pyfunction]
#[pyo3(signature = (scenario, params, set=None, sample=None, seed=0, sampling="latin-hypercube", columns=Vec::new(), check=true))]
fn sweep_study(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    params: Vec<String>,
    set: Option<&Bound<'_, PyDict>>,
    sample: Option<usize>,
    seed: u64,
    sampling: &str,
    columns: Vec<String>,
    check: bool,
) -> PyResult<(String, String, Vec<String>, usize, String)> {
    let text = scenario_text(py, scenario)?;
    let s = study(
        py,
        text,
        set_texts(set)?,
        &params,
        (sample, seed, sampling),
        columns,
    )?;
    if check {
        py.detach(|| s.scenarios(&s.cases(None)))
            .map_err(|e| scenario_err(py, &e))?;
    }
    let fingerprint = s.fingerprint();
    let total = s.design.len();
    Ok((s.scenario_text, s.origin, s.set, total, fingerprint))
}

/// What one shard of a distributed sweep gives: `(part, failed, column)`, one of them set:
/// the part file's text (`sweep --shard k/N`'s), the failed cases `(i, "case i (values):
/// error")`, or the message of a column no case's summary has. Failures are returned, not
/// raised: a case that fails fails again, so a scheduler's retries would only repeat it.
type Part = (Option<String>, Vec<(usize, String)>, Option<String>);

/// Shard `index`/`count` of a study (as [`sweep_study`] returns it) through the CLI's code
/// (`sweep --shard k/N`), on `jobs` threads with the GIL released; shard 0/1 is the whole
/// study (the sweep without Dask).
#[pyfunction]
#[pyo3(signature = (scenario_text, origin, set, params, sample, seed, sampling, columns, index, count, jobs=None))]
fn sweep_part(
    py: Python<'_>,
    scenario_text: String,
    origin: String,
    set: Vec<String>,
    params: Vec<String>,
    sample: Option<usize>,
    seed: u64,
    sampling: &str,
    columns: Vec<String>,
    index: usize,
    count: usize,
    jobs: Option<usize>,
) -> PyResult<Part> {
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let shard = Shard::parse(&format!("{index}/{count}")).map_err(|e| input_err(py, e.0))?;
    let study = study(
        py,
        (scenario_text, origin),
        set,
        &params,
        (sample, seed, sampling),
        columns,
    )?;
    match py.detach(|| study.run(Some(shard), jobs.max(1))) {
        Ok(rows) => Ok((
            Some(utf8(py, study.csv(&rows, Some(shard)))?),
            Vec::new(),
            None,
        )),
        Err(StudyFailure::Runs { failed, .. }) => Ok((None, failed, None)),
        Err(StudyFailure::Column(m)) => Ok((None, Vec::new(), Some(m))),
        Err(f) => Err(study_err(py, f)),
    }
}

/// The CSV an unsharded sweep of `total` cases writes, from the shards' results in shard
/// order (`sweep merge`: every case exactly once, one study), or the error `sweep` raises:
/// every failed case named, in case order.
#[pyfunction]
fn sweep_gather(py: Python<'_>, results: Vec<Part>, total: usize) -> PyResult<String> {
    let mut parts = Vec::new();
    let mut failed = Vec::new();
    for (k, (part, f, column)) in results.into_iter().enumerate() {
        if let Some(m) = column {
            return Err(study_err(py, StudyFailure::Column(m)));
        }
        failed.extend(f);
        parts.extend(part.map(|p| (format!("shard {k}"), p.into_bytes())));
    }
    if !failed.is_empty() {
        failed.sort();
        return Err(study_err(py, StudyFailure::Runs { failed, total }));
    }
    let bytes = py
        .detach(|| sw::merge(&parts))
        .map_err(|e| error(py, false, format!("sweep: {e}"), None))?;
    utf8(py, bytes)
}

/// A unique temporary scenario file for a command given TOML text (removed on drop).
struct TempScenario(PathBuf);

impl TempScenario {
    fn new(text: &str) -> std::io::Result<Self> {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let path = std::env::temp_dir().join(format!(
            "space-elevator-py-{}-{}.toml",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::write(&path, text)?;
        Ok(Self(path))
    }
}

impl Drop for TempScenario {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `space-elevator NAME [SCENARIO] --set … FLAGS…` and returns what it prints. A scenario
/// given as text or a dict is checked first (errors name it "(string)") and then passed in a
/// temporary file; `needs_scenario` commands (bench) get the defaults written out.
#[pyfunction]
#[pyo3(signature = (name, scenario=None, set=None, flags=Vec::new(), needs_scenario=false))]
fn command(
    py: Python<'_>,
    name: &str,
    scenario: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyDict>>,
    flags: Vec<String>,
    needs_scenario: bool,
) -> PyResult<String> {
    let src = source(scenario)?;
    let set = set_texts(set)?;
    let o = overrides(py, &set)?;
    // The input errors of the scenario itself, with the CLI's messages.
    load(&src, &o).map_err(|e| scenario_err(py, &e))?;
    let temp = match &src {
        Source::Text(t) => Some(t.clone()),
        Source::Defaults if needs_scenario => Some(String::new()),
        _ => None,
    }
    .map(|t| TempScenario::new(&t))
    .transpose()
    .map_err(|e| {
        error(
            py,
            false,
            format!("cannot write a temporary scenario: {e}"),
            None,
        )
    })?;
    let mut argv: Vec<String> = vec!["space-elevator".into(), name.into()];
    match (&src, &temp) {
        (_, Some(t)) => argv.push(t.0.display().to_string()),
        (Source::Path(p), None) => argv.push(p.display().to_string()),
        _ => {}
    }
    for s in &set {
        argv.push("--set".into());
        argv.push(s.clone());
    }
    argv.extend(flags);
    let parsed = cli::Cli::try_from_argv(&argv).map_err(|e| {
        let text = e.render().to_string();
        let message = text
            .trim()
            .trim_start_matches("error: ")
            .lines()
            .next()
            .unwrap_or("")
            .to_string();
        error(py, true, format!("{name}: {message}"), None)
    })?;
    let (result, out) = py.detach(|| cli::capture(|| cli::run(parsed)));
    drop(temp);
    result.map_err(|f| failure_err(py, &f))?;
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SpaceElevatorError", py.get_type::<SpaceElevatorError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "SUNDIALS_VERSION",
        space_elevator::sundials::SUNDIALS_VERSION,
    )?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_study, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_part, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_gather, m)?)?;
    m.add_function(wrap_pyfunction!(command, m)?)?;
    Ok(())
}
