//! `space-elevator sensitivity`: how much each parameter moves a run's outputs, by CVODES's
//! forward sensitivities through the run (src/run/sensitivity.rs); a table, or JSON with the
//! derivatives and the elasticities (key / output) d output / d key.
use super::{emit, Failure, ScenarioArgs};
use space_elevator::run::{forward_sensitivities, SensitivityRun};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct SensitivityArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A parameter to differentiate by its scenario key, e.g. --param climbers[0].mass_kg
    /// (repeatable; the model's error lists the keys it differentiates).
    #[arg(long = "param", value_name = "KEY", required = true)]
    pub params: Vec<String>,
    /// Outputs to report (comma-separated; default: all the model's: residual_libration_rad,
    /// max_abs_libration_rad and its extrema such as max_abs_base_displacement_m).
    #[arg(long = "output", value_name = "NAME,…", value_delimiter = ',')]
    pub outputs: Vec<String>,
    /// forward (CVODES forward sensitivities) or adjoint.
    #[arg(long, default_value = "forward")]
    pub method: String,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: SensitivityArgs) -> Result<(), Failure> {
    let scenario = args.scenario.load(Vec::new())?;
    if args.method != "forward" {
        return Err(Failure::input(anyhow::anyhow!(
            "--method {}: only \"forward\" is built (the adjoint method is not yet)",
            args.method
        )));
    }
    let mut model = space_elevator::model::build(&scenario)?;
    for w in model.warnings() {
        super::note(format_args!("warning: {w}"));
    }
    let mut result =
        forward_sensitivities(model.as_mut(), &scenario, &args.params).map_err(|e| {
            match e.source {
                space_elevator::solver::SolverError::Input(_) if e.t_s == 0.0 => Failure::input(e),
                _ => Failure::run(e),
            }
        })?;
    if !args.outputs.is_empty() {
        let known: Vec<String> = result.outputs.iter().map(|o| o.name.clone()).collect();
        if let Some(bad) = args.outputs.iter().find(|o| !known.contains(o)) {
            return Err(Failure::input(anyhow::anyhow!(
                "--output {bad}: this run differentiates {}",
                known.join(", ")
            )));
        }
        result.outputs.retain(|o| args.outputs.contains(&o.name));
    }
    let text = if args.json {
        let mut s = serde_json::to_string_pretty(&json(&result)).map_err(Failure::run)?;
        s.push('\n');
        s
    } else {
        table(&result)
    };
    emit(&text)
}

type Table = BTreeMap<String, BTreeMap<String, f64>>;

/// `{"outputs", "sensitivities", "elasticities", "parameters", "method", "counts"}`.
fn json(r: &SensitivityRun) -> serde_json::Value {
    let outputs: BTreeMap<String, f64> = r
        .outputs
        .iter()
        .map(|o| (o.name.clone(), o.value))
        .collect();
    let (mut sens, mut elast) = (Table::new(), Table::new());
    for o in &r.outputs {
        let row = |f: &dyn Fn(usize, f64) -> f64| {
            r.keys
                .iter()
                .zip(&o.derivatives)
                .enumerate()
                .map(|(i, (k, d))| (k.clone(), f(i, *d)))
                .collect::<BTreeMap<_, _>>()
        };
        sens.insert(o.name.clone(), row(&|_, d| d));
        elast.insert(o.name.clone(), row(&|i, d| d * r.values[i] / o.value));
    }
    let parameters: BTreeMap<String, f64> = r
        .keys
        .iter()
        .cloned()
        .zip(r.values.iter().copied())
        .collect();
    serde_json::json!({
        "outputs": outputs,
        "sensitivities": sens,
        "elasticities": elast,
        "parameters": parameters,
        "method": r.method,
        "counts": {
            "steps": r.stats.steps,
            "rhs_evals": r.stats.rhs_evals,
            "sens_rhs_evals": r.sensitivity_stats.sens_rhs_evals,
            "jac_evals": r.stats.jac_evals,
        },
    })
}

/// The digest: per output its value, then per parameter d output/d key and the elasticity.
fn table(r: &SensitivityRun) -> String {
    let mut t = format!("sensitivities by {}\n", r.method);
    let width = r.keys.iter().map(|k| k.len()).max().unwrap_or(0).max(9);
    for o in &r.outputs {
        t.push_str(&format!("\n{} = {:.6e}\n", o.name, o.value));
        t.push_str(&format!(
            "  {:<width$}  {:>13}  {:>14}  {:>11}\n",
            "parameter", "value", "d output/d key", "elasticity"
        ));
        for ((k, v), d) in r.keys.iter().zip(&r.values).zip(&o.derivatives) {
            t.push_str(&format!(
                "  {k:<width$}  {v:>13.6e}  {d:>14.6e}  {:>11.4e}\n",
                d * v / o.value
            ));
        }
    }
    t.push_str(&format!(
        "\n{} steps, {} RHS and {} sensitivity RHS evaluations\n",
        r.stats.steps, r.stats.rhs_evals, r.sensitivity_stats.sens_rhs_evals
    ));
    t
}
