//! Loading the textures a scene's materials name, and binding them to each material: the
//! BSDF's parameters, an emitter's radiance, a translucent medium's maps. Constant textures are
//! folded into the material's numbers, so they cost nothing per sample.

use super::desc::MaterialDesc;
use super::desc::SceneDesc;
use super::textures::{
    ChannelPick, ColourSpace, FieldKind, TextureDesc, TextureType, TextureValue, texturable,
};
use crate::bssrdf::maps::MediumParams;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::texture::surface::{SurfaceMaps, SurfaceSlot};
use crate::texture::{Checkerboard, ImageMap, Marble, Noise, Texture, TextureKind};
use glam::Vec2;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Loads each texture once per file and use, and shares it between materials.
pub struct TextureLoader<'a> {
    desc: &'a SceneDesc,
    scene_path: &'a Path,
    base: PathBuf,
    raw: HashMap<PathBuf, Arc<crate::texture::image::RawImage>>,
    built: HashMap<(String, FieldKind), Arc<Texture>>,
    /// Every image file read (the scene's inputs, which no output may overwrite).
    pub files: Vec<PathBuf>,
}

impl<'a> TextureLoader<'a> {
    pub fn new(desc: &'a SceneDesc, scene_path: &'a Path) -> Self {
        TextureLoader {
            desc,
            scene_path,
            base: scene_path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            raw: HashMap::new(),
            built: HashMap::new(),
            files: Vec::new(),
        }
    }

    /// The texture bound to `material.field`, checked against the field's rules at its lowest
    /// and highest values.
    pub fn bound(&mut self, material: &str, field: &str) -> Result<Option<Arc<Texture>>> {
        let Some(name) = self.desc.maps.get(material).and_then(|f| f.get(field)) else {
            return Ok(None);
        };
        let m = &self.desc.materials[material];
        let kind = texturable(m.type_name(), field).unwrap_or(FieldKind::Colour);
        let texture = self.texture(name, kind, material)?;
        let source = match &self.desc.textures[name].file {
            Some(f) => format!("texture `{name}` (file {f})"),
            None => format!("texture `{name}`"),
        };
        let (lo, hi) = texture.range();
        for (v, which) in [(lo, "lowest"), (hi, "highest")] {
            let mut probe = m.clone();
            probe.set_param(field, v);
            probe.validate_standalone(self.scene_path).map_err(|e| {
                e.reworded(
                    |place| {
                        format!("{place} (from {source}, its {which} value)")
                            .replace("field `material.", &format!("field `materials.{material}."))
                    },
                    |fix| format!("{fix}; rescale the texture's values"),
                )
            })?;
        }
        Ok(Some(texture))
    }

    /// The texture `name` for a parameter of `kind`, outside any material (for baking).
    pub fn named(&mut self, name: &str, kind: FieldKind) -> Result<Arc<Texture>> {
        if !self.desc.textures.contains_key(name) {
            let known: Vec<&str> = self.desc.textures.keys().map(String::as_str).collect();
            return Err(Error::input(
                self.scene_path,
                "textures",
                format!("no texture is named `{name}`"),
                format!("use one of [{}]", known.join(", ")),
            ));
        }
        self.texture(name, kind, "(none)")
    }

