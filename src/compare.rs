//! Statistical comparison of two renders of one scene (lucent against Mitsuba 3, or any two
//! EXRs): per channel the means and their relative difference with its standard error, the
//! relative RMSE split into noise and bias, the RMSE after k×k block averaging, and a test of
//! "both images have the same expectation": per block and channel a Welch t-test (Welch 1947)
//! on the block means, and per channel a t-test of the whole image's mean difference against
//! the blocks' spread, Šidák-corrected over all of them, in the spirit of Mitsuba 3's own
//! render tests.
//!
//! The variance of a block mean comes from independent renders where given (a second render
//! of each image with another seed: the per-pixel difference of the two has zero expectation,
//! whatever the image), otherwise from the spread of the pixels within the block, which also
//! counts the image's own variation and so makes the test conservative.

use crate::color::Rgb;
use crate::image::Image;
use serde::Serialize;

/// Relative size of colour rounding that two renderers may differ by (f32 and spectral round
/// trips are a few 1e-7; this is ten times that).
const ROUNDING: f64 = 1e-5;

#[derive(Clone, Debug, Serialize)]
pub struct ChannelReport {
    pub mean_a: f64,
    pub mean_b: f64,
    /// (mean_a − mean_b)/mean_b, and its standard error.
    pub relative_difference: f64,
    pub relative_difference_stderr: f64,
    /// √(mean squared pixel difference)/mean_b; and its parts: the noise the renders'
    /// variances explain, and the rest (bias), as in `lucent accuracy`.
    pub relative_rmse: f64,
    pub relative_noise_rmse: f64,
    pub relative_bias_rmse: f64,
    /// The RMSE of k×k block means over mean_b.
    pub block_relative_rmse: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub width: usize,
    pub height: usize,
    pub block: usize,
    pub pixels_compared: usize,
    /// "independent renders" or "pixel spread within blocks".
    pub variance_from: &'static str,
    pub channels: Vec<ChannelReport>,
    pub tests: usize,
    /// The smallest per-test p-value, its block (x, y in blocks; usize::MAX for the whole
    /// image's mean) and channel.
    pub smallest_p: f64,
    pub smallest_p_block: (usize, usize, usize),
    /// Šidák's family p-value: 1 − (1 − smallest p)^tests.
    pub family_p: f64,
    pub alpha: f64,
    pub same_expectation: bool,
}

/// Two renders of each image: the pixel mean of both and, per pixel, an estimate of the
/// variance of that mean.
struct Estimate {
    mean: Vec<Rgb>,
    /// Per pixel and channel: variance of `mean`, from the pair; None without a pair.
    variance: Option<Vec<[f64; 3]>>,
}

fn estimate(first: &Image, second: Option<&Image>) -> Estimate {
    match second {
        None => Estimate {
            mean: first.pixels.clone(),
            variance: None,
        },
        Some(s) => {
            let mut mean = Vec::with_capacity(first.pixels.len());
            let mut variance = Vec::with_capacity(first.pixels.len());
            for (p, q) in first.pixels.iter().zip(&s.pixels) {
                mean.push((*p + *q) * 0.5);
                // d = p − q has variance 2σ²; the mean of two has σ²/2 = E[d²]/4.
                variance.push([0, 1, 2].map(|c| (p[c] as f64 - q[c] as f64).powi(2) / 4.0));
            }
            Estimate {
                mean,
                variance: Some(variance),
            }
        }
    }
}

/// Two-sided p of a difference with standard error `stderr` and `dof` degrees of freedom; with
/// no noise at all, equal or not.
fn t_test(difference: f64, stderr: f64, dof: f64) -> f64 {
    if stderr > 0.0 {
        crate::stats::student_t_two_sided(difference / stderr, dof)
    } else if difference == 0.0 {
        1.0
    } else {
        0.0
    }
}

/// Checks that `images` have one size; the error names every size.
pub fn check_sizes(images: &[(&str, &Image)]) -> Result<(), String> {
    let (w, h) = (images[0].1.width, images[0].1.height);
    if images.iter().any(|(_, i)| (i.width, i.height) != (w, h)) {
        let sizes: Vec<String> = images
            .iter()
            .map(|(n, i)| format!("{n} is {}x{}", i.width, i.height))
            .collect();
        return Err(format!("the images differ in size: {}", sizes.join(", ")));
    }
    Ok(())
}

