//! `space-elevator modes`: modal analysis of the elastic ribbon (thesis §5.5.2–5.5.3), or of
//! the finite-element ribbon about its static equilibrium (`model = "finite-element"`).
use super::design::DesignFlags;
use super::{emit, Failure, ScenarioArgs};
use space_elevator::elastic::basis::LongitudinalBasis;
use space_elevator::elastic::modes::{generalized_eigen, Modes, TensionFactor};
use space_elevator::elastic::ElasticModel;
use space_elevator::scenario::Scenario;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub flags: DesignFlags,
    /// N, longitudinal modes (default: the scenario's [elastic] value).
    #[arg(long)]
    pub longitudinal_modes: Option<usize>,
    /// M, lateral modes.
    #[arg(long)]
    pub lateral_modes: Option<usize>,
    /// Longitudinal basis: legendre or monomial.
    #[arg(long, value_enum)]
    pub basis: Option<BasisArg>,
    /// Also the convergence tables (N = 5…40, M = 10…160) and the thesis's Table 5.2 (monomials).
    #[arg(long)]
    pub convergence: bool,
    /// Finite-element model: modes per problem (in plane, with Coriolis, out of plane), 1 to 100
    /// [default 10].
    #[arg(long)]
    pub count: Option<usize>,
    /// Finite-element model: also write the mode shapes as long-format CSV to this file
    /// (problem, mode, node, altitude_m, component, shape).
    #[arg(long, value_name = "FILE")]
    pub shapes_csv: Option<std::path::PathBuf>,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum BasisArg {
    Legendre,
    Monomial,
}

fn build(
    s: &Scenario,
    na: usize,
    nb: usize,
    basis: LongitudinalBasis,
) -> Result<ElasticModel, Failure> {
    ElasticModel::for_modes(s, na, nb, basis).map_err(Failure::input)
}

/// Not positive definite: name the keys that make it so.
fn not_pd(which: &str, keys: &str) -> Failure {
    Failure::run(anyhow::anyhow!(
        "the {which} mass matrix is not numerically positive definite with {keys}"
    ))
}

fn solve_pair(m: &ElasticModel) -> Result<(Option<Modes>, Modes, Modes), Failure> {
    let (ma, ka) = m.longitudinal_matrices();
    let (mb, kb) = m.lateral_matrices(TensionFactor::Exact);
    let (tb, tk) = m.lateral_matrices(TensionFactor::Thesis);
    let lateral_keys = format!(
        "elastic.lateral_modes = {} (--lateral-modes); try fewer lateral modes",
        m.modes.lateral
    );
    let lat = generalized_eigen(&mb, &kb).ok_or_else(|| not_pd("lateral", &lateral_keys))?;
    let lat_thesis = generalized_eigen(&tb, &tk).ok_or_else(|| not_pd("lateral", &lateral_keys))?;
    Ok((generalized_eigen(&ma, &ka), lat, lat_thesis))
}

/// Periods (h) of the positive frequencies; None for an unstable (ω² ≤ 0) mode.
fn periods_h(frequencies: &[f64], omega: f64) -> Vec<Option<f64>> {
    frequencies
        .iter()
        .map(|&f| (f > 0.0).then(|| 2.0 * std::f64::consts::PI / (f * omega) / 3600.0))
        .collect()
}

fn show_periods(periods: &[Option<f64>]) -> String {
    periods
        .iter()
        .take(8)
        .map(|p| p.map_or("unstable".into(), |p| format!("{p:.3}")))
        .collect::<Vec<_>>()
        .join("  ")
}

/// A warning for modes with ω² ≤ 0 (printed as −sqrt|ω²|, a growth rate, with no period).
fn unstable_warning(what: &str, modes: &Modes) -> Option<String> {
    let n = modes.eigenvalues.iter().filter(|&&l| l <= 0.0).count();
    (n > 0).then(|| {
        format!(
            "warning: {n} {what} mode(s) have ω² ≤ 0: the equilibrium is unstable in this model \
             for this design (the frequency printed is −sqrt(|ω²|), a growth rate per τ; no period)"
        )
    })
}

