//! All of a scene's triangles in one obvhs compressed-wide BVH (CwBvh), with closest-hit,
//! shadow and all-hits queries. Triangles are tested with the watertight algorithm of Woop,
//! Benthin & Wald 2013 ("Watertight Ray/Triangle Intersection", JCGT 2(1)), so rays through a
//! shared edge or vertex never slip through; all-hits queries merge the duplicate hits that a
//! shared edge then produces.

mod build;
mod clearance;
mod traverse;
mod watertight;
mod wide;

pub use clearance::NearTriangle;

use watertight::WatertightRay;

use glam::{Vec3, Vec3A};
use obvhs::{
    bvh2::reinsertion::ReinsertionOptimizer, cwbvh::CwBvh, cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh,
    ray::RayHit, triangle::Triangle,
};
use std::time::{Duration, Instant};

/// A ray segment from `origin` along `dir` (unit length), over t in (0, tmax).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3, tmax: f32) -> Self {
        Ray { origin, dir, tmax }
    }
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// A ray-triangle hit: distance and the barycentrics of vertices 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Index into the scene's triangle list (not the BVH's order).
    pub triangle: u32,
    pub b1: f32,
    pub b2: f32,
}

/// The scene's triangles as obvhs primitives, in scene order.
fn obvhs_triangles(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Triangle> {
    indices
        .iter()
        .map(|t| {
            let [v0, v1, v2] = t.map(|k| Vec3A::from(positions[k as usize]));
            Triangle { v0, v1, v2 }
        })
        .collect()
}

/// How [`Accel::build_with`] builds the tree.
#[derive(Clone, Copy, Debug)]
pub enum BuildMethod {
    /// lucent's binned SAH builder ([`build`]), then obvhs's reinsertion optimizer (Meister &
    /// Bittner 2018's batched reinsertion; none at ratio 0) over that fraction of the nodes,
    /// converted to the CwBvh with at most `max_leaf_triangles` (1 to 3) per leaf.
    BinnedSah {
        reinsertion_batch_ratio: f32,
        max_leaf_triangles: u32,
    },
    /// obvhs's own builder (PLOC, Meister & Bittner 2018) with one of its presets. Its build
    /// is quadratic where neighbouring merge costs tie (`docs/upstream/obvhs-0.4-bugs.md`), and
    /// its `pre_split` presets reference a triangle more than once: for the benchmark only.
    Ploc(obvhs::BvhBuildParams),
}

impl BuildMethod {
    /// The renderer's choice: reinsertion at the batch ratio of obvhs's `medium` preset.
    pub const DEFAULT: BuildMethod = BuildMethod::BinnedSah {
        reinsertion_batch_ratio: 0.05,
        max_leaf_triangles: 3,
    };
}

/// What a closest-hit search did: nodes whose children it tested, and triangle tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalCounts {
    pub nodes: u64,
    pub triangles: u64,
}

/// A query ray moved back along itself by `shift` (see [`Accel::shifted_ray`]), with its
/// segment's end on the same scale.
struct ShiftedRay {
    origin: Vec3A,
    dir: Vec3A,
    tmax: f32,
    shift: f32,
}

impl ShiftedRay {
    /// As obvhs's ray, for its traversals (the fallback and the comparisons). Built only
    /// there: its reciprocal direction costs three divisions that lucent's traversal, which
    /// has its own, does not need.
    fn to_obvhs(&self) -> obvhs::ray::Ray {
        obvhs::ray::Ray::new(self.origin, self.dir, 0.0, self.tmax)
    }
}

pub struct Accel {
    bvh: Option<CwBvh>,
    /// The CwBvh's nodes decoded for lucent's traversal (empty without a tree).
    wide: Vec<wide::WideNode>,
    /// Triangle vertices in BVH primitive order, so traversal reads them sequentially.
    triangles: Vec<[Vec3A; 3]>,
    /// BVH primitive slot to the scene's triangle index.
    scene_index: Vec<u32>,
    pub build_time: Duration,
}

impl Accel {
    /// Builds the binary BVH with lucent's binned SAH builder (near-linear for any input; see
    /// [`build`]), improves it with obvhs's reinsertion at the batch ratio of its `medium`
    /// preset, and converts it to obvhs's CwBvh (at most 3 triangles per leaf, children in
    /// traversal order). No triangle is referenced twice, so all-hits queries see each once.
    pub fn build(positions: &[Vec3], indices: &[[u32; 3]]) -> Accel {
        Accel::build_with(positions, indices, BuildMethod::DEFAULT)
    }

