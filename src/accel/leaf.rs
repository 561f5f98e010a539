//! A BVH leaf's triangles side by side, one per SIMD lane, for the closest-hit and shadow
//! queries: a leaf (at most 3 triangles in lucent's CwBvh) is then one watertight test of 4
//! lanes instead of a loop of scalar tests, whose trip count and per-triangle outcomes the
//! branch predictor kept missing (callgrind on `scenes/harness/surfaces.toml`: the leaf loop
//! and the triangle tests' sign branches were a fifth of the closest-hit search's
//! mispredictions). The lanes hold the coordinates per axis ("structure of arrays", Embree's
//! `Triangle4v` layout, Wald et al. 2014, section 4.3), so the watertight test's axis
//! permutation is a choice of which array to load, not a shuffle.
//!
//! The lane test rounds the same operations in the same order as the scalar test
//! ([`WatertightRay::intersect_with`]) and hands the rare lanes on which an edge function is
//! exactly zero (where the scalar test recomputes them in f64) to the scalar test itself, so
//! every hit, distance and barycentric is the scalar test's to the bit (the unit test below
//! checks it on rays through vertices and edges too).

use super::watertight::WatertightRay;
use glam::Vec3A;
use obvhs::cwbvh::CwBvh;

/// A lane's triangle index in an unused lane.
const EMPTY: u32 = u32::MAX;

/// Up to 4 triangles of one leaf, lane by lane: 160 bytes, aligned to 32 so that a block
/// spans 3 cache lines, never 4.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(super) struct LeafBlock {
    /// `v[k][axis][lane]`: vertex k's coordinate on `axis` of the lane's triangle.
    v: [[[f32; 4]; 3]; 3],
    /// Each lane's scene triangle index ([`EMPTY`] in unused lanes).
    triangle: [u32; 4],
}

impl LeafBlock {
    const NONE: LeafBlock = LeafBlock {
        v: [[[0.0; 4]; 3]; 3],
        triangle: [EMPTY; 4],
    };

    /// The vertices of the lane's triangle.
    fn vertices(&self, lane: usize) -> [Vec3A; 3] {
        std::array::from_fn(|k| {
            Vec3A::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane])
        })
    }

    /// The scene triangle index of a lane.
    #[inline(always)]
    pub(super) fn triangle(&self, lane: usize) -> u32 {
        self.triangle[lane]
    }
}

/// The leaf blocks of a CwBvh, the block of leaf child `child` of node `n` at `n * 8 + child`
/// (a fixed stride needs no table from leaf to block; the slots of inner children and empty
/// ones stay unused and are never read). `triangles` and `scene_index` are in BVH slot order.
pub(super) fn leaf_blocks(
    bvh: &CwBvh,
    triangles: &[[Vec3A; 3]],
    scene_index: &[u32],
) -> Vec<LeafBlock> {
    let mut blocks = vec![LeafBlock::NONE; bvh.nodes.len() * 8];
    for (n, node) in bvh.nodes.iter().enumerate() {
        for child in 0..8 {
            if node.is_child_empty(child) || !node.is_leaf(child) {
                continue;
            }
            let (first, count) = node.child_primitives(child);
            // lucent's trees hold at most 3 triangles per leaf (`Accel::build`).
            assert!(count <= 4, "a BVH leaf of {count} triangles");
            let block = &mut blocks[n * 8 + child];
            for lane in 0..count as usize {
                let slot = first as usize + lane;
                block.triangle[lane] = scene_index[slot];
                for (k, vertex) in triangles[slot].iter().enumerate() {
                    for axis in 0..3 {
                        block.v[k][axis][lane] = vertex[axis];
                    }
                }
            }
        }
    }
    blocks
}

/// The hits of one leaf test: a lane mask and each hit lane's distance and barycentrics.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LeafHits {
    pub mask: u32,
    pub t: [f32; 4],
    pub b1: [f32; 4],
    pub b2: [f32; 4],
}

impl LeafHits {
    /// The lane of the nearest hit (the first of equals, as a test in slot order keeps it).
    #[inline(always)]
    pub(super) fn nearest(&self) -> Option<usize> {
        let mut rest = self.mask;
        let mut best: Option<usize> = None;
        while rest != 0 {
            let lane = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if best.is_none_or(|b| self.t[lane] < self.t[b]) {
                best = Some(lane);
            }
        }
        best
    }
}

