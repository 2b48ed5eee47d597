//! The thesis reproduced by one call (`space-elevator reproduce`): every figure and table the
//! tool covers — Ch. 2, Figs. 4.2–4.6, Tables 5.2–5.3, Figs. 5.4–5.6, Figs. 6.1–6.5 — and the
//! work–precision diagram, each computed now from the scenarios in `scenarios/` (compiled in),
//! with the thesis's value, this tool's value, the command that reproduces it and the note
//! (the README's corrections and errata, each with its evidence).
//!
//! Items are independent and run on the available cores ([`run_parts`]); [`write_report`]
//! writes the figures (SVG, and PNG where asked), `report.md` and `report.json` as one set.

use crate::bench::{run_bench, Variant};
use crate::design::{DesignReport, Ribbon};
use crate::elastic::basis::LongitudinalBasis;
use crate::elastic::modes::{generalized_eigen, Modes, TensionFactor};
use crate::elastic::ElasticModel;
use crate::launch::{
    cheap_circular_range, circularise, libration_impulse_m_s, lowest_release_altitude_m,
    parabolic_release_altitude_m, static_release, vertical_release_with_libration,
};
use crate::output::{Chart, Figure, Series};
use crate::rigid::closed_form::wind_coefficient;
use crate::rigid::{BaseParams, RigidModel};
use crate::run::{run_scenario, RunResult, Table};
use crate::scenario::{Override, Scenario};
use serde::Serialize;
use std::path::Path;

/// The parts `--only` selects, in report order.
pub const PARTS: [&str; 5] = ["ch2", "ch4", "ch5", "ch6", "bench"];

const BASELINE: (&str, &str) = (
    "scenarios/thesis-baseline.toml",
    include_str!("../scenarios/thesis-baseline.toml"),
);
const FIG4_2: (&str, &str) = (
    "scenarios/thesis-fig4-2.toml",
    include_str!("../scenarios/thesis-fig4-2.toml"),
);
const FIG4_3: (&str, &str) = (
    "scenarios/thesis-fig4-3.toml",
    include_str!("../scenarios/thesis-fig4-3.toml"),
);
const FIG4_5: (&str, &str) = (
    "scenarios/thesis-fig4-5.toml",
    include_str!("../scenarios/thesis-fig4-5.toml"),
);
const FIG4_6: (&str, &str) = (
    "scenarios/thesis-fig4-6.toml",
    include_str!("../scenarios/thesis-fig4-6.toml"),
);
const FIG5_5: (&str, &str) = (
    "scenarios/thesis-fig5-5.toml",
    include_str!("../scenarios/thesis-fig5-5.toml"),
);
const BENCH_RIGID: (&str, &str) = (
    "scenarios/bench/rigid-fig4-2.toml",
    include_str!("../scenarios/bench/rigid-fig4-2.toml"),
);

/// Fig. 4.4's sweep: the time ratios and the run length (s) the README's command uses.
pub const FIG4_4_TIME_RATIOS: [f64; 6] = [0.001, 0.01, 0.1, 0.5, 1.0, 1.5];
pub const FIG4_4_DURATION_S: f64 = 3.5e6;
/// Times (days) at which the lateral displacement along the ribbon is drawn (Fig. 5.5's run).
pub const LATERAL_SNAPSHOT_DAYS: [f64; 5] = [2.0, 5.0, 8.0, 12.0, 16.0];

/// How a quantity is compared with the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", content = "value", rename_all = "snake_case")]
pub enum Check {
    /// |here − thesis| ≤ f |thesis|.
    Relative(f64),
    /// |here − thesis| ≤ a (in the quantity's unit).
    Absolute(f64),
    /// here < x (the thesis states a bound).
    Below(f64),
    /// here > x.
    Above(f64),
    /// Not compared: the thesis gives no number, or the note says why the values differ.
    None,
}

/// One reported number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantity {
    /// The figure or table it belongs to ("Fig. 4.2", "Table 5.3").
    pub figure: String,
    pub name: String,
    pub unit: String,
    /// The thesis's statement as printed ("≈ 0.81 mrad", "—").
    pub thesis: String,
    /// The thesis's number in `unit`, where it gives one.
    pub thesis_value: Option<f64>,
    /// This tool's value, computed by this run, in `unit`.
    pub value: f64,
    pub check: Check,
    /// Whether `value` satisfies `check` (None when not compared).
    pub agrees: Option<bool>,
    pub command: String,
    pub note: String,
}

impl Quantity {
    fn verdict(value: f64, thesis: Option<f64>, check: Check) -> Option<bool> {
        match (check, thesis) {
            (Check::Relative(f), Some(t)) => Some((value - t).abs() <= f * t.abs()),
            (Check::Absolute(a), Some(t)) => Some((value - t).abs() <= a),
            (Check::Below(x), _) => Some(value < x),
            (Check::Above(x), _) => Some(value > x),
            _ => None,
        }
    }
}

/// One figure or table: its quantities and its plots.
#[derive(Debug, Clone, Serialize)]
pub struct Item {
    /// File stem and `--only` part ("fig4-2", part "ch4").
    pub id: String,
    pub part: String,
    pub title: String,
    /// The command that reproduces it on its own.
    pub command: String,
    /// File names of its figures in the output folder (SVG; PNG beside them when asked).
    pub figures: Vec<String>,
    pub quantities: Vec<Quantity>,
    #[serde(skip)]
    pub plots: Vec<(String, Figure)>,
}

impl Item {
    fn new(id: &str, part: &str, title: &str, command: &str) -> Self {
        Self {
            id: id.into(),
            part: part.into(),
            title: title.into(),
            command: command.into(),
            figures: Vec::new(),
            quantities: Vec::new(),
            plots: Vec::new(),
        }
    }

