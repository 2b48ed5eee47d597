//! Scenario files: TOML, SI units in every key name, unknown keys rejected, every error naming
//! the key path, the allowed range and the unit. `--set key.path=value` overrides any key.
//!
//! The sections a run reads besides the design (model, `[elastic]`, climbers, initial state,
//! `[run]`, releases) are in [`sections`] and re-exported here.
//!
//! The schema is documented in the README ("Scenario schema"); `scenarios/thesis-baseline.toml`
//! shows every key with its default.

use crate::aero::AeroParams;
use crate::design::{DesignError, OperationsParams, Ribbon, RibbonParams};
use crate::earth::Earth;
use crate::rigid::BaseParams;

mod sections;
/// The finite-element ribbon's section, its own (src/fem/scenario.rs).
pub use crate::fem::scenario::*;
pub use sections::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text naming the case.
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub earth: Earth,
    #[serde(default)]
    pub ribbon: RibbonParams,
    #[serde(default)]
    pub operations: OperationsParams,
    /// The model a `run` integrates.
    #[serde(default)]
    pub model: ModelKind,
    #[serde(default)]
    pub base: BaseParams,
    #[serde(default)]
    pub elastic: ElasticParams,
    #[serde(default)]
    pub finite_element: FiniteElementParams,
    #[serde(
        default,
        skip_serializing_if = "crate::pendulum::PendulumParams::is_default"
    )]
    pub pendulum: crate::pendulum::PendulumParams,
    #[serde(default)]
    pub climbers: Vec<ClimberSpec>,
    /// Aerodynamic loads; none without this table.
    #[serde(default)]
    pub aerodynamics: Option<AeroParams>,
    #[serde(default)]
    pub initial: InitialState,
    /// Payload releases during a run (thesis §6.2).
    #[serde(default)]
    pub releases: Vec<ReleaseSpec>,
    #[serde(default)]
    pub run: RunParams,
}

/// Why a scenario could not be used.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scenario {origin} is not valid TOML: {message}")]
    Syntax { origin: String, message: String },
    #[error("scenario key `{key}`: {message}")]
    Key { key: String, message: String },
    #[error("--set {0}: expected key.path=value")]
    OverrideSyntax(String),
    #[error(transparent)]
    Design(#[from] DesignError),
}

/// Lightest and heaviest base accepted (kg), `base.mass_kg`: from 1 kg (a subnormal mass
/// makes the base's equations of motion infinite) to 1e15 kg (a billion tonnes, 20 million
/// times the thesis's 50,000 t platform).
pub const MIN_BASE_MASS_KG: f64 = 1.0;
pub const MAX_BASE_MASS_KG: f64 = 1.0e15;

/// The keys of a section whose values differ between `a` and `b`, in the section's order.
fn changed_keys<T: Serialize>(a: &T, b: &T) -> Vec<String> {
    let table = |v: &T| toml::Table::try_from(v).unwrap_or_default();
    let (a, b) = (table(a), table(b));
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(*v))
        .map(|(k, _)| k.clone())
        .chain(b.keys().filter(|k| !a.contains_key(*k)).cloned())
        .collect()
}

/// Largest scenario file read (bytes): 16 MiB, a thousand times the largest scenario shipped.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// An override value that TOML does not read: a number TOML's grammar refuses but Rust reads
/// (`.5`, `1.`, `007`, or an integer beyond 64 bits, taken as a float), an error for a number
/// beyond the range of an f64 (`1e400`), and otherwise the text as a bare string.
fn bare_value(key: &str, raw: &str) -> Result<toml::Value, ScenarioError> {
    let numeric = raw.bytes().any(|b| b.is_ascii_digit())
        && raw
            .bytes()
            .all(|b| b.is_ascii_digit() || b"+-._eE".contains(&b));
    match raw.replace('_', "").parse::<f64>() {
        Ok(x) if numeric && x.is_finite() => Ok(toml::Value::Float(x)),
        Ok(_) if numeric => Err(beyond_f64(key, raw)),
        _ => Ok(toml::Value::String(raw.into())),
    }
}

/// The error for a number literal beyond the range of an f64.
fn beyond_f64(key: &str, raw: &str) -> ScenarioError {
    ScenarioError::Key {
        key: key.into(),
        message: format!(
            "{raw} is out of the range of a 64-bit float (magnitudes up to {})",
            crate::check::show(f64::MAX)
        ),
    }
}

