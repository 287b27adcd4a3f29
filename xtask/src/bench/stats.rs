//! Medians, spreads and ratios of the LAMMPS comparison's repeated measurements, and how the
//! reports print them.

use serde_json::{json, Value};

/// Median and (min, max) of the finite values of `v` (all NaN when there are none).
pub(crate) fn median_spread(v: &[f64]) -> (f64, f64, f64) {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let med = median(&mut s);
    (med, s[0], s[s.len() - 1])
}

/// The median of `v` (NaN if empty); sorts `v` (NaNs last).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The median of `v` as JSON, null when nothing was measured.
pub(crate) fn median_json(v: &[f64]) -> Value {
    finite_or_null(median_spread(v).0)
}

/// Median, min, max and every run of `v` as JSON.
pub(crate) fn spread_json(v: &[f64]) -> Value {
    let (m, lo, hi) = median_spread(v);
    json!({"median": m, "min": lo, "max": hi, "runs": v})
}

/// `x` as a JSON number, or null when it is not finite.
pub(crate) fn finite_or_null(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// A JSON number with `decimals` decimals, or "-" for anything else (a size LAMMPS did not
/// run).
pub(crate) fn num_or_dash(v: &Value, decimals: usize) -> String {
    v.as_f64()
        .map_or("-".to_string(), |x| format!("{x:.decimals$}"))
}

/// The largest over the smallest value of `key` among `rows` (null with fewer than two).
pub(crate) fn max_over_min(rows: &[Value], key: &str) -> Value {
    let x: Vec<f64> = rows.iter().filter_map(|r| r[key].as_f64()).collect();
    if x.len() < 2 {
        return Value::Null;
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &y| (a.min(y), b.max(y)));
    json!(hi / lo)
}

/// Prints a report as pretty JSON on stdout.
pub(crate) fn print_json(out: &Value) -> Result<(), String> {
    println!(
        "{}",
        serde_json::to_string_pretty(out).map_err(|e| e.to_string())?
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Middle value, or the mean of the two middle values; NaN for no value.
    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn numbers_or_dashes() {
        assert_eq!(num_or_dash(&json!(1.23456), 3), "1.235");
        assert_eq!(num_or_dash(&Value::Null, 1), "-");
    }

    #[test]
    fn max_over_min_of_rows() {
        let rows = vec![json!({"a": 2.0}), json!({"a": 3.0}), json!({"b": 9.0})];
        assert_eq!(max_over_min(&rows, "a"), json!(1.5));
        assert_eq!(max_over_min(&rows, "b"), Value::Null);
    }

    #[test]
    fn median_and_spread() {
        assert_eq!(median_spread(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
        assert_eq!(median_spread(&[4.0, 1.0]), (2.5, 1.0, 4.0));
        assert!(median_spread(&[]).0.is_nan());
        assert_eq!(median_json(&[f64::NAN]), Value::Null);
    }
}
