//! Statistics for verifying samplers: Pearson's chi-square goodness-of-fit test over a
//! histogram of samples against the integral of their claimed density, with low-count cells
//! pooled and the significance corrected for multiple tests (Šidák 1967). It checks every
//! sampler in lucent, BSDF directions and profile radii alike.

mod order;

pub use order::{MedianInterval, TIMING_CONFIDENCE, median, median_interval, quantile};

use crate::math::Sampler;
use glam::Vec3;
use std::f64::consts::PI;

/// The outcome of one goodness-of-fit test.
#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    pub statistic: f64,
    pub degrees_of_freedom: usize,
    pub p_value: f64,
    /// Cells after pooling.
    pub cells: usize,
    /// Samples that landed in the histogram (a sampler may also decline, or sample a delta).
    pub samples_binned: f64,
    pub expected_binned: f64,
}

impl Chi2Outcome {
    /// True if the sampler and the density agree at significance `alpha`.
    pub fn passes(&self, alpha: f64) -> bool {
        self.p_value >= alpha
    }
}

/// Per-test significance that keeps the family-wise error at `family_alpha` over `tests`
/// independent tests: 1 − (1 − α)^(1/n) (Šidák 1967).
pub fn sidak_alpha(family_alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - family_alpha).powf(1.0 / tests.max(1) as f64)
}

/// Pearson's statistic over cells, pooling every cell whose expected count is below
/// `min_expected` into one (the usual rule of thumb is 5).
pub fn chi2_from_histogram(observed: &[f64], expected: &[f64], min_expected: f64) -> Chi2Outcome {
    assert_eq!(observed.len(), expected.len());
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pool_obs, mut pool_exp) = (0.0, 0.0);
    let (mut statistic, mut cells) = (0.0, 0usize);
    for &i in &order {
        if expected[i] < min_expected {
            pool_obs += observed[i];
            pool_exp += expected[i];
        } else {
            statistic += (observed[i] - expected[i]).powi(2) / expected[i];
            cells += 1;
        }
    }
    if pool_exp > 0.0 || pool_obs > 0.0 {
        if pool_exp < min_expected && pool_obs > 10.0 * min_expected {
            // Samples where the density says there should be (almost) none: fail outright.
            statistic = f64::INFINITY;
        } else if pool_exp > 0.0 {
            statistic += (pool_obs - pool_exp).powi(2) / pool_exp;
            cells += 1;
        }
    }
    let dof = cells.saturating_sub(1).max(1);
    Chi2Outcome {
        statistic,
        degrees_of_freedom: dof,
        p_value: if statistic.is_finite() {
            gamma_q(dof as f64 / 2.0, statistic / 2.0)
        } else {
            0.0
        },
        cells,
        samples_binned: observed.iter().sum(),
        expected_binned: expected.iter().sum(),
    }
}

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, n = 9; Press et al., Numerical Recipes,
/// 3rd ed., section 6.1), accurate to about 1e-15.
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized upper incomplete gamma Q(a, x) = Γ(a, x)/Γ(a): the series for x < a + 1, the
/// continued fraction (modified Lentz) otherwise (Numerical Recipes, 3rd ed., section 6.2).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let front = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * front).clamp(0.0, 1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (front * h).clamp(0.0, 1.0)
    }
}

/// The regularized incomplete beta function I_x(a, b), by its continued fraction (modified
/// Lentz), on the side where it converges fast (Numerical Recipes, 3rd ed., section 6.4;
/// Abramowitz & Stegun 26.5.8).
pub fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    let fraction = |a: f64, b: f64, x: f64| {
        let tiny = 1e-300;
        let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
        d = 1.0 / if d.abs() < tiny { tiny } else { d };
        let mut h = d;
        for m in 1..10_000 {
            let m = m as f64;
            for numerator in [
                m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
                -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
            ] {
                d = 1.0 + numerator * d;
                d = 1.0 / if d.abs() < tiny { tiny } else { d };
                c = 1.0 + numerator / c;
                if c.abs() < tiny {
                    c = tiny;
                }
                h *= d * c;
            }
            if (d * c - 1.0).abs() < 1e-15 {
                break;
            }
        }
        h
    };
    if x < (a + 1.0) / (a + b + 2.0) {
        (front * fraction(a, b, x) / a).clamp(0.0, 1.0)
    } else {
        (1.0 - front * fraction(b, a, 1.0 - x) / b).clamp(0.0, 1.0)
    }
}

