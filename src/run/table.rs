//! The output table of a run: its columns and rows in SI, and the rows of a segmented
//! integration on the output grid.

use super::*;

/// The output table: named columns (units in the names), one row per output time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Index of column `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// max |v| of column `name` over the rows for which `keep(t_s)` holds (0 with none).
    pub fn max_abs_where(&self, name: &str, keep: impl Fn(f64) -> bool) -> Option<f64> {
        let i = self.index(name)?;
        Some(
            self.rows
                .iter()
                .filter(|r| keep(r[0]))
                .map(|r| r[i].abs())
                .fold(0.0, f64::max),
        )
    }

    /// max |v| of column `name`.
    pub fn max_abs(&self, name: &str) -> Option<f64> {
        self.max_abs_where(name, |_| true)
    }

    /// (min, max) of column `name`.
    pub fn min_max(&self, name: &str) -> Option<(f64, f64)> {
        let v = self.column(name)?;
        Some(
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                    (lo.min(*x), hi.max(*x))
                }),
        )
    }

    /// The table as CSV: times as written, every other value in exponent form.
    ///
    /// The header goes through the csv writer (a column name could need quoting); the
    /// values are formatted straight into one buffer, since a formatted `f64` (digits, `.`,
    /// `-`, `e`, `inf`, `NaN`) never needs quoting: the same bytes as writing every value as
    /// a csv field, without an allocation per value and the writer's per-field scan (3 ms
    /// of the 721-row Fig. 4.2 run, now 1; docs/benchmarks.md, "The run's fixed cost").
    pub fn to_csv(&self) -> Vec<u8> {
        use std::fmt::Write as _;
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.columns).expect("in-memory CSV");
        let header = w.into_inner().expect("in-memory CSV");
        // About 20 bytes a value (17 significant digits, sign and exponent).
        let mut text = String::with_capacity(self.rows.len() * (self.columns.len() * 22 + 1));
        for r in &self.rows {
            debug_assert_eq!(r.len(), self.columns.len(), "a row of the table is ragged");
            for (i, v) in r.iter().enumerate() {
                if i > 0 {
                    text.push(',');
                }
                // Writing to a String cannot fail.
                let _ = if i < 2 {
                    write!(text, "{v}")
                } else {
                    write!(text, "{v:e}")
                };
            }
            text.push('\n');
        }
        let mut out = header;
        out.extend_from_slice(text.as_bytes());
        out
    }
}

/// The output table of a segmented integration: t_s, t_days, the model's columns, the
/// climbers', and the companion's libration.
pub(super) fn table(
    model: &mut dyn Model,
    seg: &Segmented,
    companion: Option<&RunResult>,
    (interval_s, t_end): (f64, f64),
) -> Result<Table, RunError> {
    let omega = model.omega();
    let nc = model.climbers().len();
    let mut columns = vec!["t_s".to_string(), "t_days".to_string()];
    columns.extend(model.columns());
    let own = columns.len() - 2;
    for k in 0..nc {
        columns.extend(CLIMBER_COLUMNS.iter().map(|c| format!("climber{k}_{c}")));
    }
    let other = companion.map(|c| {
        let alpha = c.table.column("alpha_rad").unwrap_or_default();
        (format!("alpha_{}_rad", c.summary.model), alpha)
    });
    if let Some((name, _)) = &other {
        columns.push(name.clone());
    }
    let mut climbers = vec![[0.0; 4]; nc];
    let mut rows = Vec::with_capacity(seg.states.len());
    for (i, (tau, y)) in seg.states.iter().enumerate() {
        let mut row = vec![0.0; columns.len()];
        row[0] = output_time_s(*tau, omega, interval_s, t_end);
        row[1] = row[0] / DAY_S;
        let err = |e| RunError::model(*tau, omega, e);
        model
            .write_row(*tau, y, &mut row[2..2 + own])
            .map_err(err)?;
        if nc > 0 {
            model.climber_outputs(*tau, y, &mut climbers).map_err(err)?;
        }
        for (k, c) in climbers.iter().enumerate() {
            row[2 + own + 4 * k..2 + own + 4 * k + 4].copy_from_slice(c);
        }
        if let Some((_, alpha)) = &other {
            *row.last_mut().expect("companion column") = alpha.get(i).copied().unwrap_or(f64::NAN);
        }
        rows.push(row);
    }
    Ok(Table { columns, rows })
}

/// t (s) of an output at τ: k × `interval_s` on the output grid (an integer counter: τ/Ω
/// of τ = k Δτ gave 53999.99999999999 s for the 15th hour), `t_end` at the end, τ/Ω at any
/// other instant (a stopping root).
pub(super) fn output_time_s(tau: f64, omega: f64, interval_s: f64, t_end: f64) -> f64 {
    let t = tau / omega;
    let k = (t / interval_s).round();
    if same_instant(k * interval_s, t) {
        k * interval_s
    } else if same_instant(t, t_end) {
        t_end
    } else {
        t
    }
}