/// serde's type errors with their floats as [`crate::check::show`] prints them: "invalid type:
/// floating point `1e300`", not 300 digits.
fn readable_floats(message: &str) -> String {
    const TAG: &str = "floating point `";
    let mut out = String::new();
    let mut rest = message;
    while let Some(i) = rest.find(TAG) {
        let (head, tail) = rest.split_at(i + TAG.len());
        out.push_str(head);
        let end = tail.find('`').unwrap_or(tail.len());
        match tail[..end].parse::<f64>() {
            Ok(x) => out.push_str(&crate::check::show(x)),
            Err(_) => out.push_str(&tail[..end]),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

/// The documented range of each integer key (by its path with array indices removed), for
/// the message when it gets something else than a whole number.
fn integer_range(key: &str) -> &'static str {
    let mut path = String::new();
    let mut depth = 0;
    for c in key.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => path.push(c),
            _ => {}
        }
    }
    match path.as_str() {
        "finite_element.elements" => "in [10, 20000] (elements)",
        "finite_element.tension_stride" => "in [1, finite_element.elements] (elements)",
        "finite_element.snapshots" => "in [0, 20] (shapes)",
        "elastic.longitudinal_modes" => "in [1, 60] (modes; at most 10 with basis = \"monomial\")",
        "elastic.lateral_modes" => "in [0, 400] (modes)",
        "run.max_steps" => "≥ 1 (internal steps per output interval)",
        "run.max_order" => "in [1, 5] for bdf and ida, [1, 12] for adams (order)",
        "run.newton_max_iters" => "in [1, 100] (iterations)",
        "run.newton_setup_frequency" => "in [1, 1000000] (steps)",
        "run.newton_jacobian_frequency" => "in [1, 1000000000] (steps)",
        "run.implicit_predictor" => {
            "in [0, 4] (0 trivial, 1 maximum order, 2 variable order, 3 cutoff order, 4 bootstrap)"
        }
        "releases.climber" => "≥ 0 (an index into [[climbers]], counted from 0)",
        _ => "≥ 0",
    }
}

/// serde's message for an integer key given a negative number, a fraction, an exponent
/// literal or a string ("invalid value: integer `-1`, expected u32"), as the key's range and
/// the value found; None for any other message.
fn integer_message(key: &str, message: &str) -> Option<String> {
    let (head, want) = message.rsplit_once(", expected ")?;
    if !matches!(want, "u8" | "u16" | "u32" | "u64" | "usize") {
        return None;
    }
    let found = match (head.find('`'), head.rfind('`')) {
        (Some(a), Some(b)) if b > a => head[a + 1..b].to_string(),
        _ => head
            .split_once(": ")
            .map_or(head, |(_, what)| what)
            .to_string(),
    };
    Some(format!(
        "must be a whole number {} (written without a fraction or exponent), found {found}",
        integer_range(key)
    ))
}

/// For a name key given something else than a string ([`not_a_name`]), the names it takes:
/// the scenario's table with a name no key has at `key` makes serde list them.
fn expected_names(mut probe: toml::Table, key: &str) -> Option<String> {
    let name = Override {
        key: key.into(),
        value: toml::Value::String("\u{1}".into()),
    };
    name.apply(&mut probe).ok()?;
    let e = serde_path_to_error::deserialize::<_, Scenario>(toml::Value::Table(probe)).err()?;
    let listed = e.inner().message();
    let names = listed.split_once(", expected ")?.1;
    (e.path().to_string() == key && listed.starts_with("unknown variant"))
        .then(|| format!("must be a quoted name, {names}"))
}

/// Whether toml's message says a name key got something else than a string: its words for a
/// scalar or an array, and for a table.
fn not_a_name(message: &str) -> bool {
    message.contains("unit variant, expected string only")
        || message.starts_with("wanted exactly 1 element")
}

/// Command-line edits of a scenario, applied in this order: `unset` keys cleared (each must
/// be set in the file); the file's keys that do not apply to `method` (a command-line
/// `--method`) cleared, with a warning each; the `--set` overrides (validated against the
/// method: a clash on the command line itself is refused); `method` put in `run.method`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Edits {
    pub unset: Vec<String>,
    pub overrides: Vec<Override>,
    pub method: Option<MethodName>,
}

/// Removes `key` (a dotted path, `name[i]` for array elements) from `table`; an error naming
/// the key when the scenario does not set it.
fn unset(table: &mut toml::Table, key: &str) -> Result<(), ScenarioError> {
    let probe = Override {
        key: key.trim().into(),
        value: toml::Value::Boolean(false),
    };
    let mut parts: Vec<&str> = probe.key.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    let missing = || ScenarioError::Key {
        key: probe.key.clone(),
        message: "is not set in this scenario, so --unset has nothing to clear (it clears \
                  a key of the file or an earlier edit, leaving its default)"
            .into(),
    };
    if probe.key.is_empty() || last.is_empty() || last.contains('[') {
        return Err(ScenarioError::Key {
            key: probe.key.clone(),
            message: "--unset takes a key path such as run.max_order or climbers[0].start_s".into(),
        });
    }
    let mut node = &mut *table;
    for part in parts {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (
                n,
                Some(
                    rest.strip_suffix(']')
                        .and_then(|i| i.parse::<usize>().ok())
                        .ok_or_else(missing)?,
                ),
            ),
            None => (part, None),
        };
        let entry = node.get_mut(name).ok_or_else(missing)?;
        let entry = match index {
            Some(i) => entry
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(missing)?,
            None => entry,
        };
        node = entry.as_table_mut().ok_or_else(missing)?;
    }
    node.remove(last).map(|_| ()).ok_or_else(missing)
}

