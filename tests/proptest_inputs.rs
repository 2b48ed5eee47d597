//! Property tests of the scenario parser, `--set` overrides and the `design` report (issue 9 D):
//! every input either succeeds with finite outputs or fails with an error naming a key, and
//! nothing panics. Values mix ordinary ranges with hostile ones (0, −x, NaN, ±inf, 1e300,
//! 1e-300, huge integers, strings, arrays, nested tables, unknown keys).
//!
//! In-process cases: 6,000 scenario documents, 3,000 override sets, 3,000 designs, 3,000
//! finite-element documents, 3,000 method names (parsed, and given as a command-line method
//! over generated `[run]` tables), 3,000 mutated `sweep merge` parts: 21,000; plus 50 runs of
//! the real binary. The seed is fixed (set `PROPTEST_RNG_SEED` to explore others).

mod common;

use proptest::prelude::*;
use proptest::strategy::Union;
use proptest::test_runner::{Config, RngSeed};
use space_elevator::design::{DesignReport, OperationsParams, RibbonParams};
use space_elevator::earth::Earth;
use space_elevator::scenario::{Override, Scenario, ScenarioError};
use toml::Value;

/// Shipped scenarios the documents and overrides start from ("" is the built-in defaults).
const BASES: [&str; 6] = [
    "",
    include_str!("../scenarios/thesis-baseline.toml"),
    include_str!("../scenarios/thesis-fig4-2.toml"),
    include_str!("../scenarios/thesis-fig4-6.toml"),
    include_str!("../scenarios/thesis-fig5-5.toml"),
    include_str!("../scenarios/release-at-geo.toml"),
];

/// Top-level keys and sections of a scenario: an error must name one of these (or the
/// unknown key the generator put in, all of which start with `zz`).
const ROOTS: [&str; 13] = [
    "description",
    "finite_element",
    "earth",
    "ribbon",
    "operations",
    "model",
    "base",
    "elastic",
    "climbers",
    "aerodynamics",
    "initial",
    "releases",
    "run",
];

fn config(cases: u32) -> Config {
    let default = Config::default();
    Config {
        cases,
        // Found failures become named tests; nothing is written into the tree.
        failure_persistence: None,
        rng_seed: match default.rng_seed {
            RngSeed::Random => RngSeed::Fixed(0x5ACE_E1E7),
            seed => seed,
        },
        ..default
    }
}

// ---------------------------------------------------------------------------------------------
// Generators

/// Hostile numbers: zeros, extremes, non-finite values and arbitrary bit patterns.
fn hostile() -> BoxedStrategy<f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e300),
        Just(1e-300),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        -1e6..1e6f64,
        any::<f64>(),
    ]
    .boxed()
}

/// A number near `typical` (within a decade, either sign) or a hostile one.
fn number(typical: f64) -> BoxedStrategy<f64> {
    prop_oneof![
        4 => (-1.0..1.0f64).prop_map(move |e| typical * 10f64.powf(e)),
        1 => Just(typical),
        1 => (-1.0..1.0f64).prop_map(move |e| -typical * 10f64.powf(e)),
        2 => hostile(),
    ]
    .boxed()
}

/// A value of the wrong kind for most keys.
fn junk() -> BoxedStrategy<Value> {
    let scalar = prop_oneof![
        "[a-z0-9 .-]{0,12}".prop_map(Value::String),
        any::<i64>().prop_map(Value::Integer),
        hostile().prop_map(Value::Float),
        any::<bool>().prop_map(Value::Boolean),
    ];
    prop_oneof![
        4 => scalar.clone(),
        1 => prop::collection::vec(scalar.clone(), 0..4).prop_map(Value::Array),
        1 => prop::collection::vec(("[a-z_]{1,8}", scalar), 0..3)
            .prop_map(|kv| Value::Table(kv.into_iter().collect())),
    ]
    .boxed()
}

/// What a scenario key holds.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// A float near this typical value.
    Num(f64),
    /// An integer up to about twice this.
    Int(i64),
    Bool,
    /// One of these words.
    Word(&'static [&'static str]),
    /// A list of floats near this value.
    Nums(f64),
    /// `[[t_s, eastward_m_s]]` rows.
    WindTable,
    /// A list of leg tables.
    Legs,
}

