//! `space-elevator launch`: orbits of payloads released from the ribbon (thesis Ch. 6).
use super::{emit, Failure, ScenarioArgs};
use plotters::coord::Shift;
use plotters::prelude::*;
use space_elevator::check;
use space_elevator::launch::LibratingRibbon;
use space_elevator::launch::{
    cheap_circular_range, circularise, libration_impulse_m_s, lowest_release_altitude_m,
    parabolic_release_altitude_m, static_release, vertical_release_with_libration, Circularisation,
    Orbit, MAX_LIBRATION_AMPLITUDE_RAD,
};
use space_elevator::model::registry;
use std::path::PathBuf;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct LaunchArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Release altitudes (km), comma-separated; default 20,000 to 50,000 km every 2,500 km.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "KM,…"
    )]
    pub altitude_km: Vec<f64>,
    /// Target circular-orbit radii (km) for the circularisation table; default a spread from
    /// low orbit to beyond GEO.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "KM,…"
    )]
    pub circular_radius_km: Vec<f64>,
    /// Residual libration amplitudes (rad) for the moving-ribbon table (Fig. 6.5), each in
    /// [0, 0.1] rad: the small-angle range the models assume.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "RAD,…"
    )]
    pub alpha_res_rad: Vec<f64>,
    /// Write the curves of Figs. 6.1, 6.3–6.5 as SVG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

fn km(m: f64) -> String {
    if m.is_finite() {
        check::show_fixed(m / 1e3, 1)
    } else {
        "inf".into()
    }
}

pub fn run(args: LaunchArgs) -> Result<(), Failure> {
    let scenario = args.scenario.load(Vec::new())?;
    // The figure's place is checked before anything is computed (bad input: exit 2).
    if let Some(path) = &args.plot {
        super::check_output_file("--plot", path)?;
    }
    let earth = scenario.earth;
    let length = scenario.ribbon.length_m;
    let rg = earth.geosynchronous_radius_m();
    let geo = rg - earth.radius_m;
    let altitudes = release_altitudes(&args, length)?;
    let top = earth.radius_m + parabolic_release_altitude_m(&earth).min(length);
    let radii = circular_radii(&args, &earth, top)?;
    let alphas = libration_amplitudes(&args)?;
    let orbits: Vec<Orbit> = altitudes
        .iter()
        .map(|&d| static_release(&earth, d))
        .collect();
    let circ: Vec<Circularisation> = radii
        .iter()
        .filter(|&&r| r < 2.0 * top)
        .map(|&r| circularise(&earth, r, length))
        .collect();
    let (low, high) = cheap_circular_range(&earth, 100.0, length);
    let parabolic = parabolic_release_altitude_m(&earth);
    let lowest = lowest_release_altitude_m(&earth, 100e3);
    let model = registry::entry(scenario.model)
        .release_ribbon(&scenario)
        .map_err(Failure::input)?;
    let still = static_release(&earth, geo);
    let libration: Vec<serde_json::Value> = alphas
        .iter()
        .map(|&a| {
            let o = vertical_release_with_libration(model.as_ref(), a, geo);
            serde_json::json!({
                "alpha_res_rad": a,
                "delta_v_eq_6_3_m_s": libration_impulse_m_s(model.as_ref(), a, geo),
                "delta_semi_major_axis_m": o.semi_major_axis_m - still.semi_major_axis_m,
                "eccentricity": o.eccentricity,
            })
        })
        .collect();
    let value = serde_json::json!({
        "rotation_rate_rad_s": earth.rotation_rate_rad_s,
        "geosynchronous_altitude_m": geo,
        "parabolic_release_altitude_m": parabolic,
        "parabolic_release_altitude_over_earth_radius": parabolic / earth.radius_m,
        "lowest_release_altitude_100km_perigee_m": lowest,
        "cheap_circular_radius_range_m": [low, high],
        "cheap_circular_altitude_range_m": [low - earth.radius_m, high - earth.radius_m],
        "libration_frequency_w": model.libration_frequency(),
        "omega_w_rad_s": model.rotation_rate_rad_s() * model.libration_frequency(),
        "releases": altitudes.iter().zip(&orbits).map(|(d, o)| serde_json::json!({"altitude_m": d, "orbit": o})).collect::<Vec<_>>(),
        "circularisation": circ,
        "libration_at_geo": libration,
    });
    if let Some(path) = &args.plot {
        let svg = plot(&earth, length, model.as_ref())
            .map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
        super::write_output(path, svg.as_bytes())?;
    }
    if args.json {
        return emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&value).map_err(Failure::run)?
        ));
    }
    emit(&text_report(&Tables {
        earth: &earth,
        parabolic,
        lowest,
        low,
        high,
        altitudes: &altitudes,
        orbits: &orbits,
        circ: &circ,
        model: model.as_ref(),
        libration: &libration,
    }))
}

