//! Command-line edits of a scenario: `--set key.path=value` overrides, `--unset` keys, and a
//! command-line `--method` with the keys that do not apply to it cleared; the messages that
//! make TOML's own errors name the key, the range and the unit.

use super::{MethodName, Scenario, ScenarioError};

/// An override value that TOML does not read: a number TOML's grammar refuses but Rust reads
/// (`.5`, `1.`, `007`, or an integer beyond 64 bits, taken as a float), an error for a number
/// beyond the range of an f64 (`1e400`), and otherwise the text as a bare string.
pub(super) fn bare_value(key: &str, raw: &str) -> Result<toml::Value, ScenarioError> {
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
pub(super) fn beyond_f64(key: &str, raw: &str) -> ScenarioError {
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
pub(super) fn readable_floats(message: &str) -> String {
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
pub(super) fn integer_range(key: &str) -> &'static str {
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
pub(super) fn integer_message(key: &str, message: &str) -> Option<String> {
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
pub(super) fn expected_names(mut probe: toml::Table, key: &str) -> Option<String> {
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

/// For a number key given something else than a number ("invalid type: boolean `true`,
/// expected f64"), its range and unit: the scenario's table with NaN at `key` makes the key's
/// own check (the model-free checks and the climbers') say them. `None` when no check
/// names the key; the caller then says "must be a number".
pub(super) fn expected_number(mut probe: toml::Table, key: &str, found: &str) -> Option<String> {
    let nan = Override {
        key: key.into(),
        value: toml::Value::Float(f64::NAN),
    };
    nan.apply(&mut probe).ok()?;
    let scenario: Scenario = toml::Value::Table(probe).try_into().ok()?;
    let e = scenario
        .validate()
        .and_then(|()| scenario.climbers_in_model_units().map(|_| ()))
        .err()?;
    let message = match e {
        ScenarioError::Key { key: k, message } if k == key => message,
        ScenarioError::Design(d) if d.key == key => d.message,
        _ => return None,
    };
    let rule = message.split(", found").next().unwrap_or(&message);
    Some(format!("{rule}, found {found}"))
}

/// What toml's "invalid type" message says a number key was given (`boolean `true``,
/// `string "abc"`, `map`), if it is that message.
pub(super) fn not_a_number(message: &str) -> Option<&str> {
    let given = message.strip_prefix("invalid type: ")?;
    given.strip_suffix(", expected f64")
}

/// Whether toml's message says a name key got something else than a string: its words for a
/// scalar or an array, and for a table.
pub(super) fn not_a_name(message: &str) -> bool {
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
pub(super) fn unset(table: &mut toml::Table, key: &str) -> Result<(), ScenarioError> {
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
pub(super) fn fit_to_method(
    table: &mut toml::Table,
    method: MethodName,
    warnings: &mut Vec<String>,
) {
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

    pub(super) fn apply(&self, table: &mut toml::Table) -> Result<(), ScenarioError> {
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