fn typed(kind: Kind) -> BoxedStrategy<Value> {
    match kind {
        Kind::Num(t) => number(t).prop_map(Value::Float).boxed(),
        Kind::Int(t) => prop_oneof![
            4 => (0..=2 * t).prop_map(Value::Integer),
            1 => any::<i64>().prop_map(Value::Integer),
            1 => Just(Value::Integer(-1)),
        ]
        .boxed(),
        Kind::Bool => any::<bool>().prop_map(Value::Boolean).boxed(),
        Kind::Word(words) => prop_oneof![
            4 => prop::sample::select(words).prop_map(|w| Value::String(w.into())),
            1 => "[a-z-]{0,10}".prop_map(Value::String),
        ]
        .boxed(),
        Kind::Nums(t) => prop::collection::vec(number(t).prop_map(Value::Float), 0..4)
            .prop_map(Value::Array)
            .boxed(),
        Kind::WindTable => prop::collection::vec((number(1e5), number(30.0)), 0..4)
            .prop_map(|rows| {
                Value::Array(
                    rows.into_iter()
                        .map(|(t, w)| Value::Array(vec![Value::Float(t), Value::Float(w)]))
                        .collect(),
                )
            })
            .boxed(),
        Kind::Legs => prop::collection::vec(table(LEG), 0..3)
            .prop_map(|legs| Value::Array(legs.into_iter().map(Value::Table).collect()))
            .boxed(),
    }
}

/// A value for a key of this kind: mostly of the right type, sometimes junk.
fn value(kind: Kind) -> BoxedStrategy<Value> {
    prop_oneof![9 => typed(kind), 1 => junk()].boxed()
}

type Keys = &'static [(&'static str, Kind)];

const EARTH: Keys = &[
    ("gravitational_parameter_m3_s2", Kind::Num(3.986e14)),
    ("radius_m", Kind::Num(6.378e6)),
    ("rotation_rate_rad_s", Kind::Num(7.29e-5)),
];
const RIBBON: Keys = &[
    ("length_m", Kind::Num(1e8)),
    ("stress_pa", Kind::Num(35e9)),
    ("density_kg_m3", Kind::Num(1300.0)),
    ("modulus_pa", Kind::Num(1e12)),
    ("max_area_m2", Kind::Num(1e-5)),
];
const OPERATIONS: Keys = &[
    ("max_stress_increase_fraction", Kind::Num(0.1)),
    ("climber_mass_kg", Kind::Num(500.0)),
    ("electricity_usd_per_mj", Kind::Num(0.012)),
    ("efficiency", Kind::Num(0.3)),
    ("payload_fraction", Kind::Num(0.65)),
];
const BASE: Keys = &[
    ("mass_kg", Kind::Num(5e7)),
    ("displacement_scale_m", Kind::Num(10.0)),
    ("anchor_stiffness_n_m", Kind::Num(1e3)),
    ("anchor_damping_n_s_m", Kind::Num(1e3)),
    ("torsional_stiffness_n_m_rad", Kind::Num(1e12)),
    ("fixed", Kind::Bool),
    (
        "thrust_reaction",
        Kind::Word(&["internal", "thesis-external"]),
    ),
];
const ELASTIC: Keys = &[
    ("longitudinal_modes", Kind::Int(4)),
    ("lateral_modes", Kind::Int(4)),
    ("aerodynamic_mode", Kind::Bool),
    ("basis", Kind::Word(&["legendre", "monomial"])),
    ("damping_ratio", Kind::Num(0.05)),
    ("kelvin_voigt_time_s", Kind::Num(10.0)),
    ("output_altitudes_m", Kind::Nums(1e6)),
];
const LEG: Keys = &[
    ("to_fraction", Kind::Num(0.5)),
    ("to_altitude_m", Kind::Num(3e7)),
    ("speed_km_h", Kind::Num(280.0)),
    ("time_ratio", Kind::Num(0.1)),
    ("dwell_s", Kind::Num(1e4)),
    ("start_s", Kind::Num(1e5)),
];
const CLIMBER: Keys = &[
    ("mass_kg", Kind::Num(800.0)),
    ("start_s", Kind::Num(1e4)),
    ("from_fraction", Kind::Num(0.1)),
    ("from_altitude_m", Kind::Num(1e6)),
    ("to_fraction", Kind::Num(0.5)),
    ("to_altitude_m", Kind::Num(3e7)),
    ("speed_km_h", Kind::Num(280.0)),
    ("time_ratio", Kind::Num(0.1)),
    ("legs", Kind::Legs),
];
const AERODYNAMICS: Keys = &[
    ("effective_width_m", Kind::Num(0.05)),
    ("drag_coefficient", Kind::Num(1.0)),
    ("sea_level_density_kg_m3", Kind::Num(1.3)),
    ("scale_height_m", Kind::Num(7074.0)),
    ("top_altitude_m", Kind::Num(1e5)),
    ("wind_eastward_m_s", Kind::Num(-30.0)),
    ("wind_table", Kind::WindTable),
    ("force_model", Kind::Word(&["thesis", "drag-only"])),
];
const INITIAL: Keys = &[
    ("alpha_rad", Kind::Num(1e-3)),
    ("alpha_rate_rad_s", Kind::Num(1e-8)),
    ("base_displacement_m", Kind::Num(10.0)),
    ("base_velocity_m_s", Kind::Num(1e-3)),
];
const RELEASE: Keys = &[
    ("climber", Kind::Int(1)),
    ("trigger", Kind::Word(&["time", "vertical", "altitude"])),
    ("time_s", Kind::Num(5e5)),
    ("altitude_m", Kind::Num(3.6e7)),
];
const RUN: Keys = &[
    ("duration_s", Kind::Num(1e5)),
    ("output_interval_s", Kind::Num(3600.0)),
    (
        "method",
        Kind::Word(&["bdf", "adams", "erk-dp", "erk-default"]),
    ),
    ("rtol", Kind::Num(1e-8)),
    ("atol_alpha_rad", Kind::Num(1e-12)),
    ("atol_alpha_rate_rad_s", Kind::Num(1e-17)),
    ("atol_base_m", Kind::Num(1e-6)),
    ("atol_base_velocity_m_s", Kind::Num(1e-11)),
    ("atol_modal", Kind::Num(1e-12)),
    ("jacobian", Kind::Word(&["analytic", "difference-quotient"])),
    ("max_steps", Kind::Int(100_000)),
    ("max_step_s", Kind::Num(100.0)),
    ("max_order", Kind::Int(5)),
    ("stability_limit_detection", Kind::Bool),
    ("accept_overstress", Kind::Bool),
];

