//! Ch. 5: the elastic ribbon's modes (Tables 5.2–5.3, Fig. 5.4) and its climb (Figs. 5.5–5.6).

use super::{
    days_series, fail, libration_chart, scenario, simulate, Check, Item, ReproduceError, BASELINE,
    FIG5_5, LATERAL_SNAPSHOT_DAYS,
};
use crate::design::Ribbon;
use crate::elastic::basis::LongitudinalBasis;
use crate::elastic::modes::{generalized_eigen, Modes, TensionFactor};
use crate::elastic::ElasticModel;
use crate::output::{Chart, Figure, Series};
use crate::run::Table;
use crate::scenario::Scenario;

/// An elastic model of a scenario's design for the modal problems, N and M given.
fn modal_model(
    item: &str,
    s: &Scenario,
    na: usize,
    nb: usize,
    basis: LongitudinalBasis,
) -> Result<ElasticModel, ReproduceError> {
    ElasticModel::for_modes(s, na, nb, basis).map_err(|e| fail(item)(e.to_string()))
}

fn longitudinal(item: &str, m: &ElasticModel) -> Result<Modes, ReproduceError> {
    let (ma, ka) = m.longitudinal_matrices();
    generalized_eigen(&ma, &ka)
        .ok_or_else(|| fail(item)("the longitudinal mass matrix is not positive definite".into()))
}

fn lateral(item: &str, m: &ElasticModel) -> Result<Modes, ReproduceError> {
    let (mb, kb) = m.lateral_matrices(TensionFactor::Exact);
    generalized_eigen(&mb, &kb)
        .ok_or_else(|| fail(item)("the lateral mass matrix is not positive definite".into()))
}

pub(super) fn table5_2() -> Result<Item, ReproduceError> {
    let id = "table5-2";
    let mut it = Item::new(
        id,
        "ch5",
        "Table 5.2: longitudinal frequencies (monomials, N = 3–5; Legendre N = 40)",
        "space-elevator modes scenarios/thesis-fig5-5.toml --convergence",
    );
    let s = scenario(id, FIG5_5, &[])?;
    let thesis: [&[f64]; 3] = [
        &[4.52, 12.85, 24.76],
        &[4.45, 12.82, 24.43, 38.04],
        &[4.41, 12.73, 24.36, 37.70, 57.80],
    ];
    let mut lines = Vec::new();
    for (n, t) in (3..=5).zip(thesis) {
        let md = longitudinal(id, &modal_model(id, &s, n, 1, LongitudinalBasis::Monomial)?)?;
        for (k, (&tv, &v)) in t.iter().zip(&md.frequencies).enumerate() {
            let agree = !(n == 4 && k == 3 || n == 5 && k >= 3);
            let note = if agree {
                ""
            } else {
                "the thesis's higher monomial modes are less accurate: the converged values (Legendre, N = 40) are lower still; monomials beyond N = 10 lose positive definiteness (`modes --convergence`)"
            };
            it.q(
                "Table 5.2",
                &format!("N = {n}, mode {}", k + 1),
                "ω/Ω",
                &format!("{tv:.2}"),
                Some(tv),
                v,
                if agree {
                    Check::Absolute(0.01)
                } else {
                    Check::None
                },
                note,
            );
        }
        lines.push(Series::marked(
            format!("monomials, N = {n}"),
            md.frequencies
                .iter()
                .enumerate()
                .map(|(k, f)| ((k + 1) as f64, *f))
                .collect(),
        ));
        lines.push(Series::line(
            format!("thesis, N = {n}"),
            t.iter()
                .enumerate()
                .map(|(k, f)| ((k + 1) as f64, *f))
                .collect(),
        ));
    }
    let conv = longitudinal(
        id,
        &modal_model(id, &s, 40, 1, LongitudinalBasis::Legendre)?,
    )?;
    for (k, v) in conv.frequencies.iter().take(5).enumerate() {
        it.q(
            "Table 5.2",
            &format!("converged (Legendre, N = 40), mode {}", k + 1),
            "ω/Ω",
            "—",
            None,
            *v,
            Check::None,
            "",
        );
    }
    lines.push(Series::marked(
        "Legendre, N = 40",
        conv.frequencies
            .iter()
            .take(5)
            .enumerate()
            .map(|(k, f)| ((k + 1) as f64, *f))
            .collect(),
    ));
    it.plot(
        "table5-2",
        Figure::new(
            "Table 5.2: longitudinal frequencies against mode number",
            vec![Chart::new(
                "ω_k/Ω: this tool (markers) and the thesis (lines)",
                "mode k",
                "ω/Ω",
                lines,
            )],
        ),
    );
    Ok(it)
}