/// Scenario text with the `keys` cleared (as `--unset` does), for a study whose cases all
/// start from the same text: TOML again, the rest of the file unchanged in meaning.
pub fn without_keys(text: &str, origin: &str, keys: &[String]) -> Result<String, ScenarioError> {
    if keys.is_empty() {
        return Ok(text.to_string());
    }
    let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
        origin: origin.into(),
        message: e.message().trim_end().to_string(),
    })?;
    for k in keys {
        unset(&mut table, k)?;
    }
    toml::to_string(&table).map_err(|e| ScenarioError::Syntax {
        origin: origin.into(),
        message: e.to_string(),
    })
}

/// Puts `method` in the table's `run.method` and clears the `[run]` keys that do not apply
/// to it (the file's `max_order` for an ARKODE method, say), each with a warning: a method
/// chosen on the command line wins over the file's method-specific settings.
fn fit_to_method(table: &mut toml::Table, method: MethodName, warnings: &mut Vec<String>) {
    let run = table
        .entry("run")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(run) = run.as_table_mut() else {
        return; // `run` is not a table: deserialising names it.
    };
    run.insert("method".into(), toml::Value::String(method.name().into()));
    let name = method.name();
    let max_order = match method {
        MethodName::Bdf | MethodName::Auto | MethodName::Ida => Some(5),
        MethodName::Adams => Some(12),
        _ => None,
    };
    let newton = !matches!(
        method,
        MethodName::ErkDp | MethodName::ErkDefault | MethodName::Ida
    );
    let arkode = matches!(
        method,
        MethodName::Auto | MethodName::Dirk(_) | MethodName::Imex(_)
    );
    let keys: Vec<String> = run.keys().cloned().collect();
    for k in keys {
        let why = match k.as_str() {
            "max_order" => match (max_order, run.get(&k).and_then(toml::Value::as_integer)) {
                (None, _) => Some("applies to bdf, ida and adams only".to_string()),
                (Some(q), Some(v)) if v > q => Some(format!("exceeds {name}'s highest order {q}")),
                _ => None,
            },
            "stability_limit_detection"
                if !matches!(method, MethodName::Bdf | MethodName::Auto) =>
            {
                Some("applies to bdf only".into())
            }
            k if k.starts_with("newton_") && !newton => Some(format!(
                "is a Newton setting of CVODE and ARKStep, which {name} does not take"
            )),
            k if k.starts_with("implicit_") && !arkode => {
                Some("applies to the ARKODE DIRK and IMEX tables only".into())
            }
            _ => None,
        };
        if let Some(why) = why {
            let v = run.remove(&k).map_or(String::new(), |v| v.to_string());
            warnings.push(format!(
                "--method {name}: run.{k} = {v} {why}; cleared (the command-line method wins \
                 over the scenario file's settings)"
            ));
        }
    }
}

/// One `key.path=value` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: toml::Value,
}

