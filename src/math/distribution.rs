//! Piecewise-constant distributions over [0, 1) and [0, 1)², tabulated in f64.

use glam::Vec2;

/// Piecewise-constant 1D distribution over [0, 1), tabulated in f64 so that long tables stay
/// normalized.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    func: Vec<f64>,
    cdf: Vec<f64>,
    integral: f64,
}

impl Distribution1D {
    /// `func` must be finite and non-negative; an all-zero function becomes uniform.
    pub fn new(func: &[f64]) -> Self {
        assert!(!func.is_empty(), "a distribution needs at least one bin");
        let n = func.len() as f64;
        let mut cdf = Vec::with_capacity(func.len() + 1);
        cdf.push(0.0);
        for (i, f) in func.iter().enumerate() {
            cdf.push(cdf[i] + f.max(0.0) / n);
        }
        let integral = cdf[func.len()];
        let (func, cdf) = if integral > 0.0 {
            (func.to_vec(), cdf.iter().map(|c| c / integral).collect())
        } else {
            let uniform = vec![1.0; func.len()];
            let cdf = (0..=func.len()).map(|i| i as f64 / n).collect();
            (uniform, cdf)
        };
        Distribution1D {
            func,
            cdf,
            integral: integral.max(0.0),
        }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }
    /// The integral of the function over [0, 1) before normalization.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Probability of choosing bin `i` when sampling discretely.
    pub fn discrete_pmf(&self, i: usize) -> f64 {
        self.cdf[i + 1] - self.cdf[i]
    }

    /// Chooses a bin with probability proportional to its value: (bin, pmf).
    #[inline]
    pub fn sample_bin(&self, u: f32) -> (usize, f64) {
        let u = u as f64;
        // Largest i with cdf[i] <= u, kept inside a bin of non-zero mass. The cdf does not
        // decrease, so the entries ≤ u are a prefix, their count the partition point: over a
        // few bins (a scene's lights, a quad lamp's two triangles) a branch-free count, where
        // a binary search's branches are a coin toss each.
        let below = if self.cdf.len() <= 16 {
            self.cdf.iter().map(|&c| (c <= u) as usize).sum()
        } else {
            self.cdf.partition_point(|&c| c <= u)
        };
        let mut i = below.saturating_sub(1);
        i = i.min(self.func.len() - 1);
        while self.discrete_pmf(i) == 0.0 && i > 0 {
            i -= 1;
        }
        (i, self.discrete_pmf(i))
    }

    /// As [`Distribution1D::sample_bin`], with u remapped to [0, 1) inside the bin, so the
    /// caller can reuse it: (bin, pmf, remapped u).
    pub fn sample_discrete(&self, u: f32) -> (usize, f64, f32) {
        let (i, pmf) = self.sample_bin(u);
        let remapped = if pmf > 0.0 {
            ((u as f64 - self.cdf[i]) / pmf).clamp(0.0, 1.0 - f64::EPSILON)
        } else {
            0.0
        };
        (i, pmf, remapped as f32)
    }

    /// Continuous sample in [0, 1) with its density.
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let (i, pmf, du) = self.sample_discrete(u);
        let n = self.func.len() as f64;
        let x = ((i as f64 + du as f64) / n).min(1.0 - f64::EPSILON);
        (x as f32, (pmf * n) as f32, i)
    }

    /// Density at x in [0, 1).
    pub fn pdf(&self, x: f32) -> f32 {
        let n = self.func.len();
        let i = ((x as f64 * n as f64) as usize).min(n - 1);
        (self.discrete_pmf(i) * n as f64) as f32
    }
}

/// Piecewise-constant 2D distribution on [0,1)²: a marginal over rows (v) and a conditional per
/// row (u), as in pbrt-v3 section 13.6.7.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// `func[v * width + u]`, `height` rows of `width` values.
    pub fn new(func: &[f64], width: usize, height: usize) -> Self {
        assert_eq!(func.len(), width * height);
        let conditional: Vec<_> = (0..height)
            .map(|v| Distribution1D::new(&func[v * width..(v + 1) * width]))
            .collect();
        let marginal_func: Vec<f64> = conditional.iter().map(|c| c.integral()).collect();
        Distribution2D {
            marginal: Distribution1D::new(&marginal_func),
            conditional,
        }
    }

    /// Returns a point in [0,1)² and its density with respect to area on the square.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (v, pdf_v, row) = self.marginal.sample_continuous(u.y);
        let (x, pdf_u, _) = self.conditional[row].sample_continuous(u.x);
        (Vec2::new(x, v), pdf_v * pdf_u)
    }

    pub fn pdf(&self, p: Vec2) -> f32 {
        let h = self.conditional.len();
        let row = ((p.y * h as f32) as usize).min(h - 1);
        self.marginal.pdf(p.y) * self.conditional[row].pdf(p.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    #[test]
    fn distribution_1d_matches_its_function() {
        let func = [1.0, 0.0, 3.0, 4.0];
        let d = Distribution1D::new(&func);
        assert!((d.integral() - 2.0).abs() < 1e-12);
        assert!((d.pdf(0.1) - 0.5).abs() < 1e-6);
        assert_eq!(d.pdf(0.3), 0.0);
        let (x, pdf, bin) = d.sample_continuous(0.99);
        assert_eq!(bin, 3);
        assert!((0.75..1.0).contains(&x) && (pdf - 2.0).abs() < 1e-6);
        // A u that lands exactly on the empty bin's cdf must not pick the empty bin.
        let (_, pmf, _) = d.sample_discrete(0.125);
        assert!(pmf > 0.0);
    }

    /// Discrete sampling picks the last bin of non-zero mass whose cdf is at most u, over
    /// few bins (a branch-free count) and many (a binary search) alike, empty bins included.
    #[test]
    fn discrete_sampling_finds_the_bin_below_u() {
        let mut s = Sampler::for_pixel(5, 0);
        for n in 1..40 {
            let func: Vec<f64> = (0..n)
                .map(|_| {
                    if s.next_1d() < 0.3 {
                        0.0
                    } else {
                        s.next_1d() as f64
                    }
                })
                .collect();
            if func.iter().all(|&f| f == 0.0) {
                continue;
            }
            let d = Distribution1D::new(&func);
            for k in 0..200 {
                let u = if k < 10 {
                    d.cdf[k % d.cdf.len()] as f32
                } else {
                    s.next_1d()
                };
                let (i, pmf, _) = d.sample_discrete(u);
                let expect = (0..n)
                    .rev()
                    .find(|&j| d.discrete_pmf(j) > 0.0 && d.cdf[j] <= u as f64)
                    .unwrap_or(0);
                assert_eq!(i, expect, "{n} bins, u = {u}");
                assert!(pmf > 0.0 || i == 0, "{n} bins, u = {u}");
            }
        }
    }

    #[test]
    fn distribution_2d_pdf_integrates_to_one() {
        let (w, h) = (7, 5);
        let func: Vec<f64> = (0..w * h).map(|i| ((i * 37) % 11) as f64).collect();
        let d = Distribution2D::new(&func, w, h);
        // A grid of 210 = 6·35 points puts equally many in every one of the 7×5 cells, so the
        // midpoint sum of a piecewise-constant density is exact up to rounding.
        let n = 210;
        let mut sum = 0.0;
        for j in 0..n {
            for i in 0..n {
                sum += d.pdf(Vec2::new(
                    (i as f32 + 0.5) / n as f32,
                    (j as f32 + 0.5) / n as f32,
                )) as f64;
            }
        }
        assert!((sum / (n * n) as f64 - 1.0).abs() < 1e-5);
    }
}