/// The tables of a scenario, by name.
const SECTIONS: [(&str, Keys); 9] = [
    ("earth", EARTH),
    ("ribbon", RIBBON),
    ("operations", OPERATIONS),
    ("base", BASE),
    ("elastic", ELASTIC),
    ("aerodynamics", AERODYNAMICS),
    ("initial", INITIAL),
    ("run", RUN),
    ("climbers", CLIMBER),
];

/// A table of up to five of `keys` (rarely an unknown key).
fn table(keys: Keys) -> BoxedStrategy<toml::Table> {
    let mut entries: Vec<BoxedStrategy<(String, Value)>> = keys
        .iter()
        .map(|&(k, kind)| value(kind).prop_map(move |v| (k.to_string(), v)).boxed())
        .collect();
    entries.push(("zz[a-z_]{0,6}", junk()).boxed());
    prop::collection::vec(Union::new(entries), 0..6)
        .prop_map(|kv| kv.into_iter().collect())
        .boxed()
}

/// A change to a scenario: sections to merge key by key, arrays of tables to replace.
fn changes() -> BoxedStrategy<Vec<(String, Value)>> {
    let mut entries: Vec<BoxedStrategy<(String, Value)>> = SECTIONS
        .iter()
        .filter(|(name, _)| *name != "climbers")
        .map(|&(name, keys)| {
            table(keys)
                .prop_map(move |t| (name.to_string(), Value::Table(t)))
                .boxed()
        })
        .collect();
    entries.push(
        prop::collection::vec(table(CLIMBER), 0..3)
            .prop_map(|c| {
                let c = c.into_iter().map(Value::Table).collect();
                ("climbers".to_string(), Value::Array(c))
            })
            .boxed(),
    );
    entries.push(
        prop::collection::vec(table(RELEASE), 0..2)
            .prop_map(|r| {
                let r = r.into_iter().map(Value::Table).collect();
                ("releases".to_string(), Value::Array(r))
            })
            .boxed(),
    );
    entries.push(
        typed(Kind::Word(&["rigid", "elastic"]))
            .prop_map(|v| ("model".to_string(), v))
            .boxed(),
    );
    entries.push(
        value(Kind::Word(&["a case"]))
            .prop_map(|v| ("description".to_string(), v))
            .boxed(),
    );
    entries.push(("zz[a-z_]{0,6}", junk()).boxed());
    prop::collection::vec(Union::new(entries), 0..5).boxed()
}

