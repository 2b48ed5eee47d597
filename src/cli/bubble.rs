//! `space-elevator bubble`: the wind bubble of the elastic ribbon (thesis §5.5.4, Fig. 5.4).
use super::design::DesignFlags;
use super::{emit, Failure, ScenarioArgs};
use plotters::prelude::*;
use space_elevator::aero::AeroParams;
use space_elevator::check;
use space_elevator::design::Ribbon;
use space_elevator::elastic::bubble::Bubble;
use space_elevator::elastic::ElasticModel;
use std::path::PathBuf;

/// Fastest wind accepted (m/s): about the speed of sound at sea level, beyond which the
/// quadratic drag law of Eq. (3.28) does not hold.
const MAX_WIND_M_S: f64 = 340.0;

#[derive(Debug, Clone, Default, clap::Args)]
pub struct BubbleArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub flags: DesignFlags,
    /// Westward wind speeds (m/s), comma-separated, each in [0, 340] m/s (subsonic: the
    /// quadratic drag of Eq. 3.28); default 0.5 to 60 m/s.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "M_S,…"
    )]
    pub wind_m_s: Vec<f64>,
    /// Effective width b_eff (m), overriding the scenario's [aerodynamics] (default 0.05).
    #[arg(long, allow_hyphen_values = true, value_name = "M")]
    pub width_m: Option<f64>,
    /// Write Fig. 5.4 (C_ss and the bubble's displacement against wind speed) as SVG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

/// Narrowest effective width `--width-m` accepts (m).
const MIN_WIDTH_M: f64 = 1e-6;

pub fn run(args: BubbleArgs) -> Result<(), Failure> {
    let s = args.scenario.load(args.flags.overrides()?)?;
    let mut aero = s.aerodynamics.clone().unwrap_or_else(|| AeroParams {
        wind_eastward_m_s: Some(-30.0),
        ..AeroParams::default()
    });
    if let Some(b) = args.width_m {
        // A micrometre: narrower is no ribbon (1e-320 m gave a bubble of exactly 0); the
        // upper limit is the model's range of validity, checked per wind below.
        super::check_flag(check::at_least(
            "--width-m",
            b,
            MIN_WIDTH_M,
            "m, effective width b_eff",
        ))?;
        aero.effective_width_m = b;
    }
    let winds: Vec<f64> = if args.wind_m_s.is_empty() {
        [
            0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0,
        ]
        .to_vec()
    } else {
        args.wind_m_s.clone()
    };
    super::check_all(
        "--wind-m-s",
        &winds,
        0.0,
        MAX_WIND_M_S,
        "m/s, westward; the drag law of Eq. 3.28 is subsonic",
    )?;
    let ribbon = Ribbon::new(s.earth, s.ribbon).map_err(Failure::input)?;
    let h = aero.scale_height_m;
    let mut model = ElasticModel::for_bubble(ribbon, aero.clone());
    let rows: Vec<Bubble> = winds
        .iter()
        .map(|&w| {
            model
                .steady_bubble(-w)
                .map_err(|e| Failure::input(anyhow::anyhow!("--wind-m-s, --width-m: {e}")))
        })
        .collect::<Result<_, _>>()?;
    if let Some(path) = &args.plot {
        let svg = plot(&rows).map_err(|e| Failure::run(anyhow::anyhow!("plot: {e}")))?;
        super::write_output(path, svg.as_bytes())?;
    }
    if args.json {
        return emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&rows).map_err(Failure::run)?
        ));
    }
    let mut out = format!(
        "Wind bubble (§5.5.4, Eq. 5.52), b_eff = {} m, C_D = {}, H = {} m; s* = −H ln(H/L0) = {:.2} km (Eq. 5.7)\n  wind_m_s  C_ss         bubble_displacement_km  base_departure_angle_deg\n",
        check::show(aero.effective_width_m),
        check::show(aero.drag_coefficient),
        check::show(h),
        rows.first().map_or(f64::NAN, |b| b.bubble_position_m / 1e3)
    );
    for (w, b) in winds.iter().zip(&rows) {
        out.push_str(&format!(
            "  {:<9} {:<12.4e} {:<23} {}\n",
            check::show(*w),
            b.c_ss,
            check::show_fixed(b.bubble_displacement_m / 1e3, 3),
            check::show_fixed(b.base_departure_angle_rad.to_degrees(), 2)
        ));
    }
    emit(&out)
}

fn plot(rows: &[Bubble]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let vmax = rows.iter().map(|b| -b.wind_m_s).fold(1.0, f64::max);
        let cmax = rows.iter().map(|b| b.c_ss.abs()).fold(1e-12, f64::max);
        let mut c = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .caption(
                "Fig. 5.4: steady coordinate C_ss of V_a against wind speed",
                ("sans-serif", 18),
            )
            .build_cartesian_2d(0.0..vmax, 0.0..cmax * 1.05)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("westward wind (m/s)")
            .y_desc("C_ss")
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        c.draw_series(LineSeries::new(
            rows.iter().map(|b| (-b.wind_m_s, b.c_ss.abs())),
            BLUE,
        ))
        .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
