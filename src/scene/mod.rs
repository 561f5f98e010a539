//! A scene ready to render: geometry in one BVH, materials, lights and the camera. Parsing the
//! file (`desc`) is separate from building these structures (`build`).

pub mod build;
pub mod desc;
pub mod materials;
pub mod texture_load;
pub mod textures;
pub mod validate;

use crate::accel::{Accel, Hit, Ray};
use crate::bsdf::Bsdf;
use crate::camera::Camera;
use crate::light::{EnvironmentLight, Light};
use crate::math::Distribution1D;
use glam::{Vec2, Vec3};

pub use build::load_scene;

/// Reads a scene file as UTF-8 text; a file that is not UTF-8 is refused with the line and
/// column of its first invalid byte.
pub fn read_scene_text(path: &std::path::Path) -> crate::Result<String> {
    crate::error::check_input_file(path, "scene file")?;
    let bytes =
        std::fs::read(path).map_err(|e| crate::Error::io(path, "could not read the scene", e))?;
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = valid.len() - valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
        crate::Error::input(
            path,
            format!("line {line}, column {column}"),
            "the file is not UTF-8 text (an invalid byte is there)",
            "save the scene file as UTF-8",
        )
    })
}

/// What a surface does: scatter (a BSDF), emit, or both.
#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    /// None absorbs everything (a black body, e.g. the back of an emitter).
    pub bsdf: Option<Bsdf>,
    /// The subsurface term of a translucent material (its `bsdf` is then the boundary).
    pub subsurface: Option<Box<crate::bssrdf::Subsurface>>,
    /// A translucent material simulated by the volumetric random walk instead of a profile.
    pub volume: Option<Box<crate::bssrdf::Volume>>,
    /// Textures on the BSDF's parameters (none for most materials).
    pub maps: Option<crate::texture::surface::SurfaceMaps>,
}

impl Material {
    /// The BSDF at a point of UV `uv`: the material's own, or for a textured material a copy
    /// with the maps' values there.
    #[inline]
    pub fn bsdf_at(&self, uv: Vec2) -> Option<std::borrow::Cow<'_, Bsdf>> {
        let bsdf = self.bsdf.as_ref()?;
        Some(match &self.maps {
            None => std::borrow::Cow::Borrowed(bsdf),
            Some(maps) => {
                let mut b = bsdf.clone();
                maps.apply(&mut b, uv);
                std::borrow::Cow::Owned(b)
            }
        })
    }
}

#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    pub material: u32,
    /// The area light this object is, if its material emits.
    pub light: Option<u32>,
}

#[derive(Clone, Copy, Debug)]
pub struct IntegratorSettings {
    pub max_depth: u32,
    pub rr_start_depth: u32,
    pub russian_roulette: bool,
    pub light_sampling: bool,
    pub walk_clearance: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct FilmSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    pub exposure: f32,
    pub sampler: crate::sampler::SamplerKind,
}

/// Facts about the loaded scene that the render summary reports.
#[derive(Clone, Debug, Default)]
pub struct LoadStats {
    pub triangles: usize,
    pub degenerate_triangles_skipped: usize,
    /// Triangles that repeated another's vertices, removed before the BVH was built.
    pub duplicate_triangles_skipped: usize,
    /// Every file the scene read (the scene file, meshes, maps): no output may be one of them.
    pub inputs: Vec<std::path::PathBuf>,
    /// Identifies the scene text, so checkpoints are only continued by the same scene.
    pub scene_id: u64,
    /// What the scene asks that f32 geometry cannot do faithfully (printed before a render).
    pub warnings: Vec<String>,
    /// What the loader chose that the user should know (printed before a render).
    pub notes: Vec<String>,
}

