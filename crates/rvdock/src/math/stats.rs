//! Empirical quantiles.

/// The `q`-quantile (`0 ≤ q ≤ 1`) of `values` by nearest rank: with `x₍₁₎ ≤ … ≤ x₍ₙ₎` the
/// sorted sample, `x₍ₖ₎` for `k = max(1, ⌈q n⌉)`, the smallest value with at least a fraction
/// `q` of the sample at or below it. It is always an observed value (no interpolation), so a
/// quantile of a campaign names a run. `None` for an empty sample.
///
/// Values are ordered by [`f64::total_cmp`]: a NaN sorts above `+∞`, so filter NaNs out first
/// when they are not data. The run summary, the campaign statistics and the benchmark all use
/// this one definition.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let rank = (q * n as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn nearest_rank_examples() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        // ⌈0.61 · 5⌉ = 4: no interpolation between 3 and 4.
        assert_eq!(quantile(&v, 0.61), Some(4.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    proptest! {
        /// The definition: an observed value with at least ⌈q n⌉ values at or below it and
        /// fewer than ⌈q n⌉ strictly below.
        #[test]
        fn is_the_smallest_value_covering_a_fraction_q(
            v in prop::collection::vec(-1e3f64..1e3, 1..60),
            q in 0.0f64..=1.0,
        ) {
            let x = quantile(&v, q).unwrap();
            let k = ((q * v.len() as f64).ceil() as usize).max(1);
            prop_assert!(v.contains(&x));
            prop_assert!(v.iter().filter(|&&y| y <= x).count() >= k);
            prop_assert!(v.iter().filter(|&&y| y < x).count() < k);
        }
    }
}
