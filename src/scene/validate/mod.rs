//! Validation of a parsed scene: every value the types alone do not rule out, checked field by
//! field before anything is built, each error naming the field and the fix. Products and
//! normalizations are checked too, not only each number: a direction must normalize, and a
//! light's value times its scale must stay finite.

use super::desc::*;
use crate::error::{Error, Result, show};
use std::path::Path;

mod material;

/// Field-by-field checks, each error naming the field and the fix.
pub(super) struct Check<'a> {
    pub(super) file: &'a Path,
}

impl Check<'_> {
    pub(super) fn fail(&self, place: &str, problem: String, fix: &str) -> Error {
        Error::input(self.file, format!("field `{place}`"), problem, fix)
    }

    pub(super) fn finite(&self, place: &str, v: f32) -> Result<()> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.fail(
                place,
                format!(
                    "{} is not a finite number (scene values are f32: beyond 3.4e38 they overflow)",
                    show(v)
                ),
                "give a finite number",
            ))
        }
    }

    pub(super) fn finite3(&self, place: &str, v: [f32; 3]) -> Result<()> {
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{place}[{i}]"), *x)?;
        }
        Ok(())
    }

    pub(super) fn positive(&self, place: &str, v: f32, fix: &str) -> Result<()> {
        self.finite(place, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.fail(place, format!("{v} must be greater than zero"), fix))
        }
    }

    pub(super) fn non_negative3(&self, place: &str, v: [f32; 3], fix: &str) -> Result<()> {
        self.finite3(place, v)?;
        for (i, x) in v.iter().enumerate() {
            if *x < 0.0 {
                return Err(self.fail(&format!("{place}[{i}]"), format!("{x} is negative"), fix));
            }
        }
        Ok(())
    }

    pub(super) fn unit3(&self, place: &str, v: [f32; 3]) -> Result<()> {
        let fix = "a reflectance is a fraction: give each channel in [0, 1]";
        self.non_negative3(place, v, fix)?;
        for (i, x) in v.iter().enumerate() {
            if *x > 1.0 {
                return Err(self.fail(
                    &format!("{place}[{i}]"),
                    format!("{x} is above 1, which creates energy"),
                    fix,
                ));
            }
        }
        Ok(())
    }

    /// A vector that normalizes in f32: its squared length must be a normal number, or the
    /// normalization divides by zero (a vector of 1e-45 passes every per-number check).
    pub(super) fn direction(&self, place: &str, v: [f32; 3]) -> Result<()> {
        self.finite3(place, v)?;
        let length_squared = glam::Vec3::from(v).length_squared();
        if !(length_squared >= f32::MIN_POSITIVE && length_squared.is_finite()) {
            return Err(self.fail(
                place,
                format!("the vector {v:?} is too short or too long to give a direction"),
                "give a direction whose length is between 1e-19 and 1e19",
            ));
        }
        Ok(())
    }

    /// A light quantity: non-negative, and at most [`MAX_LIGHT`] after its `scale`.
    pub(super) fn light3(&self, place: &str, v: [f32; 3], scale: f32) -> Result<()> {
        self.non_negative3(place, v, "light quantities cannot be negative")?;
        for (i, x) in v.iter().enumerate() {
            let scaled = *x as f64 * scale as f64;
            if scaled > MAX_LIGHT as f64 {
                return Err(self.fail(
                    &format!("{place}[{i}]"),
                    format!("{scaled:e} (with its scale) is above {MAX_LIGHT:e}"),
                    "scale the scene's light down: images are linear, so only the exposure changes",
                ));
            }
        }
        Ok(())
    }

    /// A scattering parameter in one of the computable ranges of [`crate::profile::limits`].
    pub(super) fn limit(
        &self,
        place: &str,
        v: f32,
        check: fn(f64) -> std::result::Result<(), String>,
    ) -> Result<()> {
        check(v as f64).map_err(|e| self.fail(place, e, "give a value in that range"))
    }

    pub(super) fn limit3(
        &self,
        place: &str,
        v: [f32; 3],
        check: fn(f64) -> std::result::Result<(), String>,
    ) -> Result<()> {
        for (i, x) in v.iter().enumerate() {
            self.limit(&format!("{place}[{i}]"), *x, check)?;
        }
        Ok(())
    }
}

/// The largest radiance, intensity or irradiance a light may have (times its scale): f32 holds
/// 3.4e38, and a path multiplies the light's value by BSDF values and inverse pdfs that reach
/// 1e4 each in hard cases, so 1e30 leaves that headroom.
pub const MAX_LIGHT: f32 = 1e30;

/// The most scattering events on a path: with roulette off, `max_depth` alone bounds a path's
/// cost, and 10⁴ bounces reach the converged albedo of any surface below 0.999.
pub const MAX_DEPTH: u32 = 10_000;