/// A base scenario with the changes merged in.
fn document(base: &str, changes: Vec<(String, Value)>) -> toml::Table {
    let mut doc: toml::Table = toml::from_str(base).expect("shipped scenarios parse");
    for (name, v) in changes {
        match (doc.get_mut(&name), v) {
            (Some(Value::Table(old)), Value::Table(new)) => old.extend(new),
            (_, v) => {
                doc.insert(name, v);
            }
        }
    }
    doc
}

/// Scenario keys an override may name (some deliberately wrong).
fn override_key() -> BoxedStrategy<String> {
    let mut paths: Vec<String> = Vec::new();
    for (name, keys) in SECTIONS {
        for (k, _) in keys {
            if name == "climbers" {
                paths.push(format!("climbers[0].{k}"));
                paths.push(format!("climbers[1].{k}"));
            } else {
                paths.push(format!("{name}.{k}"));
            }
        }
    }
    paths.extend(
        [
            "model",
            "description",
            "releases[0].time_s",
            "climbers[0].legs[0].speed_km_h",
            "climbers.mass_kg",
            "aerodynamics.wind_table[0]",
            "run.rtol.x",
            "zz.unknown",
            "ribbon",
        ]
        .map(String::from),
    );
    prop_oneof![
        9 => prop::sample::select(paths),
        1 => "[a-z_.\\[\\]0-9]{0,16}",
    ]
    .boxed()
}

/// Override values as typed on a command line, hostile ones included.
fn override_value() -> BoxedStrategy<String> {
    prop_oneof![
        3 => number(1.0).prop_map(|x| format!("{x:e}")),
        1 => any::<f64>().prop_map(|x| x.to_string()),
        2 => prop::sample::select(&[
            "1e400", "-1e400", "1e-400", "inf", "-inf", "nan", "+inf", "1e300", "0", "-5",
            "99999999999999999999", "-99999999999999999999", ".5", "1.", "007", "1_000",
            "abc", "\"quoted\"", "[1, 2]", "[[0, 1], [1, 2]]", "{ a = 1 }", "true", "",
            "1e", "--1", "0x10", "1 2", "=", "bdf", "elastic", "1\nx = 2",
        ][..])
        .prop_map(String::from),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => "[ -~]{0,12}",
    ]
    .boxed()
}

// ---------------------------------------------------------------------------------------------
// Properties

/// The longest run of decimal digits in `text` (a number printed in full has hundreds).
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// A key names the input: a known section or top-level key, or the generator's unknown key.
fn names_a_key(key: &str) -> bool {
    let root = key.split(['.', '[']).next().unwrap_or("");
    ROOTS.contains(&root) || root.starts_with("zz")
}

/// What an error is judged against.
#[derive(Debug, Clone, Copy)]
struct Judge<'a> {
    /// Check that numbers are printed readably (not when the input had one typed in full).
    digits: bool,
    /// Keys the overrides named (an error may name one of them, even an unknown one).
    overrides: &'a [String],
}

/// The error of a refused scenario names a key (or the override that could not be read).
fn check_error(e: &ScenarioError, judge: Judge) -> Result<(), TestCaseError> {
    let text = e.to_string();
    let given = |key: &str| {
        let root = key.split(['.', '[']).next().unwrap_or(key);
        !root.is_empty() && judge.overrides.iter().any(|o| o.starts_with(root))
    };
    match e {
        ScenarioError::Key { key, message } => {
            // serde names an unknown top-level key by the root path ".".
            let ok =
                names_a_key(key) || given(key) || (key == "." && message.contains("unknown field"));
            prop_assert!(ok, "error names no key: {text}");
            prop_assert!(!message.is_empty(), "{text}");
        }
        ScenarioError::Design(d) => {
            prop_assert!(names_a_key(&d.key) || given(&d.key), "{text}")
        }
        // It echoes the text given on the command line.
        ScenarioError::OverrideSyntax(_) => return Ok(()),
        ScenarioError::Syntax { .. } | ScenarioError::Io { .. } => {
            prop_assert!(false, "generated scenarios are valid TOML: {text}")
        }
    }
    if judge.digits {
        prop_assert!(longest_digit_run(&text) < 20, "a number in full: {text}");
    }
    Ok(())
}