pub fn run(args: ModesArgs) -> Result<(), Failure> {
    let s = args.scenario.load(args.flags.overrides())?;
    if s.model == space_elevator::scenario::ModelKind::FiniteElement {
        return fem::run(&args, &s);
    }
    if args.count.is_some() || args.shapes_csv.is_some() {
        return Err(Failure::input(anyhow::anyhow!(
            "--count and --shapes-csv apply to model = \"finite-element\"; this scenario's \
             model is \"{}\" (use --longitudinal-modes, --lateral-modes)",
            format!("{:?}", s.model).to_lowercase()
        )));
    }
    let na = args
        .longitudinal_modes
        .unwrap_or(s.elastic.longitudinal_modes);
    let nb = args.lateral_modes.unwrap_or(s.elastic.lateral_modes);
    let basis = match args.basis {
        Some(BasisArg::Monomial) => LongitudinalBasis::Monomial,
        Some(BasisArg::Legendre) => LongitudinalBasis::Legendre,
        None => s.elastic.basis,
    };
    // The flags --longitudinal-modes, --lateral-modes and --basis set these keys.
    space_elevator::elastic::run::check_mode_counts(na, nb, basis).map_err(|(k, m)| {
        Failure::input(anyhow::anyhow!(
            "{k} (--longitudinal-modes, --lateral-modes, --basis): {m}"
        ))
    })?;
    let mut m = build(&s, na, nb, basis)?;
    let omega = m.omega;
    let (lon, lat, lat_thesis) = solve_pair(&m)?;
    let jacobian_keys = format!(
        "elastic.longitudinal_modes = {na}, elastic.basis = \"{}\" and elastic.lateral_modes = \
         {nb} (--longitudinal-modes, --basis, --lateral-modes); --basis legendre is well conditioned",
        format!("{basis:?}").to_lowercase()
    );
    let lin = m
        .try_linearised_frequencies(false)
        .ok_or_else(|| not_pd("time-domain", &jacobian_keys))?;
    let gyro = m
        .try_linearised_frequencies(true)
        .ok_or_else(|| not_pd("time-domain", &jacobian_keys))?;
    let warnings: Vec<String> = lon
        .as_ref()
        .and_then(|l| unstable_warning("longitudinal", l))
        .into_iter()
        .chain(unstable_warning("lateral", &lat))
        .collect();
    for w in &warnings {
        eprintln!("{w}");
    }
    let lon_periods = lon.as_ref().map(|l| periods_h(&l.frequencies, omega));
    let lat_periods = periods_h(&lat.frequencies, omega);
    // Closeness of the lateral modal matrix to the identity.
    let n_show = (nb + 1).min(10);
    let diag: Vec<f64> = (0..n_show).map(|j| lat.shapes[(j, j)].abs()).collect();
    let mut off: f64 = 0.0;
    for j in 0..nb + 1 {
        for i in 0..nb + 1 {
            if i != j {
                off = off.max(lat.shapes[(i, j)].abs());
            }
        }
    }
    let mut conv_lon = Vec::new();
    let mut conv_lat = Vec::new();
    let mut table52 = Vec::new();
    if args.convergence {
        for n in [5, 10, 20, 40] {
            let mm = build(&s, n, 1, LongitudinalBasis::Legendre)?;
            conv_lon.push((
                n,
                solve_pair(&mm)?
                    .0
                    .map(|md| md.frequencies.into_iter().take(5).collect::<Vec<_>>()),
            ));
        }
        for nl in [10, 20, 40, 80, 160] {
            let mm = build(&s, 1, nl, LongitudinalBasis::Legendre)?;
            conv_lat.push((
                nl,
                solve_pair(&mm)?
                    .1
                    .frequencies
                    .into_iter()
                    .take(6)
                    .collect::<Vec<_>>(),
            ));
        }
        for n in [3, 4, 5, 6, 8, 10, 12, 20] {
            let mm = build(&s, n, 1, LongitudinalBasis::Monomial)?;
            let r = solve_pair(&mm)?.0;
            table52.push((
                n,
                r.map(|md| {
                    (
                        md.frequencies.into_iter().take(5).collect::<Vec<_>>(),
                        md.eigenvalues.iter().any(|&l| l < 0.0),
                    )
                }),
            ));
        }
    }
    let value = serde_json::json!({
        "rotation_rate_rad_s": omega,
        "axial_frequency_ratio": m.omega_a2.sqrt(),
        "nominal_strain": m.eps0,
        "basis": format!("{basis:?}").to_lowercase(),
        "longitudinal_frequencies": lon.as_ref().map(|l| l.frequencies.clone()),
        "longitudinal_periods_h": lon_periods,
        "lateral_frequencies": lat.frequencies,
        "lateral_periods_h": lat_periods,
        "warnings": warnings,
        "lateral_frequencies_thesis_tension": lat_thesis.frequencies,
        "lateral_modal_matrix_abs_diagonal": diag,
        "longitudinal_shapes_columns": lon.as_ref().map(|l| (0..l.shapes.ncols()).map(|j| l.shapes.column(j).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>()),
        "lateral_shapes_columns": (0..lat.shapes.ncols().min(20)).map(|j| lat.shapes.column(j).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
        "lateral_modal_matrix_max_abs_off_diagonal": off,
        "linearised_frequencies_without_gyroscopic": lin,
        "linearised_frequencies_with_gyroscopic": gyro,
        "convergence_longitudinal_legendre": conv_lon,
        "convergence_lateral": conv_lat,
        "table_5_2_monomials": table52,
    });
    if args.json {
        return emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&value).map_err(Failure::run)?
        ));
    }
    let fmt = |v: &[f64], k: usize| {
        v.iter()
            .take(k)
            .map(|f| format!("{f:.4}"))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let mut out = format!(
        "Elastic ribbon modes (Ch. 5), Ω = {:.10e} rad/s, Ω̄a = {:.4}, ε0 = {:.4}, N = {na} ({basis:?}), M = {nb}\n",
        omega,
        m.omega_a2.sqrt(),
        m.eps0
    );
    match &lon {
        Some(l) => out.push_str(&format!(
            "  longitudinal (5.41):          {}\n  periods (h):                  {}\n",
            fmt(&l.frequencies, 8),
            show_periods(lon_periods.as_deref().unwrap_or_default())
        )),
        None => out.push_str(&format!(
            "  longitudinal (5.41): the mass matrix is not numerically positive definite with \
             elastic.basis = \"{}\", elastic.longitudinal_modes = {na}\n",
            format!("{basis:?}").to_lowercase()
        )),
    }
    out.push_str(&format!(
        "  lateral (5.43), mode 0 = α:   {}\n  periods (h):                  {}\n  lateral, thesis tension ε0−ε0²: {}\n",
        fmt(&lat.frequencies, 8),
        show_periods(&lat_periods),
        fmt(&lat_thesis.frequencies, 8)
    ));
    if nb >= 99 {
        out.push_str(&format!("  lateral mode 99: {:.2}\n", lat.frequencies[99]));
    }
    out.push_str(&format!(
        "  lateral modal matrix: |diagonal| {:?}, max |off-diagonal| {off:.3}\n",
        diag.iter()
            .map(|d| (d * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    ));
    out.push_str(&format!(
        "  time-domain Jacobian at equilibrium, no gyroscopic coupling: {}\n  with gyroscopic coupling:                                   {}\n",
        fmt(&lin, 8),
        fmt(&gyro, 8)
    ));
    for (n, f) in &conv_lon {
        out.push_str(&format!(
            "  convergence, longitudinal N = {n:>3}: {}\n",
            f.as_ref().map_or("failed".into(), |f| fmt(f, 5))
        ));
    }
    for (n, f) in &conv_lat {
        out.push_str(&format!(
            "  convergence, lateral M = {n:>3}:      {}\n",
            fmt(f, 6)
        ));
    }
    for (n, r) in &table52 {
        out.push_str(&format!(
            "  monomials N = {n:>2}: {}\n",
            match r {
                Some((f, neg)) => format!(
                    "{}{}",
                    fmt(f, 5),
                    if *neg { "  (negative eigenvalues)" } else { "" }
                ),
                None => format!(
                    "mass matrix not numerically positive definite (elastic.basis = \"monomial\", \
                     elastic.longitudinal_modes = {n})"
                ),
            }
        ));
    }
    emit(&out)
}

/// `modes` for the finite-element ribbon: M q̈ + G q̇ + K q = 0 about the static equilibrium
/// (src/fem/modes.rs), in plane without and with Coriolis, and out of plane in 3-D.
mod fem {
    use super::{emit, periods_h, show_periods, Failure, ModesArgs};
    use space_elevator::fem::modes::{FemModes, ModePlane};
    use space_elevator::fem::FemModel;
    use space_elevator::linear_modes::{ModesError, ModesOptions};
    use space_elevator::scenario::Scenario;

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

    fn solve(
        m: &mut FemModel,
        eq: &[f64],
        plane: ModePlane,
        coriolis: bool,
        nev: usize,
    ) -> Result<(FemModes, f64), Failure> {
        let mut opts = ModesOptions {
            nev,
            ..ModesOptions::default()
        };
        let fail = |e: ModesError| match e {
            // The solver's count is the command's --count.
            ModesError::Input(m) if m.starts_with("nev = ") => Failure::input(anyhow::anyhow!(
                "--count {}: this mesh has fewer; raise finite_element.elements (--set) or lower \
                 --count",
                m.trim_start_matches("nev = ")
                    .replace("the number of modes must be", "modes per problem must be")
            )),
            ModesError::Input(_) => Failure::input(e),
            _ => Failure::run(anyhow::anyhow!("finite-element modes: {e}")),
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

    pub fn run(args: &ModesArgs, s: &Scenario) -> Result<(), Failure> {
        if args.longitudinal_modes.is_some()
            || args.lateral_modes.is_some()
            || args.basis.is_some()
            || args.convergence
        {
            return Err(Failure::input(anyhow::anyhow!(
                "--longitudinal-modes, --lateral-modes, --basis and --convergence apply to the \
                 elastic model; with model = \"finite-element\" set finite_element.elements \
                 (--set) and --count"
            )));
        }
        let nev = args.count.unwrap_or(10);
        if !(1..=100).contains(&nev) {
            return Err(Failure::input(anyhow::anyhow!(
                "--count = {nev}: modes per problem must be in [1, 100]"
            )));
        }
        let mut m = FemModel::from_scenario(s)?;
        let eq = m.equilibrium_state().to_vec();
        let omega = m.omega;
        let mut problems = Vec::new();
        let mut push = |name, caption, plane, coriolis| -> Result<(), Failure> {
            let (modes, shift) = solve(&mut m, &eq, plane, coriolis, nev)?;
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
        let (d, b) = (m.d, m.block());
        let altitude: Vec<f64> = (0..m.nodes())
            .map(|n| {
                let r: f64 = (0..d).map(|c| eq[n * b + c].powi(2)).sum::<f64>().sqrt();
                r * m.l0 - m.ribbon.earth.radius_m
            })
            .collect();
        const COMPONENT: [&str; 3] = ["vertical", "horizontal", "out_of_plane"];
        if let Some(path) = &args.shapes_csv {
            use std::fmt::Write;
            let mut csv = String::from("problem,mode,node,altitude_m,component,shape\n");
            for p in &problems {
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
            space_elevator::output::write_atomic(path, csv.as_bytes()).map_err(|e| {
                let usage = e.kind() == std::io::ErrorKind::InvalidInput;
                let e = anyhow::Error::new(e)
                    .context(format!("cannot write --shapes-csv {}", path.display()));
                if usage {
                    Failure::input(e)
                } else {
                    Failure::run(e)
                }
            })?;
        }
        if args.json {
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
            return emit(&format!(
                "{}\n",
                serde_json::to_string_pretty(&value).map_err(Failure::run)?
            ));
        }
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
        for p in &problems {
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
        emit(&out)
    }
}