impl SceneDesc {
    /// Parses TOML; syntax, unknown fields and wrong types are reported with line and column.
    pub fn parse(text: &str, file: &Path) -> Result<SceneDesc> {
        let (text, maps) = super::textures::extract_references(text);
        let text = text.as_str();
        let mut desc: SceneDesc = toml::from_str(text).map_err(|e| {
            let place = match e.span() {
                Some(span) => {
                    let before = &text[..span.start.min(text.len())];
                    let line = before.matches('\n').count() + 1;
                    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                    format!("line {line}, column {column}")
                }
                None => "document".to_string(),
            };
            Error::input(
                file,
                place,
                e.message().trim().replace('\n', " "),
                "correct the TOML there (the format is documented in scenes/README.md)",
            )
        })?;
        desc.maps = maps;
        desc.validate(file)?;
        Ok(desc)
    }

    /// Checks every value that the types alone do not rule out.
    pub fn validate(&self, file: &Path) -> Result<()> {
        let c = Check { file };
        if !(self.scale_mm_per_unit.is_finite() && self.scale_mm_per_unit > 0.0) {
            return Err(c.fail(
                "scale_mm_per_unit",
                format!(
                    "{} must be a finite number above zero",
                    self.scale_mm_per_unit
                ),
                "state how many millimetres one scene unit is, e.g. 10.0",
            ));
        }
        let cam = &self.camera;
        c.finite3("camera.position", cam.position)?;
        c.finite3("camera.target", cam.target)?;
        c.direction("camera.up", cam.up)?;
        c.finite("camera.fov_deg", cam.fov_deg)?;
        if !(cam.fov_deg > 0.0 && cam.fov_deg < 180.0) {
            return Err(c.fail(
                "camera.fov_deg",
                format!("{} is outside (0, 180)", cam.fov_deg),
                "give a vertical field of view between 0 and 180 degrees",
            ));
        }
        let view = glam::Vec3::from(cam.target) - glam::Vec3::from(cam.position);
        if view.length_squared() < f32::MIN_POSITIVE || !view.is_finite() {
            return Err(c.fail(
                "camera.target",
                "the target is at (or rounds to) the position, or too far from it".into(),
                "move the target away from the camera position",
            ));
        }
        if view
            .normalize()
            .cross(glam::Vec3::from(cam.up).normalize())
            .length()
            < 1e-4
        {
            return Err(c.fail(
                "camera.up",
                "up is parallel to the viewing direction".into(),
                "choose an up vector that is not along target - position",
            ));
        }
        let film = &self.film;
        if film.width == 0 || film.height == 0 {
            return Err(c.fail(
                "film",
                format!("the film is {}x{} pixels", film.width, film.height),
                "give a width and height of at least 1 pixel",
            ));
        }
        if film.width > 1 << 15 || film.height > 1 << 15 {
            return Err(c.fail(
                "film",
                format!("the film is {}x{} pixels", film.width, film.height),
                "keep width and height at most 32768",
            ));
        }
        if film.spp == 0 {
            return Err(c.fail(
                "film.spp",
                "0 samples per pixel renders nothing".into(),
                "give at least 1 sample per pixel",
            ));
        }
        c.finite("film.exposure", film.exposure)?;
        if self.integrator.max_depth == 0 || self.integrator.max_depth > MAX_DEPTH {
            return Err(c.fail(
                "integrator.max_depth",
                format!("{} is outside 1..={MAX_DEPTH}", self.integrator.max_depth),
                "give max_depth between 1 and 10000 scattering events",
            ));
        }
        for (name, m) in &self.materials {
            m.validate(&c, &format!("materials.{name}"))?;
        }
        super::textures::validate(self, file)?;
        for (i, o) in self.objects.iter().enumerate() {
            let place = |f: &str| format!("objects[{i}].{f}");
            if !self.materials.contains_key(&o.material) {
                let known: Vec<&str> = self.materials.keys().map(String::as_str).collect();
                return Err(c.fail(
                    &place("material"),
                    format!("no material is named `{}`", o.material),
                    &format!(
                        "use one of [{}] or define [materials.{}]",
                        known.join(", "),
                        o.material
                    ),
                ));
            }
            match (o.shape, &o.file) {
                (ShapeKind::Mesh, None) => {
                    return Err(c.fail(
                        &place("file"),
                        "a mesh object needs a file".into(),
                        "add file = \"path/to/mesh.obj\"",
                    ));
                }
                (ShapeKind::Mesh, Some(_)) => {}
                (_, Some(_)) => {
                    return Err(c.fail(
                        &place("file"),
                        "only shape = \"mesh\" reads a file".into(),
                        "remove `file` or set shape = \"mesh\"",
                    ));
                }
                (_, None) => {}
            }
            if o.subdivisions.is_some() && o.shape != ShapeKind::Sphere {
                return Err(c.fail(
                    &place("subdivisions"),
                    "only spheres are subdivided".into(),
                    "remove `subdivisions`",
                ));
            }
            if o.subdivisions.is_some_and(|s| s > 9) {
                return Err(c.fail(
                    &place("subdivisions"),
                    "more than 9 levels is over 5 million triangles".into(),
                    "use at most 9 subdivisions",
                ));
            }
            c.finite3(&place("translate"), o.translate)?;
            c.finite3(&place("rotate_deg"), o.rotate_deg)?;
            let s = o.scale.to_array();
            c.finite3(&place("scale"), s)?;
            if s.contains(&0.0) {
                return Err(c.fail(
                    &place("scale"),
                    "a zero scale flattens the object".into(),
                    "give non-zero scale factors",
                ));
            }
            let max = super::build::MAX_COORDINATE;
            let outside = |v: &[f32; 3], lo: f32| v.iter().any(|x| x.abs() > max || (x.abs() < lo));
            if outside(&o.translate, 0.0) || outside(&s, 1.0 / max) {
                return Err(c.fail(
                    &place("scale"),
                    format!(
                        "scale {s:?} or translate {:?} is beyond the {max:e} scene units (or a scale below {:e}) that f32 geometry can intersect",
                        o.translate,
                        1.0 / max
                    ),
                    "keep scale factors within [1e-12, 1e12] and translations within 1e12 (scale_mm_per_unit keeps the physical size)",
                ));
            }
        }
        let mut environments = 0;
        for (i, l) in self.lights.iter().enumerate() {
            let place = |f: &str| format!("lights[{i}].{f}");
            match l {
                LightDesc::Point {
                    position,
                    intensity,
                } => {
                    c.finite3(&place("position"), *position)?;
                    c.light3(&place("intensity"), *intensity, 1.0)?;
                }
                LightDesc::Directional {
                    direction,
                    irradiance,
                } => {
                    c.direction(&place("direction"), *direction)?;
                    c.light3(&place("irradiance"), *irradiance, 1.0)?;
                }
                LightDesc::Spot {
                    position,
                    target,
                    intensity,
                    cone_deg,
                    falloff_start_deg,
                } => {
                    c.finite3(&place("position"), *position)?;
                    c.finite3(&place("target"), *target)?;
                    let axis = glam::Vec3::from(*target) - glam::Vec3::from(*position);
                    if axis.length_squared() < f32::MIN_POSITIVE || !axis.is_finite() {
                        return Err(c.fail(
                            &place("target"),
                            "the target is at (or rounds to) the position, or too far from it"
                                .into(),
                            "aim the spot at a different point",
                        ));
                    }
                    c.light3(&place("intensity"), *intensity, 1.0)?;
                    c.finite(&place("cone_deg"), *cone_deg)?;
                    if !(*cone_deg > 0.0 && *cone_deg <= 90.0) {
                        return Err(c.fail(
                            &place("cone_deg"),
                            format!("{cone_deg} is outside (0, 90]"),
                            "give the cone's half-angle in degrees",
                        ));
                    }
                    if let Some(f) = falloff_start_deg {
                        c.finite(&place("falloff_start_deg"), *f)?;
                        if !(*f >= 0.0 && f <= cone_deg) {
                            return Err(c.fail(
                                &place("falloff_start_deg"),
                                format!("{f} is outside [0, cone_deg]"),
                                "start the falloff inside the cone",
                            ));
                        }
                    }
                }
                LightDesc::Environment {
                    radiance,
                    map,
                    scale,
                    rotate_y_deg,
                } => {
                    environments += 1;
                    match (radiance, map) {
                        (Some(r), None) => c.light3(&place("radiance"), *r, *scale)?,
                        (None, Some(_)) => {}
                        _ => {
                            return Err(c.fail(
                                &place("radiance"),
                                "an environment needs exactly one of `radiance` and `map`".into(),
                                "give either a constant radiance or an EXR map",
                            ));
                        }
                    }
                    c.finite(&place("scale"), *scale)?;
                    if *scale < 0.0 {
                        return Err(c.fail(
                            &place("scale"),
                            format!("{scale} is negative"),
                            "give a non-negative scale",
                        ));
                    }
                    c.finite(&place("rotate_y_deg"), *rotate_y_deg)?;
                }
            }
        }
        if environments > 1 {
            return Err(c.fail(
                "lights",
                format!("{environments} environment lights"),
                "keep one environment light",
            ));
        }
        Ok(())
    }
}