/// Every f64 of a design report is finite (NaN and ±inf serialise as JSON null); the
/// optional climber stress is null only without a climber mass.
fn check_report(r: &DesignReport) -> Result<(), TestCaseError> {
    let json = serde_json::to_value(r).expect("reports serialise");
    let mut stack = vec![(String::new(), &json)];
    while let Some((path, v)) = stack.pop() {
        match v {
            serde_json::Value::Null => prop_assert!(
                path == ".climber_stress_increase_fraction"
                    || path == ".operations.climber_mass_kg",
                "{path} is not finite in {json}"
            ),
            serde_json::Value::Object(m) => {
                stack.extend(m.iter().map(|(k, v)| (format!("{path}.{k}"), v)))
            }
            _ => {}
        }
    }
    prop_assert_eq!(
        r.climber_stress_increase_fraction.is_some(),
        r.operations.climber_mass_kg.is_some()
    );
    Ok(())
}

/// An accepted scenario: its design report is finite or refused naming a key (the report
/// checks its own outputs, which the scenario's validation does not compute), and the
/// scenario round-trips through TOML.
fn check_accepted(s: &Scenario) -> Result<(), TestCaseError> {
    match DesignReport::new(s.earth, s.ribbon, s.operations) {
        Ok(r) => check_report(&r)?,
        Err(e) => {
            prop_assert!(names_a_key(&e.key), "design refused naming no key: {e}");
            prop_assert!(
                longest_digit_run(&e.to_string()) < 20,
                "a number in full: {e}"
            );
        }
    }
    // Compared as TOML: the setups validate `[initial]`, so `initial.alpha_rad = nan` is
    // accepted by a scenario without climbers (and NaN ≠ NaN).
    let text = s.to_toml();
    match Scenario::from_toml(&text, "round trip", &[]) {
        Ok(again) => prop_assert_eq!(again.to_toml(), text),
        Err(e) => prop_assert!(false, "round trip refused: {e}\n{text}"),
    }
    Ok(())
}

fn check_scenario(text: &str, overrides: &[Override], judge: Judge) -> Result<(), TestCaseError> {
    match Scenario::from_toml(text, "generated", overrides) {
        Ok(s) => check_accepted(&s),
        Err(e) => check_error(&e, judge),
    }
}

proptest! {
    #![proptest_config(config(6_000))]

    #[test]
    fn generated_scenarios_are_accepted_finite_or_refused_naming_a_key(
        base in prop::sample::select(&BASES[..]),
        changes in changes(),
    ) {
        let text = toml::to_string(&document(base, changes)).expect("tables serialise");
        check_scenario(&text, &[], Judge { digits: true, overrides: &[] })?;
    }
}

proptest! {
    #![proptest_config(config(3_000))]

    #[test]
    fn overrides_are_accepted_finite_or_refused_naming_a_key(
        base in prop::sample::select(&BASES[..]),
        sets in prop::collection::vec((override_key(), override_value()), 1..4),
    ) {
        let keys: Vec<String> = sets.iter().map(|(k, _)| k.clone()).collect();
        // A value typed with many digits may come back in its error.
        let echoes = sets.iter().any(|(_, v)| longest_digit_run(v) >= 20);
        let judge = Judge { digits: !echoes, overrides: &keys };
        let mut overrides = Vec::new();
        for (k, v) in &sets {
            match Override::parse(&format!("{k}={v}")) {
                Ok(o) => overrides.push(o),
                Err(e) => return check_error(&e, judge),
            }
        }
        check_scenario(base, &overrides, judge)?;
    }
}

