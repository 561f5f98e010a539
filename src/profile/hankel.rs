//! The zero-order Hankel transform (the 2D Fourier transform of radially symmetric
//! functions): F(k) = 2π∫₀^∞ f(r) J0(kr) r dr and f(r) = (1/2π)∫₀^∞ F(k) J0(kr) k dk.

use std::f64::consts::PI;

/// Bessel function J0: rational approximations for |x| < 8 and the asymptotic form beyond
/// (Press et al., Numerical Recipes in C, 2nd ed., section 6.5, `bessj0`; |error| < 1e-8).
pub fn j0(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 8.0 {
        let y = x * x;
        let a1 = 57_568_490_574.0
            + y * (-13_362_590_354.0
                + y * (651_619_640.7
                    + y * (-11_214_424.18 + y * (77_392.330_17 + y * -184.905_245_6))));
        let a2 = 57_568_490_411.0
            + y * (1_029_532_985.0
                + y * (9_494_680.718 + y * (59_272.648_53 + y * (267.853_271_2 + y))));
        a1 / a2
    } else {
        let z = 8.0 / ax;
        let y = z * z;
        let xx = ax - 0.785_398_164;
        let a1 = 1.0
            + y * (-0.109_862_862_7e-2
                + y * (0.273_451_040_7e-4 + y * (-0.207_337_063_9e-5 + y * 0.209_388_721_1e-6)));
        let a2 = -0.156_249_999_5e-1
            + y * (0.143_048_876_5e-3
                + y * (-0.691_114_765_1e-5 + y * (0.762_109_516_1e-6 - y * 0.934_935_152e-7)));
        (std::f64::consts::FRAC_2_PI / ax).sqrt() * (xx.cos() * a1 - z * xx.sin() * a2)
    }
}

/// 8-point Gauss-Legendre nodes and weights on [−1, 1] (Abramowitz & Stegun, table 25.4).
const GL_NODES: [f64; 8] = [
    -0.960_289_856_497_536,
    -0.796_666_477_413_627,
    -0.525_532_409_916_329,
    -0.183_434_642_495_650,
    0.183_434_642_495_650,
    0.525_532_409_916_329,
    0.796_666_477_413_627,
    0.960_289_856_497_536,
];
const GL_WEIGHTS: [f64; 8] = [
    0.101_228_536_290_376,
    0.222_381_034_453_374,
    0.313_706_645_877_887,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887,
    0.222_381_034_453_374,
    0.101_228_536_290_376,
];

/// Quadrature nodes over [0, k_max] in panels of width at most `panel` (8-point
/// Gauss-Legendre each), with their weights.
pub fn frequency_nodes(k_max: f64, panel: f64) -> (Vec<f64>, Vec<f64>) {
    let panels = (k_max / panel).ceil().max(1.0) as usize;
    let width = k_max / panels as f64;
    let mut k = Vec::with_capacity(panels * 8);
    let mut w = Vec::with_capacity(panels * 8);
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * width;
        for (x, wx) in GL_NODES.iter().zip(GL_WEIGHTS) {
            k.push(mid + 0.5 * width * x);
            w.push(0.5 * width * wx);
        }
    }
    (k, w)
}

/// f(r) = (1/2π) Σ w F(k) J0(kr) k at each radius, from F sampled at the nodes. Panels no
/// wider than π/r_max resolve J0's oscillation at every radius; Gauss-Legendre has no
/// endpoint error at k = 0, where the integrand is odd in k.
pub fn inverse(f_hat: &[f64], k: &[f64], w: &[f64], radii: &[f64]) -> Vec<f64> {
    let weighted: Vec<f64> = f_hat
        .iter()
        .zip(k)
        .zip(w)
        .map(|((f, k), w)| f * k * w)
        .collect();
    radii
        .iter()
        .map(|&r| {
            weighted
                .iter()
                .zip(k)
                .map(|(a, &kk)| a * j0(kk * r))
                .sum::<f64>()
                / (2.0 * PI)
        })
        .collect()
}

/// F(k) = 2π∫ f(r) J0(kr) r dr by adaptive Simpson over doubling segments (for tests and
/// diagnostics, not speed).
pub fn forward(f: &dyn Fn(f64) -> f64, k: f64, scale: f64, extent: f64) -> f64 {
    let g = |r: f64| 2.0 * PI * f(r) * j0(k * r) * r;
    let mut total = crate::stats::adaptive_simpson(&g, 0.0, scale, 1e-14, 40);
    let mut a = scale;
    while a < extent {
        total += crate::stats::adaptive_simpson(&g, a, 2.0 * a, 1e-14, 40);
        a *= 2.0;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn j0_matches_tabulated_values() {
        // Abramowitz & Stegun table 9.1.
        for (x, v) in [
            (0.0, 1.0),
            (1.0, 0.765_197_686_6),
            (2.404_825_557_7, 0.0),
            (5.0, -0.177_596_771_3),
            (10.0, -0.245_935_764_5),
            (20.0, 0.167_024_664_3),
        ] {
            assert!((j0(x) - v).abs() < 2e-8, "J0({x}) = {} vs {v}", j0(x));
        }
    }

    #[test]
    fn gaussian_transforms_to_gaussian_and_back() {
        // f(r) = e^{−r²/2v}/(2πv) has F(k) = e^{−v k²/2}.
        let v = 0.3;
        let f = |r: f64| (-r * r / (2.0 * v)).exp() / (2.0 * PI * v);
        for k in [0.0, 1.0, 3.0] {
            let got = forward(&f, k, 0.5, 20.0);
            // J0's own error (1e-8) bounds the transform's.
            assert!(
                (got - (-v * k * k / 2.0).exp()).abs() < 3e-8,
                "k = {k}: {got}"
            );
        }
        let (nodes, weights) = frequency_nodes(30.0, 0.2);
        let fhat: Vec<f64> = nodes.iter().map(|k| (-v * k * k / 2.0).exp()).collect();
        let radii = [0.0, 0.3, 1.0, 2.0];
        for (r, got) in radii.iter().zip(inverse(&fhat, &nodes, &weights, &radii)) {
            assert!(
                (got - f(*r)).abs() < 1e-8 * f(0.0),
                "r = {r}: {got} vs {}",
                f(*r)
            );
        }
    }
}
