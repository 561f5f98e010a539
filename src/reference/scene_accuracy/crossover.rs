//! Where the random walk becomes cheaper than a diffusion model: time to reach an error along
//! each measured curve.

use super::{Crossover, MethodCurve};

/// Time to reach `error` along a measured curve: log-log interpolation between its points;
/// beyond its largest budget a curve improves as noise does, ∝ t^(−1/2), but never below
/// `floor` (infinite time there).
fn time_to_reach(curve: &MethodCurve, floor: f64, error: f64) -> f64 {
    let p = &curve.points;
    if p.is_empty() || error <= floor {
        return f64::INFINITY;
    }
    if error >= p[0].error {
        return p[0].seconds;
    }
    for w in p.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if error <= a.error && error >= b.error && a.error > b.error {
            let s = (error.ln() - a.error.ln()) / (b.error.ln() - a.error.ln());
            return (a.seconds.ln() + s * (b.seconds.ln() - a.seconds.ln())).exp();
        }
    }
    let last = &p[p.len() - 1];
    // Extrapolate the noise part: e² = floor² + noise², noise ∝ t^(−1/2).
    let noise_now = (last.error.powi(2) - floor.powi(2)).max(1e-300).sqrt();
    let noise_needed = (error.powi(2) - floor.powi(2)).max(1e-300).sqrt();
    last.seconds * (noise_now / noise_needed).powi(2)
}

/// For each diffusion model, the largest error below which the walk needs less time.
pub(super) fn crossovers(curves: &[MethodCurve]) -> Vec<Crossover> {
    let Some(walk) = curves.iter().find(|c| c.method == "random-walk") else {
        return Vec::new();
    };
    let errors: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.error))
        .filter(|e| *e > 0.0)
        .collect();
    let (measured_lo, hi) = errors.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
        (lo.min(e), hi.max(e))
    });
    // Below the smallest measured error only extrapolation reaches; a decade is enough to
    // pass every diffusion floor that a few budgets can resolve.
    let lo = measured_lo / 10.0;
    curves
        .iter()
        .filter(|c| c.method != "random-walk")
        .map(|c| {
            // Scan errors downwards on a log grid; the crossover is where the walk first wins.
            // Above either curve's first point both are at their smallest budget, where time
            // says nothing about error: the scan starts below both.
            let first = |m: &MethodCurve| m.points.first().map_or(hi, |p| p.error);
            let hi = hi.min(first(walk)).min(first(c));
            let steps = 400;
            let mut found = None;
            for i in 0..=steps {
                let e = hi * (lo / hi).powf(i as f64 / steps as f64);
                // The walk is the reference's own estimator, unbiased by construction: what its
                // curve shows as bias is the spread of the noise estimate, so it gets no floor.
                let t = time_to_reach(walk, 0.0, e);
                if t < time_to_reach(c, c.bias_floor, e) {
                    found = Some((e, t));
                    break;
                }
            }
            Crossover {
                model: c.method.clone(),
                error_below: found.map(|f| f.0),
                walk_seconds: found.map(|f| f.1),
                extrapolated: found.is_some_and(|(e, _)| e < measured_lo),
            }
        })
        .collect()
}