    /// Adds a quantity (`thesis_value` None when the thesis prints no number).
    #[allow(clippy::too_many_arguments)]
    fn q(
        &mut self,
        figure: &str,
        name: &str,
        unit: &str,
        thesis: &str,
        thesis_value: Option<f64>,
        value: f64,
        check: Check,
        note: &str,
    ) {
        let command = self.command.clone();
        self.quantities.push(Quantity {
            figure: figure.into(),
            name: name.into(),
            unit: unit.into(),
            thesis: thesis.into(),
            thesis_value,
            value,
            check,
            agrees: Quantity::verdict(value, thesis_value, check),
            command,
            note: note.into(),
        });
    }

    fn plot(&mut self, file_stem: &str, figure: Figure) {
        self.figures.push(format!("{file_stem}.svg"));
        self.plots.push((file_stem.into(), figure));
    }
}

/// A failure of one item: its id and the reason.
#[derive(Debug, Clone, thiserror::Error)]
#[error("reproduce item {item}: {message}")]
pub struct ReproduceError {
    pub item: String,
    pub message: String,
}

fn fail(item: &str) -> impl Fn(String) -> ReproduceError + '_ {
    move |message| ReproduceError {
        item: item.into(),
        message,
    }
}

/// The whole report: every item of the selected parts, in report order.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub space_elevator_version: String,
    pub sundials_version: String,
    pub parts: Vec<String>,
    pub items: Vec<Item>,
}

/// Parses `--only` (comma-separated part names); an empty list is every part.
pub fn parse_parts(list: &[String]) -> Result<Vec<&'static str>, String> {
    if list.is_empty() {
        return Ok(PARTS.to_vec());
    }
    let mut parts = Vec::new();
    for p in list {
        let p = p.trim();
        let known = PARTS
            .iter()
            .find(|k| **k == p)
            .ok_or_else(|| format!("unknown part {p:?}; known: {}", PARTS.join(", ")))?;
        if !parts.contains(known) {
            parts.push(*known);
        }
    }
    parts.sort_by_key(|p| PARTS.iter().position(|k| k == p));
    Ok(parts)
}

type Job = (
    &'static str,
    &'static str,
    fn() -> Result<Item, ReproduceError>,
);

/// Every item: (part, id, computation).
const JOBS: [Job; 15] = [
    ("ch2", "ch2-design", ch2),
    ("ch4", "stability", stability),
    ("ch4", "fig4-2", fig4_2),
    ("ch4", "fig4-3", fig4_3),
    ("ch4", "fig4-4", fig4_4),
    ("ch4", "fig4-5", fig4_5),
    ("ch4", "fig4-6", fig4_6),
    ("ch5", "table5-2", table5_2),
    ("ch5", "table5-3", table5_3),
    ("ch5", "fig5-4", fig5_4),
    ("ch5", "fig5-5", fig5_5),
    ("ch6", "fig6-1", fig6_1_2),
    ("ch6", "fig6-3", fig6_3_4),
    ("ch6", "fig6-5", fig6_5),
    ("bench", "work-precision", work_precision),
];

/// The item ids of a part, in report order.
pub fn item_ids(part: &str) -> Vec<&'static str> {
    JOBS.iter().filter(|j| j.0 == part).map(|j| j.1).collect()
}

/// Computes the items of `parts` on `threads` threads (independent items in parallel);
/// `progress(line)` is called once per finished item, from the computing thread.
pub fn run_parts(
    parts: &[&str],
    threads: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Report, ReproduceError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let jobs: Vec<&Job> = JOBS.iter().filter(|j| parts.contains(&j.0)).collect();
    // Longest first (the elastic run and the modal tables), so that the cores stay busy.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    let cost = |id: &str| match id {
        "fig5-5" => 0,
        "table5-3" => 1,
        "work-precision" => 2,
        "table5-2" => 3,
        _ => 4,
    };
    order.sort_by_key(|&i| cost(jobs[i].1));
    let results: Mutex<Vec<Option<Result<Item, ReproduceError>>>> =
        Mutex::new(vec![None; jobs.len()]);
    let next = AtomicUsize::new(0);
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, total.max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(&i) = order.get(k) else { break };
                let started = std::time::Instant::now();
                let result = (jobs[i].2)();
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                progress(&format!(
                    "[{n}/{total}] {} {} ({:.1} s)",
                    jobs[i].1,
                    match &result {
                        Ok(item) => item.title.clone(),
                        Err(e) => format!("failed: {}", e.message),
                    },
                    started.elapsed().as_secs_f64()
                ));
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(result);
            });
        }
    });
    let items = results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Report {
        space_elevator_version: env!("CARGO_PKG_VERSION").into(),
        sundials_version: crate::sundials::SUNDIALS_VERSION.to_string(),
        parts: parts.iter().map(|p| p.to_string()).collect(),
        items,
    })
}

fn scenario(
    item: &str,
    (name, text): (&str, &str),
    set: &[Override],
) -> Result<Scenario, ReproduceError> {
    Scenario::from_toml(text, name, set).map_err(|e| fail(item)(e.to_string()))
}

fn simulate(item: &str, s: &Scenario) -> Result<RunResult, ReproduceError> {
    run_scenario(s, &mut |_| {}).map_err(|e| fail(item)(e.to_string()))
}

fn column(item: &str, table: &Table, name: &str) -> Result<Vec<f64>, ReproduceError> {
    table
        .column(name)
        .ok_or_else(|| fail(item)(format!("the run has no column {name}")))
}

/// A series against days from a run's table, scaled.
fn days_series(
    item: &str,
    table: &Table,
    label: &str,
    name: &str,
    scale: f64,
) -> Result<Series, ReproduceError> {
    let days = column(item, table, "t_days")?;
    let v = column(item, table, name)?;
    Ok(Series::line(
        label,
        days.iter().zip(&v).map(|(d, x)| (*d, x * scale)).collect(),
    ))
}

