//! Range checks and number formatting for input-error messages, shared by every section of a
//! scenario and every command-line flag: one wording, units in every message, and numbers
//! printed as a person reads them (`1e300`, not 300 digits; `inf` called infinite, not "≤ 0").

/// (key, message) of an input error.
pub type KeyError = (String, String);

/// Smallest magnitude [`show`] writes positionally (below it: exponent form).
pub const POSITIONAL_MIN: f64 = 1e-3;
/// Magnitude from which [`show`] writes exponent form (1e7 = "1e7", 9999999 as is).
pub const POSITIONAL_MAX: f64 = 1e7;

/// The one formatter of printed numbers: the shortest digits that parse back to `v` exactly
/// (Rust's round-trip algorithm; `1.0000001` stays `1.0000001`, `200.0001` stays `200.0001`),
/// written positionally in [1e-3, 1e7) and in exponent form outside (`1e300`, `-2.5e-9`,
/// `3.5e10`), `NaN`, `inf` and `-inf` spelled out, −0 as `0`. At most 24 characters for any f64
/// (`-1.2345678901234567e-308`), never the 300 digits of `format!("{}", 1e300)`.
pub fn show(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = v.abs();
    if v == 0.0 {
        // −0 prints as "0": a person reads no sign on zero.
        "0".into()
    } else if (POSITIONAL_MIN..POSITIONAL_MAX).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `s`, a number printed from a value that is zero or rounds to zero at the printed digits
/// (`-0.000` of −1e-9 at 3 decimals, `-0` of −0), without its sign; any other text as is.
pub fn unsigned_zero(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// A computed `v` to `digits` significant digits (at least 1), laid out as [`show`] lays out
/// the rounded value: `39253.3` for h̄ = 39253.33523220491 m at 6 digits, `2.23932e-60`.
/// Given values are shown by [`show`], as given.
pub fn show_sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return show(v);
    }
    let d = digits.max(1) - 1;
    show(format!("{v:.d$e}").parse().unwrap_or(v))
}

/// `v` with `decimals` digits after the point where [`show`] writes it positionally (the
/// fixed columns of a report: `{:.1}` of 35786.03 km), otherwise [`show`] rounded to
/// `decimals + 1` significant digits in exponent form: a report's figure never takes 100–300
/// digits (a 1e146 taper ratio is `1.0e146`-like, not 147 digits).
pub fn show_fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return show(v);
    }
    let a = v.abs();
    if v == 0.0 || (POSITIONAL_MIN..POSITIONAL_MAX).contains(&a) {
        unsigned_zero(format!("{v:.decimals$}"))
    } else {
        let s = format!("{v:.decimals$e}");
        let (m, e) = s.split_once('e').expect("exponent form");
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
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

/// `v` must be finite and in (lo, hi]: one range in one message for a quantity that must be
/// positive and bounded ("must be in (0, 1e6] (kg)" for 1e300 and for −0 alike).
pub fn above_within(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        Err((
            key.into(),
            format!(
                "must be in ({}, {}] ({unit}), {}",
                show(lo),
                show(hi),
                found(v)
            ),
        ))
    }
}

/// `v` must be finite and ≥ `lo` (a lower bound only: the quantity's upper limit is a
/// computed one, checked where it is known).
pub fn at_least(key: &str, v: f64, lo: f64, unit: &str) -> Result<(), KeyError> {
    if v.is_finite() && v >= lo {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be ≥ {} ({unit}), {}", show(lo), found(v)),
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
        assert_eq!(show(0.0012345678), "0.0012345678");
        assert_eq!(show(1.0000001), "1.0000001");
        assert_eq!(show(200.0001), "200.0001");
        assert_eq!(show(53999.99999999999), "53999.99999999999");
        assert_eq!(show(1e7), "1e7");
        assert_eq!(show(9999999.0), "9999999");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show_fixed(-0.0, 2), "0.00");
        assert_eq!(show_fixed(-0.002, 2), "0.00");
        assert_eq!(show_fixed(-0.5, 1), "-0.5");
        assert_eq!(show_sig(-0.0, 6), "0");
        assert_eq!(show(5e-324), "5e-324");
        assert_eq!(show(f64::MAX), "1.7976931348623157e308");
        assert_eq!(show(f64::NEG_INFINITY), "-inf");
        assert_eq!(show(35e9), "3.5e10");
        assert_eq!(show(280.0), "280");
        assert_eq!(show(0.0), "0");
        assert_eq!(show(f64::INFINITY), "inf");
        assert_eq!(show(f64::NAN), "NaN");
    }

    #[test]
    fn fixed_columns_fall_back_to_exponent_form() {
        assert_eq!(show_fixed(35786.034, 1), "35786.0");
        assert_eq!(show_fixed(0.0, 2), "0.00");
        assert_eq!(show_fixed(1.3e162, 3), "1.3e162");
        assert_eq!(show_fixed(-2.345678e-200, 2), "-2.35e-200");
        assert_eq!(show_fixed(1e300, 1), "1e300");
        assert_eq!(show_fixed(f64::NAN, 1), "NaN");
        assert!(show_fixed(f64::MAX, 4).len() < 16);
        assert_eq!(show_sig(39253.33523220491, 6), "39253.3");
        assert_eq!(show_sig(2.2393156616796105e-60, 6), "2.23932e-60");
        assert_eq!(show_sig(0.9486093793478574, 3), "0.949");
        assert_eq!(show_sig(1e300, 6), "1e300");
        assert_eq!(show_sig(f64::MAX, 6), "1.79769e308");
        assert_eq!(show_sig(f64::INFINITY, 6), "inf");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]
        /// Every f64 bit pattern: `show` parses back to the same value (NaN to a NaN), in at
        /// most 24 characters.
        #[test]
        fn show_round_trips_every_f64_in_at_most_24_characters(bits in proptest::num::u64::ANY) {
            let v = f64::from_bits(bits);
            let s = show(v);
            proptest::prop_assert!(s.chars().count() <= 24, "{v:e}: {s}");
            let back: f64 = s.parse().map_err(|e| {
                proptest::test_runner::TestCaseError::fail(format!("{s}: {e}"))
            })?;
            if v.is_nan() {
                proptest::prop_assert!(back.is_nan());
            } else if v == 0.0 {
                proptest::prop_assert_eq!(back.to_bits(), 0u64, "{}", s);
            } else {
                proptest::prop_assert_eq!(back.to_bits(), v.to_bits(), "{}", s);
            }
            proptest::prop_assert!(show_fixed(v, 4).chars().count() <= 24, "{}", show_fixed(v, 4));
        }

        /// Decimal inputs as a person types them print as typed (up to 15 significant digits).
        #[test]
        fn typed_decimals_print_as_typed(m in 1u64..1_000_000_000_000_000u64, e in -20i32..20) {
            let typed = format!("{m}e{e}");
            let v: f64 = typed.parse().unwrap();
            let back: f64 = show(v).parse().unwrap();
            proptest::prop_assert_eq!(back, v);
            proptest::prop_assert!(show(v).len() <= 24);
        }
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