    /// Builds with the given method (`lucent bench --builds` compares them).
    pub fn build_with(positions: &[Vec3], indices: &[[u32; 3]], method: BuildMethod) -> Accel {
        let start = Instant::now();
        if indices.is_empty() {
            return Accel {
                bvh: None,
                wide: Vec::new(),
                triangles: Vec::new(),
                scene_index: Vec::new(),
                build_time: start.elapsed(),
            };
        }
        let tris = obvhs_triangles(positions, indices);
        let bvh = match method {
            BuildMethod::BinnedSah {
                reinsertion_batch_ratio,
                max_leaf_triangles,
            } => {
                let boxes: Vec<_> = tris.iter().map(|t| t.aabb()).collect();
                let mut bvh2 = build::build_bvh2(&boxes);
                if reinsertion_batch_ratio > 0.0 {
                    ReinsertionOptimizer::default().run(&mut bvh2, reinsertion_batch_ratio, None);
                }
                bvh2_to_cwbvh(&bvh2, max_leaf_triangles.clamp(1, 3), true, false)
            }
            BuildMethod::Ploc(params) => {
                let mut core = Duration::ZERO;
                obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, params, &mut core)
            }
        };
        // The arrays every search reads go on 2 MiB pages: a large mesh's tree and triangles
        // span tens of megabytes, and 4 KiB pages would add a TLB miss to most reads.
        let mut bvh = bvh;
        bvh.nodes = crate::system::collect_on_huge_pages(bvh.nodes.iter().copied());
        let scene_index =
            crate::system::collect_on_huge_pages(bvh.primitive_indices.iter().copied());
        let triangles = crate::system::collect_on_huge_pages(scene_index.iter().map(|&i| {
            let t = &tris[i as usize];
            [t.v0, t.v1, t.v2]
        }));
        Accel {
            wide: wide::decode(&bvh, &triangles),
            bvh: Some(bvh),
            triangles,
            scene_index,
            build_time: start.elapsed(),
        }
    }

    /// Where the triangles of a leaf (primitive slots from `first`) start, for traversal to
    /// ask for them ahead of their tests: traversal of a large mesh waits on memory.
    #[inline(always)]
    fn leaf_address(&self, first: u32) -> *const u8 {
        self.triangles.as_ptr().wrapping_add(first as usize).cast()
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// obvhs classifies a direction component as negative by `d < 0.0` but inverts it with its
    /// sign, so a component of -0.0 gets a negative inverse on a "positive" axis and the slab
    /// test misses every node (seen with `-Vec3::Z`). Adding +0.0 turns -0.0 into +0.0.
    ///
    /// obvhs' CwBvh also culls every child box the ray leaves before t = 1e-4 (a fixed
    /// `EPSILON` in its node test, obvhs 0.4 `cwbvh/node.rs`), so a wall closer than 1e-4
    /// scene units is never found: inside a dense medium (free paths of 0.1 µm at
    /// σt = 1e4 mm⁻¹) walks slipped through the surface. The traversal therefore starts
    /// `shift` behind the true origin, where every hit in (0, tmax) lies beyond that cull
    /// distance; the triangle test keeps the true origin, so distances are exact and nothing
    /// behind the origin is accepted. Callbacks convert: true t = traversal t − shift.
    /// lucent's own traversal ([`traverse`]) culls at 0, not 1e-4, but takes the same shifted
    /// ray: every box that holds a hit then has an exit distance of at least `shift`, far above
    /// the rounding of the slab test, and obvhs's traversal stays a drop-in fallback.
    fn shifted_ray(ray: &Ray) -> ShiftedRay {
        const CULL_GUARD: f32 = 2e-4;
        // Large coordinates round a small step away: the shift also covers a few ulps.
        let shift = CULL_GUARD + ray.origin.abs().max_element() * 4.0 * f32::EPSILON;
        let dir = ray.dir + Vec3::ZERO;
        ShiftedRay {
            origin: (ray.origin - dir * shift).into(),
            dir: dir.into(),
            tmax: ray.tmax + shift,
            shift,
        }
    }

    /// The closest hit in (0, tmax), beyond the rounding error of t.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.closest(ray, u32::MAX, true, &mut ())
    }

    /// The closest hit in (0, tmax) on any triangle but `skip` (a scene triangle index),
    /// however close: a ray may then start exactly on that triangle, with no offset along the
    /// normal, and a wall a rounding error away is still found. The volumetric walk needs
    /// both: pbrt-v4's conservative offset is ~100 ulps of the coordinates (1.2e-5 at 6
    /// units), a tenth of a free path at σt = 1e4 mm⁻¹, and would be skipped unattenuated by
    /// every walk that starts at a wall; and a scattering point next to a wall must meet it.
    pub fn intersect_skipping(&self, ray: &Ray, skip: u32) -> Option<Hit> {
        self.closest(ray, skip, false, &mut ())
    }

    /// As [`Accel::intersect`], counting the nodes and triangles the search tests.
    pub fn intersect_counted(&self, ray: &Ray, counts: &mut TraversalCounts) -> Option<Hit> {
        self.closest(ray, u32::MAX, true, counts)
    }

    fn closest(
        &self,
        ray: &Ray,
        skip: u32,
        conservative: bool,
        counter: &mut impl traverse::Counter,
    ) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let traversal = Self::shifted_ray(ray);
        let mut test = ClosestTest::new(self, ray, traversal.shift, skip, conservative);
        let node_ray = traverse::NodeRay::new(traversal.origin, traversal.dir);
        let slot = match traverse::closest(
            &self.wide,
            &node_ray,
            traversal.tmax,
            &mut test,
            |first| self.leaf_address(first),
            counter,
        ) {
            Some(found) => found.map(|(slot, _)| slot),
            None => self.obvhs_closest(bvh, traversal.to_obvhs(), &mut test),
        };
        slot.map(|slot| test.hit(slot))
    }

    /// obvhs's own closest-hit traversal, for a tree deeper than lucent's traversal stack.
    fn obvhs_closest(
        &self,
        bvh: &CwBvh,
        traversal: obvhs::ray::Ray,
        test: &mut ClosestTest,
    ) -> Option<u32> {
        use traverse::LeafTest;
        let mut hit = RayHit::none();
        bvh.ray_traverse(traversal, &mut hit, |r, id| {
            test.test(id as u32, r.tmax).unwrap_or(f32::INFINITY)
        })
        .then_some(hit.primitive_id)
    }

    /// The closest hit by obvhs's own CwBvh traversal (`ray_traverse`), for the benchmark's
    /// and the tests' comparison with lucent's.
    pub fn intersect_by_obvhs(&self, ray: &Ray) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let traversal = Self::shifted_ray(ray);
        let mut test = ClosestTest::new(self, ray, traversal.shift, u32::MAX, true);
        let slot = self.obvhs_closest(bvh, traversal.to_obvhs(), &mut test)?;
        Some(test.hit(slot))
    }

    /// True if anything lies in (0, tmax).
    pub fn occluded(&self, ray: &Ray) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let wr = WatertightRay::new(ray.origin, ray.dir);
        let traversal = Self::shifted_ray(ray);
        let node_ray = traverse::NodeRay::new(traversal.origin, traversal.dir);
        let blocks = |slot: u32| {
            wr.intersect(&self.triangles[slot as usize], ray.tmax)
                .is_some()
        };
        traverse::occluded(&self.wide, &node_ray, traversal.tmax, blocks).unwrap_or_else(|| {
            !bvh.ray_traverse_miss(traversal.to_obvhs(), |_, id| {
                if blocks(id as u32) {
                    0.0
                } else {
                    f32::INFINITY
                }
            })
        })
    }

    /// True if anything lies in (0, tmax), by obvhs's own traversal (`ray_traverse_miss`).
    pub fn occluded_by_obvhs(&self, ray: &Ray) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let wr = WatertightRay::new(ray.origin, ray.dir);
        let traversal = Self::shifted_ray(ray);
        let shift = traversal.shift;
        !bvh.ray_traverse_miss(traversal.to_obvhs(), |_, id| {
            wr.intersect(&self.triangles[id], ray.tmax)
                .map_or(f32::INFINITY, |h| h.0 + shift)
        })
    }

    /// Every distinct surface crossing in (0, tmax) on triangles that `keep` accepts, sorted by
    /// t, written into `out` (cleared first). Hits closer than a relative 1e-6 of the segment
    /// are one crossing reported by two triangles sharing an edge or vertex, and are merged.
    pub fn all_hits(&self, ray: &Ray, mut keep: impl FnMut(u32) -> bool, out: &mut Vec<Hit>) {
        out.clear();
        let Some(bvh) = self.bvh.as_ref() else { return };
        let wr = WatertightRay::new(ray.origin, ray.dir);
        let traversal = Self::shifted_ray(ray);
        let crossing = |slot: u32, keep: &mut dyn FnMut(u32) -> bool| {
            let triangle = self.scene_index[slot as usize];
            if !keep(triangle) {
                return None;
            }
            let (t, b1, b2) = wr.intersect(&self.triangles[slot as usize], ray.tmax)?;
            Some(Hit {
                t,
                triangle,
                b1,
                b2,
            })
        };
        let node_ray = traverse::NodeRay::new(traversal.origin, traversal.dir);
        let complete = traverse::every(&self.wide, &node_ray, traversal.tmax, |slot| {
            out.extend(crossing(slot, &mut keep))
        });
        if !complete {
            out.clear();
            bvh.ray_traverse_anyhit(traversal.to_obvhs(), |_, id| {
                out.extend(crossing(id as u32, &mut keep))
            });
        }
        merge_coincident_hits(ray, out);
    }
}