pub(super) fn table5_3() -> Result<Item, ReproduceError> {
    let id = "table5-3";
    let mut it = Item::new(
        id,
        "ch5",
        "Table 5.3: lateral frequencies (M = 100) and gyroscopic coupling",
        "space-elevator modes scenarios/thesis-fig5-5.toml --lateral-modes 100",
    );
    let s = scenario(id, FIG5_5, &[])?;
    let mut m = modal_model(id, &s, s.elastic.longitudinal_modes, 100, s.elastic.basis)?;
    let lat = lateral(id, &m)?;
    let thesis = [
        (0, 0.16),
        (1, 2.32),
        (2, 4.66),
        (3, 6.93),
        (4, 9.20),
        (5, 11.48),
        (12, 27.40),
        (13, 29.67),
        (14, 30.53),
        (15, 31.96),
        (99, 232.57),
    ];
    for (k, tv) in thesis {
        let (check, note) = match k {
            1 => (
                Check::None,
                "mode 1 mixes with libration (largest off-diagonal of the modal matrix 0.47)",
            ),
            14 | 15 => (
                Check::None,
                "the thesis's table turns irregular after mode 13",
            ),
            99 => (
                Check::None,
                "the thesis's table turns irregular after mode 13",
            ),
            12 | 13 => (Check::Absolute(0.03), ""),
            _ => (Check::Absolute(0.01), ""),
        };
        it.q(
            "Table 5.3",
            &format!("mode {k}"),
            "ω/Ω",
            &format!("{tv:.2}"),
            Some(tv),
            lat.frequencies[k],
            check,
            note,
        );
    }
    let lin = m
        .try_linearised_frequencies(false)
        .ok_or_else(|| fail(id)("linearisation failed".into()))?;
    let gyro = m
        .try_linearised_frequencies(true)
        .ok_or_else(|| fail(id)("linearisation failed".into()))?;
    it.q(
        "Table 5.3",
        "pendulum mode with gyroscopic coupling",
        "ω/Ω",
        "not modelled",
        None,
        gyro[0],
        Check::None,
        &format!("{:.4} without", lin[0]),
    );
    it.plot(
        "table5-3",
        Figure::new(
            "Table 5.3: lateral frequencies, M = 100",
            vec![Chart::new(
                "ω_k/Ω (mode 0 = libration): this tool and the thesis's printed modes",
                "mode k",
                "ω/Ω",
                vec![
                    Series::line(
                        "this tool",
                        lat.frequencies
                            .iter()
                            .enumerate()
                            .map(|(k, f)| (k as f64, *f))
                            .collect(),
                    ),
                    Series::marked(
                        "thesis",
                        thesis.iter().map(|(k, f)| (*k as f64, *f)).collect(),
                    ),
                ],
            )],
        ),
    );
    Ok(it)
}

