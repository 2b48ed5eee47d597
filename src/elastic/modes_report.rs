//! The elastic ribbon's `modes` report (thesis §5.5.2–5.5.3): longitudinal and lateral
//! frequencies and shapes, the linearised time-domain model with and without gyroscopic
//! coupling, and the convergence tables.

use super::basis::LongitudinalBasis;
use super::modes::{generalized_eigen, Modes, TensionFactor};
use super::ElasticModel;
use crate::model::registry::{periods_h, show_periods, ModesReport, ModesRequest, ReportError};
use crate::scenario::Scenario;

fn build(
    s: &Scenario,
    na: usize,
    nb: usize,
    basis: LongitudinalBasis,
) -> Result<ElasticModel, ReportError> {
    ElasticModel::for_modes(s, na, nb, basis).map_err(ReportError::input)
}

/// Not positive definite: name the keys that make it so.
fn not_pd(which: &str, keys: &str) -> ReportError {
    ReportError::run(format!(
        "the {which} mass matrix is not numerically positive definite with {keys}"
    ))
}

fn solve_pair(m: &ElasticModel) -> Result<(Option<Modes>, Modes, Modes), ReportError> {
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

fn lowercase(basis: LongitudinalBasis) -> String {
    format!("{basis:?}").to_lowercase()
}

/// N, M and the basis of the report: the flags, or else the scenario's `[elastic]` values,
/// checked.
fn mode_counts(
    s: &Scenario,
    r: &ModesRequest,
) -> Result<(usize, usize, LongitudinalBasis), ReportError> {
    if r.count.is_some() || r.shapes_csv {
        return Err(ReportError::input(format!(
            "--count and --shapes-csv apply to model = \"finite-element\"; this scenario's \
             model is \"{}\" (use --longitudinal-modes, --lateral-modes)",
            s.model.name()
        )));
    }
    let na = r.longitudinal_modes.unwrap_or(s.elastic.longitudinal_modes);
    let nb = r.lateral_modes.unwrap_or(s.elastic.lateral_modes);
    let basis = match r.basis.as_deref() {
        Some("monomial") => LongitudinalBasis::Monomial,
        Some("legendre") => LongitudinalBasis::Legendre,
        Some(other) => {
            return Err(ReportError::input(format!(
                "--basis {other}: the longitudinal basis is legendre or monomial"
            )))
        }
        None => s.elastic.basis,
    };
    // The flags --longitudinal-modes, --lateral-modes and --basis set these keys.
    super::run::check_mode_counts(na, nb, basis).map_err(|(k, m)| {
        ReportError::input(format!(
            "{k} (--longitudinal-modes, --lateral-modes, --basis): {m}"
        ))
    })?;
    Ok((na, nb, basis))
}

/// A row of Table 5.2: the lowest frequencies and whether an eigenvalue is negative (None:
/// the mass matrix is not numerically positive definite).
type MonomialRow = Option<(Vec<f64>, bool)>;

/// The convergence tables of `--convergence`: longitudinal (Legendre, N = 5…40), lateral
/// (M = 10…160) and the thesis's Table 5.2 (monomials).
struct Convergence {
    lon: Vec<(usize, Option<Vec<f64>>)>,
    lat: Vec<(usize, Vec<f64>)>,
    table52: Vec<(usize, MonomialRow)>,
}

fn convergence(s: &Scenario) -> Result<Convergence, ReportError> {
    let mut c = Convergence {
        lon: Vec::new(),
        lat: Vec::new(),
        table52: Vec::new(),
    };
    for n in [5, 10, 20, 40] {
        let mm = build(s, n, 1, LongitudinalBasis::Legendre)?;
        c.lon.push((
            n,
            solve_pair(&mm)?
                .0
                .map(|md| md.frequencies.into_iter().take(5).collect::<Vec<_>>()),
        ));
    }
    for nl in [10, 20, 40, 80, 160] {
        let mm = build(s, 1, nl, LongitudinalBasis::Legendre)?;
        c.lat.push((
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
        let mm = build(s, n, 1, LongitudinalBasis::Monomial)?;
        let r = solve_pair(&mm)?.0;
        c.table52.push((
            n,
            r.map(|md| {
                (
                    md.frequencies.into_iter().take(5).collect::<Vec<_>>(),
                    md.eigenvalues.iter().any(|&l| l < 0.0),
                )
            }),
        ));
    }
    Ok(c)
}

/// Everything the report shows.
struct Computed {
    na: usize,
    nb: usize,
    basis: LongitudinalBasis,
    m: ElasticModel,
    lon: Option<Modes>,
    lat: Modes,
    lat_thesis: Modes,
    lin: Vec<f64>,
    gyro: Vec<f64>,
    warnings: Vec<String>,
    diag: Vec<f64>,
    off: f64,
    conv: Convergence,
}

fn compute(
    s: &Scenario,
    r: &ModesRequest,
    warn: &mut dyn FnMut(&str),
) -> Result<Computed, ReportError> {
    let (na, nb, basis) = mode_counts(s, r)?;
    let mut m = build(s, na, nb, basis)?;
    let (lon, lat, lat_thesis) = solve_pair(&m)?;
    let jacobian_keys = format!(
        "elastic.longitudinal_modes = {na}, elastic.basis = \"{}\" and elastic.lateral_modes = \
         {nb} (--longitudinal-modes, --basis, --lateral-modes); --basis legendre is well conditioned",
        lowercase(basis)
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
        warn(w);
    }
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
    let conv = if r.convergence {
        convergence(s)?
    } else {
        Convergence {
            lon: Vec::new(),
            lat: Vec::new(),
            table52: Vec::new(),
        }
    };
    Ok(Computed {
        na,
        nb,
        basis,
        m,
        lon,
        lat,
        lat_thesis,
        lin,
        gyro,
        warnings,
        diag,
        off,
        conv,
    })
}

fn json(c: &Computed) -> Result<String, ReportError> {
    let (m, lon, lat) = (&c.m, &c.lon, &c.lat);
    let omega = m.omega;
    let value = serde_json::json!({
        "rotation_rate_rad_s": omega,
        "axial_frequency_ratio": m.omega_a2.sqrt(),
        "nominal_strain": m.eps0,
        "basis": lowercase(c.basis),
        "longitudinal_frequencies": lon.as_ref().map(|l| l.frequencies.clone()),
        "longitudinal_periods_h": lon.as_ref().map(|l| periods_h(&l.frequencies, omega)),
        "lateral_frequencies": lat.frequencies,
        "lateral_periods_h": periods_h(&lat.frequencies, omega),
        "warnings": c.warnings,
        "lateral_frequencies_thesis_tension": c.lat_thesis.frequencies,
        "lateral_modal_matrix_abs_diagonal": c.diag,
        "longitudinal_shapes_columns": lon.as_ref().map(|l| (0..l.shapes.ncols()).map(|j| l.shapes.column(j).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>()),
        "lateral_shapes_columns": (0..lat.shapes.ncols().min(20)).map(|j| lat.shapes.column(j).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
        "lateral_modal_matrix_max_abs_off_diagonal": c.off,
        "linearised_frequencies_without_gyroscopic": c.lin,
        "linearised_frequencies_with_gyroscopic": c.gyro,
        "convergence_longitudinal_legendre": c.conv.lon,
        "convergence_lateral": c.conv.lat,
        "table_5_2_monomials": c.conv.table52,
    });
    Ok(format!(
        "{}\n",
        serde_json::to_string_pretty(&value).map_err(ReportError::run)?
    ))
}

fn fmt(v: &[f64], k: usize) -> String {
    v.iter()
        .take(k)
        .map(|f| format!("{f:.4}"))
        .collect::<Vec<_>>()
        .join("  ")
}

fn text(c: &Computed) -> String {
    let (m, na, nb, basis) = (&c.m, c.na, c.nb, c.basis);
    let omega = m.omega;
    let mut out = format!(
        "Elastic ribbon modes (Ch. 5), Ω = {:.10e} rad/s, Ω̄a = {:.4}, ε0 = {:.4}, N = {na} ({basis:?}), M = {nb}\n",
        omega,
        m.omega_a2.sqrt(),
        m.eps0
    );
    match &c.lon {
        Some(l) => out.push_str(&format!(
            "  longitudinal (5.41):          {}\n  periods (h):                  {}\n",
            fmt(&l.frequencies, 8),
            show_periods(&periods_h(&l.frequencies, omega))
        )),
        None => out.push_str(&format!(
            "  longitudinal (5.41): the mass matrix is not numerically positive definite with \
             elastic.basis = \"{}\", elastic.longitudinal_modes = {na}\n",
            lowercase(basis)
        )),
    }
    let lat = &c.lat;
    out.push_str(&format!(
        "  lateral (5.43), mode 0 = α:   {}\n  periods (h):                  {}\n  lateral, thesis tension ε0−ε0²: {}\n",
        fmt(&lat.frequencies, 8),
        show_periods(&periods_h(&lat.frequencies, omega)),
        fmt(&c.lat_thesis.frequencies, 8)
    ));
    if nb >= 99 {
        out.push_str(&format!("  lateral mode 99: {:.2}\n", lat.frequencies[99]));
    }
    out.push_str(&format!(
        "  lateral modal matrix: |diagonal| {:?}, max |off-diagonal| {:.3}\n",
        c.diag
            .iter()
            .map(|d| (d * 100.0).round() / 100.0)
            .collect::<Vec<_>>(),
        c.off
    ));
    out.push_str(&format!(
        "  time-domain Jacobian at equilibrium, no gyroscopic coupling: {}\n  with gyroscopic coupling:                                   {}\n",
        fmt(&c.lin, 8),
        fmt(&c.gyro, 8)
    ));
    out.push_str(&convergence_text(&c.conv));
    out
}

fn convergence_text(c: &Convergence) -> String {
    let mut out = String::new();
    for (n, f) in &c.lon {
        out.push_str(&format!(
            "  convergence, longitudinal N = {n:>3}: {}\n",
            f.as_ref().map_or("failed".into(), |f| fmt(f, 5))
        ));
    }
    for (n, f) in &c.lat {
        out.push_str(&format!(
            "  convergence, lateral M = {n:>3}:      {}\n",
            fmt(f, 6)
        ));
    }
    for (n, r) in &c.table52 {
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
    out
}

/// The report: text, or pretty JSON with `request.json`.
pub fn report(
    s: &Scenario,
    request: &ModesRequest,
    warn: &mut dyn FnMut(&str),
) -> Result<ModesReport, ReportError> {
    let c = compute(s, request, warn)?;
    Ok(ModesReport {
        text: if request.json { json(&c)? } else { text(&c) },
        shapes_csv: None,
    })
}