/// Earth, ribbon and operations parameters near the thesis's, or hostile.
fn design_inputs() -> impl Strategy<Value = (Earth, RibbonParams, OperationsParams)> {
    let earth = (number(3.986e14), number(6.378e6), number(7.29e-5)).prop_map(|e| Earth {
        gravitational_parameter_m3_s2: e.0,
        radius_m: e.1,
        rotation_rate_rad_s: e.2,
    });
    let ribbon = (
        number(1e8),
        number(35e9),
        number(1300.0),
        number(1e12),
        number(1e-5),
    )
        .prop_map(|r| RibbonParams {
            length_m: r.0,
            stress_pa: r.1,
            density_kg_m3: r.2,
            modulus_pa: r.3,
            max_area_m2: r.4,
        });
    let operations = (
        number(0.1),
        prop::option::of(number(500.0)),
        number(0.012),
        number(0.3),
        number(0.65),
    )
        .prop_map(|o| OperationsParams {
            max_stress_increase_fraction: o.0,
            climber_mass_kg: o.1,
            electricity_usd_per_mj: o.2,
            efficiency: o.3,
            payload_fraction: o.4,
        });
    (earth, ribbon, operations)
}

fn check_design(
    (earth, ribbon, operations): (Earth, RibbonParams, OperationsParams),
) -> Result<(), TestCaseError> {
    match DesignReport::new(earth, ribbon, operations) {
        Ok(r) => check_report(&r),
        Err(e) => {
            let root = e.key.split('.').next().unwrap_or("");
            prop_assert!(["earth", "ribbon", "operations"].contains(&root), "{e}");
            prop_assert!(
                longest_digit_run(&e.to_string()) < 20,
                "a number in full: {e}"
            );
            Ok(())
        }
    }
}

proptest! {
    #![proptest_config(config(3_000))]

    #[test]
    fn designs_are_finite_or_refused_naming_a_key(inputs in design_inputs()) {
        check_design(inputs)?;
    }
}