/// Compares `a` with `b` (each optionally with an independent second render) over the pixels
/// `mask` selects (all if None), in blocks of `block`×`block` pixels, at significance `alpha`.
pub fn compare(
    (a, a2): (&Image, Option<&Image>),
    (b, b2): (&Image, Option<&Image>),
    mask: Option<&[bool]>,
    block: usize,
    alpha: f64,
) -> Result<Report, String> {
    let mut all = vec![("A", a), ("B", b)];
    all.extend(a2.map(|i| ("A2", i)));
    all.extend(b2.map(|i| ("B2", i)));
    check_sizes(&all)?;
    if a2.is_some() != b2.is_some() {
        return Err("give a second render of both images, or of neither".into());
    }
    if block == 0 {
        return Err("the block size must be at least 1 pixel".into());
    }
    let (w, h) = (a.width, a.height);
    let keep = |i: usize| mask.is_none_or(|m| m[i]);
    let (ea, eb) = (estimate(a, a2), estimate(b, b2));
    let paired = ea.variance.is_some();
    let pixels: Vec<usize> = (0..w * h).filter(|&i| keep(i)).collect();
    if pixels.is_empty() {
        return Err("the mask selects no pixel".into());
    }
    let n = pixels.len() as f64;

    // Blocks: their pixel lists (masked pixels only).
    let (bw, bh) = (w.div_ceil(block), h.div_ceil(block));
    let mut blocks: Vec<Vec<usize>> = vec![Vec::new(); bw * bh];
    for &i in &pixels {
        blocks[(i / w / block) * bw + (i % w) / block].push(i);
    }

    let mut channels = Vec::new();
    let (mut tests, mut smallest_p, mut smallest_at) = (0usize, 1.0f64, (0, 0, 0));
    let mut record = |p: f64, at: (usize, usize, usize)| {
        tests += 1;
        if p < smallest_p {
            smallest_p = p;
            smallest_at = at;
        }
    };
    for c in 0..3 {
        let va = |i: usize| ea.mean[i][c] as f64;
        let vb = |i: usize| eb.mean[i][c] as f64;
        let mean_a = pixels.iter().map(|&i| va(i)).sum::<f64>() / n;
        let mean_b = pixels.iter().map(|&i| vb(i)).sum::<f64>() / n;
        let mse = pixels.iter().map(|&i| (va(i) - vb(i)).powi(2)).sum::<f64>() / n;
        let noise = match (&ea.variance, &eb.variance) {
            (Some(x), Some(y)) => pixels.iter().map(|&i| x[i][c] + y[i][c]).sum::<f64>() / n,
            _ => 0.0,
        };
        let mut block_sq = 0.0f64;
        let mut block_count = 0.0f64;
        // Standard error of the mean difference from the block means' spread.
        let mut block_diffs = Vec::new();
        for (k, members) in blocks.iter().enumerate() {
            let m = members.len();
            if m == 0 {
                continue;
            }
            let mf = m as f64;
            let ma = members.iter().map(|&i| va(i)).sum::<f64>() / mf;
            let mb = members.iter().map(|&i| vb(i)).sum::<f64>() / mf;
            block_sq += (ma - mb).powi(2);
            block_count += 1.0;
            block_diffs.push((ma - mb, mf));
            // The block means' variances and their degrees of freedom.
            let spread = |f: &dyn Fn(usize) -> f64, mean: f64| {
                members.iter().map(|&i| (f(i) - mean).powi(2)).sum::<f64>() / (mf - 1.0).max(1.0)
            };
            let (var_a, var_b, dof) = match (&ea.variance, &eb.variance) {
                (Some(x), Some(y)) => (
                    members.iter().map(|&i| x[i][c]).sum::<f64>() / (mf * mf),
                    members.iter().map(|&i| y[i][c]).sum::<f64>() / (mf * mf),
                    mf,
                ),
                _ if m > 1 => (spread(&va, ma) / mf, spread(&vb, mb) / mf, mf - 1.0),
                _ => continue,
            };
            // A floor for colour rounding, which differs between renderers without being
            // noise: Mitsuba's RGB round trip turns a sky of 0.2 into 0.19999988.
            let var = var_a + var_b + (ROUNDING * ma.abs().max(mb.abs())).powi(2);
            // Welch–Satterthwaite degrees of freedom.
            let nu = var * var / (var_a * var_a / dof + var_b * var_b / dof).max(1e-300);
            record(
                t_test(ma - mb, var.sqrt(), nu.max(1.0)),
                (k % bw, k / bw, c),
            );
        }
        let total: f64 = block_diffs.iter().map(|d| d.1).sum();
        let mean_diff = block_diffs.iter().map(|d| d.0 * d.1).sum::<f64>() / total;
        let spread = block_diffs
            .iter()
            .map(|d| d.1 * (d.0 - mean_diff).powi(2))
            .sum::<f64>()
            / total;
        let stderr = (spread / (block_diffs.len() as f64 - 1.0).max(1.0)).sqrt();
        // The whole image's mean difference against the blocks' spread: a small bias over the
        // whole image shows here long before it does in any one block.
        if block_diffs.len() > 2 {
            let dof = block_diffs.len() as f64 - 1.0;
            record(t_test(mean_diff, stderr, dof), (usize::MAX, usize::MAX, c));
        }
        let scale = mean_b.abs().max(1e-300);
        channels.push(ChannelReport {
            mean_a,
            mean_b,
            relative_difference: (mean_a - mean_b) / scale,
            relative_difference_stderr: stderr / scale,
            relative_rmse: mse.sqrt() / scale,
            relative_noise_rmse: noise.sqrt() / scale,
            relative_bias_rmse: (mse - noise).max(0.0).sqrt() / scale,
            block_relative_rmse: (block_sq / block_count.max(1.0)).sqrt() / scale,
        });
    }
    let family_p = 1.0 - (1.0 - smallest_p).powf(tests.max(1) as f64);
    Ok(Report {
        width: w,
        height: h,
        block,
        pixels_compared: pixels.len(),
        variance_from: if paired {
            "independent renders"
        } else {
            "pixel spread within blocks"
        },
        channels,
        tests,
        smallest_p,
        smallest_p_block: smallest_at,
        family_p,
        alpha,
        same_expectation: family_p >= alpha,
    })
}