/// Two-sided tail probability P(|T| ≥ |t|) of Student's t with `dof` degrees of freedom:
/// I_{ν/(ν+t²)}(ν/2, 1/2) (Abramowitz & Stegun 26.7.1 with 26.5.27).
pub fn student_t_two_sided(t: f64, dof: f64) -> f64 {
    if !t.is_finite() {
        return if t.is_nan() { 1.0 } else { 0.0 };
    }
    incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t))
}

/// Adaptive Simpson quadrature of f over [a, b] to absolute tolerance `eps`.
pub fn adaptive_simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, eps: f64, max_depth: u32) -> f64 {
    fn step(
        f: &dyn Fn(f64) -> f64,
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: f64,
        eps: f64,
        depth: u32,
    ) -> f64 {
        let m = 0.5 * (a + b);
        let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
        let (flm, frm) = (f(lm), f(rm));
        let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * eps {
            return left + right + delta / 15.0;
        }
        step(f, a, m, fa, flm, fm, left, eps / 2.0, depth - 1)
            + step(f, m, b, fm, frm, fb, right, eps / 2.0, depth - 1)
    }
    let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    step(f, a, b, fa, fm, fb, whole, eps, max_depth)
}

/// A direction on the unit sphere from spherical angles (z is the pole).
fn direction(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(
        (theta.sin() * phi.cos()) as f32,
        (theta.sin() * phi.sin()) as f32,
        theta.cos() as f32,
    )
}

/// Chi-square test of a direction sampler against its solid-angle density over the sphere.
/// Cells are uniform in θ (`theta_cells` over [0, π]) and φ (`2·theta_cells` over [0, 2π)),
/// as in Mitsuba's test suite; expected counts integrate the density over each cell by nested
/// adaptive Simpson quadrature. `sample` returns None for a declined sample or a delta
/// sample; such samples are not binned, and the density must account only for the rest.
pub fn chi2_sphere(
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
    samples: usize,
    theta_cells: usize,
    seed: u64,
) -> Chi2Outcome {
    let phi_cells = 2 * theta_cells;
    let mut observed = vec![0.0; theta_cells * phi_cells];
    let mut rng = Sampler::for_pixel(seed, 0x5eed);
    for _ in 0..samples {
        if let Some(w) = sample(&mut rng) {
            if !w.is_finite() {
                continue;
            }
            let w = w.normalize();
            let theta = (w.z as f64).clamp(-1.0, 1.0).acos();
            let phi = (w.y as f64).atan2(w.x as f64).rem_euclid(2.0 * PI);
            let i = ((theta / PI * theta_cells as f64) as usize).min(theta_cells - 1);
            let j = ((phi / (2.0 * PI) * phi_cells as f64) as usize).min(phi_cells - 1);
            observed[i * phi_cells + j] += 1.0;
        }
    }
    let (dt, dp) = (PI / theta_cells as f64, 2.0 * PI / phi_cells as f64);
    let mut expected = vec![0.0; theta_cells * phi_cells];
    for i in 0..theta_cells {
        for j in 0..phi_cells {
            let (t0, p0) = (i as f64 * dt, j as f64 * dp);
            let inner = |theta: f64| {
                let g = |phi: f64| pdf(direction(theta, phi)) * theta.sin();
                adaptive_simpson(&g, p0, p0 + dp, 1e-7, 12)
            };
            expected[i * phi_cells + j] =
                samples as f64 * adaptive_simpson(&inner, t0, t0 + dt, 1e-7, 12);
        }
    }
    chi2_from_histogram(&observed, &expected, 5.0)
}