impl Override {
    /// Parses `key.path=value`; the value is read as a TOML value (number, boolean, array,
    /// quoted string) and otherwise taken as a bare string.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let (key, raw) = text
            .split_once('=')
            .ok_or_else(|| ScenarioError::OverrideSyntax(text.into()))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.is_empty() || p.starts_with('[')) {
            return Err(ScenarioError::OverrideSyntax(text.into()));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            // Exactly one key: a value with a newline cannot smuggle in other keys.
            Ok(mut t) if t.len() == 1 => t.remove("v"),
            _ => None,
        };
        let value = match value {
            // TOML reads `-1e400` as −∞ (and refuses `1e400`): only `inf`/`nan` spell them.
            Some(toml::Value::Float(x))
                if !x.is_finite()
                    && !matches!(raw.trim_start_matches(['+', '-']), "inf" | "nan") =>
            {
                return Err(beyond_f64(key, raw))
            }
            Some(v) => v,
            None => bare_value(key, raw)?,
        };
        Ok(Self {
            key: key.into(),
            value,
        })
    }

    /// An override from a number (used by CLI flags that convert units).
    pub fn number(key: &str, value: f64) -> Self {
        Self {
            key: key.into(),
            value: toml::Value::Float(value),
        }
    }

    fn apply(&self, table: &mut toml::Table) -> Result<(), ScenarioError> {
        // Segments are `name` or `name[index]` (arrays of tables, e.g. climbers[0]).
        let mut segments: Vec<(&str, Option<usize>)> = Vec::new();
        for part in self.key.split('.') {
            match part.split_once('[') {
                Some((name, rest)) => {
                    let digits = rest
                        .strip_suffix(']')
                        .filter(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()));
                    let digits =
                        digits.ok_or_else(|| ScenarioError::OverrideSyntax(self.key.clone()))?;
                    let index = digits.parse::<usize>().map_err(|_| ScenarioError::Key {
                        key: format!("{name}[{digits}]"),
                        message: format!(
                            "index {digits} is beyond any array (indices count from 0 up to the \
                             array's length − 1)"
                        ),
                    })?;
                    segments.push((name, Some(index)));
                }
                None => segments.push((part, None)),
            }
        }
        let (last, last_index) = segments.pop().expect("non-empty key");
        if last_index.is_some() {
            return Err(ScenarioError::Key {
                key: self.key.clone(),
                message: "an override must end at a key, not at an array element".into(),
            });
        }
        let mut node = table;
        let mut walked = String::new();
        for (name, index) in segments {
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(name);
            let entry = node
                .entry(name.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let entry = match index {
                None => entry,
                Some(i) => {
                    walked.push_str(&format!("[{i}]"));
                    let array = entry.as_array_mut().ok_or_else(|| ScenarioError::Key {
                        key: walked.clone(),
                        message: "is not an array in this scenario".into(),
                    })?;
                    let len = array.len();
                    array.get_mut(i).ok_or_else(|| ScenarioError::Key {
                        key: walked.clone(),
                        message: format!("does not exist: the scenario has {len} element(s)"),
                    })?
                }
            };
            let message = if entry.is_array() {
                format!("is an array: name one element, e.g. {walked}[0]")
            } else {
                "is a value, not a table, so it has no sub-keys".into()
            };
            node = entry.as_table_mut().ok_or_else(|| ScenarioError::Key {
                key: walked.clone(),
                message,
            })?;
        }
        node.insert(last.to_string(), self.value.clone());
        Ok(())
    }
}

impl Scenario {
    /// Reads a scenario file and applies the overrides.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self, ScenarioError> {
        Self::from_toml(&read_text(path)?, &path.display().to_string(), overrides)
    }

    /// A scenario file (or the defaults, for `None`) with command-line edits: the `--unset`
    /// keys cleared, the overrides applied, and a command-line method put in `run.method`
    /// with the keys that do not apply to it cleared; the warnings say which were cleared.
    pub fn load_edited(
        path: Option<&Path>,
        edits: &Edits,
    ) -> Result<(Self, Vec<String>), ScenarioError> {
        match path {
            Some(p) => Self::from_toml_edited(&read_text(p)?, &p.display().to_string(), edits),
            None => Self::from_toml_edited("", "(defaults)", edits),
        }
    }
}

/// The files [`read_text`] has read in this process: (device, inode, path as given). An output
/// that is one of them would destroy an input, and the command-line writers refuse it.
static INPUTS_READ: std::sync::Mutex<Vec<(u64, u64, std::path::PathBuf)>> =
    std::sync::Mutex::new(Vec::new());

/// The (device, inode) of a regular file at `path`, if it is one (links followed).
pub fn file_identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| (m.dev(), m.ino()))
}

/// The input file read by [`read_text`] that `path` is (the same device and inode, through any
/// link or other spelling), as it was named when read; `None` if `path` is none of them.
pub fn input_read_at(path: &Path) -> Option<std::path::PathBuf> {
    let id = file_identity(path)?;
    INPUTS_READ
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(dev, ino, _)| (*dev, *ino) == id)
        .map(|(_, _, p)| p.clone())
}

/// Records `path` (a regular file) among the inputs an output must not replace: what
/// [`read_text`] does for every file it reads, for a reader of its own.
pub fn record_input(path: &Path) {
    if let Some((dev, ino)) = file_identity(path) {
        INPUTS_READ
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((dev, ino, path.to_path_buf()));
    }
}

/// Forgets the inputs [`read_text`] recorded: a new command in the same process (the Python
/// package runs several) starts with none.
pub fn forget_inputs() {
    INPUTS_READ
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
}

