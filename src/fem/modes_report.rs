//! The finite-element ribbon's `modes` report: M q̈ + G q̇ + K q = 0 about the static
//! equilibrium (src/fem/modes.rs), in plane without and with Coriolis, and out of plane in
//! 3-D.

use super::modes::{FemModes, ModePlane};
use super::FemModel;
use crate::linear_modes::{ModesError, ModesOptions};
use crate::model::registry::{periods_h, show_periods, ModesReport, ModesRequest, ReportError};
use crate::scenario::Scenario;

/// One problem's modes and its name.
struct Problem {
    name: &'static str,
    caption: &'static str,
    modes: FemModes,
    shift: f64,
}

/// The shift a singular stiffness (a mobile base without anchor: a rigid-body mode) is
/// retried with, per Ω² (undamped) or per Ω (gyroscopic).
const RIGID_BODY_SHIFT: f64 = -1e-3;

const COMPONENT: [&str; 3] = ["vertical", "horizontal", "out_of_plane"];

fn solve(
    m: &mut FemModel,
    eq: &[f64],
    plane: ModePlane,
    coriolis: bool,
    nev: usize,
) -> Result<(FemModes, f64), ReportError> {
    let mut opts = ModesOptions {
        nev,
        ..ModesOptions::default()
    };
    let fail = |e: ModesError| match e {
        // The solver's count is the command's --count.
        ModesError::Input(m) if m.starts_with("nev = ") => ReportError::input(format!(
            "--count {}: this mesh has fewer; raise finite_element.elements (--set) or lower \
             --count",
            m.trim_start_matches("nev = ")
                .replace("the number of modes must be", "modes per problem must be")
        )),
        ModesError::Input(_) => ReportError::input(e),
        _ => ReportError::run(format!("finite-element modes: {e}")),
    };
    match m.modes_with(eq, plane, coriolis, &opts) {
        Err(ModesError::Singular { .. }) => {
            opts.shift = RIGID_BODY_SHIFT;
            let r = m.modes_with(eq, plane, coriolis, &opts).map_err(fail)?;
            Ok((r, opts.shift))
        }
        r => Ok((r.map_err(fail)?, 0.0)),
    }
}

/// The modes count of `--count`, checked, after refusing the elastic model's flags.
fn count(r: &ModesRequest) -> Result<usize, ReportError> {
    if r.longitudinal_modes.is_some()
        || r.lateral_modes.is_some()
        || r.basis.is_some()
        || r.convergence
    {
        return Err(ReportError::input(
            "--longitudinal-modes, --lateral-modes, --basis and --convergence apply to the \
             elastic model; with model = \"finite-element\" set finite_element.elements \
             (--set) and --count"
                .to_string(),
        ));
    }
    let nev = r.count.unwrap_or(10);
    if !(1..=100).contains(&nev) {
        return Err(ReportError::input(format!(
            "--count = {nev}: modes per problem must be in [1, 100]"
        )));
    }
    Ok(nev)
}

/// Every problem's modes.
fn problems(
    s: &Scenario,
    m: &mut FemModel,
    eq: &[f64],
    nev: usize,
) -> Result<Vec<Problem>, ReportError> {
    let mut problems = Vec::new();
    let mut push = |name, caption, plane, coriolis| -> Result<(), ReportError> {
        let (modes, shift) = solve(m, eq, plane, coriolis, nev)?;
        problems.push(Problem {
            name,
            caption,
            modes,
            shift,
        });
        Ok(())
    };
    push(
        "in_plane",
        "in plane, no Coriolis",
        ModePlane::InPlane,
        false,
    )?;
    push(
        "in_plane_coriolis",
        "in plane, Coriolis",
        ModePlane::InPlane,
        true,
    )?;
    if s.finite_element.out_of_plane {
        push("out_of_plane", "out of plane", ModePlane::OutOfPlane, false)?;
    }
    Ok(problems)
}