/// The libration envelope of a run: the largest and smallest α (mrad) within half a libration
/// period (2π/(ΩW)) either side of each output time. After the last arrival it is ±α_res of
/// Eq. (4.23); in transit it follows the drift that the climbers' Coriolis forces cause. It
/// ends half a period before the run does (the window would run past it); at the start the
/// window is clipped (the ribbon starts at rest in the thesis's cases).
pub fn libration_envelope_mrad(table: &Table, omega: f64, w: f64) -> Option<[Vec<(f64, f64)>; 2]> {
    let days = table.column("t_days")?;
    let alpha = table.column("alpha_rad")?;
    let half = std::f64::consts::PI / (omega * w) / 86_400.0;
    let (mut upper, mut lower) = (Vec::new(), Vec::new());
    let mut lo = 0;
    let mut hi = 0;
    let last = *days.last()?;
    for (i, &d) in days.iter().enumerate() {
        if d + half > last {
            break;
        }
        while days[lo] < d - half {
            lo += 1;
        }
        while hi + 1 < days.len() && days[hi + 1] <= d + half {
            hi += 1;
        }
        let window = &alpha[lo..=hi.max(i)];
        upper.push((
            d,
            1e3 * window.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        ));
        lower.push((
            d,
            1e3 * window.iter().cloned().fold(f64::INFINITY, f64::min),
        ));
    }
    Some([upper, lower])
}

/// The libration panel of a rigid run: numerical α, its envelope (both signs) and, where the
/// run has it, the closed form of Eq. (4.24).
fn libration_chart(
    item: &str,
    r: &RunResult,
    omega: f64,
    caption: &str,
) -> Result<Chart, ReproduceError> {
    let table = &r.table;
    let w = r.summary.libration_frequency;
    let [upper, lower] = libration_envelope_mrad(table, omega, w)
        .ok_or_else(|| fail(item)("the run has no libration columns".into()))?;
    let mut series = vec![days_series(item, table, "numerical α", "alpha_rad", 1e3)?];
    series.push(Series::line(
        "envelope (max over a libration period)",
        upper,
    ));
    series.push(Series::line("envelope (min)", lower));
    if table.index("alpha_closed_form_rad").is_some() {
        series.push(days_series(
            item,
            table,
            "closed form, Eq. (4.24)",
            "alpha_closed_form_rad",
            1e3,
        )?);
    }
    Ok(Chart::new(caption, "t (days)", "alpha (mrad)", series))
}

fn climber_chart(
    item: &str,
    r: &RunResult,
    caption: &str,
    what: &str,
) -> Result<Chart, ReproduceError> {
    let n = r.summary.climbers.len();
    let (suffix, label, scale) = match what {
        "speed" => ("speed_m_s", "speed (km/h)", 3.6),
        _ => ("altitude_m", "altitude (1000 km)", 1e-6),
    };
    let series = (0..n)
        .map(|k| {
            days_series(
                item,
                &r.table,
                &format!("climber {k}"),
                &format!("climber{k}_{suffix}"),
                scale,
            )
        })
        .collect::<Result<_, _>>()?;
    Ok(Chart::new(caption, "t (days)", label, series))
}