/// A false-colour image of the difference: per pixel (A − B) over the local noise (with
/// independent renders) or over B's mean (without), averaged over channels, from blue
/// (A lower) through white to red (A higher), saturating at 4σ (or 20%).
pub fn difference_image(a: &Image, a2: Option<&Image>, b: &Image, b2: Option<&Image>) -> Image {
    let (ea, eb) = (estimate(a, a2), estimate(b, b2));
    let mean_b: f64 =
        eb.mean.iter().map(|p| p.average() as f64).sum::<f64>() / eb.mean.len() as f64;
    let mut out = Image::new(a.width, a.height);
    for (i, px) in out.pixels.iter_mut().enumerate() {
        let z = (0..3)
            .map(|c| {
                let d = ea.mean[i][c] as f64 - eb.mean[i][c] as f64;
                match (&ea.variance, &eb.variance) {
                    (Some(x), Some(y)) => d / (x[i][c] + y[i][c]).sqrt().max(1e-12) / 4.0,
                    _ => d / mean_b.max(1e-12) / 0.2,
                }
            })
            .sum::<f64>()
            / 3.0;
        *px = diverging(z as f32);
    }
    out
}

/// A diverging colour map for t in [−1, 1] (clamped): blue at −1, white at 0, red at 1.
pub fn diverging(t: f32) -> Rgb {
    let t = t.clamp(-1.0, 1.0);
    if t >= 0.0 {
        Rgb::new(1.0, 1.0 - t, 1.0 - t)
    } else {
        Rgb::new(1.0 + t, 1.0 + t, 1.0)
    }
}

