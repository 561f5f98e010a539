//! Textures in the scene format: the `[textures.NAME]` tables, and the material parameters
//! that name one instead of giving a number (`albedo = "NAME"`).
//!
//! A texture reference is a string where a number is expected. The parser finds those first
//! (with their byte spans), records them in [`SceneDesc::maps`], and puts a placeholder number
//! in their place, so the rest of the format stays plain numbers and TOML errors keep their
//! line numbers. Each reference is then checked against its texture's range with the same
//! rules as a number in that field.

use super::desc::{MaterialDesc, SceneDesc};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::texture::Wrap;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Per material, the fields given as textures: field name to texture name.
pub type MaterialMaps = BTreeMap<String, BTreeMap<String, String>>;

/// Whether a parameter is a colour (three channels) or one number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FieldKind {
    Colour,
    Scalar,
}

/// The parameters that may be textures, by material type.
pub fn texturable(material_type: &str, field: &str) -> Option<FieldKind> {
    use FieldKind::*;
    Some(match (material_type, field) {
        ("lambert", "albedo") | ("oren-nayar", "albedo") | ("cook-torrance", "albedo") => Colour,
        ("mirror", "reflectance") | ("conductor", "reflectance") | ("schlick", "c") => Colour,
        ("emitter", "radiance") => Colour,
        ("translucent", "reflectance" | "mfp_mm" | "sigma_a" | "sigma_s_prime") => Colour,
        (
            "oren-nayar" | "cook-torrance" | "schlick" | "dielectric" | "conductor" | "ggx"
            | "translucent",
            "alpha",
        ) => Scalar,
        _ => return None,
    })
}

/// A number in the field's valid range, standing in for a texture until it is bound.
fn placeholder(field: &str, kind: FieldKind) -> &'static str {
    match (kind, field) {
        (FieldKind::Scalar, _) => "0.5",
        (_, "radiance" | "mfp_mm" | "sigma_a" | "sigma_s_prime") => "[1.0, 1.0, 1.0]",
        _ => "[0.5, 0.5, 0.5]",
    }
}

/// Finds the texture references among the material parameters of `text`: returns the text
/// with placeholders in their place, and the references. Text that does not parse is returned
/// unchanged, for the real parse to report.
pub fn extract_references(text: &str) -> (String, MaterialMaps) {
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default)]
        materials: BTreeMap<String, BTreeMap<String, toml::Spanned<toml::Value>>>,
    }
    let Ok(probe) = toml::from_str::<Probe>(text) else {
        return (text.to_string(), MaterialMaps::new());
    };
    let mut maps = MaterialMaps::new();
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for (material, fields) in &probe.materials {
        let Some(kind) = fields.get("type").and_then(|t| t.get_ref().as_str()) else {
            continue;
        };
        for (field, value) in fields {
            let (Some(name), Some(field_kind)) =
                (value.get_ref().as_str(), texturable(kind, field))
            else {
                continue;
            };
            maps.entry(material.clone())
                .or_default()
                .insert(field.clone(), name.to_string());
            let span = value.span();
            // Keep the line count, so later errors name the lines the user wrote.
            let newlines = text[span.clone()].matches('\n').count();
            edits.push((
                span,
                format!(
                    "{}{}",
                    placeholder(field, field_kind),
                    "\n".repeat(newlines)
                ),
            ));
        }
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (range, with) in edits {
        out.replace_range(range, &with);
    }
    (out, maps)
}

/// A value in a texture table: one number or a colour.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
pub enum TextureValue {
    Scalar(f32),
    Colour([f32; 3]),
}

impl TextureValue {
    pub fn rgb(self) -> Rgb {
        match self {
            TextureValue::Scalar(v) => Rgb::splat(v),
            TextureValue::Colour(c) => Rgb::from_array(c),
        }
    }
    fn is_colour(self) -> bool {
        matches!(self, TextureValue::Colour(c) if !(c[0] == c[1] && c[1] == c[2]))
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TextureType {
    Constant,
    Image,
    Checkerboard,
    Noise,
    Marble,
}

/// How a PNG's 8- or 16-bit values are read.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ColourSpace {
    Srgb,
    Linear,
}

/// One channel of an image for a scalar parameter.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum ChannelPick {
    R,
    G,
    B,
    A,
}