fn ch2() -> Result<Item, ReproduceError> {
    let id = "ch2-design";
    let mut it = Item::new(
        id,
        "ch2",
        "Ch. 2 design: self-balanced length, taper, masses, climber limit, energy and cost",
        "space-elevator design scenarios/thesis-baseline.toml",
    );
    let s = scenario(id, BASELINE, &[])?;
    let r =
        DesignReport::new(s.earth, s.ribbon, s.operations).map_err(|e| fail(id)(e.to_string()))?;
    let f = "Ch. 2";
    it.q(
        f,
        "self-balanced L, Eq. (2.3)",
        "km",
        "144,206 km",
        Some(144_206.0),
        r.self_balanced_length_m / 1e3,
        Check::Relative(1e-4),
        "R and μ are not given in the thesis; R = 6,378 km gives 144,202 km",
    );
    it.q(
        f,
        "(L + R)/R_G",
        "",
        "3.565",
        Some(3.565),
        r.self_balanced_radius_over_geosynchronous,
        Check::Relative(5e-4),
        "",
    );
    it.q(
        f,
        "characteristic height h̄, Eq. (2.14)",
        "km",
        "2,750 km",
        Some(2750.0),
        r.characteristic_height_m / 1e3,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "nominal strain ε0",
        "",
        "0.035",
        Some(0.035),
        r.nominal_strain,
        Check::Relative(0.01),
        "",
    );
    it.q(f, "taper ratio, Eq. (2.22)", "", "≈ 6", Some(6.0), r.taper_ratio, Check::None,
        "the thesis's \"exp(0.776 R/h̄) ≈ 6\" drops the (1 + ε0) of its own Eq. (2.22); Pearson's form below gives its 6");
    it.q(
        f,
        "taper ratio, Pearson's form (no 1 + ε0)",
        "",
        "≈ 6",
        Some(6.0),
        r.taper_ratio_pearson,
        Check::Relative(0.01),
        "",
    );
    it.q(
        f,
        "ribbon mass, Eq. (2.25)",
        "t",
        "≈ 990 t",
        Some(990.0),
        r.ribbon_mass_kg / 1e3,
        Check::Relative(5e-3),
        "",
    );
    it.q(f, "counterweight mass, Eq. (2.27)", "t", "≈ 330 t", Some(330.0), r.counterweight_mass_kg / 1e3, Check::Relative(5e-3),
        "Eq. (2.26) reads `R + s + ε0` where the radius is R + s(1 + ε0): the static equilibrium of ribbon and counterweight with the base tension holds to 1e-11 only with the latter (test `static_equilibrium_with_base_tension` in src/design.rs)");
    it.q(
        f,
        "m_e,max per unit ν, Eq. (2.29)",
        "t",
        "5.9 t",
        Some(5.9),
        r.max_climber_mass_per_nu_kg / 1e3,
        Check::None,
        "5.9ν t follows from Pearson's taper; see the next row",
    );
    it.q(
        f,
        "m_e,max per unit ν with Pearson's taper",
        "t",
        "5.9 t",
        Some(5.9),
        r.max_climber_mass_per_nu_kg / 1e3 * r.taper_ratio / r.taper_ratio_pearson,
        Check::Relative(0.01),
        "m_e,max × (Eq. 2.22 taper)/(Pearson's taper)",
    );
    it.q(
        f,
        "work to GEO, Eq. (2.32)",
        "MJ/kg",
        "48.5 MJ/kg",
        Some(48.5),
        r.work_to_geo_j_per_kg / 1e6,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "energy gain to GEO, Eq. (2.34)",
        "MJ/kg",
        "57.7 MJ/kg",
        Some(57.7),
        r.energy_gain_to_geo_j_per_kg / 1e6,
        Check::Relative(2e-3),
        "",
    );
    it.q(
        f,
        "energy cost to GEO, Eq. (2.35)",
        "USD/kg",
        "≈ 3 USD/kg",
        Some(3.0),
        r.cost_to_geo_usd_per_kg,
        Check::Relative(0.01),
        "Eq. (2.35) hard-codes 48.5 MJ/kg; the tool uses the work it computes",
    );
    // Fig. 2.1: loads per unit mass against radius.
    let earth = s.earth;
    let (r0, r1) = (earth.radius_m, earth.radius_m + s.ribbon.length_m);
    let radii: Vec<f64> = (0..=400)
        .map(|k| r0 + (r1 - r0) * k as f64 / 400.0)
        .collect();
    let om2 = earth.rotation_rate_rad_s.powi(2);
    let mu = earth.gravitational_parameter_m3_s2;
    let pts = |f: &dyn Fn(f64) -> f64| radii.iter().map(|&r| (r / 1e6, f(r))).collect::<Vec<_>>();
    it.plot(
        "fig2-1",
        Figure::new(
            "Fig. 2.1: loads per unit mass against radial position",
            vec![Chart::new(
                "centripetal Ω²r, gravitational −μ/r² and net load (outward positive)",
                "r (1000 km)",
                "load (m/s²)",
                vec![
                    Series::line("centripetal", pts(&|r| om2 * r)),
                    Series::line("gravitational", pts(&|r| -mu / (r * r))),
                    Series::line("net (outward)", pts(&|r| -earth.net_load_per_mass(r))),
                ],
            )],
        ),
    );
    // Fig. 2.3: cross-section along the ribbon.
    let ribbon = Ribbon::new(s.earth, s.ribbon).map_err(|e| fail(id)(e.to_string()))?;
    let l0 = ribbon.unstretched_length_m;
    let area: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let sv = l0 * k as f64 / 400.0;
            (ribbon.radius_at(sv) / 1e6, ribbon.area_m2(sv) * 1e6)
        })
        .collect();
    it.plot(
        "fig2-3",
        Figure::new(
            &format!(
                "Fig. 2.3: cross-sectional area against radial position, h̄ = {:.0} km",
                r.characteristic_height_m / 1e3
            ),
            vec![Chart::new(
                "A(r), Eq. (2.19); maximum A_m at R_G",
                "r (1000 km)",
                "A (mm²)",
                vec![Series::line("A(r)", area)],
            )],
        ),
    );
    // Fig. 2.4: masses per unit A_m against stretched length.
    let mut rib = Vec::new();
    let mut cw = Vec::new();
    let mut tot = Vec::new();
    for k in 0..=36 {
        let length = 5.0e7 + 2.5e6 * k as f64;
        let mut p = s.ribbon;
        p.length_m = length;
        if let Ok(rb) = Ribbon::new(s.earth, p) {
            let per = 1e3 * p.max_area_m2 * 1e6; // kg → t per mm² of A_m
            let (m, c) = (rb.ribbon_mass_kg() / per, rb.counterweight_mass_kg() / per);
            rib.push((length / 1e6, m));
            cw.push((length / 1e6, c));
            tot.push((length / 1e6, m + c));
        }
    }
    it.plot(
        "fig2-4",
        Figure::new(
            "Fig. 2.4: ribbon, counterweight and total mass per unit A_m against stretched length",
            vec![Chart::new(
                &format!(
                    "σ0 = {} GPa, γ = {} kg/m³, E = {} GPa",
                    s.ribbon.stress_pa / 1e9,
                    s.ribbon.density_kg_m3,
                    s.ribbon.modulus_pa / 1e9
                ),
                "L (1000 km)",
                "mass per A_m (t/mm²)",
                vec![
                    Series::line("ribbon", rib),
                    Series::line("counterweight", cw),
                    Series::line("total", tot),
                ],
            )],
        ),
    );
    Ok(it)
}

/// The design and base of a scenario as a climber-free rigid model (Ch. 4's closed forms).
fn bare_rigid(item: &str, s: &Scenario, base: BaseParams) -> Result<RigidModel, ReproduceError> {
    let ribbon = Ribbon::rigid(s.earth, s.ribbon).map_err(|e| fail(item)(e.to_string()))?;
    Ok(RigidModel::new(ribbon, base, vec![], None))
}