pub fn to_markdown(r: &Report) -> String {
    let mut s = format!(
        "{}x{} pixels ({} compared), blocks of {}x{}, variance from {}\n\n| channel | mean A | mean B | A/B − 1 | ± | rel. RMSE | noise | bias | block RMSE |\n|---|---|---|---|---|---|---|---|---|\n",
        r.width, r.height, r.pixels_compared, r.block, r.block, r.variance_from
    );
    for (name, c) in ["red", "green", "blue"].iter().zip(&r.channels) {
        s += &format!(
            "| {name} | {:.5} | {:.5} | {:+.2}% | {:.2}% | {:.2}% | {:.2}% | {:.2}% | {:.2}% |\n",
            c.mean_a,
            c.mean_b,
            100.0 * c.relative_difference,
            100.0 * c.relative_difference_stderr,
            100.0 * c.relative_rmse,
            100.0 * c.relative_noise_rmse,
            100.0 * c.relative_bias_rmse,
            100.0 * c.block_relative_rmse
        );
    }
    s += &format!(
        "\nWelch t-tests per block and channel, and of each channel's mean: {} tests, smallest p = {:.3e} (block {:?}), Šidák family p = {:.4} at α = {}: {}\n",
        r.tests,
        r.smallest_p,
        r.smallest_p_block,
        r.family_p,
        r.alpha,
        if r.same_expectation {
            "same expectation (not rejected)"
        } else {
            "REJECTED: the images differ beyond their noise"
        }
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    /// A noisy render of a smooth image: per pixel the expectation times (1 + 0.2·N(0,1)).
    fn noisy(w: usize, h: usize, gain: f32, seed: u64) -> Image {
        let mut s = Sampler::for_pixel(seed, 0);
        let mut img = Image::new(w, h);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            let base = 0.2 + 0.6 * ((i % w) as f32 / w as f32);
            let mut g = || {
                // Box-Muller.
                let (u1, u2) = (s.next_1d().max(1e-7), s.next_1d());
                (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
            };
            *p = Rgb::new(
                base * (1.0 + 0.2 * g()),
                base * (1.0 + 0.2 * g()),
                base * (1.0 + 0.2 * g()),
            ) * gain;
        }
        img
    }

    #[test]
    fn equal_expectations_pass_and_a_five_percent_change_fails() {
        let (a, a2, b, b2) = (
            noisy(64, 64, 1.0, 1),
            noisy(64, 64, 1.0, 2),
            noisy(64, 64, 1.0, 3),
            noisy(64, 64, 1.0, 4),
        );
        let r = compare((&a, Some(&a2)), (&b, Some(&b2)), None, 8, 0.01).unwrap();
        assert!(r.same_expectation, "{}", to_markdown(&r));
        // The noise explains the RMSE: per pixel σ_rel = 0.2/√2 for each mean, √2 of that for
        // their difference, so about 0.2 of the mean over a pixel's mean.
        let c = &r.channels[0];
        assert!(c.relative_bias_rmse < 0.3 * c.relative_noise_rmse, "{c:?}");
        assert!(c.relative_difference.abs() < 4.0 * c.relative_difference_stderr);
        let (b5, b52) = (noisy(64, 64, 1.05, 3), noisy(64, 64, 1.05, 4));
        let r = compare((&a, Some(&a2)), (&b5, Some(&b52)), None, 8, 0.01).unwrap();
        assert!(!r.same_expectation, "{}", to_markdown(&r));
        assert!(
            (r.channels[1].relative_difference + 0.0476).abs() < 0.01,
            "{:?}",
            r.channels[1]
        );
        // Without second renders the within-block spread (which includes the image's ramp)
        // gives the variance: equal images still pass.
        let r = compare((&a, None), (&b, None), None, 8, 0.01).unwrap();
        assert!(r.same_expectation);
    }

    #[test]
    fn sizes_must_agree() {
        let err = compare(
            (&Image::new(4, 4), None),
            (&Image::new(4, 5), None),
            None,
            2,
            0.01,
        )
        .unwrap_err();
        assert!(
            err.contains("A is 4x4") && err.contains("B is 4x5"),
            "{err}"
        );
    }
}