/// A `[textures.NAME]` table. Which fields apply depends on `type` (scenes/README.md).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureDesc {
    #[serde(rename = "type")]
    pub kind: TextureType,
    /// constant
    #[serde(default)]
    pub value: Option<TextureValue>,
    /// image: a PNG or EXR file, relative to the scene file.
    #[serde(default)]
    pub file: Option<String>,
    /// image (PNG): sRGB-decoded for colour parameters and linear for scalar ones by default.
    #[serde(default)]
    pub colorspace: Option<ColourSpace>,
    /// image: the channel a scalar parameter reads from a multi-channel image.
    #[serde(default)]
    pub channel: Option<ChannelPick>,
    #[serde(default)]
    pub wrap: Wrap,
    /// checkerboard
    #[serde(default)]
    pub even: Option<TextureValue>,
    #[serde(default)]
    pub odd: Option<TextureValue>,
    /// noise: the values at noise 0 and 1.
    #[serde(default)]
    pub low: Option<TextureValue>,
    #[serde(default)]
    pub high: Option<TextureValue>,
    /// marble
    #[serde(default)]
    pub base: Option<TextureValue>,
    #[serde(default)]
    pub vein: Option<TextureValue>,
    /// noise: features per UV unit; marble: veins per UV unit.
    #[serde(default)]
    pub frequency: Option<f32>,
    #[serde(default)]
    pub turbulence: Option<f32>,
    #[serde(default)]
    pub sharpness: Option<f32>,
    #[serde(default)]
    pub octaves: Option<u32>,
    #[serde(default)]
    pub seed: u32,
    /// image: a factor on every texel (an 8-bit data map of lengths stores value / scale).
    #[serde(default)]
    pub scale: Option<f32>,
    /// st = uv · uv_scale + uv_offset.
    #[serde(default = "default_uv_scale")]
    pub uv_scale: [f32; 2],
    #[serde(default)]
    pub uv_offset: [f32; 2],
}

fn default_uv_scale() -> [f32; 2] {
    [1.0, 1.0]
}