proptest! {
    #![proptest_config(config(50))]

    /// The real binary: exit 0 with finite JSON, or exit 2 naming a key or the override.
    #[test]
    fn the_design_command_exits_0_or_2_naming_a_key(
        base in prop::sample::select(&[
            None,
            Some("scenarios/thesis-baseline.toml"),
            Some("scenarios/thesis-fig4-6.toml"),
            Some("scenarios/thesis-fig5-5.toml"),
        ][..]),
        sets in prop::collection::vec((override_key(), override_value()), 1..4),
    ) {
        let mut cmd = common::bin();
        cmd.arg("design").arg("--json");
        cmd.args(base);
        for (k, v) in &sets {
            cmd.arg("--set").arg(format!("{k}={v}"));
        }
        let out = cmd.output().expect("the binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        match out.status.code() {
            Some(0) => {
                let json: serde_json::Value =
                    serde_json::from_slice(&out.stdout).expect("JSON on stdout");
                let report = json.as_object().expect("an object");
                for (k, v) in report {
                    let optional = k == "climber_stress_increase_fraction";
                    prop_assert!(!v.is_null() || optional, "{k} is not finite: {json}");
                }
            }
            Some(2) => {
                let named = stderr.contains('`') || stderr.contains("--set");
                prop_assert!(named, "exit 2 naming no key: {stderr}");
                let echoes = sets.iter().any(|(_, v)| longest_digit_run(v) >= 20);
                if !echoes {
                    prop_assert!(longest_digit_run(&stderr) < 20, "a number in full: {stderr}");
                }
            }
            code => prop_assert!(false, "exit {code:?} for {sets:?}: {stderr}"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Finite-element keys, method names and `sweep merge`'s parser (issue 20)

const FINITE_ELEMENT: Keys = &[
    ("elements", Kind::Int(200)),
    ("mesh", Kind::Word(&["uniform", "graded"])),
    ("grading_ratio", Kind::Num(10.0)),
    ("refinement_length_m", Kind::Num(2e6)),
    ("out_of_plane", Kind::Bool),
    ("damping_ratio", Kind::Num(0.05)),
    ("kelvin_voigt_time_s", Kind::Num(100.0)),
    ("rupture_stress_pa", Kind::Num(5e10)),
    ("tension_stride", Kind::Int(4)),
    ("snapshots", Kind::Int(6)),
    ("radial_atol", Kind::Num(1e-6)),
    ("climber_kernel_length_m", Kind::Num(1e5)),
];

/// Scenarios with a `[finite_element]` table: the shipped finite-element ones and a rigid one
/// (on which any key that differs from its default is refused).
const FE_BASES: [&str; 3] = [
    include_str!("../scenarios/fem-fig4-2.toml"),
    include_str!("../scenarios/fem-fig4-6.toml"),
    include_str!("../scenarios/thesis-fig4-2.toml"),
];

proptest! {
    #![proptest_config(config(3_000))]

    #[test]
    fn finite_element_tables_are_accepted_finite_or_refused_naming_a_key(
        base in prop::sample::select(&FE_BASES[..]),
        fe in table(FINITE_ELEMENT),
        model in prop::option::of(typed(Kind::Word(&["rigid", "elastic", "finite-element"]))),
        run in prop::option::of(table(RUN)),
    ) {
        let mut changes = vec![("finite_element".to_string(), Value::Table(fe.clone()))];
        changes.extend(model.map(|m| ("model".to_string(), m)));
        changes.extend(run.map(|r| ("run".to_string(), Value::Table(r))));
        let text = toml::to_string(&document(base, changes)).expect("tables serialise");
        match Scenario::from_toml(&text, "generated", &[]) {
            Ok(s) => {
                check_accepted(&s)?;
                // Only a finite-element scenario keeps finite-element keys of its own.
                if s.model != space_elevator::scenario::ModelKind::FiniteElement {
                    prop_assert_eq!(&s.finite_element, &Default::default());
                }
            }
            Err(e) => check_error(&e, Judge { digits: true, overrides: &[] })?,
        }
    }
}

/// Method names as typed: every accepted name, near misses (case, prefixes, suffixes) and junk.
fn method_text() -> BoxedStrategy<String> {
    use space_elevator::scenario::MethodName;
    let names: Vec<String> = MethodName::all()
        .iter()
        .map(|m| m.name().to_string())
        .collect();
    let near = prop::sample::select(names.clone()).prop_flat_map(|n| {
        prop_oneof![
            Just(n.to_uppercase()),
            Just(n.to_lowercase()),
            Just(format!(" {n}")),
            Just(format!("{n}x")),
            (0..n.len().max(1)).prop_map(move |k| n[..k].to_string()),
        ]
    });
    prop_oneof![
        4 => prop::sample::select(names),
        3 => near,
        1 => "[ -~]{0,30}",
    ]
    .boxed()
}

proptest! {
    #![proptest_config(config(3_000))]

    /// A name parses exactly when it is listed; a command-line method over a generated `[run]`
    /// table wins: it is the run's method, every key it clears is named in a warning, and any
    /// refusal names a key.
    #[test]
    fn method_names_parse_exactly_and_a_command_line_method_wins(
        text in method_text(),
        base in prop::sample::select(&BASES[..]),
        run in table(RUN),
    ) {
        use space_elevator::scenario::{Edits, MethodName};
        let listed = MethodName::all().into_iter().find(|m| m.name() == text);
        prop_assert_eq!(MethodName::parse(&text), listed);
        match text.parse::<MethodName>() {
            Ok(m) => prop_assert_eq!(Some(m), listed),
            Err(e) => {
                prop_assert!(listed.is_none());
                prop_assert!(e.contains("erk-dp") && e.contains("ARKODE_ARK548L2SA_8_4_5"), "{e}");
            }
        }
        let Some(method) = listed else { return Ok(()) };
        let doc = document(base, vec![("run".to_string(), Value::Table(run))]);
        let text = toml::to_string(&doc).expect("tables serialise");
        let edits = Edits { method: Some(method), ..Edits::default() };
        match Scenario::from_toml_edited(&text, "generated", &edits) {
            Ok((s, warnings)) => {
                prop_assert_eq!(s.run.method, method);
                for w in &warnings {
                    prop_assert!(w.contains("run.") && w.contains("cleared"), "{w}");
                }
            }
            Err(e) => {
                let text = e.to_string();
                // Keys that do not fit the method are cleared, never refused.
                prop_assert!(!text.contains("apply to") && !text.contains("applies to method"), "{text}");
                check_error(&e, Judge { digits: true, overrides: &[] })?;
            }
        }
    }
}

/// Two parts of a study of `rows` cases (even cases in part 0, odd in part 1) and the CSV an
/// unsharded run writes.
fn study_parts(values: &[f64]) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    use space_elevator::sweep::{to_csv, Design, Shard, DEFAULT_COLUMNS};
    let mut header = vec!["case".to_string(), "climbers[0].mass_kg".to_string()];
    header.extend(DEFAULT_COLUMNS.iter().map(|c| c.to_string()));
    let rows: Vec<_> = values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            (
                i,
                vec![format!("{}", 500 + i)],
                vec![v; DEFAULT_COLUMNS.len()],
            )
        })
        .collect();
    // The study's design: the parameter values of the rows, case i at index i.
    let grid: Vec<String> = rows.iter().map(|r| r.1[0].clone()).collect();
    let design = Design::parse(&[format!("climbers[0].mass_kg={}", grid.join(","))], None).unwrap();
    let part = |k: usize| {
        let mine: Vec<_> = rows.iter().filter(|r| r.0 % 2 == k).cloned().collect();
        to_csv(
            &header,
            &mine,
            Some(("00000000deadbeef", &design, Shard { index: k, count: 2 })),
        )
    };
    (part(0), part(1), to_csv(&header, &rows, None))
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Cut the part to this many bytes (modulo its length): always refused.
    Cut(usize),
    /// Replace a byte.
    Byte(usize, u8),
    /// Insert text at a byte.
    Insert(usize, String),
    /// Remove a line.
    DropLine(usize),
}

proptest! {
    #![proptest_config(config(3_000))]

    /// A part cut short is always refused; any other mutation merges into the whole study's
    /// CSV (the mutation changed nothing the merge reads) or a CSV of one row per case with
    /// every value in sweep's own format, or is refused naming the part; nothing panics.
    #[test]
    fn merge_refuses_cut_parts_and_reads_every_value_by_its_column(
        values in prop::collection::vec(hostile(), 2..6),
        which in 0..2usize,
        mutation in prop_oneof![
            (0..10_000usize).prop_map(Mutation::Cut),
            (0..10_000usize, any::<u8>()).prop_map(|(i, b)| Mutation::Byte(i, b)),
            (0..10_000usize, prop_oneof![
                Just("\n".to_string()), Just(",".to_string()), Just("abc".to_string()),
                Just("\"".to_string()), Just("e".to_string()), Just("0".to_string()),
                "[ -~]{0,8}",
            ]).prop_map(|(i, t)| Mutation::Insert(i, t)),
            (0..10usize).prop_map(Mutation::DropLine),
        ],
    ) {
        use space_elevator::sweep::merge;
        let (p0, p1, whole) = study_parts(&values);
        let mut parts = [p0, p1];
        let target = &mut parts[which];
        let cut = match &mutation {
            Mutation::Cut(k) => {
                let k = k % target.len();
                target.truncate(k);
                true
            }
            Mutation::Byte(i, b) => {
                let i = i % target.len();
                target[i] = *b;
                false
            }
            Mutation::Insert(i, t) => {
                let i = i % (target.len() + 1);
                target.splice(i..i, t.bytes());
                false
            }
            Mutation::DropLine(k) => {
                let text = String::from_utf8(target.clone()).expect("parts are text");
                let lines: Vec<&str> = text.split_inclusive('\n').collect();
                let k = k % lines.len();
                *target = lines.iter().enumerate().filter(|(j, _)| *j != k).map(|(_, l)| *l).collect::<String>().into_bytes();
                false
            }
        };
        let named = [("part-0.csv".to_string(), parts[0].clone()), ("part-1.csv".to_string(), parts[1].clone())];
        match merge(&named) {
            Ok(out) => {
                prop_assert!(!cut, "a part cut short was merged: {mutation:?}");
                if out != whole {
                    let text = String::from_utf8(out).expect("CSV is text");
                    let mut rdr = csv::ReaderBuilder::new().from_reader(text.as_bytes());
                    let width = rdr.headers().expect("a header").len();
                    let mut n = 0;
                    for r in rdr.records() {
                        let r = r.expect("merged rows read back");
                        prop_assert_eq!(r.len(), width);
                        for v in r.iter().skip(2) {
                            let x: f64 = v.parse().expect("numbers");
                            prop_assert_eq!(format!("{x:e}"), v);
                        }
                        n += 1;
                    }
                    prop_assert_eq!(n, values.len());
                }
            }
            Err(e) => prop_assert!(e.0.contains("part-") || e.0.starts_with("sweep merge:"), "{e}"),
        }
    }
}
