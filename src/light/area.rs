//! Diffuse area light: every triangle of an emissive object emits constant radiance from its
//! front side (or both sides). Points are sampled uniformly by area over the whole object.

use super::LightSample;
use crate::color::Rgb;
use crate::math::{Distribution1D, square_to_triangle_barycentric};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct AreaLight {
    pub radiance: Rgb,
    pub two_sided: bool,
    /// World-space vertices of each emitting triangle.
    triangles: Vec<[Vec3; 3]>,
    /// Front-facing unit normal of each triangle.
    normals: Vec<Vec3>,
    by_area: Distribution1D,
    area: f32,
    /// A radiance texture and each triangle's vertex UVs; `radiance` is then its mean.
    map: Option<(std::sync::Arc<crate::texture::Texture>, Vec<[Vec2; 3]>)>,
}

impl AreaLight {
    /// `triangles` with their front normals; zero-area triangles must already be removed.
    pub fn new(
        radiance: Rgb,
        two_sided: bool,
        triangles: Vec<[Vec3; 3]>,
        normals: Vec<Vec3>,
    ) -> Self {
        let areas: Vec<f64> = triangles
            .iter()
            .map(|[a, b, c]| 0.5 * (*b - *a).cross(*c - *a).length() as f64)
            .collect();
        let area = areas.iter().sum::<f64>() as f32;
        AreaLight {
            radiance,
            two_sided,
            by_area: Distribution1D::new(&areas),
            triangles,
            normals,
            area,
            map: None,
        }
    }

    /// Emits `texture`'s value at each point instead of a constant; `uvs` are the triangles'
    /// vertex UVs. The light's power (for choosing among lights) uses the texture's mean.
    pub fn with_radiance_map(
        mut self,
        texture: std::sync::Arc<crate::texture::Texture>,
        uvs: Vec<[Vec2; 3]>,
    ) -> Self {
        assert_eq!(uvs.len(), self.triangles.len());
        self.radiance = texture.mean();
        self.map = Some((texture, uvs));
        self
    }

    /// The radiance at a point of UV `uv`.
    #[inline]
    fn radiance_at(&self, uv: Vec2) -> Rgb {
        match &self.map {
            Some((t, _)) => t.eval(uv),
            None => self.radiance,
        }
    }

    pub fn area(&self) -> f32 {
        self.area
    }

    /// Radiance leaving a point of UV `uv` with front normal `n` in direction `w`.
    pub fn emitted(&self, n: Vec3, w: Vec3, uv: Vec2) -> Rgb {
        if self.two_sided || n.dot(w) > 0.0 {
            self.radiance_at(uv)
        } else {
            Rgb::BLACK
        }
    }

    /// Solid-angle density of sampling the point at `distance` along `wi` whose normal is
    /// `n_light`: (1/A)·d²/|cos θ_l|.
    pub fn pdf_solid_angle(&self, distance: f32, wi: Vec3, n_light: Vec3) -> f32 {
        let cos_l = n_light.dot(wi).abs();
        if cos_l == 0.0 || self.area == 0.0 {
            return 0.0;
        }
        distance * distance / (cos_l * self.area)
    }

    pub fn sample_li(&self, p: Vec3, u: Vec2) -> Option<LightSample> {
        let (i, _, ux) = self.by_area.sample_discrete(u.x);
        let (b1, b2) = square_to_triangle_barycentric(Vec2::new(ux, u.y));
        let [a, b, c] = self.triangles[i];
        let point = a * (1.0 - b1 - b2) + b * b1 + c * b2;
        let d = point - p;
        let dist2 = d.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let distance = dist2.sqrt();
        let wi = d / distance;
        let n = self.normals[i];
        let uv = match &self.map {
            Some((_, uvs)) => {
                let [ta, tb, tc] = uvs[i];
                ta * (1.0 - b1 - b2) + tb * b1 + tc * b2
            }
            None => Vec2::ZERO,
        };
        // The side and the density from d itself rather than from wi = d/|d|, so neither
        // waits for that division: the point faces p where n·d < 0 (`emitted`'s n·(−wi) > 0),
        // and `pdf_solid_angle`'s d²/(|cos θ_l| A) is |d|³/(|n·d| A).
        let n_dot_d = n.dot(d);
        let li = if self.two_sided || n_dot_d < 0.0 {
            self.radiance_at(uv)
        } else {
            Rgb::BLACK
        };
        let pdf = dist2 * distance / (n_dot_d.abs() * self.area);
        if li.is_black() || pdf == 0.0 || !pdf.is_finite() {
            return None;
        }
        Some(LightSample {
            li,
            wi,
            distance,
            pdf,
            is_delta: false,
            n_light: n,
        })
    }

    pub fn power(&self) -> f64 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        sides * std::f64::consts::PI * self.area as f64 * self.radiance.luminance() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A light sample carries the radiance `emitted` gives and the density `pdf_solid_angle`
    /// gives for its point and direction (the MIS weights of emitter hits use those), from
    /// points in front of the light, behind it and beside it, one- and two-sided.
    #[test]
    fn samples_carry_the_radiance_and_density_of_their_point() {
        let triangles = vec![
            [Vec3::ZERO, Vec3::X, Vec3::new(0.0, 0.0, 1.0)],
            [Vec3::X, Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 1.0)],
        ];
        let normals = vec![Vec3::NEG_Y; 2];
        let (mut front, mut back) = (0, 0);
        for two_sided in [false, true] {
            let light = AreaLight::new(
                Rgb::new(3.0, 2.0, 1.0),
                two_sided,
                triangles.clone(),
                normals.clone(),
            );
            for i in 0..2000u32 {
                let f = |k: u32| ((i.wrapping_mul(k) >> 7) % 1000) as f32 / 1000.0;
                let p = Vec3::new(
                    4.0 * f(2654435761) - 1.5,
                    4.0 * f(40503) - 2.0,
                    4.0 * f(9973) - 1.5,
                );
                let u = Vec2::new(f(69069) + 0.0005, f(1103515245) + 0.0005);
                let Some(s) = light.sample_li(p, u) else {
                    // Only a point in the light's plane, or one that sees the back of a
                    // one-sided light, gets nothing.
                    assert!(p.y == 0.0 || (!two_sided && p.y > 0.0), "{p}");
                    back += 1;
                    continue;
                };
                front += 1;
                let expected_pdf = light.pdf_solid_angle(s.distance, s.wi, s.n_light);
                assert!(
                    (s.pdf - expected_pdf).abs() <= 1e-5 * expected_pdf,
                    "{} vs {expected_pdf}",
                    s.pdf
                );
                assert_eq!(s.li, light.emitted(s.n_light, -s.wi, Vec2::ZERO));
            }
        }
        assert!(front > 2000 && back > 200, "{front} {back}");
    }
}
