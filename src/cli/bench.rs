//! `space-elevator bench`: work–precision of every integrator on a scenario.
use super::{emit, Failure};
use plotters::prelude::*;
use space_elevator::bench::{run_bench, BenchReport, BenchRow, Variant};
use space_elevator::model::registry;
use space_elevator::scenario::{Override, Scenario};
use std::path::PathBuf;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct BenchArgs {
    /// Scenario file (see scenarios/bench/).
    pub scenario: PathBuf,
    /// Relative tolerances (absolute tolerances scale with them).
    #[arg(long, value_delimiter = ',', default_value = "1e-4,1e-6,1e-8")]
    pub rtol: Vec<f64>,
    /// Methods: any run.method name (bdf, adams, ida, erk-dp, erk-default, ARKODE's DIRK tables
    /// and IMEX pairs by ARKODE's names) and bdf-dq, bdf2-sld, ida2 (IDA at max order 2)
    /// (default: all that fit the model).
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Runs per cell; the median wall time is reported with the min and max.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Tolerance of the reference solution (default: the smallest rtol / 1000, at least 1e-12).
    #[arg(long)]
    pub reference_rtol: Option<f64>,
    /// Overrides applied to the scenario.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Clear a key the scenario file sets, leaving its default (repeatable; before --set).
    #[arg(long = "unset", value_name = "KEY.PATH")]
    pub unset: Vec<String>,
    /// Folder for bench.csv, bench.json and work-precision.svg.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
}

/// Most runs per cell.
const MAX_REPEAT: usize = 1000;

/// The reference's tolerance: --reference-rtol, or the smallest rtol / 1000 (at least 1e-12).
fn reference_rtol(args: &BenchArgs) -> f64 {
    let smallest = args.rtol.iter().cloned().fold(1.0, f64::min);
    args.reference_rtol.unwrap_or((smallest * 1e-3).max(1e-12))
}

/// The flags' ranges and the output folder, checked before anything is computed.
fn check_inputs(args: &BenchArgs) -> Result<(), Failure> {
    use space_elevator::check::within;
    use space_elevator::scenario::RTOL_RANGE;
    if args.rtol.is_empty() {
        return Err(Failure::input(anyhow::anyhow!(
            "--rtol: give at least one relative tolerance"
        )));
    }
    let (lo, hi) = RTOL_RANGE;
    super::check_all("--rtol", &args.rtol, lo, hi, "dimensionless")?;
    // Each cell once: a tolerance given twice would run twice and write duplicate rows.
    if let Some((_, r)) = args
        .rtol
        .iter()
        .enumerate()
        .find(|(k, r)| args.rtol[..*k].contains(r))
    {
        return Err(Failure::input(anyhow::anyhow!(
            "--rtol {} is given twice: give each relative tolerance once (dimensionless)",
            space_elevator::check::show(*r)
        )));
    }
    if let Some(r) = args.reference_rtol {
        // The reference must be at least as tight as the tolerances it judges.
        let smallest = args.rtol.iter().cloned().fold(hi, f64::min);
        super::check_flag(within(
            "--reference-rtol",
            r,
            lo,
            smallest,
            "dimensionless, at most the smallest --rtol",
        ))?;
    }
    if !(1..=MAX_REPEAT).contains(&args.repeat) {
        return Err(Failure::input(anyhow::anyhow!(
            "--repeat must be in [1, {MAX_REPEAT}] (runs per cell), found {}",
            args.repeat
        )));
    }
    super::check_output_folder("--out", &args.out)
}

