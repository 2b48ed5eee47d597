//! Output files: written whole or not at all (temporary file in the same folder, then rename),
//! SI units in every column and key name.

use crate::run::RunResult;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file next to it, flushed and synced, then
/// renamed over `path`. A failure leaves any previous file untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("output");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// `timeseries.csv` of a rigid run.
pub fn timeseries_csv(result: &RunResult) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let nc = result.rows.first().map_or(0, |r| r.climbers.len());
    let has_cf = result
        .rows
        .first()
        .is_some_and(|r| r.alpha_closed_form_rad.is_some());
    let mut header: Vec<String> = [
        "t_s",
        "t_days",
        "alpha_rad",
        "alpha_rate_rad_s",
        "base_displacement_m",
        "base_velocity_m_s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 0..nc {
        for col in ["position_m", "altitude_m", "speed_m_s", "thrust_n"] {
            header.push(format!("climber{k}_{col}"));
        }
    }
    if has_cf {
        header.push("alpha_closed_form_rad".into());
    }
    w.write_record(&header).expect("in-memory CSV");
    for r in &result.rows {
        let mut rec = vec![
            format!("{}", r.t_s),
            format!("{}", r.t_s / 86_400.0),
            format!("{:e}", r.alpha_rad),
            format!("{:e}", r.alpha_rate_rad_s),
            format!("{:e}", r.base_displacement_m),
            format!("{:e}", r.base_velocity_m_s),
        ];
        for c in &r.climbers {
            rec.extend(c.iter().map(|v| format!("{v:e}")));
        }
        if let Some(a) = r.alpha_closed_form_rad {
            rec.push(format!("{a:e}"));
        }
        w.write_record(&rec).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-300 {
        let pad = if hi.abs() > 0.0 { 0.1 * hi.abs() } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The three panels of the thesis's Fig. 4.2 as SVG: climber speed (km/h), libration (mrad,
/// with the closed form when there is one) and base position (m) against days.
pub fn rigid_plot_svg(result: &RunResult, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((3, 1));
        let days: Vec<f64> = result.rows.iter().map(|r| r.t_s / 86_400.0).collect();
        let (d0, d1) = (days[0], *days.last().unwrap_or(&1.0));
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        let nc = result.rows[0].climbers.len();
        // (a) climber speed.
        let (lo, hi) = range(
            result
                .rows
                .iter()
                .flat_map(|r| r.climbers.iter().map(|c| c[2] * 3.6))
                .chain([0.0]),
        );
        let mut chart = ChartBuilder::on(&panels[0])
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .caption("(a) climber speed", ("sans-serif", 16))
            .build_cartesian_2d(d0..d1, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (days)")
            .y_desc("speed (km/h)")
            .draw()
            .map_err(|e| e.to_string())?;
        for k in 0..nc {
            let c = colors[k % colors.len()];
            chart
                .draw_series(LineSeries::new(
                    days.iter()
                        .zip(&result.rows)
                        .map(|(d, r)| (*d, r.climbers[k][2] * 3.6)),
                    c,
                ))
                .map_err(|e| e.to_string())?
                .label(format!("climber {k}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
        }
        if nc > 0 {
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        // (b) libration.
        let (lo, hi) = range(result.rows.iter().flat_map(|r| {
            [
                Some(r.alpha_rad * 1e3),
                r.alpha_closed_form_rad.map(|a| a * 1e3),
            ]
            .into_iter()
            .flatten()
        }));
        let mut chart = ChartBuilder::on(&panels[1])
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .caption("(b) libration angle", ("sans-serif", 16))
            .build_cartesian_2d(d0..d1, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (days)")
            .y_desc("alpha (mrad)")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(
                days.iter()
                    .zip(&result.rows)
                    .map(|(d, r)| (*d, r.alpha_rad * 1e3)),
                BLUE,
            ))
            .map_err(|e| e.to_string())?
            .label("numerical")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        if result.rows[0].alpha_closed_form_rad.is_some() {
            chart
                .draw_series(LineSeries::new(
                    days.iter()
                        .zip(&result.rows)
                        .filter_map(|(d, r)| r.alpha_closed_form_rad.map(|a| (*d, a * 1e3))),
                    RED,
                ))
                .map_err(|e| e.to_string())?
                .label("closed form, Eq. (4.24)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        // (c) base position.
        let (lo, hi) = range(result.rows.iter().map(|r| r.base_displacement_m));
        let mut chart = ChartBuilder::on(&panels[2])
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .caption("(c) base position", ("sans-serif", 16))
            .build_cartesian_2d(d0..d1, lo..hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("t (days)")
            .y_desc("d_b (m)")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(
                days.iter()
                    .zip(&result.rows)
                    .map(|(d, r)| (*d, r.base_displacement_m)),
                BLUE,
            ))
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// `timeseries.csv` of an elastic run.
pub fn elastic_csv(
    rows: &[crate::elastic::run::ElasticRow],
    na: usize,
    nb: usize,
    aero: bool,
    altitudes_m: &[f64],
) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "t_s",
        "t_days",
        "alpha_rad",
        "alpha_rate_rad_s",
        "alpha_rigid_rad",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend((1..=na).map(|k| format!("A{k}")));
    header.extend((1..=na).map(|k| format!("A{k}_bar")));
    header.extend((1..=nb).map(|k| format!("B{k}")));
    if aero {
        header.push("C".into());
    }
    header.push("tip_extension_m".into());
    header.extend(
        altitudes_m
            .iter()
            .map(|a| format!("lateral_displacement_at_{:.0}_km_m", a / 1e3)),
    );
    header.push("tension_base_n".into());
    header.push("tension_geo_n".into());
    let nc = rows.first().map_or(0, |r| r.climbers.len());
    for k in 0..nc {
        for col in ["position_m", "altitude_m", "speed_m_s", "thrust_n"] {
            header.push(format!("climber{k}_{col}"));
        }
    }
    w.write_record(&header).expect("in-memory CSV");
    for r in rows {
        let mut rec = vec![
            format!("{}", r.t_s),
            format!("{}", r.t_s / 86_400.0),
            format!("{:e}", r.alpha_rad),
            format!("{:e}", r.alpha_rate_rad_s),
            format!("{:e}", r.alpha_rigid_rad),
        ];
        rec.extend(r.q[..na].iter().map(|v| format!("{v:e}")));
        rec.extend(r.a_bar.iter().map(|v| format!("{v:e}")));
        rec.extend(r.q[na..].iter().map(|v| format!("{v:e}")));
        rec.push(format!("{:e}", r.tip_extension_m));
        rec.extend(r.lateral_m.iter().map(|v| format!("{v:e}")));
        rec.push(format!("{:e}", r.tension_base_n));
        rec.push(format!("{:e}", r.tension_geo_n));
        for c in &r.climbers {
            rec.extend(c.iter().map(|v| format!("{v:e}")));
        }
        w.write_record(&rec).expect("in-memory CSV");
    }
    w.into_inner().expect("in-memory CSV")
}

/// A plot panel: caption, y label and named series.
type Panel<'a> = (&'a str, &'a str, Vec<(String, Vec<f64>)>);

/// Figs. 5.5–5.6 as SVG: libration of the elastic and rigid ribbons, Ā_k and B_k against days.
pub fn elastic_plot_svg(
    rows: &[crate::elastic::run::ElasticRow],
    na: usize,
    nb: usize,
    title: &str,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((3, 1));
        let days: Vec<f64> = rows.iter().map(|r| r.t_s / 86_400.0).collect();
        let (d0, d1) = (days[0], *days.last().unwrap_or(&1.0));
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        let series: [Panel; 3] = [
            (
                "(a) libration: elastic (blue) and rigid (red)",
                "alpha (mrad)",
                vec![
                    (
                        "elastic".into(),
                        rows.iter().map(|r| r.alpha_rad * 1e3).collect(),
                    ),
                    (
                        "rigid".into(),
                        rows.iter().map(|r| r.alpha_rigid_rad * 1e3).collect(),
                    ),
                ],
            ),
            (
                "(b) longitudinal coordinates A_k − A_k,eq",
                "A_bar",
                (0..na)
                    .map(|k| {
                        (
                            format!("A{}_bar", k + 1),
                            rows.iter().map(|r| r.a_bar[k]).collect(),
                        )
                    })
                    .collect(),
            ),
            (
                "(c) lateral coordinates B_k",
                "B",
                (0..nb.min(6))
                    .map(|k| {
                        (
                            format!("B{}", k + 1),
                            rows.iter().map(|r| r.q[na + k]).collect(),
                        )
                    })
                    .collect(),
            ),
        ];
        for (panel, (caption, ylabel, lines)) in panels.iter().zip(series.iter()) {
            let (lo, hi) = range(
                lines
                    .iter()
                    .flat_map(|(_, v)| v.iter().copied())
                    .filter(|v| v.is_finite()),
            );
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(80)
                .caption(*caption, ("sans-serif", 16))
                .build_cartesian_2d(d0..d1, lo..hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t (days)")
                .y_desc(*ylabel)
                .y_label_formatter(&|v| format!("{v:.2e}"))
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, (name, v)) in lines.iter().enumerate() {
                let c = colors[i % colors.len()];
                chart
                    .draw_series(LineSeries::new(
                        days.iter()
                            .zip(v)
                            .filter(|(_, y)| y.is_finite())
                            .map(|(d, y)| (*d, *y)),
                        c,
                    ))
                    .map_err(|e| e.to_string())?
                    .label(name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