    fn texture(&mut self, name: &str, kind: FieldKind, material: &str) -> Result<Arc<Texture>> {
        if let Some(t) = self.built.get(&(name.to_string(), kind)) {
            return Ok(t.clone());
        }
        let d = &self.desc.textures[name];
        let v = |x: Option<TextureValue>| x.map_or(Rgb::BLACK, TextureValue::rgb);
        let kind_of = match d.kind {
            TextureType::Constant => TextureKind::Constant(v(d.value)),
            TextureType::Checkerboard => TextureKind::Checkerboard(Checkerboard {
                even: v(d.even),
                odd: v(d.odd),
            }),
            TextureType::Noise => TextureKind::Noise(Noise {
                low: v(d.low),
                high: v(d.high),
                frequency: d.frequency.unwrap_or(8.0),
                octaves: d.octaves.unwrap_or(5),
                seed: d.seed,
            }),
            TextureType::Marble => TextureKind::Marble(Marble {
                base: v(d.base),
                vein: v(d.vein),
                frequency: d.frequency.unwrap_or(4.0),
                turbulence: d.turbulence.unwrap_or(2.0),
                sharpness: d.sharpness.unwrap_or(6.0),
                octaves: d.octaves.unwrap_or(5),
                seed: d.seed,
            }),
            TextureType::Image => {
                TextureKind::Image(Arc::new(self.image(name, d, kind, material)?))
            }
        };
        let t = Arc::new(Texture {
            kind: kind_of,
            uv_scale: Vec2::from(d.uv_scale),
            uv_offset: Vec2::from(d.uv_offset),
        });
        self.built.insert((name.to_string(), kind), t.clone());
        Ok(t)
    }

    fn image(
        &mut self,
        name: &str,
        d: &TextureDesc,
        kind: FieldKind,
        material: &str,
    ) -> Result<ImageMap> {
        let path = self.base.join(d.file.as_deref().unwrap_or_default());
        let raw = match self.raw.get(&path) {
            Some(r) => r.clone(),
            None => {
                let r = Arc::new(crate::texture::image::read_raw(&path).map_err(|e| {
                    with_context(e, &format!("texture `{name}` of material `{material}`"))
                })?);
                self.files.push(path.clone());
                self.raw.insert(path.clone(), r.clone());
                r
            }
        };
        let n = raw.channels;
        let fail = |problem: String, fix: &str| {
            Error::input(
                &path,
                format!("texture `{name}` of material `{material}`"),
                problem,
                fix,
            )
        };
        // Which stored channel feeds each of R, G, B.
        let pick = |c: ChannelPick| -> Result<usize> {
            let index = match (c, n) {
                (ChannelPick::A, 2) => 1,
                (ChannelPick::A, 4) => 3,
                (ChannelPick::R | ChannelPick::G | ChannelPick::B, 1 | 2) => 0,
                (ChannelPick::R, _) => 0,
                (ChannelPick::G, _) => 1,
                (ChannelPick::B, _) => 2,
                (ChannelPick::A, _) => {
                    return Err(fail(
                        format!("channel a was asked of an image with {n} channels and no alpha"),
                        "choose r, g or b, or save the map with alpha",
                    ));
                }
            };
            Ok(index)
        };
        let sources: [usize; 3] = match (kind, d.channel) {
            (_, Some(c)) => [pick(c)?; 3],
            (FieldKind::Scalar, None) if n <= 2 => [0; 3],
            (FieldKind::Scalar, None) => {
                return Err(fail(
                    format!(
                        "a data map for a single-number parameter must have one channel, and this one has {n}"
                    ),
                    "save the map as greyscale, or name the channel to read: channel = \"r\"",
                ));
            }
            (FieldKind::Colour, None) if n <= 2 => [0; 3],
            (FieldKind::Colour, None) => [0, 1, 2],
        };
        let srgb = raw.encoded
            && match d.colorspace {
                Some(ColourSpace::Srgb) => true,
                Some(ColourSpace::Linear) => false,
                None => kind == FieldKind::Colour,
            };
        let factor = d.scale.unwrap_or(1.0);
        let decode = |x: f32| {
            factor
                * if srgb {
                    crate::texture::image::srgb_decode(x)
                } else {
                    x
                }
        };
        let texels = raw
            .values
            .chunks_exact(n)
            .map(|t| {
                Rgb::new(
                    decode(t[sources[0]]),
                    decode(t[sources[1]]),
                    decode(t[sources[2]]),
                )
            })
            .collect();
        Ok(ImageMap::new(raw.width, raw.height, texels, d.wrap))
    }
}

/// The same input error with `context` before its place.
fn with_context(e: Error, context: &str) -> Error {
    match e {
        Error::Io {
            file,
            action,
            source,
        } => Error::Input {
            file,
            place: context.to_string(),
            problem: format!("{action}: {source}"),
            fix: "check that the image exists and can be read".into(),
        },
        e => e.reworded(|place| format!("{context}: {place}"), |fix| fix),
    }
}