impl WatertightRay {
    /// The watertight test of every triangle of `block` but `skip` (a scene triangle index, or
    /// `u32::MAX` for none), with [`WatertightRay::intersect_with`]'s `tmax` and
    /// `conservative`.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(super) fn intersect_block(
        &self,
        block: &LeafBlock,
        tmax: f32,
        conservative: bool,
        skip: u32,
    ) -> LeafHits {
        use std::arch::x86_64::*;
        // SAFETY: SSE and SSE2 are part of x86-64; the loads read 4 aligned floats or words
        // from the block's arrays (32-byte aligned by its repr, each array at a multiple of 16), the stores write 4 floats
        // into [f32; 4].
        unsafe {
            let [kx, ky, kz] = self.axes;
            let o = [self.origin.x, self.origin.y, self.origin.z];
            let (ox, oy, oz) = (_mm_set1_ps(o[kx]), _mm_set1_ps(o[ky]), _mm_set1_ps(o[kz]));
            let s = self.shear;
            let (sx, sy, sz) = (_mm_set1_ps(s.x), _mm_set1_ps(s.y), _mm_set1_ps(s.z));
            let load = |k: usize, axis: usize| _mm_load_ps(block.v[k][axis].as_ptr());
            // Vertex k in the ray's sheared frame, as in the scalar test: relative to the
            // origin, then x + s.x·z and y + s.y·z.
            let sheared = |k: usize| {
                let qz = _mm_sub_ps(load(k, kz), oz);
                let px = _mm_add_ps(_mm_sub_ps(load(k, kx), ox), _mm_mul_ps(sx, qz));
                let py = _mm_add_ps(_mm_sub_ps(load(k, ky), oy), _mm_mul_ps(sy, qz));
                (px, py, qz)
            };
            let (p0x, p0y, p0z) = sheared(0);
            let (p1x, p1y, p1z) = sheared(1);
            let (p2x, p2y, p2z) = sheared(2);
            let edge = |ax, by, ay, bx| _mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx));
            let e0 = edge(p1x, p2y, p1y, p2x);
            let e1 = edge(p2x, p0y, p2y, p0x);
            let e2 = edge(p0x, p1y, p0y, p1x);
            let zero = _mm_setzero_ps();
            let or3 = |a, b, c| _mm_or_ps(_mm_or_ps(a, b), c);
            let negative = or3(
                _mm_cmplt_ps(e0, zero),
                _mm_cmplt_ps(e1, zero),
                _mm_cmplt_ps(e2, zero),
            );
            let positive = or3(
                _mm_cmpgt_ps(e0, zero),
                _mm_cmpgt_ps(e1, zero),
                _mm_cmpgt_ps(e2, zero),
            );
            let on_edge = or3(
                _mm_cmpeq_ps(e0, zero),
                _mm_cmpeq_ps(e1, zero),
                _mm_cmpeq_ps(e2, zero),
            );
            let triangles = _mm_load_si128(block.triangle.as_ptr().cast());
            let unused = _mm_or_si128(
                _mm_cmpeq_epi32(triangles, _mm_set1_epi32(EMPTY as i32)),
                _mm_cmpeq_epi32(triangles, _mm_set1_epi32(skip as i32)),
            );
            // Edge functions of both signs, none zero: the ray passes outside (most lanes).
            let outside = _mm_andnot_ps(on_edge, _mm_and_ps(negative, positive));
            let all = _mm_castsi128_ps(_mm_set1_epi32(-1));
            let candidate = _mm_xor_ps(_mm_or_ps(outside, _mm_castsi128_ps(unused)), all);
            let mut hits = LeafHits::default();
            if _mm_movemask_ps(candidate) == 0 {
                return hits;
            }
            // Lanes with a zero edge function go to the scalar test (f64 edge functions).
            let exact = _mm_movemask_ps(_mm_and_ps(candidate, on_edge)) as u32;
            let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
            let t_scaled = _mm_mul_ps(
                _mm_add_ps(
                    _mm_add_ps(_mm_mul_ps(e0, p0z), _mm_mul_ps(e1, p1z)),
                    _mm_mul_ps(e2, p2z),
                ),
                sz,
            );
            let tmax_det = _mm_mul_ps(_mm_set1_ps(tmax), det);
            let det_negative = _mm_cmplt_ps(det, zero);
            let det_positive = _mm_cmpgt_ps(det, zero);
            // The scalar test's rejections: det = 0, or t_scaled outside (0, tmax·det).
            let beyond_negative = _mm_and_ps(
                det_negative,
                _mm_or_ps(
                    _mm_cmpge_ps(t_scaled, zero),
                    _mm_cmplt_ps(t_scaled, tmax_det),
                ),
            );
            let beyond_positive = _mm_and_ps(
                det_positive,
                _mm_or_ps(
                    _mm_cmple_ps(t_scaled, zero),
                    _mm_cmpgt_ps(t_scaled, tmax_det),
                ),
            );
            let mut ok = _mm_andnot_ps(
                _mm_or_ps(on_edge, _mm_or_ps(beyond_negative, beyond_positive)),
                _mm_and_ps(candidate, _mm_or_ps(det_negative, det_positive)),
            );
            let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
            let t = _mm_mul_ps(t_scaled, inv_det);
            ok = _mm_and_ps(
                ok,
                _mm_and_ps(_mm_cmpgt_ps(t, zero), _mm_cmplt_ps(t, _mm_set1_ps(tmax))),
            );
            if conservative && _mm_movemask_ps(ok) != 0 {
                // pbrt-v4's bound on the error of t (section 6.8.7), as in the scalar test.
                let abs = |v: __m128| _mm_andnot_ps(_mm_set1_ps(-0.0), v);
                let max3 = |a, b, c| _mm_max_ps(_mm_max_ps(abs(a), abs(b)), abs(c));
                let gamma = |n: f32| {
                    let e = n * f32::EPSILON * 0.5;
                    _mm_set1_ps(e / (1.0 - e))
                };
                let max_zt = abs(_mm_mul_ps(max3(p0z, p1z, p2z), sz));
                let max_xt = max3(p0x, p1x, p2x);
                let max_yt = max3(p0y, p1y, p2y);
                let delta_z = _mm_mul_ps(gamma(3.0), max_zt);
                let delta_x = _mm_mul_ps(gamma(5.0), _mm_add_ps(max_xt, max_zt));
                let delta_y = _mm_mul_ps(gamma(5.0), _mm_add_ps(max_yt, max_zt));
                let delta_e = _mm_mul_ps(
                    _mm_set1_ps(2.0),
                    _mm_add_ps(
                        _mm_add_ps(
                            _mm_mul_ps(_mm_mul_ps(gamma(2.0), max_xt), max_yt),
                            _mm_mul_ps(delta_y, max_xt),
                        ),
                        _mm_mul_ps(delta_x, max_yt),
                    ),
                );
                let max_e = max3(e0, e1, e2);
                let delta_t = _mm_mul_ps(
                    _mm_mul_ps(
                        _mm_set1_ps(3.0),
                        _mm_add_ps(
                            _mm_add_ps(
                                _mm_mul_ps(_mm_mul_ps(gamma(3.0), max_e), max_zt),
                                _mm_mul_ps(delta_e, max_zt),
                            ),
                            _mm_mul_ps(delta_z, max_e),
                        ),
                    ),
                    abs(inv_det),
                );
                ok = _mm_and_ps(ok, _mm_cmpgt_ps(t, delta_t));
            }
            hits.mask = _mm_movemask_ps(ok) as u32;
            _mm_storeu_ps(hits.t.as_mut_ptr(), t);
            _mm_storeu_ps(hits.b1.as_mut_ptr(), _mm_mul_ps(e1, inv_det));
            _mm_storeu_ps(hits.b2.as_mut_ptr(), _mm_mul_ps(e2, inv_det));
            if exact != 0 {
                self.exact_lanes(block, exact, tmax, conservative, &mut hits);
            }
            hits
        }
    }

    /// [`Self::intersect_block`] off x86-64: the scalar test lane by lane.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub(super) fn intersect_block(
        &self,
        block: &LeafBlock,
        tmax: f32,
        conservative: bool,
        skip: u32,
    ) -> LeafHits {
        self.intersect_block_portable(block, tmax, conservative, skip)
    }

    /// The scalar test lane by lane: the fallback off x86-64, and the reference of the lane
    /// test.
    #[cfg(any(test, not(target_arch = "x86_64")))]
    fn intersect_block_portable(
        &self,
        block: &LeafBlock,
        tmax: f32,
        conservative: bool,
        skip: u32,
    ) -> LeafHits {
        let lanes = (0..4)
            .filter(|&lane| block.triangle[lane] != EMPTY && block.triangle[lane] != skip)
            .fold(0, |m, lane| m | 1 << lane);
        let mut hits = LeafHits::default();
        self.exact_lanes(block, lanes, tmax, conservative, &mut hits);
        hits
    }

    /// The scalar test on the lanes of `lanes`, its hits written into `hits`.
    #[cold]
    #[inline(never)]
    fn exact_lanes(
        &self,
        block: &LeafBlock,
        lanes: u32,
        tmax: f32,
        conservative: bool,
        hits: &mut LeafHits,
    ) {
        for lane in 0..4 {
            if lanes & (1 << lane) == 0 {
                continue;
            }
            hits.mask &= !(1 << lane);
            if let Some((t, b1, b2)) =
                self.intersect_with(&block.vertices(lane), tmax, conservative)
            {
                hits.mask |= 1 << lane;
                (hits.t[lane], hits.b1[lane], hits.b2[lane]) = (t, b1, b2);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The lane test gives the scalar test's hits to the bit (or both miss), on random
    /// leaves and on rays aimed at their vertices and edges, where an edge function is zero,
    /// with and without the conservative bound and a skipped triangle.
    #[test]
    fn lane_test_gives_the_scalar_tests_bits() {
        let mut sampler = crate::math::Sampler::for_pixel(5, 0);
        let mut point = || {
            Vec3A::new(
                sampler.next_1d() * 4.0 - 2.0,
                sampler.next_1d() * 4.0 - 2.0,
                sampler.next_1d() * 4.0 - 2.0,
            )
        };
        let (mut hit_lanes, mut exact_hits) = (0, 0);
        for k in 0..20_000 {
            let count = 1 + k % 3;
            let triangles: Vec<[Vec3A; 3]> =
                (0..count).map(|_| [point(), point(), point()]).collect();
            let mut block = LeafBlock::NONE;
            for (lane, tri) in triangles.iter().enumerate() {
                block.triangle[lane] = 100 + lane as u32;
                for (v, vertex) in tri.iter().enumerate() {
                    for axis in 0..3 {
                        block.v[v][axis][lane] = vertex[axis];
                    }
                }
            }
            let origin = point();
            let tri = &triangles[k % count];
            let target = match k % 4 {
                0 => tri[k % 3],
                1 => (tri[0] + tri[1]) * 0.5,
                _ => point(),
            };
            let dir = Vec3::from(target - origin).normalize();
            let wr = WatertightRay::new(origin.into(), dir);
            let tmax = if k % 5 == 0 { 1.5 } else { f32::INFINITY };
            let conservative = k % 2 == 0;
            let skip = if k % 7 == 0 { 100 } else { u32::MAX };
            let fast = wr.intersect_block(&block, tmax, conservative, skip);
            let reference = wr.intersect_block_portable(&block, tmax, conservative, skip);
            assert_eq!(
                fast.mask, reference.mask,
                "leaf {triangles:?}, ray {origin} + t {dir}"
            );
            for lane in 0..4 {
                if fast.mask & (1 << lane) != 0 {
                    let bits = |h: &LeafHits| [h.t[lane], h.b1[lane], h.b2[lane]].map(f32::to_bits);
                    assert_eq!(bits(&fast), bits(&reference));
                    hit_lanes += 1;
                    exact_hits += (k % 4 < 2) as usize;
                }
            }
            // Each lane against the scalar test of its own triangle.
            for (lane, tri) in triangles.iter().enumerate() {
                let scalar = (block.triangle[lane] != skip)
                    .then(|| wr.intersect_with(tri, tmax, conservative))
                    .flatten();
                assert_eq!(scalar.is_some(), fast.mask & (1 << lane) != 0);
            }
        }
        // Hits occur often, also for rays through vertices and edges.
        assert!(
            hit_lanes > 4000 && exact_hits > 1000,
            "{hit_lanes} hits, {exact_hits} aimed"
        );
    }

    #[test]
    fn a_block_spans_three_cache_lines() {
        assert_eq!(std::mem::size_of::<LeafBlock>(), 160);
        assert_eq!(std::mem::align_of::<LeafBlock>(), 32);
    }

    #[test]
    fn nearest_lane_is_the_first_of_equals() {
        let hits = LeafHits {
            mask: 0b1110,
            t: [0.5, 2.0, 1.0, 1.0],
            ..LeafHits::default()
        };
        assert_eq!(hits.nearest(), Some(2));
        assert_eq!(LeafHits::default().nearest(), None);
    }
}
