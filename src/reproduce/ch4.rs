//! Chs. 3–4: the rigid ribbon's stability and Figs. 4.2–4.6.

use super::{
    bare_rigid, climber_chart, column, days_series, fail, libration_chart, scenario, simulate,
    Check, Item, ReproduceError, FIG4_2, FIG4_3, FIG4_4_DURATION_S, FIG4_4_TIME_RATIOS, FIG4_5,
    FIG4_6,
};
use crate::output::{Chart, Figure, Series};
use crate::rigid::closed_form::wind_coefficient;
use crate::rigid::RigidModel;
use crate::scenario::Override;

pub(super) fn stability() -> Result<Item, ReproduceError> {
    let id = "stability";
    let mut it = Item::new(
        id,
        "ch4",
        "§4.1: libration frequency, M̄e and eigenvalues (rigid ribbon)",
        "space-elevator stability scenarios/thesis-fig4-2.toml",
    );
    let s = scenario(id, FIG4_2, &[])?;
    let model = bare_rigid(id, &s, s.base)?;
    let st = model.stability(800.0);
    let f = "§4.1";
    it.q(
        f,
        "W, Eq. (4.16)",
        "",
        "0.183",
        Some(0.183),
        model.libration_frequency(),
        Check::Relative(5e-3),
        "",
    );
    let mbar = model.mass_ratio_bar(800.0);
    it.q(
        f,
        "M̄e, Eq. (4.20), 800 kg",
        "",
        "0.0013",
        Some(0.0013),
        mbar,
        Check::None,
        "0.0013 is M_e/(M_c + M_p Î3), Eq. (4.20) without its factor 2: see the next row",
    );
    it.q(
        f,
        "M̄e / 2",
        "",
        "0.0013",
        Some(0.0013),
        mbar / 2.0,
        Check::Relative(0.05),
        "",
    );
    let re = st
        .eigenvalues
        .iter()
        .map(|e| e[0].abs())
        .fold(0.0, f64::max);
    let im = st
        .eigenvalues
        .iter()
        .map(|e| e[1].abs())
        .fold(0.0, f64::max);
    it.q(
        f,
        "eigenvalue, real pair ±",
        "per τ",
        "≈ √3",
        Some(3f64.sqrt()),
        re,
        Check::Relative(1e-3),
        "",
    );
    it.q(
        f,
        "eigenvalue, imaginary pair ±i",
        "per τ",
        "≈ 0.18",
        Some(0.18),
        im,
        Check::Relative(0.05),
        "equals W",
    );
    let c_at = |length: f64| {
        let mut sc = s.clone();
        sc.ribbon.length_m = length;
        bare_rigid(id, &sc, sc.base).map(|m| m.stability(800.0).c)
    };
    it.q(f, "C at L0 = 75,000 km", "", "−0.036", Some(-0.036), c_at(7.5e7)?, Check::Relative(0.06),
        "the thesis's range −0.036 < C < −0.03 over 75,000–120,000 km; C ≈ −W² (lengths as L0 of the rigid ribbon)");
    it.q(
        f,
        "C at L0 = 120,000 km",
        "",
        "−0.03",
        Some(-0.03),
        c_at(1.2e8)?,
        Check::Relative(0.06),
        "",
    );
    let lengths: Vec<f64> = (0..=9).map(|k| 7.5e7 + 5.0e6 * k as f64).collect();
    let cs = lengths
        .iter()
        .map(|&l| c_at(l).map(|c| (l / 1e6, c)))
        .collect::<Result<Vec<_>, _>>()?;
    let w2 = lengths
        .iter()
        .map(|&l| {
            let mut sc = s.clone();
            sc.ribbon.length_m = l;
            bare_rigid(id, &sc, sc.base).map(|m| (l / 1e6, -m.libration_frequency().powi(2)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    it.plot(
        "stability",
        Figure::new(
            "§4.1: coefficient C of Eq. (4.10) against ribbon length",
            vec![Chart::new(
                "C and −W² (800 kg climber)",
                "L0 (1000 km)",
                "C",
                vec![Series::marked("C", cs), Series::line("−W²", w2)],
            )],
        ),
    );
    Ok(it)
}

pub(super) fn fig4_2() -> Result<Item, ReproduceError> {
    let id = "fig4-2";
    let mut it = Item::new(
        id,
        "ch4",
        "Fig. 4.2: 800 kg climber from the ground to the tip (rigid ribbon, free base)",
        "space-elevator run scenarios/thesis-fig4-2.toml",
    );
    let s = scenario(id, FIG4_2, &[])?;
    let r = simulate(id, &s)?;
    let sm = &r.summary;
    let f = "Fig. 4.2";
    let res = sm.residual_libration_rad.unwrap_or(f64::NAN) * 1e3;
    it.q(
        f,
        "residual libration, Eq. (4.23)",
        "mrad",
        "≈ 0.81 mrad",
        Some(0.81),
        res,
        Check::Relative(0.01),
        "",
    );
    let cf = sm
        .details
        .get("closed_form")
        .and_then(|c| c.get("residual_libration_rad"))
        .and_then(|v| v.as_f64())
        .unwrap_or(f64::NAN);
    it.q(f, "residual libration, closed form (Eq. 4.24, T_R = 0)", "mrad", "above the numerical", None, cf * 1e3, Check::Above(res),
        "the closed form assumes instantaneous ramps; a higher time ratio leaves less libration (§4.3.1)");
    it.q(
        f,
        "max |base displacement|",
        "m",
        "a few metres",
        None,
        sm.detail_f64("max_abs_base_displacement_m")
            .unwrap_or(f64::NAN),
        Check::Below(10.0),
        "",
    );
    let ramp = sm.climbers.first().map_or(f64::NAN, |c| c.first_ramp_hours);
    it.q(f, "ramp duration", "h", "32 h each", Some(32.0), ramp, Check::Relative(0.02),
        "280 km/h (the thesis's \"V_c = 0.0111\" is 290.6 km/h at its Ω; 280 km/h reproduces its 32 h ramps and 15-day transit)");
    let omega = s.earth.rotation_rate_rad_s;
    let fig = Figure::new(
        &s.description.clone().unwrap_or_default(),
        vec![
            climber_chart(id, &r, "(a) climber speed", "speed")?,
            libration_chart(
                id,
                &r,
                omega,
                "(b) libration: numerical, its envelope and the closed form (Eq. 4.24)",
            )?,
            Chart::new(
                "(c) base position",
                "t (days)",
                "d_b (m)",
                vec![days_series(
                    id,
                    &r.table,
                    "base",
                    "base_displacement_m",
                    1.0,
                )?],
            ),
        ],
    );
    it.plot("fig4-2", fig);
    Ok(it)
}

pub(super) fn fig4_3() -> Result<Item, ReproduceError> {
    let id = "fig4-3";
    let mut it = Item::new(
        id,
        "ch4",
        "Fig. 4.3: 800 kg climber from the tip to the ground (rigid ribbon)",
        "space-elevator run scenarios/thesis-fig4-3.toml",
    );
    let s = scenario(id, FIG4_3, &[])?;
    let r = simulate(id, &s)?;
    let up = simulate(id, &scenario(id, FIG4_2, &[])?)?;
    let ratio =
        r.summary.max_abs_libration_in_transit_rad / up.summary.max_abs_libration_in_transit_rad;
    it.q(
        "Fig. 4.3",
        "max |α| in transit, descent over ascent (Fig. 4.2)",
        "",
        "> 1 (greater oscillations during descent)",
        None,
        ratio,
        Check::Above(1.0),
        "",
    );
    it.q(
        "Fig. 4.3",
        "residual libration after descent, Eq. (4.23)",
        "mrad",
        "—",
        None,
        r.summary.residual_libration_rad.unwrap_or(f64::NAN) * 1e3,
        Check::None,
        "",
    );
    let omega = s.earth.rotation_rate_rad_s;
    it.plot(
        "fig4-3",
        Figure::new(
            &s.description.clone().unwrap_or_default(),
            vec![
                libration_chart(id, &r, omega, "(a) libration angle and its envelope")?,
                climber_chart(id, &r, "(b) climber position", "altitude")?,
            ],
        ),
    );
    Ok(it)
}

pub(super) fn fig4_4() -> Result<Item, ReproduceError> {
    let id = "fig4-4";
    let mut it = Item::new(id, "ch4", "Fig. 4.4: residual libration against the time ratio T_R (ground to tip, 280 km/h)",
        "space-elevator sweep scenarios/thesis-fig4-2.toml --param 'climbers[0].time_ratio=0.001,0.01,0.1,0.5,1.0,1.5' --set run.duration_s=3.5e6 --out fig4-4.csv");
    let mut rows = Vec::new();
    for tr in FIG4_4_TIME_RATIOS {
        let s = scenario(
            id,
            FIG4_2,
            &[
                Override::number("climbers[0].time_ratio", tr),
                Override::number("run.duration_s", FIG4_4_DURATION_S),
            ],
        )?;
        let r = simulate(id, &s)?;
        let c = r
            .summary
            .climbers
            .first()
            .ok_or_else(|| fail(id)("no climber".into()))?;
        rows.push((
            tr,
            r.summary.residual_libration_rad.unwrap_or(f64::NAN),
            c.arrival_days - c.departure_days,
        ));
    }
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    let f = "Fig. 4.4";
    it.q(
        f,
        "residual ratio, T_R = 0.001 over T_R = 1.5",
        "",
        "≈ 30",
        Some(30.0),
        first.1 / last.1,
        Check::Relative(0.05),
        "",
    );
    it.q(
        f,
        "transit at T_R = 0.001",
        "days",
        "≈ 15 d",
        Some(15.0),
        first.2,
        Check::Relative(0.01),
        "",
    );
    it.q(
        f,
        "added transit at T_R = 1.5",
        "days",
        "≈ +9 d",
        Some(9.0),
        last.2 - first.2,
        Check::Relative(0.05),
        "",
    );
    it.plot(
        "fig4-4",
        Figure::new(
            "Fig. 4.4: residual libration against time ratio, ground to tip at 280 km/h",
            vec![
                Chart::new(
                    "residual libration (Eq. 4.23)",
                    "T_R",
                    "alpha_res (mrad)",
                    vec![Series::marked(
                        "residual",
                        rows.iter().map(|r| (r.0, r.1 * 1e3)).collect(),
                    )],
                )
                .log(true, false),
                Chart::new(
                    "transit time",
                    "T_R",
                    "transit (days)",
                    vec![Series::marked(
                        "transit",
                        rows.iter().map(|r| (r.0, r.2)).collect(),
                    )],
                )
                .log(true, false),
            ],
        ),
    );
    Ok(it)
}

pub(super) fn fig4_5() -> Result<Item, ReproduceError> {
    let id = "fig4-5";
    let mut it = Item::new(
        id,
        "ch4",
        "Fig. 4.5: three climbers phased by Eq. (4.36), n = 0",
        "space-elevator run scenarios/thesis-fig4-5.toml",
    );
    let s = scenario(id, FIG4_5, &[])?;
    let r = simulate(id, &s)?;
    let one = simulate(id, &scenario(id, FIG4_2, &[])?)?;
    let single = one.summary.residual_libration_rad.unwrap_or(f64::NAN);
    let f = "Fig. 4.5";
    let res = r.summary.residual_libration_rad.unwrap_or(f64::NAN);
    it.q(
        f,
        "residual after 3 climbers over one climber's",
        "",
        "≈ 0",
        Some(0.0),
        res / single,
        Check::Absolute(0.01),
        &format!("residual {res:.2e} rad"),
    );
    it.q(
        f,
        "in-transit max |α| over one climber's residual",
        "",
        "≈ 3",
        Some(3.0),
        r.summary.max_abs_libration_in_transit_rad / single,
        Check::Relative(0.15),
        "read off the thesis's figure (\"nearly three times\")",
    );
    let omega = s.earth.rotation_rate_rad_s;
    it.plot(
        "fig4-5",
        Figure::new(
            &s.description.clone().unwrap_or_default(),
            vec![
                libration_chart(id, &r, omega, "(a) libration angle and its envelope")?,
                climber_chart(id, &r, "(b) climber positions", "altitude")?,
            ],
        ),
    );
    Ok(it)
}

pub(super) fn fig4_6() -> Result<Item, ReproduceError> {
    let id = "fig4-6";
    let mut it = Item::new(
        id,
        "ch4",
        "Fig. 4.6: 30 m/s westward wind on the rigid ribbon, b_eff = 5 cm",
        "space-elevator run scenarios/thesis-fig4-6.toml",
    );
    let s = scenario(id, FIG4_6, &[])?;
    let r = simulate(id, &s)?;
    let aero = s
        .aerodynamics
        .clone()
        .ok_or_else(|| fail(id)("no [aerodynamics]".into()))?;
    let model = RigidModel::from_scenario(&s).map_err(|e| fail(id)(e.to_string()))?;
    let k = wind_coefficient(
        &model,
        aero.drag_coefficient,
        aero.sea_level_density_kg_m3,
        aero.scale_height_m,
    );
    let f = "Fig. 4.6";
    it.q(
        f,
        "coefficient of Eq. (4.43)",
        "rad/(m·(m/s)²)",
        "8e-5",
        Some(8e-5),
        k,
        Check::None,
        "the peak 2 k b_eff v_w² of Eq. (4.42) is what the simulation gives (next rows)",
    );
    let peak = r
        .summary
        .detail_f64("wind_closed_form_peak_rad")
        .unwrap_or(f64::NAN);
    it.q(
        f,
        "closed-form peak, Eq. (4.42)",
        "mrad",
        "—",
        None,
        peak * 1e3,
        Check::None,
        "",
    );
    it.q(
        f,
        "numerical peak over closed-form peak",
        "",
        "1 (Eq. 4.42)",
        Some(1.0),
        r.summary.max_abs_libration_rad / peak,
        Check::Relative(1e-3),
        "",
    );
    let days = column(id, &r.table, "t_days")?;
    let omega = s.earth.rotation_rate_rad_s;
    let w = model.libration_frequency();
    let v = aero.wind_eastward_m_s.unwrap_or(0.0);
    let closed: Vec<(f64, f64)> = days
        .iter()
        .map(|d| {
            (
                *d,
                1e3 * k * aero.effective_width_m * v * v * (1.0 - (w * omega * d * 86_400.0).cos()),
            )
        })
        .collect();
    it.plot(
        "fig4-6",
        Figure::new(
            &s.description.clone().unwrap_or_default(),
            vec![Chart::new(
                "libration angle: numerical and Eq. (4.42) (magnitude)",
                "t (days)",
                "|alpha| (mrad)",
                vec![
                    Series::line(
                        "numerical |α|",
                        days.iter()
                            .zip(column(id, &r.table, "alpha_rad")?)
                            .map(|(d, a)| (*d, 1e3 * a.abs()))
                            .collect(),
                    ),
                    Series::line("closed form, Eq. (4.42)", closed),
                ],
            )],
        ),
    );
    Ok(it)
}