/// The release altitudes (m): `--altitude-km`, each along the ribbon of length `length` (m),
/// or 20,000 to 50,000 km every 2,500 km.
fn release_altitudes(args: &LaunchArgs, length: f64) -> Result<Vec<f64>, Failure> {
    let altitudes: Vec<f64> = if args.altitude_km.is_empty() {
        (0..=12)
            .map(|k| (20_000.0 + 2_500.0 * k as f64) * 1e3)
            .collect()
    } else {
        args.altitude_km.iter().map(|a| a * 1e3).collect()
    };
    for &a in &altitudes {
        super::check_flag(check::within(
            "--altitude-km",
            a / 1e3,
            0.0,
            length / 1e3,
            "km, along the ribbon",
        ))
        .map_err(|f| Failure::input(f.error.context("a release altitude is outside the ribbon")))?;
    }
    Ok(altitudes)
}

/// The target radii (m) of the circularisation table: `--circular-radius-km`, each above the
/// Earth's radius and below twice the highest release radius `top` (m), or a spread from low
/// orbit to beyond GEO.
fn circular_radii(
    args: &LaunchArgs,
    earth: &space_elevator::earth::Earth,
    top: f64,
) -> Result<Vec<f64>, Failure> {
    let rg = earth.geosynchronous_radius_m();
    let radii: Vec<f64> = if args.circular_radius_km.is_empty() {
        let r = earth.radius_m / 1e3;
        [
            r + 300.0,
            r + 2000.0,
            15_000.0,
            20_000.0,
            25_000.0,
            30_000.0,
            30_300.0,
            35_000.0,
            40_000.0,
            rg / 1e3,
            43_500.0,
            45_000.0,
            50_000.0,
        ]
        .iter()
        .map(|k| k * 1e3)
        .collect()
    } else {
        args.circular_radius_km.iter().map(|r| r * 1e3).collect()
    };
    for &r in &radii {
        if !(r.is_finite() && r > earth.radius_m) {
            return Err(Failure::input(anyhow::anyhow!(
                "--circular-radius-km must exceed the Earth's radius {} km, found {}",
                check::show(earth.radius_m / 1e3),
                check::show(r / 1e3)
            )));
        }
        // The table covers radii below twice the highest release radius; a radius given
        // beyond it would be dropped without a word.
        if !args.circular_radius_km.is_empty() && r >= 2.0 * top {
            return Err(Failure::input(anyhow::anyhow!(
                "--circular-radius-km must be in ({}, {}) km (above the Earth's radius, below \
                 twice the highest release radius of this ribbon), found {}",
                check::show(earth.radius_m / 1e3),
                check::show_sig(2.0 * top / 1e3, 6),
                check::show(r / 1e3)
            )));
        }
    }
    Ok(radii)
}

/// The libration amplitudes (rad) of the moving-ribbon table: `--alpha-res-rad`, each in
/// [0, 0.1] rad, or 0.5, 1, 2 and 5 mrad.
fn libration_amplitudes(args: &LaunchArgs) -> Result<Vec<f64>, Failure> {
    let alphas = if args.alpha_res_rad.is_empty() {
        vec![0.5e-3, 1e-3, 2e-3, 5e-3]
    } else {
        args.alpha_res_rad.clone()
    };
    super::check_all(
        "--alpha-res-rad",
        &alphas,
        0.0,
        MAX_LIBRATION_AMPLITUDE_RAD,
        "rad, a libration amplitude: the models are small-angle",
    )?;
    Ok(alphas)
}

/// What `launch` computed, for its text report.
struct Tables<'a> {
    earth: &'a space_elevator::earth::Earth,
    parabolic: f64,
    lowest: f64,
    low: f64,
    high: f64,
    altitudes: &'a [f64],
    orbits: &'a [Orbit],
    circ: &'a [Circularisation],
    model: &'a dyn LibratingRibbon,
    libration: &'a [serde_json::Value],
}