/// Reads a scenario file's text, at most [`MAX_SCENARIO_BYTES`], and records it among the
/// inputs an output must not replace ([`input_read_at`]).
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    record_input(path);
    {
        use std::io::Read;
        let io = |source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        };
        // At most MAX_SCENARIO_BYTES (+1 to tell a larger input): `/dev/zero` or a mistyped
        // path to a data file must not exhaust memory. Pipes such as /dev/stdin still work.
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_SCENARIO_BYTES + 1).read_to_string(&mut text))
            .map_err(io)?;
        if text.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(io(std::io::Error::other(format!(
                "larger than the limit of {} MiB for scenario files",
                MAX_SCENARIO_BYTES >> 20
            ))));
        }
        Ok(text)
    }
}

impl Scenario {
    /// The defaults (thesis baseline design, sidereal Earth rate) with the overrides.
    pub fn default_with(overrides: &[Override]) -> Result<Self, ScenarioError> {
        Self::from_toml("", "(defaults)", overrides)
    }

    /// Parses TOML text (`origin` names it in messages) and applies the overrides.
    pub fn from_toml(
        text: &str,
        origin: &str,
        overrides: &[Override],
    ) -> Result<Self, ScenarioError> {
        let edits = Edits {
            overrides: overrides.to_vec(),
            ..Edits::default()
        };
        Ok(Self::from_toml_edited(text, origin, &edits)?.0)
    }

