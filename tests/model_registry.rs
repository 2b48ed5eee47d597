//! One registry lists the models (src/model/registry.rs): every model kind has its entry,
//! named as the scenario's `model` key, and generic code in src/ names no model — neither a
//! model type, nor a `ModelKind` variant, nor a model's module, nor a match on a model's name —
//! outside the registry and the models' own folders.

use space_elevator::model::registry::{self, ModelKind, MODELS};
use space_elevator::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Files of src/ that name models, and why (everything else is generic and must ask the
/// registry).
const ALLOWED: [(&str, &str); 10] = [
    ("src/model/registry.rs", "the registry"),
    ("src/pendulum/", "the tethered pendulum's own folder"),
    ("src/rigid/", "the rigid ribbon's own folder"),
    ("src/elastic/", "the elastic ribbon's own folder"),
    ("src/fem/", "the finite-element ribbon's own folder"),
    (
        "src/scenario/",
        "the schema composes the models' own sections (their types, by `use`)",
    ),
    (
        "src/reproduce/",
        "the thesis's figures by chapter: Ch. 4 on the rigid ribbon, Ch. 5 on the elastic one",
    ),
    (
        "src/cli/bubble.rs",
        "the elastic ribbon's wind bubble (§5.5.4), a command of that model",
    ),
    (
        "src/cli/rigid_tools.rs",
        "`stability` on the rigid ribbon's closed forms of Ch. 4, and `plan`'s first guess from \
         them (Eqs. 4.40, 4.48), corrected on the scenario's own model",
    ),
    (
        "src/run/mod.rs",
        "`residual_eq4_23_rad`: Eq. (4.23)'s one-frequency residual from the rigid closed forms, \
         reported beside the modal residual",
    ),
];

/// What naming a model looks like in Rust source.
const NAMES: [&str; 16] = [
    "RigidModel",
    "PendulumModel",
    "ModelKind::Pendulum",
    "crate::pendulum",
    "space_elevator::pendulum",
    "ElasticModel",
    "FemModel",
    "ModelKind::Rigid",
    "ModelKind::Elastic",
    "ModelKind::FiniteElement",
    "crate::rigid",
    "crate::elastic",
    "crate::fem",
    "space_elevator::rigid",
    "space_elevator::elastic",
    "space_elevator::fem",
];

/// Name matches: `"rigid" =>`, `== "elastic"`.
const NAME_MATCHES: [&str; 4] = [
    "\"rigid\"",
    "\"elastic\"",
    "\"finite-element\"",
    "\"pendulum\"",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn generic_code_names_no_model() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    let mut found = Vec::new();
    let mut scanned = Vec::new();
    for path in files {
        let rel = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if ALLOWED.iter().any(|(p, _)| rel.starts_with(p)) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        scanned.push(rel.clone());
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            let named = NAMES.iter().any(|n| code.contains(n))
                || NAME_MATCHES.iter().any(|n| {
                    code.contains(&format!("{n} =>"))
                        || code.contains(&format!("== {n}"))
                        || code.contains(&format!("{n} if"))
                });
            if named {
                found.push(format!("{rel}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    for generic in [
        "src/bench.rs",
        "src/launch.rs",
        "src/cli/modes.rs",
        "src/cli/run.rs",
    ] {
        assert!(
            scanned.iter().any(|f| f == generic),
            "{generic} not scanned"
        );
    }
    assert!(
        found.is_empty(),
        "generic code names a model; ask the registry (space_elevator::model::registry) \
         instead:\n{}",
        found.join("\n")
    );
}

#[test]
fn every_model_kind_has_one_entry_named_as_its_scenario_key() {
    let kinds = [
        ModelKind::Rigid,
        ModelKind::Elastic,
        ModelKind::FiniteElement,
        ModelKind::Pendulum,
    ];
    assert_eq!(MODELS.len(), kinds.len());
    for kind in kinds {
        let key = serde_json::to_value(kind).unwrap();
        assert_eq!(key.as_str(), Some(registry::entry(kind).name()));
        assert_eq!(kind.name(), registry::entry(kind).name());
        assert!(registry::by_name(kind.name()).is_some());
    }
    assert!(registry::by_name("no-such-model").is_none());
}

#[test]
fn every_entry_builds_the_model_it_names() {
    for (kind, policy) in &MODELS {
        let s = Scenario {
            model: *kind,
            ..Scenario::default()
        };
        let model = policy.build(&s).unwrap();
        assert_eq!(model.name(), policy.name());
        let built = space_elevator::model::build(&s).unwrap();
        assert_eq!(built.name(), policy.name());
    }
}