/// A closest-hit search's triangle test and the nearest hit it has accepted. A struct with an
/// always-inlined method rather than a closure: whether LLVM inlined a closure of this size
/// into the search flipped with unrelated changes (once costing 20 million instructions on a
/// 16-spp surface render).
struct ClosestTest<'a> {
    accel: &'a Accel,
    wr: WatertightRay,
    /// The segment's end on the true ray's scale.
    ray_tmax: f32,
    /// The traversal's origin shift (see [`Accel::shifted_ray`]): traversal t = true t + shift.
    shift: f32,
    /// A scene triangle never to report (`u32::MAX`: none).
    skip: u32,
    conservative: bool,
    /// The last accepted hit's (t, b1, b2): the closest, since a hit is only accepted if it
    /// is nearer than every one before it.
    best: (f32, f32, f32),
}

impl traverse::LeafTest for ClosestTest<'_> {
    #[inline(always)]
    fn test(&mut self, slot: u32, tmax: f32) -> Option<f32> {
        let accel = self.accel;
        if self.skip != u32::MAX && accel.scene_index[slot as usize] == self.skip {
            return None;
        }
        let triangle = &accel.triangles[slot as usize];
        match self
            .wr
            .intersect_with(triangle, self.ray_tmax, self.conservative)
        {
            Some((t, b1, b2)) if t + self.shift < tmax => {
                self.best = (t, b1, b2);
                Some(t + self.shift)
            }
            _ => None,
        }
    }
}

