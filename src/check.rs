//! Range checks and number formatting for input-error messages, shared by every section of a
//! scenario and every command-line flag: one wording, units in every message, and numbers
//! printed as a person reads them (`1e300`, not 300 digits; `inf` called infinite, not "≤ 0").

/// (key, message) of an input error.
pub type KeyError = (String, String);

/// `v` for an error message: up to 6 significant digits, exponent form outside [1e-3, 1e7),
/// `NaN`, `inf` and `-inf` spelled out.
pub fn show(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = v.abs();
    if v == 0.0 || (1e-3..1e7).contains(&a) {
        let decimals = if v == 0.0 {
            0
        } else {
            (5 - a.log10().floor() as i32).max(0) as usize
        };
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').expect("exponent form");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

fn found(v: f64) -> String {
    if v.is_finite() {
        format!("found {}", show(v))
    } else {
        format!("found {} (not a finite number)", show(v))
    }
}

/// `v` must be finite and > 0.
pub fn positive(key: &str, v: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("must be > 0 ({unit}), {}", found(v))))
    }
}

/// `v` must be finite and ≥ 0.
pub fn non_negative(key: &str, v: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("must be ≥ 0 ({unit}), {}", found(v))))
    }
}

/// An absolute tolerance: finite, > 0 and at most `max` (beyond the quantity's own scale the
/// error control would be off without a word).
pub fn tolerance(key: &str, v: f64, max: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be in (0, {}] ({unit}), {}", show(max), found(v)),
        ))
    }
}

/// `v` must be finite and in [lo, hi].
pub fn within(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err((
            key.into(),
            format!(
                "must be in [{}, {}] ({unit}), {}",
                show(lo),
                show(hi),
                found(v)
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_people_write_them() {
        assert_eq!(show(1e300), "1e300");
        assert_eq!(show(-2.5e-9), "-2.5e-9");
        assert_eq!(show(0.1001), "0.1001");
        assert_eq!(show(0.0012345678), "0.00123457");
        assert_eq!(show(35e9), "3.5e10");
        assert_eq!(show(280.0), "280");
        assert_eq!(show(0.0), "0");
        assert_eq!(show(f64::INFINITY), "inf");
        assert_eq!(show(f64::NAN), "NaN");
    }

    #[test]
    fn messages_name_key_range_unit_and_non_finite_values() {
        let (k, m) = positive("run.rtol", f64::INFINITY, "dimensionless").unwrap_err();
        assert_eq!(k, "run.rtol");
        assert!(m.contains("not a finite number"), "{m}");
        let (_, m) = within("x", 1e300, 0.0, 1.0, "m").unwrap_err();
        assert!(m.contains("[0, 1] (m)") && m.contains("1e300"), "{m}");
        assert!(non_negative("y", 0.0, "s").is_ok());
    }
}
