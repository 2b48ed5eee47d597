//! The thesis reproduced by one call (`space-elevator reproduce`): every figure and table the
//! tool covers — Ch. 2, Figs. 4.2–4.6, Tables 5.2–5.3, Figs. 5.4–5.6, Figs. 6.1–6.5 — and the
//! work–precision diagram, each computed now from the scenarios in `scenarios/` (compiled in),
//! with the thesis's value, this tool's value, the command that reproduces it and the note
//! (the README's corrections and errata, each with its evidence).
//!
//! Items are independent and run on the available cores ([`run_parts`]); [`write_report`]
//! writes the figures (SVG, and PNG where asked), `report.md` and `report.json` as one set.

use crate::design::Ribbon;
use crate::output::{Chart, Figure, Series};
use crate::rigid::{BaseParams, RigidModel};
use crate::run::{run_scenario, RunResult, Table};
use crate::scenario::{Override, Scenario};
use serde::Serialize;

mod bench;
mod ch2;
mod ch4;
mod ch5;
mod ch6;
mod folder;
mod markdown;

use bench::work_precision;
pub use bench::work_precision_figure;
use ch2::ch2;
use ch4::{fig4_2, fig4_3, fig4_4, fig4_5, fig4_6, stability};
use ch5::{fig5_4, fig5_5, table5_2, table5_3};
pub use ch5::{lateral_snapshots, Snapshot};
use ch6::{fig6_1_2, fig6_3_4, fig6_5};
pub use folder::{check_out_dir, report_files, write_report, Existing, WriteError};

/// The parts `--only` selects, in report order.
pub const PARTS: [&str; 5] = ["ch2", "ch4", "ch5", "ch6", "bench"];

const BASELINE: (&str, &str) = (
    "scenarios/thesis-baseline.toml",
    include_str!("../../scenarios/thesis-baseline.toml"),
);
const FIG4_2: (&str, &str) = (
    "scenarios/thesis-fig4-2.toml",
    include_str!("../../scenarios/thesis-fig4-2.toml"),
);
const FIG4_3: (&str, &str) = (
    "scenarios/thesis-fig4-3.toml",
    include_str!("../../scenarios/thesis-fig4-3.toml"),
);
const FIG4_5: (&str, &str) = (
    "scenarios/thesis-fig4-5.toml",
    include_str!("../../scenarios/thesis-fig4-5.toml"),
);
const FIG4_6: (&str, &str) = (
    "scenarios/thesis-fig4-6.toml",
    include_str!("../../scenarios/thesis-fig4-6.toml"),
);
const FIG5_5: (&str, &str) = (
    "scenarios/thesis-fig5-5.toml",
    include_str!("../../scenarios/thesis-fig5-5.toml"),
);
const BENCH_RIGID: (&str, &str) = (
    "scenarios/bench/rigid-fig4-2.toml",
    include_str!("../../scenarios/bench/rigid-fig4-2.toml"),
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

/// The design and base of a scenario as a climber-free rigid model (Ch. 4's closed forms).
fn bare_rigid(item: &str, s: &Scenario, base: BaseParams) -> Result<RigidModel, ReproduceError> {
    let ribbon = Ribbon::rigid(s.earth, s.ribbon).map_err(|e| fail(item)(e.to_string()))?;
    Ok(RigidModel::new(ribbon, base, vec![], None))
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
}