fn stability() -> Result<Item, ReproduceError> {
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

fn fig4_2() -> Result<Item, ReproduceError> {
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

fn fig4_3() -> Result<Item, ReproduceError> {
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

fn fig4_4() -> Result<Item, ReproduceError> {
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

fn fig4_5() -> Result<Item, ReproduceError> {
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

fn fig4_6() -> Result<Item, ReproduceError> {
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

fn table5_2() -> Result<Item, ReproduceError> {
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

fn table5_3() -> Result<Item, ReproduceError> {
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

fn fig5_4() -> Result<Item, ReproduceError> {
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

fn fig5_5() -> Result<Item, ReproduceError> {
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

fn launch_setup(item: &str) -> Result<(Scenario, RigidModel), ReproduceError> {
    let s = scenario(item, BASELINE, &[])?;
    let model = bare_rigid(
        item,
        &s,
        BaseParams {
            fixed: true,
            ..s.base
        },
    )?;
    Ok((s, model))
}

fn fig6_1_2() -> Result<Item, ReproduceError> {
    let id = "fig6-1";
    let mut it = Item::new(
        id,
        "ch6",
        "Figs. 6.1–6.2: free orbits of payloads released from the static ribbon",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, _) = launch_setup(id)?;
    let earth = s.earth;
    let r = earth.radius_m;
    let parabolic = parabolic_release_altitude_m(&earth);
    let lowest = lowest_release_altitude_m(&earth, 100e3);
    let f = "Fig. 6.1";
    it.q(
        f,
        "parabolic release altitude",
        "km",
        "7.345 R ≈ 46,850 km",
        Some(46_850.0),
        parabolic / 1e3,
        Check::Relative(1e-3),
        "R = 6,378.137 km; the thesis's R is not given",
    );
    it.q(
        f,
        "parabolic release altitude over R",
        "",
        "7.345",
        Some(7.345),
        parabolic / r,
        Check::Relative(1e-3),
        "",
    );
    it.q(
        f,
        "lowest release, perigee 100 km",
        "km",
        "23,500 km",
        Some(23_500.0),
        lowest / 1e3,
        Check::Relative(5e-3),
        "",
    );
    let top = parabolic.min(s.ribbon.length_m) * 0.995;
    let alts: Vec<f64> = (0..=200)
        .map(|k| lowest + (top - lowest) * k as f64 / 200.0)
        .collect();
    let orbits: Vec<_> = alts.iter().map(|&d| static_release(&earth, d)).collect();
    let amax = 40.0;
    it.plot(
        "fig6-1",
        Figure::new(
            "Fig. 6.1: orbit parameters against release altitude",
            vec![
                Chart::new(
                    "(a) semi-major axis / R (clipped at 40)",
                    "d0 / R",
                    "a / R",
                    vec![Series::line(
                        "a / R",
                        alts.iter()
                            .zip(&orbits)
                            .map(|(d, o)| (d / r, (o.semi_major_axis_m / r).min(amax)))
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(b) eccentricity",
                    "d0 / R",
                    "e",
                    vec![Series::line(
                        "e",
                        alts.iter()
                            .zip(&orbits)
                            .map(|(d, o)| (d / r, o.eccentricity.min(1.0)))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    let free: Vec<(f64, f64, f64)> = alts
        .iter()
        .zip(&orbits)
        .filter(|(_, o)| o.apogee_altitude_m.is_finite())
        .map(|(d, o)| {
            (
                d / 1e3,
                o.perigee_altitude_m / 1e3,
                o.apogee_altitude_m / 1e3,
            )
        })
        .collect();
    it.plot(
        "fig6-2",
        Figure::new(
            "Fig. 6.2: free Earth orbits from the space elevator",
            vec![Chart::new(
                "perigee and apogee altitudes against release altitude (log scale)",
                "release altitude (km)",
                "altitude (km)",
                vec![
                    Series::line("perigee", free.iter().map(|x| (x.0, x.1)).collect()),
                    Series::line("apogee", free.iter().map(|x| (x.0, x.2)).collect()),
                ],
            )
            .log(false, true)],
        ),
    );
    Ok(it)
}

fn fig6_3_4() -> Result<Item, ReproduceError> {
    let id = "fig6-3";
    let mut it = Item::new(
        id,
        "ch6",
        "Figs. 6.3–6.4: impulse to circularise, and the release altitude",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, _) = launch_setup(id)?;
    let earth = s.earth;
    let length = s.ribbon.length_m;
    let (low, high) = cheap_circular_range(&earth, 100.0, length);
    let f = "Fig. 6.3";
    it.q(
        f,
        "circular orbits for < 100 m/s, lower",
        "km",
        "30,300 km",
        Some(30_300.0),
        (low - earth.radius_m) / 1e3,
        Check::Relative(0.01),
        &format!(
            "the thesis's figures are altitudes (radius {:.0} km)",
            low / 1e3
        ),
    );
    it.q(
        f,
        "circular orbits for < 100 m/s, upper",
        "km",
        "43,500 km",
        Some(43_500.0),
        (high - earth.radius_m) / 1e3,
        Check::Relative(0.01),
        &format!("altitude; radius {:.0} km", high / 1e3),
    );
    let leo = circularise(&earth, earth.radius_m + 300e3, length);
    it.q(
        f,
        "impulse to a 300 km circular orbit, opposite apsis",
        "km/s",
        "> 3 km/s",
        Some(3.0),
        leo.delta_v_opposite_apsis_m_s / 1e3,
        Check::None,
        &format!(
            "by the opposite-apsis impulse; {:.2} km/s circularising at release (Fig. 6.4)",
            leo.delta_v_at_release_m_s / 1e3
        ),
    );
    let radii: Vec<f64> = (0..=200)
        .map(|k| (earth.radius_m + 300e3) + (60_000e3 - earth.radius_m - 300e3) * k as f64 / 200.0)
        .collect();
    let circ: Vec<_> = radii
        .iter()
        .map(|&rc| circularise(&earth, rc, length))
        .collect();
    it.plot(
        "fig6-3",
        Figure::new(
            "Fig. 6.3: minimum cost and release altitude to reach circular orbits",
            vec![
                Chart::new(
                    "(top) impulse at the opposite apsis",
                    "r_c (km)",
                    "Δv (m/s)",
                    vec![Series::line(
                        "Δv",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_best_m_s))
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(bottom) release altitude of the original elliptic orbit",
                    "r_c (km)",
                    "release altitude (km)",
                    vec![Series::line(
                        "release altitude",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.release_altitude_m / 1e3))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    it.plot(
        "fig6-4",
        Figure::new(
            "Fig. 6.4: impulse for two ways of circularising",
            vec![Chart::new(
                "at the opposite apsis and at release",
                "r_c (km)",
                "Δv (m/s)",
                vec![
                    Series::line(
                        "opposite apsis",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_opposite_apsis_m_s))
                            .collect(),
                    ),
                    Series::line(
                        "at release",
                        radii
                            .iter()
                            .zip(&circ)
                            .map(|(x, c)| (x / 1e3, c.delta_v_at_release_m_s))
                            .collect(),
                    ),
                ],
            )],
        ),
    );
    Ok(it)
}

fn fig6_5() -> Result<Item, ReproduceError> {
    let id = "fig6-5";
    let mut it = Item::new(
        id,
        "ch6",
        "Fig. 6.5: vertical release at GEO from a librating ribbon",
        "space-elevator launch scenarios/thesis-baseline.toml",
    );
    let (s, model) = launch_setup(id)?;
    let earth = s.earth;
    let geo = earth.geosynchronous_radius_m() - earth.radius_m;
    let still = static_release(&earth, geo);
    let w = model.libration_frequency();
    it.q(
        "Fig. 6.5",
        "ΩW",
        "rad/s",
        "≈ 1.5e-5 rad/s",
        Some(1.5e-5),
        model.omega * w,
        Check::None,
        &format!("= Ω × {w:.4}"),
    );
    let o = vertical_release_with_libration(&model, 1e-3, geo);
    it.q(
        "Fig. 6.5",
        "Δa at α_res = 1 mrad",
        "km",
        "tens of km",
        None,
        (o.semi_major_axis_m - still.semi_major_axis_m) / 1e3,
        Check::None,
        &format!(
            "Δv of Eq. (6.3) = {:.3} m/s",
            libration_impulse_m_s(&model, 1e-3, geo)
        ),
    );
    it.q(
        "Fig. 6.5",
        "eccentricity at α_res = 1 mrad",
        "",
        "~ 1e-3",
        None,
        o.eccentricity,
        Check::None,
        "5 mrad gives 1.6e-3",
    );
    let alphas: Vec<f64> = (0..=50).map(|k| 5e-3 * k as f64 / 50.0).collect();
    let orbits: Vec<_> = alphas
        .iter()
        .map(|&a| vertical_release_with_libration(&model, a, geo))
        .collect();
    it.plot(
        "fig6-5",
        Figure::new(
            "Fig. 6.5: deviation of the geosynchronous orbit due to residual libration",
            vec![
                Chart::new(
                    "(a) change of semi-major axis",
                    "alpha_res (mrad)",
                    "Δa (km)",
                    vec![Series::line(
                        "Δa",
                        alphas
                            .iter()
                            .zip(&orbits)
                            .map(|(a, o)| {
                                (
                                    a * 1e3,
                                    (o.semi_major_axis_m - still.semi_major_axis_m) / 1e3,
                                )
                            })
                            .collect(),
                    )],
                ),
                Chart::new(
                    "(b) eccentricity",
                    "alpha_res (mrad)",
                    "e",
                    vec![Series::line(
                        "e",
                        alphas
                            .iter()
                            .zip(&orbits)
                            .map(|(a, o)| (a * 1e3, o.eccentricity))
                            .collect(),
                    )],
                ),
            ],
        ),
    );
    Ok(it)
}

/// The work–precision diagram of a bench report: error against wall time per method, log–log.
pub fn work_precision_figure(report: &crate::bench::BenchReport, title: &str) -> Figure {
    let mut methods: Vec<&str> = Vec::new();
    for r in &report.rows {
        if !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    let series = methods
        .into_iter()
        .filter_map(|name| {
            let pts: Vec<(f64, f64)> = report
                .rows
                .iter()
                .filter(|x| x.method == name)
                .map(|x| (x.wall_median_s, x.error_alpha_rad))
                .collect();
            (!pts.is_empty()).then(|| Series::marked(name, pts))
        })
        .collect();
    Figure::new(
        &format!("Work–precision: {title}"),
        vec![Chart::new(
            "max |α error| against median wall time (log–log)",
            "wall time (s)",
            "max |alpha error| (rad)",
            series,
        )
        .log(true, true)],
    )
}

/// The integrators of the reproduced work–precision diagram: CVODE's (exact and
/// difference-quotient Jacobians, order ≤ 2 with stability-limit detection, Adams), the two
/// explicit Runge–Kutta tables and two of ARKODE's L-stable DIRKs (`bench --methods` runs
/// any other).
fn work_precision_methods() -> Vec<Variant> {
    [
        "bdf",
        "bdf-dq",
        "bdf2-sld",
        "adams",
        "erk-dp",
        "erk-default",
        "ARKODE_ESDIRK547L2SA2_7_4_5",
        "ARKODE_TRBDF2_3_3_2",
    ]
    .into_iter()
    .filter_map(Variant::parse)
    .collect()
}

fn work_precision() -> Result<Item, ReproduceError> {
    let id = "work-precision";
    let mut it = Item::new(
        id,
        "bench",
        "Work–precision of every integrator on the Fig. 4.2 case",
        "space-elevator bench scenarios/bench/rigid-fig4-2.toml --rtol 1e-4,1e-6,1e-8 --repeat 1",
    );
    let s = scenario(id, BENCH_RIGID, &[])?;
    let rtols = [1e-4, 1e-6, 1e-8];
    let report = run_bench(&s, &work_precision_methods(), &rtols, 1, 1e-11, &mut |_| {})
        .map_err(|e| fail(id)(e.to_string()))?;
    for row in report.rows.iter().filter(|r| r.rtol == 1e-6) {
        it.q(
            "work–precision",
            &format!("{} error at rtol 1e-6", row.method),
            "rad",
            "—",
            None,
            row.error_alpha_rad,
            Check::None,
            &format!("{} steps, {} RHS", row.steps, row.rhs_evals),
        );
    }
    it.plot(
        "work-precision",
        work_precision_figure(&report, &s.description.clone().unwrap_or_default()),
    );
    Ok(it)
}

fn show(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.3e}")
    } else if a >= 1000.0 {
        format!("{v:.1}")
    } else {
        // Five significant digits.
        let decimals = if a == 0.0 {
            0
        } else {
            (4 - a.log10().floor() as i32).max(0) as usize
        };
        let t = format!("{v:.decimals$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    }
}

impl Report {
    /// The Markdown report: per part, a table of quantities and the figures.
    pub fn to_markdown(&self) -> String {
        let mut md = format!(
            "# The thesis reproduced\n\nGenerated by `space-elevator reproduce` {} (SUNDIALS {}); parts: {}.\n\
             Every value under \"here\" was computed by this run. \"check\" says how it is compared \
             with the thesis: ✓ agrees within the stated tolerance, ✗ does not, — not compared (the \
             note says why).\n",
            self.space_elevator_version,
            self.sundials_version,
            self.parts.join(", ")
        );
        let titles = [
            ("ch2", "Chapter 2"),
            ("ch4", "Chapters 3–4"),
            ("ch5", "Chapter 5"),
            ("ch6", "Chapter 6"),
            ("bench", "Work–precision"),
        ];
        for (part, heading) in titles {
            let items: Vec<&Item> = self.items.iter().filter(|i| i.part == part).collect();
            if items.is_empty() {
                continue;
            }
            md.push_str(&format!("\n## {heading}\n"));
            for it in items {
                md.push_str(&format!("\n### {}\n\n`{}`\n\n", it.title, it.command));
                if !it.quantities.is_empty() {
                    md.push_str("| figure | quantity | thesis | here | check | note |\n| --- | --- | --- | --- | --- | --- |\n");
                    for q in &it.quantities {
                        let unit = if q.unit.is_empty() {
                            String::new()
                        } else {
                            format!(" {}", q.unit)
                        };
                        let check = match (q.agrees, q.check) {
                            (Some(true), c) => format!("✓ {}", describe(c)),
                            (Some(false), c) => format!("✗ {}", describe(c)),
                            _ => "—".into(),
                        };
                        md.push_str(&format!(
                            "| {} | {} | {} | {}{} | {} | {} |\n",
                            q.figure,
                            cell(&q.name),
                            cell(&q.thesis),
                            show(q.value),
                            unit,
                            check,
                            cell(&q.note)
                        ));
                    }
                    md.push('\n');
                }
                for f in &it.figures {
                    md.push_str(&format!("![{}]({f})\n", f.trim_end_matches(".svg")));
                }
            }
        }
        md
    }
}

/// Text for a Markdown table cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

fn describe(c: Check) -> String {
    match c {
        Check::Relative(f) => format!("±{} %", show(100.0 * f)),
        Check::Absolute(a) => format!("±{}", show(a)),
        Check::Below(x) => format!("< {}", show(x)),
        Check::Above(x) => format!("> {}", show(x)),
        Check::None => String::new(),
    }
}

/// How [`write_report`] treats an existing output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse a non-empty folder.
    Refuse,
    /// Replace it whole.
    Replace,
}

/// Why the output folder was not written: the user's path (`usage`) or a failure.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct WriteError {
    pub usage: bool,
    pub message: String,
}

/// Checks that `dir` may be written (absent, an empty folder, or any folder with
/// [`Existing::Replace`]) before anything is computed.
pub fn check_out_dir(dir: &Path, existing: Existing) -> Result<(), WriteError> {
    let usage = |m: String| WriteError {
        usage: true,
        message: m,
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(usage(format!("--out {}: {e}", dir.display()))),
        Ok(m) if m.file_type().is_symlink() => Err(usage(format!(
            "--out {} is a symbolic link{}: the report replaces its folder whole, which would \
             replace the link, not the folder it points to; give the folder's own path",
            dir.display(),
            std::fs::canonicalize(dir).map_or(" to nothing".to_string(), |t| format!(
                " to {}",
                t.display()
            ))
        ))),
        Ok(m) if !m.is_dir() => Err(usage(format!(
            "--out {} exists and is not a folder (the outputs are a set of files in a folder)",
            dir.display()
        ))),
        Ok(_) => {
            let empty = std::fs::read_dir(dir)
                .map_err(|e| usage(format!("--out {}: {e}", dir.display())))?
                .next()
                .is_none();
            if empty || existing == Existing::Replace {
                Ok(())
            } else {
                Err(usage(format!(
                    "--out {} is a folder that is not empty; choose a new folder or pass --force to replace it whole",
                    dir.display()
                )))
            }
        }
    }
}

/// The files of a report: each figure as SVG (and PNG when `png`), report.md and report.json.
/// The figures are drawn on the available cores (rasterising is the slow part).
pub fn report_files(report: &Report, png: bool) -> Result<Vec<(String, Vec<u8>)>, String> {
    let plots: Vec<&(String, Figure)> = report.items.iter().flat_map(|i| &i.plots).collect();
    let draw = |(stem, fig): &(String, Figure)| -> Result<Vec<(String, Vec<u8>)>, String> {
        let svg = fig.to_svg()?;
        let mut out = Vec::new();
        if png {
            out.push((format!("{stem}.png"), crate::output::svg_to_png(&svg)?));
        }
        out.insert(0, (format!("{stem}.svg"), svg.into_bytes()));
        Ok(out)
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = plots.len().div_ceil(threads).max(1);
    let drawn: Vec<Result<Vec<_>, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = plots
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(|p| draw(p)).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join()
                    .unwrap_or_else(|_| vec![Err("a plot panicked".into())])
            })
            .collect()
    });
    let mut files = Vec::new();
    for d in drawn {
        files.extend(d?);
    }
    files.push(("report.md".into(), report.to_markdown().into_bytes()));
    let json = serde_json::to_vec_pretty(report).map_err(|e| e.to_string())?;
    files.push(("report.json".into(), json));
    Ok(files)
}

/// Writes the report's files into `dir` as one set: all are written into a temporary folder
/// beside `dir`, which is then renamed into place (an existing `dir`, when allowed, is moved
/// aside first and removed after). A failure leaves any previous `dir` as it was.
pub fn write_report(
    dir: &Path,
    report: &Report,
    existing: Existing,
    png: bool,
) -> Result<Vec<String>, WriteError> {
    check_out_dir(dir, existing)?;
    let failed = |m: String| WriteError {
        usage: false,
        message: m,
    };
    let files = report_files(report, png).map_err(|e| failed(format!("plot: {e}")))?;
    let (parent, name) = crate::output::folder_and_name(dir, "reproduce");
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let write_all = || -> std::io::Result<()> {
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp)?;
        let paths: Vec<std::path::PathBuf> = files.iter().map(|(n, _)| tmp.join(n)).collect();
        let set: Vec<(&Path, &[u8])> = paths
            .iter()
            .zip(&files)
            .map(|(p, (_, b))| (p.as_path(), b.as_slice()))
            .collect();
        crate::output::write_set_atomic(&set)?;
        if dir.exists() {
            std::fs::rename(dir, &old)?;
            if let Err(e) = std::fs::rename(&tmp, dir) {
                let _ = std::fs::rename(&old, dir);
                return Err(e);
            }
            std::fs::remove_dir_all(&old)?;
        } else {
            std::fs::rename(&tmp, dir)?;
        }
        Ok(())
    };
    write_all().map_err(|e| {
        let _ = std::fs::remove_dir_all(&tmp);
        failed(format!(
            "cannot write {} (nothing was replaced): {e}",
            dir.display()
        ))
    })?;
    Ok(files.into_iter().map(|(n, _)| n).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_of_a_free_oscillation_is_its_amplitude() {
        // α = 2 mrad sin(W Ω t), hourly for 30 days.
        let (omega, w) = (7.27220521664304e-5, 0.1833);
        let rows: Vec<Vec<f64>> = (0..=720)
            .map(|h| {
                let t = h as f64 * 3600.0;
                vec![t / 86_400.0, 2e-3 * (w * omega * t).sin()]
            })
            .collect();
        let table = Table {
            columns: vec!["t_days".into(), "alpha_rad".into()],
            rows,
        };
        let [upper, lower] = libration_envelope_mrad(&table, omega, w).unwrap();
        let period_days = 2.0 * std::f64::consts::PI / (w * omega) / 86_400.0;
        assert!(upper.len() > 500 && upper.len() == lower.len());
        // It stops half a period before the run's end.
        assert!(upper.last().unwrap().0 <= 30.0 - period_days / 2.0);
        for (u, l) in upper
            .iter()
            .zip(&lower)
            .filter(|(u, _)| u.0 > period_days / 2.0)
        {
            assert!(
                (u.1 - 2.0).abs() < 2e-3 && (l.1 + 2.0).abs() < 2e-3,
                "{u:?} {l:?}"
            );
        }
    }

    #[test]
    fn parts_parse_in_report_order_and_unknown_ones_are_named() {
        assert_eq!(parse_parts(&[]).unwrap(), PARTS.to_vec());
        let p = parse_parts(&["ch6".into(), "ch2".into(), "ch6".into()]).unwrap();
        assert_eq!(p, ["ch2", "ch6"]);
        let e = parse_parts(&["ch3".into()]).unwrap_err();
        assert!(
            e.contains("\"ch3\"") && e.contains("ch2, ch4, ch5, ch6, bench"),
            "{e}"
        );
        for part in PARTS {
            assert!(!item_ids(part).is_empty(), "{part}");
        }
    }

    #[test]
    fn verdicts_follow_the_checks() {
        assert_eq!(
            Quantity::verdict(0.809, Some(0.81), Check::Relative(0.01)),
            Some(true)
        );
        assert_eq!(
            Quantity::verdict(0.70, Some(0.81), Check::Relative(0.01)),
            Some(false)
        );
        assert_eq!(
            Quantity::verdict(4.523, Some(4.52), Check::Absolute(0.01)),
            Some(true)
        );
        assert_eq!(Quantity::verdict(0.9, None, Check::Below(1.0)), Some(true));
        assert_eq!(Quantity::verdict(0.9, None, Check::Above(1.0)), Some(false));
        assert_eq!(Quantity::verdict(5.69, Some(6.0), Check::None), None);
    }

    #[test]
    fn a_non_empty_folder_is_refused_unless_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o");
        assert!(check_out_dir(&out, Existing::Refuse).is_ok());
        std::fs::create_dir(&out).unwrap();
        assert!(check_out_dir(&out, Existing::Refuse).is_ok());
        std::fs::write(out.join("a"), "x").unwrap();
        let e = check_out_dir(&out, Existing::Refuse).unwrap_err();
        assert!(e.usage && e.message.contains("--force"), "{e}");
        assert!(check_out_dir(&out, Existing::Replace).is_ok());
        let e = check_out_dir(&out.join("a"), Existing::Replace).unwrap_err();
        assert!(e.usage && e.message.contains("not a folder"), "{e}");
    }
}
