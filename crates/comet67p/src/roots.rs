//! Bracketed bisection for the summary's crossings (no derivative, no tolerance surprises).

/// The root of a continuous `f` on [lo, hi] with f(lo) and f(hi) of opposite signs (or one of
/// them zero), to an absolute tolerance of `tol` in x. Returns `None` when the bracket has no
/// sign change. Errors from `f` are passed through.
pub(crate) fn bisect<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    mut lo: f64,
    mut hi: f64,
    tol: f64,
) -> Result<Option<f64>, E> {
    let mut f_lo = f(lo)?;
    let f_hi = f(hi)?;
    if f_lo == 0.0 {
        return Ok(Some(lo));
    }
    if f_hi == 0.0 {
        return Ok(Some(hi));
    }
    if f_lo.signum() == f_hi.signum() {
        return Ok(None);
    }
    // 200 halvings reach any f64 tolerance; the loop normally stops on `tol`.
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hi - lo <= tol || mid == lo || mid == hi {
            break;
        }
        let f_mid = f(mid)?;
        if f_mid == 0.0 {
            return Ok(Some(mid));
        }
        if f_mid.signum() == f_lo.signum() {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(0.5 * (lo + hi)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_sqrt2_and_reports_missing_brackets() {
        let r = bisect(|x| Ok::<_, ()>(x * x - 2.0), 0.0, 2.0, 1e-14)
            .unwrap()
            .unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-13);
        assert_eq!(
            bisect(|x| Ok::<_, ()>(x + 1.0), 0.0, 2.0, 1e-14).unwrap(),
            None
        );
        assert_eq!(
            bisect(|_| Err::<f64, _>("boom"), 0.0, 2.0, 1e-14),
            Err("boom")
        );
    }
}