impl<'a> ClosestTest<'a> {
    fn new(accel: &'a Accel, ray: &Ray, shift: f32, skip: u32, conservative: bool) -> Self {
        ClosestTest {
            accel,
            wr: WatertightRay::new(ray.origin, ray.dir),
            ray_tmax: ray.tmax,
            shift,
            skip,
            conservative,
            best: (0.0, 0.0, 0.0),
        }
    }

    /// The accepted hit, found in BVH primitive `slot`.
    fn hit(&self, slot: u32) -> Hit {
        Hit {
            t: self.best.0,
            triangle: self.accel.scene_index[slot as usize],
            b1: self.best.1,
            b2: self.best.2,
        }
    }
}

/// Sorts hits by t and merges those closer than a relative 1e-6 of the segment's scale: one
/// crossing reported by several triangles that share the edge or vertex it passes through.
pub fn merge_coincident_hits(ray: &Ray, hits: &mut Vec<Hit>) {
    hits.sort_by(|a, b| a.t.total_cmp(&b.t));
    let scale = if ray.tmax.is_finite() {
        ray.tmax
    } else {
        hits.last().map_or(0.0, |h| h.t)
    };
    let merge_distance = 1e-6 * (scale + ray.origin.abs().max_element());
    hits.dedup_by(|later, earlier| later.t - earlier.t <= merge_distance);
}

/// The brute-force reference for the BVH queries: every triangle, the same watertight test.
pub fn brute_force_hits(positions: &[Vec3], indices: &[[u32; 3]], ray: &Ray) -> Vec<Hit> {
    let wr = WatertightRay::new(ray.origin, ray.dir);
    let mut hits: Vec<Hit> = indices
        .iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let tri = t.map(|k| Vec3A::from(positions[k as usize]));
            wr.intersect(&tri, ray.tmax).map(|(t, b1, b2)| Hit {
                t,
                triangle: i as u32,
                b1,
                b2,
            })
        })
        .collect();
    hits.sort_by(|a, b| a.t.total_cmp(&b.t));
    hits
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_through_shared_edge_is_one_crossing() {
        // Two triangles sharing the diagonal of the unit square; aim exactly at the diagonal.
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let idx = [[0, 1, 2], [0, 2, 3]];
        let accel = Accel::build(&p, &idx);
        for k in 1..50 {
            let x = k as f32 / 50.0;
            // -Vec3::Z has components of -0.0, the case obvhs needs canonicalized.
            let ray = Ray::new(Vec3::new(x, x, 1.0), -Vec3::Z, 10.0);
            assert_eq!(
                brute_force_hits(&p, &idx, &ray).len(),
                2,
                "watertight test at x={x}"
            );
            assert!(
                accel.intersect(&ray).is_some(),
                "gap at the shared edge at x={x}"
            );
            let mut hits = Vec::new();
            accel.all_hits(&ray, |_| true, &mut hits);
            assert_eq!(hits.len(), 1, "duplicate crossing at x={x}");
        }
    }
}