/// All triangles of the scene, in world space.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    pub triangle_object: Vec<u32>,
    /// 0 for a surface; k for the interface above layer k of a layered random-walk interior.
    pub triangle_interface: Vec<u16>,
    /// Everything shading reads about a triangle, in one place: a hit then costs two cache
    /// lines instead of ten scattered loads through the index buffer.
    pub shading: Vec<TriangleShading>,
}

#[derive(Clone, Copy, Debug)]
pub struct TriangleShading {
    pub p: [Vec3; 3],
    pub n: [Vec3; 3],
    pub uv: [Vec2; 3],
    pub object: u32,
}

impl Geometry {
    /// Appends one triangle mesh (vertices, normals, UVs when it has one per vertex, zero
    /// otherwise) as part of object `object` at interface `interface` (0: its surface).
    pub fn append(
        &mut self,
        positions: impl IntoIterator<Item = Vec3>,
        normals: &[Vec3],
        uvs: &[Vec2],
        indices: &[[u32; 3]],
        object: u32,
        interface: u16,
    ) {
        let base = self.positions.len() as u32;
        self.positions.extend(positions);
        let n_vertices = self.positions.len() - base as usize;
        self.normals.extend_from_slice(normals);
        if uvs.len() == n_vertices {
            self.uvs.extend_from_slice(uvs);
        } else {
            self.uvs.extend(std::iter::repeat_n(Vec2::ZERO, n_vertices));
        }
        self.indices
            .extend(indices.iter().map(|t| t.map(|k| k + base)));
        self.triangle_object
            .extend(std::iter::repeat_n(object, indices.len()));
        self.triangle_interface
            .extend(std::iter::repeat_n(interface, indices.len()));
    }

    /// Fills `shading` from the indexed arrays; call once after the last triangle is added.
    pub fn pack_shading(&mut self) {
        // On 2 MiB pages, as the BVH's arrays: a hit reads one record at random.
        self.shading = crate::system::collect_on_huge_pages(
            self.indices
                .iter()
                .zip(&self.triangle_object)
                .map(|(t, &object)| {
                    let t = t.map(|i| i as usize);
                    TriangleShading {
                        p: t.map(|i| self.positions[i]),
                        n: t.map(|i| self.normals[i]),
                        uv: t.map(|i| self.uvs[i]),
                        object,
                    }
                }),
        );
    }
}

/// The local geometry at a ray hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    pub p: Vec3,
    /// Geometric normal, turned to the side of the shading normal.
    pub ng: Vec3,
    /// Interpolated shading normal.
    pub ns: Vec3,
    pub uv: Vec2,
    pub triangle: u32,
    pub object: u32,
    /// Distance along the ray that found this hit.
    pub t: f32,
    /// Conservative bound on the floating-point error of `p` along each axis.
    p_error: Vec3,
}

impl SurfaceHit {
    /// Origin offset off the surface to the side of `w`, beyond the error of `p` (the
    /// conservative offset of pbrt-v4 section 6.8.6).
    pub fn offset_origin(&self, w: Vec3) -> Vec3 {
        let d = self.ng.abs().dot(self.p_error);
        let offset = if w.dot(self.ng) < 0.0 { -d } else { d };
        self.p + self.ng * offset
    }

    pub fn spawn_ray(&self, dir: Vec3) -> Ray {
        Ray::new(self.offset_origin(dir), dir, f32::INFINITY)
    }

    /// A shadow ray towards `target`, stopping just short of it.
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        let origin = self.offset_origin(target - self.p);
        let d = target - origin;
        let dist = d.length();
        Ray::new(origin, d / dist, dist * (1.0 - 1e-4))
    }
}