    /// [`from_toml`](Self::from_toml) with command-line edits ([`Edits`]), and the warnings
    /// that name the keys a command-line method cleared.
    pub fn from_toml_edited(
        text: &str,
        origin: &str,
        edits: &Edits,
    ) -> Result<(Self, Vec<String>), ScenarioError> {
        let overrides = &edits.overrides;
        let mut warnings = Vec::new();
        let table = |warnings: &mut Vec<String>| -> Result<toml::Table, ScenarioError> {
            let mut table: toml::Table = toml::from_str(text).map_err(|e| {
                let at = e.span().map_or(String::new(), |span| {
                    let before = &text.as_bytes()[..span.start.min(text.len())];
                    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
                    format!(" (line {line})")
                });
                ScenarioError::Syntax {
                    origin: origin.into(),
                    message: format!("{}{at}", e.message().trim_end()),
                }
            })?;
            for key in &edits.unset {
                unset(&mut table, key)?;
            }
            // The file's keys give way to a command-line method; the command line's own
            // (--set) are validated against it.
            if let Some(m) = edits.method {
                warnings.clear();
                fit_to_method(&mut table, m, warnings);
            }
            for o in overrides {
                o.apply(&mut table)?;
            }
            if let Some(m) = edits.method {
                Override {
                    key: "run.method".into(),
                    value: toml::Value::String(m.name().into()),
                }
                .apply(&mut table)?;
            }
            Ok(table)
        };
        let scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table(
            &mut warnings,
        )?))
        .map_err(|e| {
            let key = e.path().to_string();
            let message = readable_floats(e.inner().message());
            let message = integer_message(&key, &message).unwrap_or(message);
            // The probe reads the table again (the error path only: no copy per load).
            let names = not_a_name(&message)
                .then(|| table(&mut Vec::new()))
                .and_then(Result::ok)
                .and_then(|t| expected_names(t, &key));
            ScenarioError::Key {
                key,
                message: names.unwrap_or(message),
            }
        })?;
        scenario.validate()?;
        Ok((scenario, warnings))
    }

    /// Range checks of every section that does not need a model (the design's own checks
    /// included); the model's own checks run when it is built ([`crate::model::build`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.operations.validate()?;
        Ribbon::new(self.earth, self.ribbon)?;
        let key = |(k, m): (String, String)| ScenarioError::Key { key: k, message: m };
        self.base.validate().map_err(key)?;
        crate::check::within(
            "base.mass_kg",
            self.base.mass_kg,
            MIN_BASE_MASS_KG,
            MAX_BASE_MASS_KG,
            "kg",
        )
        .map_err(key)?;
        self.run.validate().map_err(key)?;
        self.validate_model_sections().map_err(key)?;
        self.finite_element
            .validate(
                self.model,
                self.ribbon.length_m,
                self.ribbon.stress_pa,
                self.ribbon.modulus_pa,
            )
            .map_err(key)?;
        let i = &self.initial;
        for (k, v, unit) in [
            ("initial.alpha_rad", i.alpha_rad, "rad"),
            ("initial.alpha_rate_rad_s", i.alpha_rate_rad_s, "rad/s"),
            ("initial.base_displacement_m", i.base_displacement_m, "m"),
            ("initial.base_velocity_m_s", i.base_velocity_m_s, "m/s"),
        ] {
            if !v.is_finite() {
                return Err(ScenarioError::Key {
                    key: k.into(),
                    message: format!("must be finite ({unit}), found {}", crate::check::show(v)),
                });
            }
        }
        // A rate that alone would swing the ribbon beyond |α| = 0.5 rad: |α̇| ≤ 0.5 Ω.
        let rate_max = 0.5 * self.earth.rotation_rate_rad_s;
        if i.alpha_rate_rad_s.abs() > rate_max {
            return Err(ScenarioError::Key {
                key: "initial.alpha_rate_rad_s".into(),
                message: format!(
                    "must be in [{}, {}] (rad/s, |α̇| ≤ 0.5 Ω: a faster start swings the ribbon \
                     beyond the model's |α| ≤ 0.5 rad), found {}",
                    crate::check::show_sig(-rate_max, 6),
                    crate::check::show_sig(rate_max, 6),
                    crate::check::show(i.alpha_rate_rad_s)
                ),
            });
        }
        if i.alpha_rad.abs() > crate::model::MAX_LIBRATION_RAD {
            return Err(ScenarioError::Key {
                key: "initial.alpha_rad".into(),
                message: format!(
                    "= {} rad is outside the model's range (|α| ≤ {} rad; the thesis expects milliradians)",
                    crate::check::show(i.alpha_rad),
                    crate::check::show(crate::model::MAX_LIBRATION_RAD)
                ),
            });
        }
        // The rigid model's free base slides along the local horizontal within 0.01 R (its
        // range of validity, crate::rigid::params::MAX_BASE_DISPLACEMENT_OVER_RADIUS): a start
        // beyond it is refused here, so that the run's validity roots only ever see the
        // bound crossed from inside.
        let base_max = crate::rigid::MAX_BASE_DISPLACEMENT_OVER_RADIUS * self.earth.radius_m;
        if i.base_displacement_m.abs() > base_max {
            return Err(ScenarioError::Key {
                key: "initial.base_displacement_m".into(),
                message: format!(
                    "must be in [{}, {}] (m, |d_b| ≤ 0.01 R: the base slides along the local \
                     horizontal, Ch. 3 assumes d_b ≪ R), found {}",
                    crate::check::show(-base_max),
                    crate::check::show(base_max),
                    crate::check::show(i.base_displacement_m)
                ),
            });
        }
        let climbers = self.climbers_in_model_units()?;
        let length = self.ribbon.length_m;
        if let Some(a) = &self.aerodynamics {
            a.validate(length)
                .map_err(|(k, m)| ScenarioError::Key { key: k, message: m })?;
        }
        self.validate_releases(&climbers, length)
    }

    /// The sections of the other models refused where they would be ignored: the keys of a
    /// section that only another model reads ([`ModelPolicy::own_sections`]: those that differ
    /// from their defaults); and the elastic section's Kelvin–Voigt time constant checked
    /// against its ceiling.
    ///
    /// [`ModelPolicy::own_sections`]: crate::model::registry::ModelPolicy::own_sections
    fn validate_model_sections(&self) -> Result<(), crate::check::KeyError> {
        if let Some(t) = self.elastic.kelvin_voigt_time_s {
            crate::check::within(
                "elastic.kelvin_voigt_time_s",
                t,
                0.0,
                MAX_KELVIN_VOIGT_TIME_S,
                "s",
            )?;
        }
        let own = crate::model::registry::entry(self.model).own_sections();
        let sections = [
            (
                "finite_element",
                changed_keys(&self.finite_element, &FiniteElementParams::default()),
            ),
            (
                "pendulum",
                changed_keys(&self.pendulum, &crate::pendulum::PendulumParams::default()),
            ),
        ];
        for (section, given) in sections {
            if own.contains(&section) {
                continue;
            }
            if let Some(first) = given.first() {
                let owner = crate::model::registry::MODELS
                    .iter()
                    .map(|(_, p)| *p)
                    .find(|p| p.own_sections().contains(&section))
                    .map_or("another model", |p| p.name());
                return Err((
                    format!("{section}.{first}"),
                    format!(
                        "applies to model = \"{owner}\" only; this scenario's model is \
                         \"{}\", which would ignore [{section}] ({} set): remove the section or \
                         set model = \"{owner}\"",
                        self.model.name(),
                        given.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The climbers in model units (τ = Ωt, fractions of the ribbon length L), each leg
    /// checked; the mass limit of Eq. (2.29) is the model's check (its ribbon).
    pub fn climbers_in_model_units(&self) -> Result<Vec<crate::climber::Climber>, ScenarioError> {
        let omega = self.earth.rotation_rate_rad_s;
        self.climbers
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                spec.to_climber(omega, self.ribbon.length_m)
                    .map_err(|(k, m)| ScenarioError::Key {
                        key: format!("climbers[{i}].{k}"),
                        message: m,
                    })
            })
            .collect()
    }

    /// The climbers in model units, each checked against m_e,max of Eq. (2.29) for the model's
    /// `ribbon` (the excess refused, or accepted with a warning under `run.accept_overstress`).
    pub fn climbers_within_limit(
        &self,
        ribbon: &Ribbon,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<crate::climber::Climber>, ScenarioError> {
        let s = self;
        let nu = s.operations.max_stress_increase_fraction;
        let limit = ribbon.max_climber_mass_kg(nu);
        let climbers = s.climbers_in_model_units()?;
        for (i, c) in climbers.iter().enumerate() {
            if c.mass_kg > limit {
                let ratio = c.mass_kg / limit;
                let text = format!(
                "climbers[{i}].mass_kg = {} kg exceeds m_e,max = {} kg of Eq. (2.29) for ν = {} by a factor {}: the base stress would rise by {} % of σ0",
                crate::check::show(c.mass_kg),
                crate::check::show_fixed(limit, 1),
                crate::check::show(nu),
                crate::check::show_fixed(ratio, 3),
                crate::check::show_fixed(100.0 * ratio * nu, 1)
            );
                if !s.run.accept_overstress {
                    return Err(ScenarioError::Key {
                    key: format!("climbers[{i}].mass_kg"),
                    message: format!(
                        "{text}; lower the mass, raise operations.max_stress_increase_fraction, or set run.accept_overstress = true"
                    ),
                });
                }
                warnings.push(format!("overstress accepted: {text}"));
            }
        }
        warnings.extend(crate::climber::atmosphere_speed_warnings(
            &climbers,
            s.ribbon.length_m,
            s.earth.rotation_rate_rad_s,
        ));
        Ok(climbers)
    }

    /// Checks `[[releases]]` against the climbers, the ribbon length (m) and the run's length.
    pub fn validate_releases(
        &self,
        climbers: &[crate::climber::Climber],
        length_m: f64,
    ) -> Result<(), ScenarioError> {
        let climber_count = climbers.len();
        let omega = self.earth.rotation_rate_rad_s;
        let duration = self
            .run
            .duration_s
            .unwrap_or_else(|| crate::run::default_duration_s(climbers, omega));
        let err = |i: usize, f: &str, message: String| ScenarioError::Key {
            key: format!("releases[{i}].{f}"),
            message,
        };
        for (i, r) in self.releases.iter().enumerate() {
            if r.climber >= climber_count {
                return Err(err(
                    i,
                    "climber",
                    format!(
                        "= {} but the scenario has {climber_count} climber(s)",
                        r.climber
                    ),
                ));
            }
            if let Some(t) = r.time_s {
                if !(t.is_finite() && (0.0..=duration).contains(&t)) {
                    return Err(err(
                        i,
                        "time_s",
                        format!(
                            "= {} s is outside the run, [0, {}] s",
                            crate::check::show(t),
                            crate::check::show_sig(duration, 6)
                        ),
                    ));
                }
            } else if r.trigger == ReleaseTrigger::Time {
                return Err(err(
                    i,
                    "time_s",
                    "is required for trigger = \"time\" (s)".into(),
                ));
            }
            match (r.trigger, r.altitude_m) {
                (ReleaseTrigger::Altitude, Some(a))
                    if !(a.is_finite() && a > 0.0 && a < length_m) =>
                {
                    return Err(err(
                        i,
                        "altitude_m",
                        format!(
                            "= {} m is outside the ribbon, (0, {}) m",
                            crate::check::show(a),
                            crate::check::show(length_m)
                        ),
                    ))
                }
                (ReleaseTrigger::Altitude, None) => {
                    return Err(err(
                        i,
                        "altitude_m",
                        "is required for trigger = \"altitude\" (m)".into(),
                    ))
                }
                (ReleaseTrigger::Time | ReleaseTrigger::Vertical, Some(_)) => {
                    return Err(err(
                        i,
                        "altitude_m",
                        "applies to trigger = \"altitude\" only".into(),
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The resolved scenario as TOML (for manifests).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenarios serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_are_rejected_with_their_path() {
        let e = Scenario::from_toml("[ribbon]\nlenght_m = 1e8\n", "t", &[]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("ribbon"), "{text}");
        assert!(text.contains("lenght_m"), "{text}");
        assert!(text.contains("length_m"), "suggests the known keys: {text}");
        let e = Scenario::from_toml("[ribon]\n", "t", &[]).unwrap_err();
        assert!(e.to_string().contains("ribon"));
    }

    #[test]
    fn wrong_types_name_the_key() {
        let e = Scenario::from_toml("[ribbon]\nstress_pa = \"high\"\n", "t", &[]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("ribbon.stress_pa"), "{text}");
    }

    #[test]
    fn overrides_set_nested_keys_and_are_validated() {
        let o = [
            Override::parse("ribbon.length_m=1.2e8").unwrap(),
            Override::parse("operations.climber_mass_kg = 500").unwrap(),
            Override::parse("description=quick check").unwrap(),
        ];
        let s = Scenario::default_with(&o).unwrap();
        assert_eq!(s.ribbon.length_m, 1.2e8);
        assert_eq!(s.operations.climber_mass_kg, Some(500.0));
        assert_eq!(s.description.as_deref(), Some("quick check"));
        let e =
            Scenario::default_with(&[Override::parse("ribbon.length_m=2e7").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("`ribbon.length_m`"), "{e}");
        let e =
            Scenario::default_with(&[Override::parse("ribbon.colour=red").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(Override::parse("novalue").is_err());
        assert!(Override::parse("a..b=1").is_err());
        let e = Scenario::default_with(&[Override::parse("description.x=1").unwrap()]);
        assert!(e.is_err());
    }

    #[test]
    fn overrides_reach_array_elements() {
        let text = "[[climbers]]\nmass_kg = 500.0\nto_fraction = 1.0\nspeed_km_h = 200.0\ntime_ratio = 0.1\n\n[run]\naccept_overstress = false\n";
        let s = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[0].time_ratio=1.5").unwrap()],
        )
        .unwrap();
        assert_eq!(s.climbers[0].time_ratio, Some(1.5));
        let e = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[3].mass_kg=1").unwrap()],
        )
        .unwrap_err();
        assert!(e.to_string().contains("climbers[3]"), "{e}");
        assert!(e.to_string().contains("1 element"), "{e}");
        let e = Scenario::from_toml(
            text,
            "t",
            &[Override::parse("climbers[0].speed_km_h=-3").unwrap()],
        )
        .unwrap_err();
        assert!(e.to_string().contains("climbers[0].speed_km_h"), "{e}");
    }

    #[test]
    fn resolved_scenarios_round_trip() {
        let s = Scenario::default_with(&[Override::number("earth.radius_m", 6.371e6)]).unwrap();
        let again = Scenario::from_toml(&s.to_toml(), "round trip", &[]).unwrap();
        assert_eq!(s, again);
    }

    #[test]
    fn unset_clears_file_keys_and_a_command_line_method_wins_over_them() {
        let text = "[run]\nmethod = \"bdf\"\nmax_order = 2\nnewton_max_iters = 4\nstability_limit_detection = true\n";
        let edits = |unset: &[&str], method| Edits {
            unset: unset.iter().map(|k| k.to_string()).collect(),
            overrides: Vec::new(),
            method,
        };
        let (s, w) =
            Scenario::from_toml_edited(text, "t", &edits(&["run.max_order"], None)).unwrap();
        assert_eq!((s.run.max_order, w.len()), (None, 0));
        let e = Scenario::from_toml_edited(text, "t", &edits(&["run.rtol"], None)).unwrap_err();
        assert!(e.to_string().contains("`run.rtol`: is not set"), "{e}");
        let erk = MethodName::ErkDp;
        let (s, w) = Scenario::from_toml_edited(text, "t", &edits(&[], Some(erk))).unwrap();
        assert_eq!(s.run.method, erk);
        assert_eq!((s.run.max_order, s.run.newton_max_iters), (None, None));
        assert!(!s.run.stability_limit_detection);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("--method erk-dp: run.max_order = 2"), "{w:?}");
        // Keys that fit the method stay.
        let (s, w) =
            Scenario::from_toml_edited(text, "t", &edits(&[], Some(MethodName::Adams))).unwrap();
        assert_eq!(
            (s.run.max_order, s.run.newton_max_iters),
            (Some(2), Some(4))
        );
        assert_eq!(w.len(), 1, "stability_limit_detection only: {w:?}");
        let text = without_keys(text, "t", &["run.max_order".into()]).unwrap();
        assert!(
            !text.contains("max_order") && text.contains("newton_max_iters"),
            "{text}"
        );
    }

    #[test]
    fn integer_keys_state_their_range() {
        let e =
            Scenario::default_with(&[Override::parse("run.max_order=-1").unwrap()]).unwrap_err();
        assert!(
            e.to_string().contains("a whole number in [1, 5]")
                && e.to_string().contains("found -1"),
            "{e}"
        );
        let e = Scenario::default_with(&[Override::parse("elastic.lateral_modes=2.5").unwrap()])
            .unwrap_err();
        assert!(
            e.to_string().contains("in [0, 400] (modes)") && e.to_string().contains("found 2.5"),
            "{e}"
        );
        let e =
            Scenario::default_with(&[
                Override::parse("climbers[99999999999999999999].mass_kg=1").unwrap()
            ])
            .unwrap_err();
        assert!(e.to_string().contains("beyond any array"), "{e}");
    }
}
