//! Order statistics of repeated measurements: the median and quantiles that summarize
//! timings on a machine whose speed drifts, and a confidence interval for the median that
//! assumes nothing about the timings' distribution.

use super::ln_gamma;

/// The median of `values` (the mean of the middle two for an even count; NaN if empty): the
/// benchmarks' summary of repeated timings on a machine whose speed drifts.
pub fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => values[n / 2],
        _ => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

/// The `q` quantile of `values` (q in [0, 1]), interpolated linearly between the order
/// statistics at positions q·(n − 1) (Hyndman & Fan 1996, definition 7; its q = 0.5 is the
/// median); NaN if empty.
pub fn quantile(mut values: Vec<f64>, q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    let Some(last) = values.len().checked_sub(1) else {
        return f64::NAN;
    };
    let position = q.clamp(0.0, 1.0) * last as f64;
    let below = position.floor() as usize;
    let above = (below + 1).min(last);
    let t = position - below as f64;
    values[below] + t * (values[above] - values[below])
}

/// The confidence of the intervals that the benchmarks give for their medians.
pub const TIMING_CONFIDENCE: f64 = 0.95;

/// A confidence interval for a median from order statistics.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MedianInterval {
    pub lo: f64,
    pub hi: f64,
    /// The probability that the interval holds the true median, for any continuous
    /// distribution of the values.
    pub coverage: f64,
}

impl MedianInterval {
    /// "lo–hi`unit` (coverage%)", the ends multiplied by `scale` (100 for percentages) and
    /// given to `decimals` places.
    pub fn describe(&self, scale: f64, decimals: usize, unit: &str) -> String {
        format!(
            "{:.*}–{:.*}{unit} ({:.0}%)",
            decimals,
            scale * self.lo,
            decimals,
            scale * self.hi,
            100.0 * self.coverage
        )
    }
}

/// The distribution-free confidence interval for the median of `values` (the sign-test
/// interval; Conover 1999, "Practical Nonparametric Statistics", 3rd ed., section 3.2): the
/// order statistics (x₍ₖ₎, x₍ₙ₊₁₋ₖ₎) with the largest k whose coverage
/// 1 − 2·P(B ≤ k − 1), B ~ Binomial(n, ½), is at least `confidence`. The true median lies
/// below x₍ₖ₎ only if fewer than k of the n values fall below it, and each does with
/// probability ½ whatever the distribution. None if even (x₍₁₎, x₍ₙ₎) covers less than
/// `confidence` (at 0.95: with fewer than 6 values), or if a value is NaN.
pub fn median_interval(mut values: Vec<f64>, confidence: f64) -> Option<MedianInterval> {
    if values.iter().any(|v| v.is_nan()) {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let mut best = None;
    let mut below = 0.0; // P(B ≤ k − 1)
    for k in 1..=n / 2 {
        below += binomial_half_pmf(n, k - 1);
        let coverage = 1.0 - 2.0 * below;
        if coverage < confidence {
            break;
        }
        best = Some(MedianInterval {
            lo: values[k - 1],
            hi: values[n - k],
            coverage,
        });
    }
    best
}

/// P(B = i) for B ~ Binomial(n, ½): C(n, i) / 2ⁿ, through ln Γ so that large n neither
/// overflows the binomial nor underflows 2⁻ⁿ.
fn binomial_half_pmf(n: usize, i: usize) -> f64 {
    let (n, i) = (n as f64, i as f64);
    (ln_gamma(n + 1.0) - ln_gamma(i + 1.0) - ln_gamma(n - i + 1.0) - n * std::f64::consts::LN_2)
        .exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Definition 7 by hand: for 1..=5 the quartiles are 2 and 4; for 1..=4 the 0.25 quantile
    /// lies a quarter of the way from 1 to 2 of the way along 3 steps (1.75); q = 0.5 is the
    /// median for odd and even counts; the ends are the extremes.
    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let five = vec![5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(quantile(five.clone(), 0.25), 2.0);
        assert_eq!(quantile(five.clone(), 0.75), 4.0);
        assert_eq!(quantile(five.clone(), 0.5), median(five.clone()));
        let four = vec![4.0, 2.0, 1.0, 3.0];
        assert_eq!(quantile(four.clone(), 0.25), 1.75);
        assert_eq!(quantile(four.clone(), 0.5), median(four.clone()));
        assert_eq!(quantile(four.clone(), 0.0), 1.0);
        assert_eq!(quantile(four, 1.0), 4.0);
        assert!(quantile(Vec::new(), 0.5).is_nan());
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }

    /// n = 11: (x₍₂₎, x₍₁₀₎) covers 1 − 2·(1 + 11)/2¹¹ = 0.98828 ≥ 0.95 and (x₍₃₎, x₍₉₎) only
    /// 1 − 2·(1 + 11 + 55)/2¹¹ = 0.93457; n = 5 reaches 1 − 2/2⁵ = 0.9375 at most.
    #[test]
    fn median_interval_takes_the_order_statistics_of_the_binomial_sums() {
        let values: Vec<f64> = (1..=11).rev().map(f64::from).collect();
        let i = median_interval(values.clone(), 0.95).unwrap();
        assert_eq!((i.lo, i.hi), (2.0, 10.0));
        assert!((i.coverage - (1.0 - 2.0 * 12.0 / 2048.0)).abs() < 1e-12);
        let i = median_interval(values.clone(), 0.9).unwrap();
        assert_eq!((i.lo, i.hi), (3.0, 9.0));
        assert_eq!(i.describe(10.0, 1, " mm"), "30.0–90.0 mm (93%)");
        assert!((i.coverage - (1.0 - 2.0 * 67.0 / 2048.0)).abs() < 1e-12);
        assert_eq!(median_interval(vec![1.0, 2.0, 3.0, 4.0, 5.0], 0.95), None);
        let five = median_interval(vec![1.0, 2.0, 3.0, 4.0, 5.0], 0.9).unwrap();
        assert_eq!((five.lo, five.hi), (1.0, 5.0));
        assert_eq!(
            median_interval(vec![1.0, f64::NAN, 3.0, 4.0, 5.0, 6.0], 0.5),
            None
        );
    }

    /// Over 20,000 sets of 15 exponential values (median ln 2), the interval holds ln 2 as
    /// often as its stated coverage says: within 4 standard errors of the binomial count.
    #[test]
    fn median_interval_covers_the_true_median_as_often_as_it_states() {
        let mut sampler = crate::math::Sampler::for_pixel(17, 3);
        let (sets, n) = (20_000, 15);
        let mut covered = 0;
        let mut coverage = 0.0;
        for _ in 0..sets {
            let values: Vec<f64> = (0..n)
                .map(|_| -(1.0 - sampler.next_1d() as f64).ln())
                .collect();
            let i = median_interval(values, 0.95).unwrap();
            coverage = i.coverage;
            covered +=
                usize::from(i.lo <= std::f64::consts::LN_2 && std::f64::consts::LN_2 <= i.hi);
        }
        let expected = coverage * sets as f64;
        let sigma = (sets as f64 * coverage * (1.0 - coverage)).sqrt();
        assert!(
            (covered as f64 - expected).abs() < 4.0 * sigma,
            "covered {covered} of {sets}, expected {expected:.0} ± {sigma:.0}"
        );
    }
}