pub struct Scene {
    /// What this scene simulates (decided before building).
    pub plan: crate::plan::EffectPlan,
    pub camera: Camera,
    pub film: FilmSettings,
    pub integrator: IntegratorSettings,
    pub scale_mm_per_unit: f64,
    pub geometry: Geometry,
    pub accel: Accel,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    /// Chooses a light for next-event estimation (`light::selection`: lights at infinity one
    /// share each, bounded lights one together, half by power within each group).
    pub light_distribution: Option<Distribution1D>,
    pub environment: Option<u32>,
    pub stats: LoadStats,
    /// Per object, the probe-sampled profile's renormalization to the object's surface.
    pub reach: Vec<Option<crate::integrator::reach::ReachTable>>,
    /// Per object, the textures of a texture-space material (none for any other).
    pub texture_space: Vec<Option<std::sync::Arc<crate::texture_space::TextureSpaceMaps>>>,
}

impl Scene {
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.accel.intersect(ray)
    }

    /// Asks for the memory `surface` reads about scene triangle `triangle` (its shading
    /// record, whose load is otherwise a cache miss that half of `surface`'s time waits on),
    /// ahead of the call.
    #[inline(always)]
    pub fn prefetch_shading(&self, triangle: u32) {
        if let Some(record) = self.geometry.shading.get(triangle as usize) {
            crate::system::prefetch(record);
        }
    }

    /// The closest hit on any triangle but `skip` (see `Accel::intersect_skipping`).
    pub fn intersect_skipping(&self, ray: &Ray, skip: u32) -> Option<Hit> {
        self.accel.intersect_skipping(ray, skip)
    }

    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// True if no material scatters below its surface (no subsurface or volume interior):
    /// paths then only meet surfaces, and the renderer traces them as a wavefront.
    pub fn surface_only(&self) -> bool {
        self.materials
            .iter()
            .all(|m| m.subsurface.is_none() && m.volume.is_none())
    }

    pub fn environment(&self) -> Option<(u32, &EnvironmentLight)> {
        let i = self.environment?;
        match &self.lights[i as usize] {
            Light::Environment(e) => Some((i, e)),
            _ => None,
        }
    }

    /// Probability with which next-event estimation picks light `i`.
    pub fn light_pmf(&self, i: u32) -> f32 {
        self.light_distribution
            .as_ref()
            .map_or(0.0, |d| d.discrete_pmf(i as usize) as f32)
    }

    /// Interpolates the hit's position, normals and UVs from its triangle.
    pub fn surface(&self, hit: &Hit) -> SurfaceHit {
        let tri = &self.geometry.shading[hit.triangle as usize];
        let (b1, b2) = (hit.b1, hit.b2);
        let b0 = 1.0 - b1 - b2;
        let [p0, p1, p2] = tri.p;
        // Barycentric interpolation is more accurate than o + t·d; its error bound is
        // γ₇·Σ|bᵢpᵢ| (pbrt-v4 section 6.8.4), γ₇ ≈ 4.2e-7, padded here by 4x.
        let p = p0 * b0 + p1 * b1 + p2 * b2;
        let p_error = 2e-6 * ((p0 * b0).abs() + (p1 * b1).abs() + (p2 * b2).abs());
        let mut ng = (p1 - p0).cross(p2 - p0).normalize();
        let ns_interp = tri.n[0] * b0 + tri.n[1] * b1 + tri.n[2] * b2;
        let ns = if ns_interp.length_squared() > 0.0 {
            ns_interp.normalize()
        } else {
            ng
        };
        if ng.dot(ns) < 0.0 {
            ng = -ng; // follow the normals the mesh states, whatever its winding
        }
        let uv = tri.uv[0] * b0 + tri.uv[1] * b1 + tri.uv[2] * b2;
        SurfaceHit {
            p,
            ng,
            ns,
            uv,
            triangle: hit.triangle,
            object: tri.object,
            t: hit.t,
            p_error,
        }
    }

    /// Radius of the bounding sphere of all geometry (at least 1), for lights at infinity.
    pub fn bounding_radius(geometry: &Geometry) -> f32 {
        if geometry.positions.is_empty() {
            return 1.0;
        }
        let (lo, hi) = geometry.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        (0.5 * (hi - lo).length()).max(1.0)
    }
}
