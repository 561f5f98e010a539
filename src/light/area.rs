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
        let li = self.emitted(n, -wi, uv);
        let pdf = self.pdf_solid_angle(distance, wi, n);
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