/// Chi-square test of a sampler of numbers in [lo, hi) against its density, over `cells`
/// equal cells (use a transform beforehand for unbounded or strongly peaked densities).
pub fn chi2_interval(
    mut sample: impl FnMut(&mut Sampler) -> Option<f64>,
    pdf: impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    samples: usize,
    cells: usize,
    seed: u64,
) -> Chi2Outcome {
    let mut observed = vec![0.0; cells];
    let mut rng = Sampler::for_pixel(seed, 0x1d);
    let width = (hi - lo) / cells as f64;
    for _ in 0..samples {
        if let Some(x) = sample(&mut rng) {
            if x.is_finite() && x >= lo && x < hi {
                observed[(((x - lo) / width) as usize).min(cells - 1)] += 1.0;
            }
        }
    }
    let expected: Vec<f64> = (0..cells)
        .map(|i| {
            samples as f64
                * adaptive_simpson(
                    &pdf,
                    lo + i as f64 * width,
                    lo + (i + 1) as f64 * width,
                    1e-9,
                    16,
                )
        })
        .collect();
    chi2_from_histogram(&observed, &expected, 5.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::math::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};

    #[test]
    fn incomplete_gamma_matches_known_values() {
        // Q(1, x) = e^{−x}; Q(k/2, x/2) is the chi-square survival function: for 1 dof at
        // x = 3.841459 it is 0.05, for 10 dof at x = 18.307038 it is 0.05 (standard tables).
        assert!((gamma_q(1.0, 2.0) - (-2.0f64).exp()).abs() < 1e-12);
        assert!((gamma_q(0.5, 3.841_459 / 2.0) - 0.05).abs() < 1e-6);
        assert!((gamma_q(5.0, 18.307_038 / 2.0) - 0.05).abs() < 1e-6);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn student_t_tails_match_tables() {
        // Two-sided critical values from standard tables (e.g. Abramowitz & Stegun, table 26.10).
        // The tables give t to three decimals, which moves p by under 1e-4 at these points.
        for (t, dof, p) in [
            (2.228, 10.0, 0.05),
            (3.169, 10.0, 0.01),
            (1.960, 1e6, 0.05),
            (12.706, 1.0, 0.05),
            (2.0, 30.0, 0.05462),
        ] {
            let got = student_t_two_sided(t, dof);
            assert!((got - p).abs() < 2e-4, "t = {t}, ν = {dof}: {got}");
        }
        assert_eq!(student_t_two_sided(0.0, 5.0), 1.0);
        // I_x(a, b) + I_{1−x}(b, a) = 1, and I_x(1, 1) = x.
        assert!(
            (incomplete_beta(2.5, 4.0, 0.3) + incomplete_beta(4.0, 2.5, 0.7) - 1.0).abs() < 1e-12
        );
        assert!((incomplete_beta(1.0, 1.0, 0.37) - 0.37).abs() < 1e-12);
    }

    #[test]
    fn sidak_correction() {
        assert!((sidak_alpha(0.01, 1) - 0.01).abs() < 1e-15);
        let a = sidak_alpha(0.01, 100);
        assert!((1.0 - (1.0 - a).powi(100) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn harness_accepts_a_correct_sampler_and_rejects_wrong_densities() {
        let sample = |s: &mut Sampler| Some(square_to_cosine_hemisphere(s.next_2d()));
        let right = chi2_sphere(
            sample,
            |w| cosine_hemisphere_pdf(w.z) as f64,
            200_000,
            10,
            1,
        );
        assert!(right.passes(0.01), "{right:?}");
        // A density that is off by 10% in shape, and a uniform one, must both be rejected.
        let tilted = chi2_sphere(
            sample,
            |w| (w.z.max(0.0) as f64) * (0.9 + 0.2 * w.x.max(0.0) as f64) / PI,
            200_000,
            10,
            1,
        );
        assert!(!tilted.passes(1e-6), "{tilted:?}");
        let uniform = chi2_sphere(
            sample,
            |w| if w.z > 0.0 { 0.5 / PI } else { 0.0 },
            200_000,
            10,
            1,
        );
        assert!(!uniform.passes(1e-6), "{uniform:?}");
    }

    #[test]
    fn interval_harness_checks_an_exponential_sampler() {
        let sample = |s: &mut Sampler| Some(-(1.0 - s.next_1d() as f64).ln() / 2.0);
        let ok = chi2_interval(sample, |x| 2.0 * (-2.0 * x).exp(), 0.0, 4.0, 100_000, 40, 3);
        assert!(ok.passes(0.01), "{ok:?}");
        let wrong = chi2_interval(sample, |x| 2.2 * (-2.2 * x).exp(), 0.0, 4.0, 100_000, 40, 3);
        assert!(!wrong.passes(1e-6), "{wrong:?}");
    }
}