pub(super) fn fig5_4() -> Result<Item, ReproduceError> {
    let id = "fig5-4";
    let mut it = Item::new(
        id,
        "ch5",
        "Fig. 5.4: steady wind bubble of the aerodynamic mode against wind speed",
        "space-elevator bubble scenarios/thesis-baseline.toml --plot fig5-4.svg",
    );
    let s = scenario(id, BASELINE, &[])?;
    let aero = crate::aero::AeroParams {
        wind_eastward_m_s: Some(-30.0),
        ..crate::aero::AeroParams::default()
    };
    let ribbon = Ribbon::new(s.earth, s.ribbon).map_err(|e| fail(id)(e.to_string()))?;
    let mut model = ElasticModel::for_bubble(ribbon, aero);
    let winds: Vec<f64> = (1..=60).map(|k| k as f64).collect();
    let rows = winds
        .iter()
        .map(|&w| model.steady_bubble(-w))
        .collect::<Result<Vec<_>, _>>()
        .map_err(fail(id))?;
    let at30 = &rows[29];
    it.q(
        "Fig. 5.4",
        "bubble position s* over L0, Eq. (5.7)",
        "",
        "≤ 0.001",
        None,
        at30.bubble_position_m / model.l0,
        Check::Below(1e-3),
        &format!("s* = {:.1} km", at30.bubble_position_m / 1e3),
    );
    it.q(
        "Fig. 5.4",
        "bubble displacement at 30 m/s, b_eff = 5 cm, Eq. (5.52)",
        "km",
        "tens of km",
        None,
        at30.bubble_displacement_m.abs() / 1e3,
        Check::None,
        "½ of q restored in Eq. (5.49); 5.9 km in the exact-strain time domain (tests/elastic.rs)",
    );
    it.plot(
        "fig5-4",
        Figure::new(
            "Fig. 5.4: steady wind bubble against westward wind speed (b_eff = 5 cm)",
            vec![
                Chart::new(
                    "steady coordinate C_ss of V_a",
                    "westward wind (m/s)",
                    "C_ss",
                    vec![Series::line(
                        "C_ss",
                        rows.iter().map(|b| (-b.wind_m_s, b.c_ss.abs())).collect(),
                    )],
                ),
                Chart::new(
                    "lateral displacement of the bubble, Eq. (5.52)",
                    "westward wind (m/s)",
                    "|displacement| (km)",
                    vec![Series::line(
                        "bubble",
                        rows.iter()
                            .map(|b| (-b.wind_m_s, b.bubble_displacement_m.abs() / 1e3))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    Ok(it)
}

/// A profile along the ribbon at one time: (t in days, (x, y) points).
pub type Snapshot = (f64, Vec<(f64, f64)>);

/// The lateral displacement V(ξ) L0 (m) along the ribbon of an elastic run at the row nearest
/// each time (days), against altitude (1000 km): (time in days, points) per time. V is the
/// lateral field of the modes B_k, measured from the librating straight ribbon (α excluded).
pub fn lateral_snapshots(
    model: &ElasticModel,
    table: &Table,
    days: &[f64],
) -> Option<Vec<Snapshot>> {
    let t = table.column("t_days")?;
    let (na, nb) = (model.modes.longitudinal, model.modes.lateral);
    let mut names = vec!["alpha_rad".to_string()];
    names.extend((1..=na).map(|k| format!("A{k}")));
    names.extend((1..=nb).map(|k| format!("B{k}")));
    if model.modes.aerodynamic {
        names.push("C".into());
    }
    let idx = names
        .iter()
        .map(|n| table.index(n))
        .collect::<Option<Vec<_>>>()?;
    let l = model.l0 * (1.0 + model.eps0);
    days.iter()
        .map(|&d| {
            let row =
                (0..t.len()).min_by(|&a, &b| (t[a] - d).abs().total_cmp(&(t[b] - d).abs()))?;
            let q: Vec<f64> = idx.iter().map(|&i| table.rows[row][i]).collect();
            let pts = (0..=200)
                .map(|k| {
                    let xi = k as f64 / 200.0;
                    (xi * l / 1e6, model.field_at(xi, &q)[1] * model.l0)
                })
                .collect();
            Some((t[row], pts))
        })
        .collect()
}

pub(super) fn fig5_5() -> Result<Item, ReproduceError> {
    let id = "fig5-5";
    let mut it = Item::new(
        id,
        "ch5",
        "Figs. 5.5–5.6: the Fig. 4.2 climber on the elastic ribbon (N = M = 3)",
        "space-elevator run scenarios/thesis-fig5-5.toml",
    );
    let s = scenario(id, FIG5_5, &[])?;
    let r = simulate(id, &s)?;
    let sm = &r.summary;
    let el = sm.residual_libration_rad.unwrap_or(f64::NAN);
    let rig = sm
        .detail_f64("rigid_residual_libration_rad")
        .unwrap_or(f64::NAN);
    it.q(
        "Fig. 5.5",
        "residual libration, elastic",
        "mrad",
        "less than rigid",
        None,
        el * 1e3,
        Check::None,
        &format!("rigid: {:.4} mrad", rig * 1e3),
    );
    it.q(
        "Fig. 5.5",
        "residual, elastic over rigid",
        "",
        "< 1",
        None,
        el / rig,
        Check::Below(1.0),
        "",
    );
    let abar = sm
        .details
        .get("max_abs_a_bar")
        .and_then(|v| v.as_array())
        .map(|a| a.iter().filter_map(|x| x.as_f64()).fold(0.0, f64::max))
        .unwrap_or(f64::NAN);
    let eps0 = sm.detail_f64("nominal_strain").unwrap_or(f64::NAN);
    it.q(
        "Fig. 5.6",
        "max |Ā_k| over ε0",
        "",
        "≪ 1 (Ā_k ≪ ε0 ≈ 0.035)",
        None,
        abar / eps0,
        Check::Below(0.1),
        &format!("max |Ā_k| = {abar:.2e}"),
    );
    let omega = s.earth.rotation_rate_rad_s;
    let na = s.elastic.longitudinal_modes;
    let nb = s.elastic.lateral_modes;
    let abars = (1..=na)
        .map(|k| days_series(id, &r.table, &format!("Ā{k}"), &format!("A{k}_bar"), 1.0))
        .collect::<Result<_, _>>()?;
    let bs = (1..=nb)
        .map(|k| days_series(id, &r.table, &format!("B{k}"), &format!("B{k}"), 1.0))
        .collect::<Result<_, _>>()?;
    let mut lib = libration_chart(
        id,
        &r,
        omega,
        "(a) libration: elastic, its envelope and the rigid ribbon",
    )?;
    lib.series.push(days_series(
        id,
        &r.table,
        "rigid ribbon",
        "alpha_rigid_rad",
        1e3,
    )?);
    it.plot(
        "fig5-5",
        Figure::new(
            "Fig. 5.5: libration of the elastic ribbon against the rigid one",
            vec![lib],
        ),
    );
    it.plot(
        "fig5-6",
        Figure::new(
            "Fig. 5.6: modal coordinates of the elastic ribbon",
            vec![
                Chart::new(
                    "(a) longitudinal Ā_k = A_k − A_k,eq",
                    "t (days)",
                    "Ā_k",
                    abars,
                ),
                Chart::new("(b) lateral B_k", "t (days)", "B_k", bs),
            ],
        ),
    );
    let model = ElasticModel::from_scenario(&s).map_err(|e| fail(id)(e.to_string()))?;
    let snaps = lateral_snapshots(&model, &r.table, &LATERAL_SNAPSHOT_DAYS)
        .ok_or_else(|| fail(id)("no modal columns".into()))?;
    it.plot(
        "lateral-displacement",
        Figure::new(
            "Lateral displacement along the ribbon (Fig. 5.5's run)",
            vec![Chart::new(
                "V(ξ) L0 at chosen times, from the librating straight ribbon (α excluded)",
                "altitude along the ribbon (1000 km)",
                "lateral displacement (m)",
                snaps
                    .into_iter()
                    .map(|(d, p)| Series::line(format!("t = {d:.1} d"), p))
                    .collect(),
            )],
        ),
    );
    Ok(it)
}
