//! The ranges of scattering parameters lucent computes, shared by the scene format and
//! `lucent profile`, so both accept and refuse the same values with the same reasons. Outside
//! them the profiles' integrals and tables lose their scale (free paths below a nanometre
//! underflow the radial tables; an index of 10³⁰ makes every boundary a mirror, so walks never
//! leave), and no optical medium lies there.

use crate::error::show;

/// Largest coefficient in mm⁻¹: a free path of 1 nm, shorter than any medium's that scatters
/// light (a metal's absorption length is about 10 nm).
pub const MAX_SIGMA_PER_MM: f64 = 1e6;
/// Mean free paths and layer thicknesses, in mm: 1 nm to 1 km.
pub const MIN_LENGTH_MM: f64 = 1e-6;
pub const MAX_LENGTH_MM: f64 = 1e6;
/// Relative index of refraction: beyond the 2.4 of diamond and 2.9 of rutile either way.
pub const MIN_ETA: f64 = 0.25;
pub const MAX_ETA: f64 = 4.0;

/// `lo ≤ v ≤ hi`, with the bounds widened by f32's relative rounding, so that a scene's f32
/// value written as a bound (1e-6 rounds to 9.99999997e-7) is inside.
fn within(v: f64, lo: f64, hi: f64) -> bool {
    let slack = f32::EPSILON as f64;
    v.is_finite() && v >= lo * (1.0 - slack) && v <= hi * (1.0 + slack)
}

pub fn check_sigma_per_mm(v: f64) -> Result<(), String> {
    if within(v, 0.0, MAX_SIGMA_PER_MM) {
        Ok(())
    } else {
        Err(format!(
            "{} mm⁻¹ is outside [0, {MAX_SIGMA_PER_MM:e}] (a free path of at least 1 nm)",
            show(v)
        ))
    }
}

pub fn check_length_mm(v: f64, what: &str) -> Result<(), String> {
    if within(v, MIN_LENGTH_MM, MAX_LENGTH_MM) {
        Ok(())
    } else {
        Err(format!(
            "{what} {} mm is outside [{MIN_LENGTH_MM:e}, {MAX_LENGTH_MM:e}] mm",
            show(v)
        ))
    }
}

pub fn check_thickness_mm(v: f64) -> Result<(), String> {
    check_length_mm(v, "a thickness of")
}

pub fn check_eta(v: f64) -> Result<(), String> {
    if within(v, MIN_ETA, MAX_ETA) {
        Ok(())
    } else {
        Err(format!(
            "a relative index of {} is outside [{MIN_ETA}, {MAX_ETA}]",
            show(v)
        ))
    }
}

/// Henyey-Greenstein's mean cosine: |g| = 1 is a delta phase function, for which σs′ = σs(1 − g)
/// no longer defines σs.
pub fn check_g(v: f64) -> Result<(), String> {
    if v.abs() < 1.0 {
        Ok(())
    } else {
        Err(format!("g = {v} is outside (-1, 1)"))
    }
}