pub fn run(args: BenchArgs) -> Result<(), Failure> {
    let overrides: Vec<Override> = args
        .set
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<_, _>>()?;
    let edits = space_elevator::scenario::Edits {
        unset: args.unset.clone(),
        overrides,
        method: None,
    };
    let (scenario, _) = Scenario::load_edited(Some(&args.scenario), &edits)?;
    check_inputs(&args)?;
    let mut model = space_elevator::model::build(&scenario)?;
    let (has_split, has_residual_form) = (model.split().is_some(), model.residual_form().is_some());
    let fitting: Vec<Variant> = Variant::all()
        .into_iter()
        .filter(|v| v.fits(has_split, has_residual_form))
        .collect();
    let names = || {
        fitting
            .iter()
            .map(|v| v.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let variants: Vec<Variant> = if args.methods.is_empty() {
        fitting.clone()
    } else {
        args.methods
            .iter()
            .map(|m| match Variant::parse(m) {
                Some(v) if v.fits(has_split, has_residual_form) => Ok(v),
                Some(v) => Err(Failure::input(anyhow::anyhow!(
                    "--methods: {m} {}; this scenario's model has none. Methods that fit: {}",
                    v.method().needs(),
                    names()
                ))),
                None => Err(Failure::input(anyhow::anyhow!(
                    "--methods: unknown method {m:?}; known: {}",
                    names()
                ))),
            })
            .collect::<Result<Vec<_>, _>>()?
    };
    // Each method once (as `sweep --param` takes each key once): a method given twice would
    // run twice and write duplicate rows.
    if let Some((k, v)) = variants
        .iter()
        .enumerate()
        .find(|(k, v)| variants[..*k].contains(v))
    {
        return Err(Failure::input(anyhow::anyhow!(
            "--methods {} is given twice (as {:?}): give each method once",
            v.name(),
            args.methods[k]
        )));
    }
    let reference = reference_rtol(&args);
    let report = run_bench(
        &scenario,
        &variants,
        &args.rtol,
        args.repeat,
        reference,
        &mut |m| super::note(format_args!("  running {m}")),
    )
    .map_err(Failure::run)?;
    super::create_output_dir(&args.out)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &report.rows {
        w.serialize(r).map_err(Failure::run)?;
    }
    let csv = w
        .into_inner()
        .map_err(|e| Failure::run(anyhow::anyhow!("{e}")))?;
    let json = serde_json::to_vec_pretty(&report).map_err(Failure::run)?;
    let title = scenario
        .description
        .clone()
        .unwrap_or_else(|| args.scenario.display().to_string());
    let svg = plot(&report, &title).map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
    // One set under the folder's lock (as `run`'s).
    let files: [(&str, &[u8]); 3] = [
        ("bench.csv", &csv),
        ("bench.json", &json),
        ("work-precision.svg", svg.as_bytes()),
    ];
    space_elevator::output::write_folder_set(&args.out, &files, None).map_err(|e| {
        let usage = space_elevator::output::is_usage_error(&e);
        let e = anyhow::Error::new(e).context(format!(
            "cannot write the outputs to {} (nothing was replaced)",
            args.out.display()
        ));
        if usage {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    })?;
    emit(&table(
        &report,
        &title,
        &args.out,
        args.reference_rtol.is_some(),
    ))
}

/// The printed report; `reference_given`: the reference's rtol is --reference-rtol's (shown as
/// given), not computed from --rtol (shown to 6 significant digits).
fn table(r: &BenchReport, title: &str, out: &std::path::Path, reference_given: bool) -> String {
    use space_elevator::check::{show, show_sig};
    let sig = |v: f64| show_sig(v, 3);
    let reference_rtol = if reference_given {
        show(r.reference_rtol)
    } else {
        show_sig(r.reference_rtol, 6)
    };
    let modal_check = r
        .reference_check_modal
        .map_or(String::new(), |m| format!(" (modal {})", sig(m)));
    let mut s = format!(
        "{title}\n  reference: {} at rtol {reference_rtol}, checked by {} to {} rad{modal_check}; one Jacobian costs {} RHS\n  model setup: {} ms, once per design (in no cell's wall_s: a cell copies the model)\n{}\n",
        r.reference_method, r.reference_check_method, sig(r.reference_check_alpha_rad),
        show_sig(r.jacobian_cost_rhs, 3),
        show_sig(r.model_setup_s * 1e3, 3),
        registry::entry(r.model).bench_modal_legend().map_or(String::new(), |l| format!("  error_modal: {l}\n"))
    );
    s.push_str(&format!(
        "  best implicit over best explicit (the cheapest explicit run at least as accurate in α{}):\n",
        if r.reference_check_modal.is_some() { " and the modal coordinates" } else { "" }
    ));
    for h in &r.headline {
        s.push_str(&format!(
            "    rtol {}: {}\n",
            show(h.rtol),
            match (h.ratio, h.implicit, h.explicit, h.explicit_rtol) {
                (Some(v), Some(i), Some(e), Some(et)) =>
                    format!("{v:.2}× ({i} against {e} at rtol {})", show(et)),
                _ => "no explicit run is as accurate as any implicit one".into(),
            }
        ));
    }
    s.push('\n');
    rows(&mut s, &r.rows);
    // Only when an explicit method ran (and BDF did): otherwise the section has no line.
    if !r.ratios.is_empty() {
        s.push_str(
            "\n  explicit RK's wall time over CVODE BDF's at BDF's error (log-log interpolation):\n",
        );
    }
    for (name, tol, ratio) in &r.ratios {
        s.push_str(&format!(
            "    {name:<18} at BDF rtol {}: {}\n",
            show(*tol),
            ratio.map_or("outside the explicit curve".into(), |v| format!("{v:.2}×"))
        ));
    }
    s.push_str(&format!(
        "  wrote {0}/bench.csv, {0}/bench.json, {0}/work-precision.svg\n",
        out.display()
    ));
    s
}

/// The table's rows under their header; the method column as wide as the longest name.
fn rows(s: &mut String, rows: &[BenchRow]) {
    use space_elevator::check::show;
    // A model without modal outputs (the rigid one) has no error_modal column.
    let has_modal = rows.iter().any(|x| x.error_modal.is_some());
    let w = rows.iter().map(|x| x.method.len()).fold(12, usize::max);
    s.push_str(&format!(
        "  {:<w$} rtol     error_alpha_rad  {}wall_s (min–max)         setup_s   integrate_s  steps    rhs       rhs_jac   jac    setups  netf   ncf   rhs_equiv  rhs_equiv_per_step\n",
        "method",
        if has_modal { "error_modal  " } else { "" }
    ));
    for x in rows {
        let modal = x
            .error_modal
            .map_or(String::new(), |e| format!("{e:<12.3e} "));
        let wall = format!(
            "{:.3} ({:.3}–{:.3})",
            x.wall_median_s, x.wall_min_s, x.wall_max_s
        );
        let per_step = x
            .rhs_equiv_per_step
            .map_or("-".to_string(), |p| format!("{p:.2}"));
        s.push_str(&format!(
            "  {:<w$} {:<8} {:<16.3e} {modal}{wall:<24} {:<9.2e} {:<12.3} {:<8} {:<9} {:<9} {:<6} {:<7} {:<6} {:<5} {:<10.0} {per_step}\n",
            x.method, show(x.rtol), x.error_alpha_rad, x.setup_s, x.integrate_s,
            x.steps, x.rhs_evals, x.rhs_evals_jacobian, x.jac_evals, x.lin_setups, x.err_test_fails, x.nonlin_conv_fails, x.rhs_equivalent_work
        ));
    }
}

fn plot(r: &BenchReport, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let pts: Vec<(f64, f64)> = r
            .rows
            .iter()
            .filter(|x| x.error_alpha_rad > 0.0)
            .map(|x| (x.wall_median_s.max(1e-6).log10(), x.error_alpha_rad.log10()))
            .collect();
        let (x0, x1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let (y0, y1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let (x0, x1, y0, y1) = if pts.is_empty() {
            (-1.0, 1.0, -1.0, 1.0)
        } else {
            (x0 - 0.2, x1 + 0.2, y0 - 0.5, y1 + 0.5)
        };
        let mut c = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .caption(format!("Work–precision: {title}"), ("sans-serif", 16))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("log10 wall time (s)")
            .y_desc("log10 max |alpha error| (rad)")
            .draw()
            .map_err(|e| e.to_string())?;
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for (i, v) in Variant::all().iter().enumerate() {
            let line: Vec<(f64, f64)> = r
                .rows
                .iter()
                .filter(|x| x.method == v.name() && x.error_alpha_rad > 0.0)
                .map(|x| (x.wall_median_s.max(1e-6).log10(), x.error_alpha_rad.log10()))
                .collect();
            if line.is_empty() {
                continue;
            }
            let col = colors[i % colors.len()];
            c.draw_series(LineSeries::new(line.clone(), col))
                .map_err(|e| e.to_string())?
                .label(v.name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
            c.draw_series(line.iter().map(|p| Circle::new(*p, 3, col.filled())))
                .map_err(|e| e.to_string())?;
        }
        c.configure_series_labels()
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