impl TextureDesc {
    /// The fields each type takes (besides type, scale, offset), for the "does not apply" check.
    fn given_fields(&self) -> Vec<&'static str> {
        let mut f = Vec::new();
        let mut add = |present: bool, name: &'static str| {
            if present {
                f.push(name)
            }
        };
        add(self.value.is_some(), "value");
        add(self.file.is_some(), "file");
        add(self.colorspace.is_some(), "colorspace");
        add(self.channel.is_some(), "channel");
        add(self.wrap != Wrap::Repeat, "wrap");
        add(self.even.is_some(), "even");
        add(self.odd.is_some(), "odd");
        add(self.low.is_some(), "low");
        add(self.high.is_some(), "high");
        add(self.base.is_some(), "base");
        add(self.vein.is_some(), "vein");
        add(self.frequency.is_some(), "frequency");
        add(self.turbulence.is_some(), "turbulence");
        add(self.sharpness.is_some(), "sharpness");
        add(self.octaves.is_some(), "octaves");
        add(self.seed != 0, "seed");
        add(self.scale.is_some(), "scale");
        f
    }

    fn allowed_fields(&self) -> (&'static [&'static str], &'static [&'static str]) {
        // (required, optional)
        match self.kind {
            TextureType::Constant => (&["value"], &[]),
            TextureType::Image => (&["file"], &["colorspace", "channel", "wrap", "scale"]),
            TextureType::Checkerboard => (&["even", "odd"], &[]),
            TextureType::Noise => (&["low", "high"], &["frequency", "octaves", "seed"]),
            TextureType::Marble => (
                &["base", "vein"],
                &["frequency", "turbulence", "sharpness", "octaves", "seed"],
            ),
        }
    }

    /// The values the texture blends, for the colour-or-scalar check.
    fn values(&self) -> Vec<TextureValue> {
        [
            self.value, self.even, self.odd, self.low, self.high, self.base, self.vein,
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// Checks the texture tables and every reference to them.
pub fn validate(desc: &SceneDesc, file: &Path) -> Result<()> {
    let fail = |place: String, problem: String, fix: &str| {
        Error::input(file, format!("field `{place}`"), problem, fix)
    };
    for (name, t) in &desc.textures {
        let place = |f: &str| format!("textures.{name}.{f}");
        let (required, optional) = t.allowed_fields();
        for f in t.given_fields() {
            if !required.contains(&f) && !optional.contains(&f) {
                return Err(fail(
                    place(f),
                    format!("`{f}` does not apply to a {:?} texture", t.kind).to_lowercase(),
                    "remove it (scenes/README.md lists each texture type's fields)",
                ));
            }
        }
        let given = t.given_fields();
        for f in required {
            if !given.contains(f) {
                return Err(fail(
                    place(f),
                    format!("a {:?} texture needs `{f}`", t.kind).to_lowercase(),
                    "add it (scenes/README.md)",
                ));
            }
        }
        for v in t.values() {
            if !v.rgb().is_finite() {
                return Err(fail(
                    place("value"),
                    "a value is not finite".into(),
                    "give finite numbers",
                ));
            }
        }
        for (f, v) in [
            ("frequency", t.frequency),
            ("turbulence", t.turbulence),
            ("sharpness", t.sharpness),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v >= 0.0 && v <= 1e6)
            {
                return Err(fail(
                    place(f),
                    format!("{v} is not a number in [0, 1e6]"),
                    "give a finite non-negative number",
                ));
            }
        }
        if t.octaves.is_some_and(|o| o == 0 || o > 16) {
            return Err(fail(
                place("octaves"),
                "octaves must be 1 to 16".into(),
                "give 1 to 16 octaves",
            ));
        }
        if let Some(v) = t.scale
            && !(v.is_finite() && v > 0.0 && v <= 1e6)
        {
            return Err(fail(
                place("scale"),
                format!("{v} is not a factor in (0, 1e6]"),
                "give a finite positive factor",
            ));
        }
        for (f, v) in [("uv_scale", t.uv_scale), ("uv_offset", t.uv_offset)] {
            if !v.iter().all(|x| x.is_finite() && x.abs() <= 1e6) {
                return Err(fail(
                    place(f),
                    format!("{v:?} is not finite or beyond 1e6"),
                    "give two finite numbers",
                ));
            }
        }
    }
    for (material, fields) in &desc.maps {
        for (field, texture) in fields {
            let place = format!("materials.{material}.{field}");
            let Some(t) = desc.textures.get(texture) else {
                return Err(fail(
                    place,
                    format!("no texture is named `{texture}`"),
                    &format!("define [textures.{texture}], or give a number"),
                ));
            };
            let kind = desc
                .materials
                .get(material)
                .and_then(|m| texturable(m.type_name(), field));
            if kind == Some(FieldKind::Scalar) && t.values().iter().any(|v| v.is_colour()) {
                return Err(fail(
                    place,
                    format!("texture `{texture}` holds colours, and `{field}` takes one number"),
                    "give the texture single numbers (or grey colours)",
                ));
            }
        }
    }
    Ok(())
}

impl MaterialDesc {
    /// The `type` name of the material, as the scene file spells it.
    pub fn type_name(&self) -> &'static str {
        match self {
            MaterialDesc::Lambert { .. } => "lambert",
            MaterialDesc::Mirror { .. } => "mirror",
            MaterialDesc::Dielectric { .. } => "dielectric",
            MaterialDesc::Conductor { .. } => "conductor",
            MaterialDesc::Ggx { .. } => "ggx",
            MaterialDesc::OrenNayar { .. } => "oren-nayar",
            MaterialDesc::CookTorrance { .. } => "cook-torrance",
            MaterialDesc::Schlick { .. } => "schlick",
            MaterialDesc::Translucent { .. } => "translucent",
            MaterialDesc::Emitter { .. } => "emitter",
        }
    }

    /// Sets a texturable parameter to a value (a scalar reads `v.r`); false for a field the
    /// material does not have.
    pub fn set_param(&mut self, field: &str, v: Rgb) -> bool {
        let c = v.to_array();
        match (self, field) {
            (MaterialDesc::Lambert { albedo }, "albedo")
            | (MaterialDesc::OrenNayar { albedo, .. }, "albedo")
            | (MaterialDesc::CookTorrance { albedo, .. }, "albedo")
            | (
                MaterialDesc::Mirror {
                    reflectance: albedo,
                },
                "reflectance",
            )
            | (MaterialDesc::Schlick { c: albedo, .. }, "c")
            | (
                MaterialDesc::Emitter {
                    radiance: albedo, ..
                },
                "radiance",
            ) => *albedo = c,
            (MaterialDesc::Conductor { reflectance, .. }, "reflectance") => *reflectance = Some(c),
            (MaterialDesc::Translucent { reflectance, .. }, "reflectance") => {
                *reflectance = Some(c)
            }
            (MaterialDesc::Translucent { mfp_mm, .. }, "mfp_mm") => *mfp_mm = Some(c),
            (MaterialDesc::Translucent { sigma_a, .. }, "sigma_a") => *sigma_a = Some(c),
            (MaterialDesc::Translucent { sigma_s_prime, .. }, "sigma_s_prime") => {
                *sigma_s_prime = Some(c)
            }
            (
                MaterialDesc::OrenNayar { alpha, .. }
                | MaterialDesc::CookTorrance { alpha, .. }
                | MaterialDesc::Schlick { alpha, .. }
                | MaterialDesc::Dielectric { alpha, .. }
                | MaterialDesc::Conductor { alpha, .. }
                | MaterialDesc::Ggx { alpha, .. }
                | MaterialDesc::Translucent { alpha, .. },
                "alpha",
            ) => *alpha = v.r,
            _ => return false,
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_are_replaced_in_place_and_recorded() {
        let text = "[materials.a]\ntype = \"lambert\"\nalbedo = \"checks\"\n\n[materials.b]\ntype = \"dielectric\"\nior = \"x\"\n";
        let (out, maps) = extract_references(text);
        assert_eq!(maps["a"]["albedo"], "checks");
        // `ior` is not texturable: left for the parse to refuse on its own line.
        assert!(!maps.contains_key("b"));
        assert!(out.contains("albedo = [0.5, 0.5, 0.5]"));
        assert!(out.contains("ior = \"x\""));
        assert_eq!(out.lines().count(), text.lines().count());
    }
}