/// The text report of `launch`: the release figures and the three tables.
fn text_report(t: &Tables) -> String {
    let Tables {
        earth,
        parabolic,
        lowest,
        low,
        high,
        altitudes,
        orbits,
        circ,
        model,
        libration,
    } = *t;
    let rg = earth.geosynchronous_radius_m();
    let mut out = format!(
        "Launch from the ribbon (thesis Ch. 6), Ω = {:.10e} rad/s, R = {:.3} km, R_G = {:.1} km\n",
        earth.rotation_rate_rad_s,
        earth.radius_m / 1e3,
        rg / 1e3
    );
    out.push_str(&format!(
        "  parabolic release altitude      {:.1} km = {:.4} R (v0 = sqrt(2μ/r0))\n",
        parabolic / 1e3,
        parabolic / earth.radius_m
    ));
    out.push_str(&format!(
        "  lowest release, perigee ≥ 100 km {:.1} km altitude\n",
        lowest / 1e3
    ));
    out.push_str(&format!(
        "  circular orbits for < 100 m/s    radius {:.1}–{:.1} km (altitude {:.1}–{:.1} km)\n\n",
        low / 1e3,
        high / 1e3,
        (low - earth.radius_m) / 1e3,
        (high - earth.radius_m) / 1e3
    ));
    out.push_str("  altitude_km   r0_km     v0_m_s   a_km        e          perigee_alt_km  apogee_alt_km  period_h   kind        release  v_inf_m_s\n");
    for (d, o) in altitudes.iter().zip(orbits) {
        out.push_str(&format!(
            "  {:<12} {:<9} {:<8.1} {:<11} {:<10.6} {:<15} {:<14} {:<10.3} {:<11} {:<8} {:.1}\n",
            km(*d),
            km(o.release_radius_m),
            o.release_speed_m_s,
            km(o.semi_major_axis_m),
            o.eccentricity,
            km(o.perigee_altitude_m),
            km(o.apogee_altitude_m),
            o.period_s / 3600.0,
            format!("{:?}", o.kind).to_lowercase(),
            format!("{:?}", o.release_point).to_lowercase(),
            o.excess_speed_m_s
        ));
    }
    out.push_str("\n  circular r_c_km  release_alt_km  dv_opposite_apsis_m_s  dv_at_release_m_s  dv_best_m_s\n");
    for c in circ {
        out.push_str(&format!(
            "  {:<16} {:<15} {:<22.2} {:<18.2} {:.2}\n",
            km(c.target_radius_m),
            km(c.release_altitude_m),
            c.delta_v_opposite_apsis_m_s,
            c.delta_v_at_release_m_s,
            c.delta_v_best_m_s
        ));
    }
    out.push_str(&format!(
        "\n  vertical release at GEO from a swinging ribbon (W = {:.4}, ΩW = {:.3e} rad/s):\n  alpha_res_rad  dv_eq_6_3_m_s  delta_a_km  eccentricity\n",
        model.libration_frequency(),
        model.rotation_rate_rad_s() * model.libration_frequency()
    ));
    for l in libration {
        out.push_str(&format!(
            "  {:<14e} {:<14.3} {:<11.2} {:.3e}\n",
            l["alpha_res_rad"].as_f64().unwrap_or(0.0),
            l["delta_v_eq_6_3_m_s"].as_f64().unwrap_or(0.0),
            l["delta_semi_major_axis_m"].as_f64().unwrap_or(0.0) / 1e3,
            l["eccentricity"].as_f64().unwrap_or(0.0)
        ));
    }
    out
}

fn plot(
    earth: &space_elevator::earth::Earth,
    length: f64,
    model: &dyn LibratingRibbon,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 1100)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((4, 1));
        plot_releases(&panels[0], &panels[1], earth, length)?;
        plot_circularisation(&panels[2], earth, length)?;
        plot_libration(&panels[3], earth, model)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Fig. 6.1 (a) and (b): the semi-major axis and the eccentricity of static releases against
