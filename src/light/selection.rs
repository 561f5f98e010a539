//! The probabilities with which a shading point chooses one light to sample.
//!
//! Lights at infinity (environment, directional) and lights in the scene are not compared by
//! power: an infinite light's power is measured over a disk of the scene's bounding radius
//! (pbrt-v3 section 12.4), so it grows with the size of the scene (a large floor) while what
//! it delivers to a point does not. Instead, as pbrt-v4's BVH light sampler does (section
//! 12.6.3: each infinite light with probability 1/(n_infinite + 1), the bounded lights
//! together with the rest), every light at infinity counts as one choice and all bounded lights
//! together as one more. Within each group, half the probability follows power and half is
//! uniform: power alone starves small lights, giving them fireflies; the uniform half keeps
//! every light of a group at least 1/(2N) of the group's share.

use super::Light;
use crate::math::Distribution1D;

/// One weight per light, summing to 1 (the lights' order).
pub fn selection_weights(lights: &[Light], scene_radius: f32) -> Vec<f64> {
    let at_infinity: Vec<bool> = lights.iter().map(Light::is_at_infinity).collect();
    let n_infinite = at_infinity.iter().filter(|&&a| a).count();
    let n_bounded = lights.len() - n_infinite;
    // The infinite lights' group holds one share per light, the bounded group one share.
    let shares = n_infinite + n_bounded.min(1);
    let group_share = |infinite: bool| {
        if infinite {
            n_infinite as f64 / shares as f64
        } else {
            1.0 / shares as f64
        }
    };
    let powers: Vec<f64> = lights
        .iter()
        .map(|l| {
            let p = l.power(scene_radius);
            if p.is_finite() { p.max(0.0) } else { 0.0 }
        })
        .collect();
    let mut weights = vec![0.0; lights.len()];
    for infinite in [true, false] {
        let members: Vec<usize> = (0..lights.len())
            .filter(|&i| at_infinity[i] == infinite)
            .collect();
        if members.is_empty() {
            continue;
        }
        let n = members.len() as f64;
        let total: f64 = members.iter().map(|&i| powers[i]).sum();
        for &i in &members {
            let within = if total > 0.0 {
                0.5 / n + 0.5 * powers[i] / total
            } else {
                1.0 / n
            };
            weights[i] = group_share(infinite) * within;
        }
    }
    weights
}

/// The light-choice distribution over `lights`.
pub fn selection(lights: &[Light], scene_radius: f32) -> Distribution1D {
    Distribution1D::new(&selection_weights(lights, scene_radius))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;
    use crate::light::{DirectionalLight, EnvironmentLight, PointLight, environment::Emission};
    use glam::Vec3;

    fn point(intensity: f32) -> Light {
        Light::Point(PointLight {
            position: Vec3::ZERO,
            intensity: Rgb::splat(intensity),
        })
    }
    fn sky(radiance: f32) -> Light {
        Light::Environment(EnvironmentLight {
            emission: Emission::Constant(Rgb::splat(radiance)),
            scale: 1.0,
            rotation: 0.0,
        })
    }
    fn sun() -> Light {
        Light::Directional(DirectionalLight {
            direction: -Vec3::Y,
            irradiance: Rgb::splat(3.0),
        })
    }

    #[test]
    fn a_sky_and_a_lamp_get_half_each_whatever_the_scene_size() {
        for radius in [1.0, 30.0, 1e6] {
            let w = selection_weights(&[sky(0.2), point(5.0)], radius);
            assert_eq!(w, vec![0.5, 0.5], "radius {radius}");
        }
    }

    #[test]
    fn within_a_group_half_follows_power_and_half_is_uniform() {
        // Point powers 4π·I: 1 and 3 of 4 parts.
        let w = selection_weights(&[point(1.0), point(3.0)], 10.0);
        let expect = [0.5 / 2.0 + 0.5 * 0.25, 0.5 / 2.0 + 0.5 * 0.75];
        for (a, b) in w.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{w:?}");
        }
        // Two lights at infinity and two bounded ones: 1/3 each infinite light's share,
        // the bounded pair splits the last third by the same rule.
        let w = selection_weights(&[sky(1.0), point(1.0), sun(), point(3.0)], 10.0);
        assert!((w[1] - expect[0] / 3.0).abs() < 1e-12 && (w[3] - expect[1] / 3.0).abs() < 1e-12);
        assert!((w[0] + w[2] - 2.0 / 3.0).abs() < 1e-12, "{w:?}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn dark_groups_fall_back_to_uniform() {
        let w = selection_weights(&[point(0.0), point(0.0), sky(0.0)], 10.0);
        assert!((w[0] - 0.25).abs() < 1e-12 && (w[1] - 0.25).abs() < 1e-12);
        assert!((w[2] - 0.5).abs() < 1e-12, "{w:?}");
        assert!(selection_weights(&[], 1.0).is_empty());
    }
}