/// The mode shapes as long-format CSV (problem, mode, node, altitude_m, component, shape).
fn shapes_csv(problems: &[Problem], altitude: &[f64]) -> Vec<u8> {
    use std::fmt::Write;
    let mut csv = String::from("problem,mode,node,altitude_m,component,shape\n");
    for p in problems {
        for (k, shape) in p.modes.shapes.iter().enumerate() {
            for (&(node, c), v) in p.modes.coordinates.iter().zip(shape) {
                let _ = writeln!(
                    csv,
                    "{},{k},{node},{},{},{v:e}",
                    p.name, altitude[node], COMPONENT[c]
                );
            }
        }
    }
    csv.into_bytes()
}

fn json(
    s: &Scenario,
    m: &FemModel,
    problems: &[Problem],
    altitude: Vec<f64>,
) -> Result<String, ReportError> {
    let omega = m.omega;
    let list: Vec<serde_json::Value> = problems
        .iter()
        .map(|p| {
            serde_json::json!({
                "problem": p.name,
                "method": p.modes.method,
                "shift": p.shift,
                "frequencies": p.modes.frequencies,
                "periods_h": periods_h(&p.modes.frequencies, omega),
                "residuals": p.modes.residuals,
                "shape_coordinates": p.modes.coordinates.iter()
                    .map(|&(n, c)| serde_json::json!([n, COMPONENT[c]]))
                    .collect::<Vec<_>>(),
                "shapes": p.modes.shapes,
            })
        })
        .collect();
    let value = serde_json::json!({
        "model": "finite-element",
        "rotation_rate_rad_s": omega,
        "elements": m.elements(),
        "out_of_plane": s.finite_element.out_of_plane,
        "base_fixed": s.base.fixed,
        "node_altitudes_m": altitude,
        "problems": list,
    });
    Ok(format!(
        "{}\n",
        serde_json::to_string_pretty(&value).map_err(ReportError::run)?
    ))
}

fn text(s: &Scenario, m: &FemModel, problems: &[Problem]) -> String {
    let omega = m.omega;
    let mut out = format!(
        "Finite-element ribbon modes about the static equilibrium, Ω = {omega:.10e} rad/s, \
         {} elements ({:?} mesh), {} base, {}\n",
        m.elements(),
        s.finite_element.mesh,
        if s.base.fixed { "fixed" } else { "mobile" },
        if s.finite_element.out_of_plane {
            "3-D"
        } else {
            "in plane"
        },
    );
    for p in problems {
        let f = &p.modes.frequencies;
        let shift = if p.shift != 0.0 {
            format!(", shift {}", p.shift)
        } else {
            String::new()
        };
        out.push_str(&format!(
            "  {} ({}{shift}):\n    frequencies (per Ω): {}\n    periods (h):         {}\n",
            p.caption,
            p.modes.method,
            f.iter()
                .map(|w| format!("{w:.6}"))
                .collect::<Vec<_>>()
                .join("  "),
            show_periods(&periods_h(f, omega))
        ));
    }
    out
}

/// The report: text, or pretty JSON with `request.json`; the shapes' CSV with
/// `request.shapes_csv`.
pub fn report(s: &Scenario, request: &ModesRequest) -> Result<ModesReport, ReportError> {
    let nev = count(request)?;
    let mut m = FemModel::from_scenario(s)?;
    let eq = m.equilibrium_state().to_vec();
    let problems = problems(s, &mut m, &eq, nev)?;
    let (d, b) = (m.d, m.block());
    let altitude: Vec<f64> = (0..m.nodes())
        .map(|n| {
            let r: f64 = (0..d).map(|c| eq[n * b + c].powi(2)).sum::<f64>().sqrt();
            r * m.l0 - m.ribbon.earth.radius_m
        })
        .collect();
    let shapes = request.shapes_csv.then(|| shapes_csv(&problems, &altitude));
    let text = if request.json {
        json(s, &m, &problems, altitude)?
    } else {
        text(s, &m, &problems)
    };
    Ok(ModesReport {
        text,
        shapes_csv: shapes,
    })
}
