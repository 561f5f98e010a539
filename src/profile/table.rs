//! A channel's profile tabulated once at set-up: fast evaluation where the model needs it,
//! exact sampling of radii from the piecewise-linear density 2πr R(r) / ∫2πr R, and r_max.

use super::RadiusSample;
use crate::math::Measure;

/// Nodes of the radial table per channel.
pub const TABLE_NODES: usize = 1024;

/// A channel's profile tabulated on radii dense near zero, with the cumulative distribution
/// of 2πr R(r). Sampling inverts the piecewise-linear density exactly, so `pdf` is the
/// density of `sample`, whatever the model.
#[derive(Clone, Debug)]
pub struct RadialTable {
    pub radii_mm: Vec<f64>,
    /// R(r) at the nodes.
    pub values: Vec<f64>,
    /// 2πr R(r) at the nodes, normalized so its piecewise-linear integral is 1.
    density: Vec<f64>,
    /// Cumulative integral of `density` at the nodes.
    cdf: Vec<f64>,
    /// ∫2πr R over the table, before normalization.
    pub tabulated_total: f64,
    /// Fraction of the model's total that lies beyond the table.
    pub lost_fraction: f64,
    /// The radius holding (1 − lost) of the energy: the table's end.
    pub r_end_mm: f64,
    /// Node spacing parameter: r_i = scale·(e^{i·h} − 1).
    scale: f64,
    h: f64,
}

impl RadialTable {
    /// Tabulates `f` (R(r) per mm²) out to where all but `1e-5` of `total` lies inside, or
    /// to 1e4 length scales for profiles with very long tails.
    pub fn new(f: &dyn Fn(f64) -> f64, total: f64, length_scale: f64) -> RadialTable {
        let scale = (0.05 * length_scale).max(1e-9);
        // Find the extent: the energy inside radius x, by doubling.
        let g = |r: f64| 2.0 * std::f64::consts::PI * r * f(r);
        let mut inside = crate::stats::adaptive_simpson(&g, 0.0, length_scale, 1e-14, 40);
        let mut end = length_scale;
        while end < 1e4 * length_scale && inside < (1.0 - 1e-5) * total {
            inside += crate::stats::adaptive_simpson(&g, end, 2.0 * end, 1e-14, 40);
            end *= 2.0;
        }
        let h = ((end / scale) + 1.0).ln() / (TABLE_NODES - 1) as f64;
        let radii_mm: Vec<f64> = (0..TABLE_NODES)
            .map(|i| scale * ((i as f64 * h).exp() - 1.0))
            .collect();
        let values: Vec<f64> = radii_mm.iter().map(|&r| f(r).max(0.0)).collect();
        let raw: Vec<f64> = radii_mm
            .iter()
            .zip(&values)
            .map(|(r, v)| 2.0 * std::f64::consts::PI * r * v)
            .collect();
        let mut cdf = vec![0.0; TABLE_NODES];
        for i in 1..TABLE_NODES {
            cdf[i] = cdf[i - 1] + 0.5 * (raw[i] + raw[i - 1]) * (radii_mm[i] - radii_mm[i - 1]);
        }
        let tabulated_total = cdf[TABLE_NODES - 1];
        let norm = if tabulated_total > 0.0 {
            1.0 / tabulated_total
        } else {
            0.0
        };
        let density = raw.iter().map(|v| v * norm).collect();
        let cdf = cdf.iter().map(|c| c * norm).collect();
        let lost_fraction = if total > 0.0 {
            (1.0 - inside / total).max(0.0)
        } else {
            0.0
        };
        RadialTable {
            radii_mm,
            values,
            density,
            cdf,
            tabulated_total,
            lost_fraction,
            r_end_mm: end,
            scale,
            h,
        }
    }

    fn segment(&self, r: f64) -> Option<usize> {
        if !(r >= 0.0) || r >= self.r_end_mm {
            return None;
        }
        let i = (((r / self.scale) + 1.0).ln() / self.h) as usize;
        Some(i.min(TABLE_NODES - 2))
    }

    /// R(r) interpolated linearly between nodes; zero beyond the table.
    pub fn value(&self, r_mm: f64) -> f64 {
        let Some(i) = self.segment(r_mm) else {
            return 0.0;
        };
        let (r0, r1) = (self.radii_mm[i], self.radii_mm[i + 1]);
        let t = ((r_mm - r0) / (r1 - r0)).clamp(0.0, 1.0);
        self.values[i] + t * (self.values[i + 1] - self.values[i])
    }

    /// Density of `sample` per mm of radius.
    pub fn pdf(&self, r_mm: f64) -> f64 {
        let Some(i) = self.segment(r_mm) else {
            return 0.0;
        };
        let (r0, r1) = (self.radii_mm[i], self.radii_mm[i + 1]);
        let t = ((r_mm - r0) / (r1 - r0)).clamp(0.0, 1.0);
        self.density[i] + t * (self.density[i + 1] - self.density[i])
    }

    /// Draws a radius from the piecewise-linear density by inverting its quadratic CDF.
    pub fn sample(&self, u: f64) -> Option<RadiusSample> {
        if self.tabulated_total <= 0.0 {
            return None;
        }
        let u = u.clamp(0.0, 1.0 - 1e-16);
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .clamp(1, TABLE_NODES - 1)
            - 1;
        let (r0, r1) = (self.radii_mm[i], self.radii_mm[i + 1]);
        let (d0, d1) = (self.density[i], self.density[i + 1]);
        let w = r1 - r0;
        let target = u - self.cdf[i];
        // ∫₀^x (d0 + (d1 − d0)s/w) ds = target: a quadratic in x, solved stably.
        let a = 0.5 * (d1 - d0) / w;
        let x = if a.abs() < 1e-12 * d0.max(d1) / w {
            if d0 > 0.0 { target / d0 } else { 0.0 }
        } else {
            let disc = (d0 * d0 + 4.0 * a * target).max(0.0);
            2.0 * target / (d0 + disc.sqrt())
        };
        let r = (r0 + x.clamp(0.0, w)).min(r1);
        let pdf = self.pdf(r);
        (pdf > 0.0).then_some(RadiusSample {
            r_mm: r,
            pdf_per_mm: pdf,
            measure: Measure::Length,
        })
    }

    /// The radius inside which `fraction` of the tabulated energy lies.
    pub fn radius_for_fraction(&self, fraction: f64) -> f64 {
        let f = fraction.clamp(0.0, 1.0);
        let i = self
            .cdf
            .partition_point(|&c| c < f)
            .clamp(1, TABLE_NODES - 1);
        let (c0, c1) = (self.cdf[i - 1], self.cdf[i]);
        let t = if c1 > c0 { (f - c0) / (c1 - c0) } else { 0.0 };
        self.radii_mm[i - 1] + t * (self.radii_mm[i] - self.radii_mm[i - 1])
    }
}
