//! Accessible domain of the shape parameters (paper Sec. III C, Fig. 6): on a grid of `(a, b)`
//! at a fixed span and fixed sampling parameters, the number of discs `N_p` each distribution
//! requires, and for each realizability limit `N_p_max` whether `N_p ≤ N_p_max`.

use super::{check_count, Psd, PsdError, PsdParams, MAX_N_MAX};
use crate::validate::{check_range, ParamError};

/// One grid point of the accessible domain.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DomainRow {
    /// Shape parameter `a`.
    pub a: f64,
    /// Shape parameter `b`.
    pub b: f64,
    /// Number of discs `N_p` the representativity rules require (`u64::MAX`: at least that).
    pub n_p_required: u64,
    /// For each limit of the list given, in the same order: `N_p ≤ N_p_max`.
    pub accessible: Vec<bool>,
}

/// `steps` equally spaced values from `lo` to `hi` inclusive, named `name` in errors
/// (`a-range`, `b-range`); `lo < hi`, both shape parameters in `(0, SHAPE_MAX]`, `steps ≥ 2`.
pub fn grid_axis(name: &str, lo: f64, hi: f64, steps: u32) -> Result<Vec<f64>, ParamError> {
    check_range(name, lo, 0.0, true, super::SHAPE_MAX, false)?;
    check_range(name, hi, 0.0, true, super::SHAPE_MAX, false)?;
    if lo >= hi {
        return Err(ParamError::new(
            name,
            format!("{lo}:{hi}"),
            "lo:hi with lo < hi",
        ));
    }
    if steps < 2 {
        return Err(ParamError::new("steps", steps, "an integer ≥ 2"));
    }
    let last = f64::from(steps - 1);
    Ok((0..steps)
        .map(|i| {
            if i == steps - 1 {
                hi
            } else {
                lo + (hi - lo) * (f64::from(i) / last)
            }
        })
        .collect())
}

/// The accessible domain: one row per `(a, b)` of `a_values × b_values` (a outer, b inner),
/// with `base` giving the span, `d_max` and the sampling parameters (its `a`, `b` and
/// `n_max` are ignored). Each limit of `n_max` must be a count in `[1, MAX_N_MAX]`, named
/// `n-max` in errors; the list must not be empty.
pub fn accessible_domain(
    base: &PsdParams,
    a_values: &[f64],
    b_values: &[f64],
    n_max: &[u64],
) -> Result<Vec<DomainRow>, PsdError> {
    if n_max.is_empty() {
        return Err(ParamError::new(
            "n-max",
            "(none)",
            format!("a non-empty list of integers in [1, {MAX_N_MAX}]"),
        )
        .into());
    }
    let mut largest = 0;
    for &limit in n_max {
        largest = largest.max(check_count("n-max", limit, MAX_N_MAX)?);
    }
    let mut rows = Vec::with_capacity(a_values.len() * b_values.len());
    for &a in a_values {
        for &b in b_values {
            let params = PsdParams {
                a,
                b,
                n_max: largest,
                ..*base
            };
            let required = Psd::required_particles(&params)?;
            rows.push(DomainRow {
                a,
                b,
                n_p_required: required,
                accessible: n_max.iter().map(|&limit| required <= limit).collect(),
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_is_inclusive_and_validated() {
        assert_eq!(
            grid_axis("a-range", 1.0, 3.0, 3).unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(
            grid_axis("a-range", 3.0, 1.0, 3).unwrap_err().name,
            "a-range"
        );
        assert_eq!(
            grid_axis("b-range", 0.0, 1.0, 3).unwrap_err().name,
            "b-range"
        );
        assert_eq!(
            grid_axis("b-range", 0.5, f64::NAN, 3).unwrap_err().name,
            "b-range"
        );
        assert_eq!(grid_axis("a-range", 1.0, 2.0, 1).unwrap_err().name, "steps");
    }

    #[test]
    fn rows_agree_with_psd_new_at_each_limit() {
        let base = PsdParams {
            span: 0.97,
            ..PsdParams::default()
        };
        let a = grid_axis("a-range", 0.5, 10.0, 5).unwrap();
        let b = grid_axis("b-range", 0.5, 10.0, 5).unwrap();
        let limits = [100_000, 1_000_000];
        let rows = accessible_domain(&base, &a, &b, &limits).unwrap();
        assert_eq!(rows.len(), 25);
        for row in &rows {
            for (k, &limit) in limits.iter().enumerate() {
                let p = PsdParams {
                    a: row.a,
                    b: row.b,
                    n_max: limit,
                    ..base
                };
                assert_eq!(row.accessible[k], Psd::new(p).is_ok(), "{row:?}");
            }
        }
        // a = b = 1 is inside, a = b = 10 is outside (paper Sec. III C).
        let inside = accessible_domain(&base, &[1.0], &[1.0], &limits).unwrap();
        assert_eq!(inside[0].accessible, vec![true, true]);
        let outside = accessible_domain(&base, &[10.0], &[10.0], &limits).unwrap();
        assert_eq!(outside[0].accessible, vec![false, false]);
    }

    #[test]
    fn bad_limits_are_refused() {
        let base = PsdParams::default();
        for limits in [&[][..], &[0][..], &[MAX_N_MAX + 1][..]] {
            match accessible_domain(&base, &[1.0], &[1.0], limits) {
                Err(PsdError::Param(e)) => assert_eq!(e.name, "n-max"),
                other => panic!("{other:?}"),
            }
        }
    }
}