/// A material with its textures bound: its description with constant textures folded in (and,
/// for a textured medium, each map's mean in place of the map, for the summary and the
/// profile it reports), and the maps by where they act.
pub struct BoundMaterial {
    pub desc: MaterialDesc,
    pub surface: Option<SurfaceMaps>,
    pub emission: Option<Arc<Texture>>,
    pub medium: Option<MediumParams>,
}

impl BoundMaterial {
    pub fn is_textured(&self) -> bool {
        self.surface.is_some() || self.emission.is_some() || self.medium.is_some()
    }
}

/// Binds the textures material `name` names.
pub fn bind_material(
    loader: &mut TextureLoader,
    name: &str,
    m: &MaterialDesc,
) -> Result<BoundMaterial> {
    let mut desc = m.clone();
    let mut surface = SurfaceMaps::default();
    let mut emission = None;
    let mut medium: HashMap<&'static str, Arc<Texture>> = HashMap::new();
    let fields: Vec<String> = loader
        .desc
        .maps
        .get(name)
        .map(|f| f.keys().cloned().collect())
        .unwrap_or_default();
    let kind = m.type_name();
    for field in &fields {
        let texture = loader.bound(name, field)?.expect("a mapped field");
        if let TextureKind::Constant(c) = texture.kind {
            desc.set_param(field, c);
            continue;
        }
        match (kind, field.as_str()) {
            ("emitter", "radiance") => emission = Some(texture),
            ("translucent", f @ ("reflectance" | "mfp_mm" | "sigma_a" | "sigma_s_prime")) => {
                let key = match f {
                    "reflectance" => "reflectance",
                    "mfp_mm" => "mfp_mm",
                    "sigma_a" => "sigma_a",
                    _ => "sigma_s_prime",
                };
                desc.set_param(f, texture.mean());
                medium.insert(key, texture);
            }
            (_, f) => {
                if let (
                    MaterialDesc::CookTorrance {
                        distribution: super::desc::CookTorranceKind::Gaussian,
                        ..
                    },
                    "alpha",
                ) = (m, f)
                {
                    return Err(Error::input(
                        loader.scene_path,
                        format!("field `materials.{name}.alpha`"),
                        "a roughness map on Cook-Torrance's Gaussian distribution (its sampling table is built per roughness)",
                        "use distribution = \"beckmann\", or a number",
                    ));
                }
                let slot = SurfaceSlot::for_field(kind, f).expect("texturable surface field");
                surface.bindings.push((slot, texture));
            }
        }
    }
    let medium = if medium.is_empty() {
        None
    } else {
        let MaterialDesc::Translucent {
            reflectance,
            mfp_mm,
            sigma_a,
            sigma_s_prime,
            ..
        } = &desc
        else {
            unreachable!("medium maps belong to translucent materials")
        };
        // The partner of a mapped parameter that is a number becomes a constant map.
        let map = |key: &str, number: &Option<[f32; 3]>| -> Arc<Texture> {
            medium.get(key).cloned().unwrap_or_else(|| {
                Arc::new(Texture::constant(Rgb::from_array(
                    number.unwrap_or([1.0; 3]),
                )))
            })
        };
        Some(
            if medium.contains_key("reflectance") || medium.contains_key("mfp_mm") {
                MediumParams::ReflectanceMfp {
                    rd: map("reflectance", reflectance),
                    mfp_mm: map("mfp_mm", mfp_mm),
                }
            } else {
                MediumParams::Coefficients {
                    sigma_a_per_mm: map("sigma_a", sigma_a),
                    sigma_s_prime_per_mm: map("sigma_s_prime", sigma_s_prime),
                }
            },
        )
    };
    Ok(BoundMaterial {
        desc,
        surface: (!surface.bindings.is_empty()).then_some(surface),
        emission,
        medium,
    })
}