/// the release altitude, on the panels `a` and `b`.
fn plot_releases<DB: DrawingBackend>(
    a: &DrawingArea<DB, Shift>,
    b: &DrawingArea<DB, Shift>,
    earth: &space_elevator::earth::Earth,
    length: f64,
) -> Result<(), String> {
    let r = earth.radius_m;
    let lowest = lowest_release_altitude_m(earth, 100e3);
    let top = parabolic_release_altitude_m(earth).min(length) * 0.995;
    let alts: Vec<f64> = (0..=200)
        .map(|k| lowest + (top - lowest) * k as f64 / 200.0)
        .collect();
    let orbits: Vec<Orbit> = alts.iter().map(|&d| static_release(earth, d)).collect();
    let amax = orbits
        .iter()
        .map(|o| o.semi_major_axis_m / r)
        .fold(0.0, f64::max)
        .min(40.0);
    let mut c = ChartBuilder::on(a)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .caption(
            "Fig. 6.1 (a): semi-major axis / R against release altitude / R",
            ("sans-serif", 15),
        )
        .build_cartesian_2d(lowest / r..top / r, 0.0..amax)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc("d0 / R")
        .y_desc("a / R")
        .draw()
        .map_err(|e| e.to_string())?;
    c.draw_series(LineSeries::new(
        alts.iter()
            .zip(&orbits)
            .map(|(d, o)| (d / r, (o.semi_major_axis_m / r).min(amax))),
        BLUE,
    ))
    .map_err(|e| e.to_string())?;
    let mut c = ChartBuilder::on(b)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .caption(
            "Fig. 6.1 (b): eccentricity against release altitude / R",
            ("sans-serif", 15),
        )
        .build_cartesian_2d(lowest / r..top / r, 0.0..1.0)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc("d0 / R")
        .y_desc("e")
        .draw()
        .map_err(|e| e.to_string())?;
    c.draw_series(LineSeries::new(
        alts.iter()
            .zip(&orbits)
            .map(|(d, o)| (d / r, o.eccentricity.min(1.0))),
        BLUE,
    ))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Figs. 6.3–6.4: the impulses that circularise an orbit, at the opposite apsis and at
/// release, against the target radius.
fn plot_circularisation<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    earth: &space_elevator::earth::Earth,
    length: f64,
) -> Result<(), String> {
    let r = earth.radius_m;
    let radii: Vec<f64> = (0..=200)
        .map(|k| (r + 300e3) + (60_000e3 - r - 300e3) * k as f64 / 200.0)
        .collect();
    let circ: Vec<Circularisation> = radii
        .iter()
        .map(|&rc| circularise(earth, rc, length))
        .collect();
    let vmax = circ
        .iter()
        .map(|c| c.delta_v_at_release_m_s)
        .fold(0.0, f64::max);
    let mut c = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .caption(
            "Figs. 6.3-6.4: impulse to circularise (blue: opposite apsis; red: at release)",
            ("sans-serif", 15),
        )
        .build_cartesian_2d(radii[0] / 1e3..radii[200] / 1e3, 0.0..vmax)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc("r_c (km)")
        .y_desc("dv (m/s)")
        .draw()
        .map_err(|e| e.to_string())?;
    c.draw_series(LineSeries::new(
        radii
            .iter()
            .zip(&circ)
            .map(|(x, c)| (x / 1e3, c.delta_v_opposite_apsis_m_s)),
        BLUE,
    ))
    .map_err(|e| e.to_string())?;
    c.draw_series(LineSeries::new(
        radii
            .iter()
            .zip(&circ)
            .map(|(x, c)| (x / 1e3, c.delta_v_at_release_m_s)),
        RED,
    ))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Fig. 6.5 (a): the change of semi-major axis of a vertical release at GEO from a librating
/// ribbon against the libration amplitude.
fn plot_libration<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    earth: &space_elevator::earth::Earth,
    model: &dyn LibratingRibbon,
) -> Result<(), String> {
    let r = earth.radius_m;
    let geo = earth.geosynchronous_radius_m() - r;
    let still = static_release(earth, geo);
    let alphas: Vec<f64> = (0..=50).map(|k| 5e-3 * k as f64 / 50.0).collect();
    let da: Vec<f64> = alphas
        .iter()
        .map(|&a| {
            (vertical_release_with_libration(model, a, geo).semi_major_axis_m
                - still.semi_major_axis_m)
                / 1e3
        })
        .collect();
    let dmax = da.iter().cloned().fold(0.0, f64::max).max(1e-9);
    let mut c = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .caption(
            "Fig. 6.5 (a): change of semi-major axis, vertical release at GEO",
            ("sans-serif", 15),
        )
        .build_cartesian_2d(0.0..5.0, 0.0..dmax)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc("alpha_res (mrad)")
        .y_desc("delta a (km)")
        .draw()
        .map_err(|e| e.to_string())?;
    c.draw_series(LineSeries::new(
        alphas.iter().zip(&da).map(|(a, d)| (a * 1e3, *d)),
        BLUE,
    ))
    .map_err(|e| e.to_string())?;
    Ok(())
}
