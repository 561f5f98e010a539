//! lucent's own traversal of obvhs's compressed-wide BVH (issue 14: obvhs stays the BVH, used at
//! its best), over its nodes decoded into [`WideNode`]s. obvhs 0.4 tests a node's 8 quantized
//! child boxes 4 at a time, building each lane from a scalar byte conversion, and visits hit
//! children in the fixed octant order baked into the tree; its closest-hit search therefore
//! cannot drop a stacked child that lies beyond the closest hit found since. This traversal
//! - tests all 8 child boxes at once (the loops below are written so that they vectorize to 8
//!   lanes under AVX2, and the AVX2 build uses intrinsics), and
//! - for closest hits keeps each stacked child's entry distance and visits children nearest
//!   first, skipping any that starts beyond the closest hit found so far (the ordered traversal
//!   of Embree, Wald et al. 2014, "Embree: a kernel framework for efficient CPU ray tracing",
//!   section 4.2).
//!
//! Robustness: slab distances are (plane − origin) · (1/d), with reciprocals of directions
//! clamped away from zero (so that no 0·∞ arises), and a child's exit distance is enlarged by
//! 2γ₃ relative (the conservative slab test of pbrt-v4, Pharr, Jakob & Humphreys 2023, section
//! 6.8.2), so a box is never missed by rounding; the boxes are their triangles' exact bounds
//! (see `wide`). The caller's origin shift (see `Accel::shifted_ray`) keeps every
//! box that holds a hit in (0, tmax) at an exit distance well above zero.

use super::wide::{LEAF, WideNode, leaf_slots};
use crate::system::prefetch_lines;
use glam::Vec3A;
use std::mem::MaybeUninit;

/// Entries on the traversal stack. Each level pushes at most 7, and lucent's trees are far
/// shallower than 512 / 7 levels; a deeper one falls back to obvhs's traversal (`None`).
const STACK: usize = 512;

/// The exit distance's relative enlargement 1 + 2γ₃ (pbrt-v4, section 6.8.2).
const EXIT_SCALE: f32 = 1.0 + 2.0 * gamma3();

const fn gamma3() -> f32 {
    let e = 3.0 * f32::EPSILON * 0.5;
    e / (1.0 - e)
}

/// A ray as the node test needs it.
pub struct NodeRay {
    origin: [f32; 3],
    inv_dir: [f32; 3],
    /// Per axis, the row of [`WideNode::planes`] the ray meets first (the minima for a
    /// positive direction) and the row it meets last.
    near: [usize; 3],
    far: [usize; 3],
}

impl NodeRay {
    pub fn new(origin: Vec3A, dir: Vec3A) -> Self {
        // Embree's clamp of the direction before its reciprocal: the slab distances stay
        // finite, so a box plane through the origin gives 0, never 0·∞ = NaN.
        const MIN_DIR: f32 = 1e-18;
        let small = dir.abs().cmplt(Vec3A::splat(MIN_DIR));
        let d = Vec3A::select(small, Vec3A::splat(MIN_DIR).copysign(dir), dir);
        let negative = [d.x < 0.0, d.y < 0.0, d.z < 0.0].map(usize::from);
        NodeRay {
            origin: origin.to_array(),
            inv_dir: d.recip().to_array(),
            near: [0, 1, 2].map(|a| 2 * a + negative[a]),
            far: [0, 1, 2].map(|a| 2 * a + 1 - negative[a]),
        }
    }
}

/// Entry distances (clamped at 0) to the node's 8 child boxes and the mask of those the ray
/// enters before `tmax` (empty child slots are never entered: see [`WideNode::planes`]).
///
/// With AVX2 (lucent's default build, x86-64-v3) the 8 boxes are one vector each way, written
/// with intrinsics: the portable loop below compiles to the same arithmetic, but LLVM builds its
/// masks with scalar compares and shuffles. Both versions round the same operations in the
/// same order, so they give the same bits.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
fn child_entries(node: &WideNode, ray: &NodeRay, tmax: f32) -> ([f32; 8], u32) {
    use std::arch::x86_64::*;
    // SAFETY: this version is compiled only where AVX2 is enabled for the whole build (the
    // cfg above); the loads read whole 8-float rows of the node and the store writes 8 floats
    // into an 8-float array (both unaligned forms, so no alignment is assumed).
    unsafe {
        let slab = |row: usize, axis: usize| {
            let plane = _mm256_loadu_ps(node.planes[row].as_ptr());
            let rel = _mm256_sub_ps(plane, _mm256_set1_ps(ray.origin[axis]));
            _mm256_mul_ps(rel, _mm256_set1_ps(ray.inv_dir[axis]))
        };
        let (nx, ny, nz) = (
            slab(ray.near[0], 0),
            slab(ray.near[1], 1),
            slab(ray.near[2], 2),
        );
        let (fx, fy, fz) = (
            slab(ray.far[0], 0),
            slab(ray.far[1], 1),
            slab(ray.far[2], 2),
        );
        // maxps(a, b) is a > b ? a : b and minps(a, b) is a < b ? a : b, as in the portable loop.
        let entry = _mm256_max_ps(
            _mm256_max_ps(nx, ny),
            _mm256_max_ps(nz, _mm256_setzero_ps()),
        );
        let exit = _mm256_mul_ps(
            _mm256_min_ps(
                _mm256_min_ps(fx, fy),
                _mm256_min_ps(fz, _mm256_set1_ps(tmax)),
            ),
            _mm256_set1_ps(EXIT_SCALE),
        );
        let entered = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(entry, exit)) as u32;
        let mut entries = [0.0f32; 8];
        _mm256_storeu_ps(entries.as_mut_ptr(), entry);
        (entries, entered)
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
#[inline(always)]
fn child_entries(node: &WideNode, ray: &NodeRay, tmax: f32) -> ([f32; 8], u32) {
    child_entries_portable(node, ray, tmax)
}

/// The node test in plain Rust (the fallback without AVX2, and the AVX2 version's reference).
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "avx2"))))]
#[inline(always)]
fn child_entries_portable(node: &WideNode, ray: &NodeRay, tmax: f32) -> ([f32; 8], u32) {
    let slab = |row: usize, axis: usize, i: usize| {
        (node.planes[row][i] - ray.origin[axis]) * ray.inv_dir[axis]
    };
    let mut entry = [0.0f32; 8];
    let mut exit = [0.0f32; 8];
    for i in 0..8 {
        let [tnx, tny, tnz] = [0, 1, 2].map(|a| slab(ray.near[a], a, i));
        let [tfx, tfy, tfz] = [0, 1, 2].map(|a| slab(ray.far[a], a, i));
        // Comparisons rather than f32::max/min: no NaN arises, and these compile to plain
        // vector max/min.
        let max = |a: f32, b: f32| if a > b { a } else { b };
        let min = |a: f32, b: f32| if a < b { a } else { b };
        entry[i] = max(max(tnx, tny), max(tnz, 0.0));
        exit[i] = min(min(tfx, tfy), min(tfz, tmax)) * EXIT_SCALE;
    }
    let mut mask = 0u32;
    for i in 0..8 {
        mask |= ((entry[i] <= exit[i]) as u32) << i;
    }
    (entry, mask)
}

/// The traversal stack: (code, entry distance) pairs in a fixed array that is not cleared
/// first (clearing 4 KB per ray cost more than the traversal of a small scene). The clearance
/// search keeps (node, squared distance) pairs on it.
pub(super) struct Stack {
    entries: [MaybeUninit<(u32, f32)>; STACK],
    len: usize,
}

impl Stack {
    #[inline(always)]
    pub(super) fn new() -> Self {
        Stack {
            entries: [const { MaybeUninit::uninit() }; STACK],
            len: 0,
        }
    }

    /// Pushes the entries in order; false (and nothing pushed) if they do not fit.
    #[inline(always)]
    pub(super) fn push_all(&mut self, items: &[(u32, f32)]) -> bool {
        let end = self.len + items.len();
        if end > STACK {
            return false;
        }
        for (slot, item) in self.entries[self.len..end].iter_mut().zip(items) {
            slot.write(*item);
        }
        self.len = end;
        true
    }

    /// The 8 slots above the top, to be written in place and then kept by [`Stack::commit`]
    /// (None if they do not fit).
    #[inline(always)]
    fn reserve(&mut self) -> Option<&mut [MaybeUninit<(u32, f32)>; 8]> {
        self.entries
            .get_mut(self.len..self.len + 8)?
            .try_into()
            .ok()
    }

    /// Keeps the first `n` entries written through [`Stack::reserve`].
    #[inline(always)]
    fn commit(&mut self, n: usize) {
        self.len += n;
    }

    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<(u32, f32)> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: every entry below `len` was written by `push_all` or through `reserve`.
        Some(unsafe { self.entries[self.len].assume_init() })
    }
}

/// Asks for the memory of the child that stack code `code` names: a node, or a leaf's
/// triangles, which start at `leaf_address(first slot)`. Without a branch on which (which
/// children are leaves follows no pattern a branch predictor learns): the four lines from
/// there hold a node (256 bytes, aligned) or a leaf of up to 3 triangles (144 bytes from a
/// 16-byte boundary); a smaller leaf's extra lines are its neighbours, often visited next.
#[inline(always)]
fn prefetch_child(nodes: &[WideNode], code: u32, leaf_address: &impl Fn(u32) -> *const u8) {
    let node = nodes.as_ptr().wrapping_add(code as usize).cast::<u8>();
    let leaf = leaf_address(leaf_slots(code).start);
    prefetch_lines(if code & LEAF == 0 { node } else { leaf }, 4);
}

/// Asks for the four cache lines of a node.
#[inline(always)]
pub(super) fn prefetch_node(node: &WideNode) {
    prefetch_lines((node as *const WideNode).cast(), 4);
}

/// Shadow-ray traversal: stops at the first primitive that `blocks`. Children are visited in
/// no particular order: most shadow rays are unblocked and visit every box they enter, so
/// sorting would cost more than an early occluder saves. Returns Some(blocked), or None if
/// the tree was too deep for the fixed stack.
#[inline(always)]
pub fn occluded(
    nodes: &[WideNode],
    ray: &NodeRay,
    tmax: f32,
    mut blocks: impl FnMut(u32) -> bool,
) -> Option<bool> {
    let mut blocked = false;
    // `unordered` is false only when the stack overflowed, not when `blocks` stopped it.
    unordered(nodes, ray, tmax, |slot| {
        blocked = blocks(slot);
        blocked
    })
    .then_some(blocked)
}

/// A closest-hit search's primitive test: `test(slot, tmax)` intersects BVH primitive `slot`
/// and returns its distance if it is below `tmax` (distances on the scale of the search's ray).
pub trait LeafTest {
    fn test(&mut self, slot: u32, tmax: f32) -> Option<f32>;
}

/// What a traversal reports as it goes: a no-op for the renderer (`()`, compiled away), counts
/// for the benchmark.
pub trait Counter {
    fn node(&mut self) {}
    fn triangle(&mut self) {}
}

impl Counter for () {}

impl Counter for super::TraversalCounts {
    fn node(&mut self) {
        self.nodes += 1;
    }
    fn triangle(&mut self) {
        self.triangles += 1;
    }
}

/// Closest-hit traversal, nearest child first, testing primitives with `test`. Returns the slot and
/// distance of the closest hit below `tmax`, or `Some(None)` for a miss; `None` if the tree was
/// too deep for the fixed stack (the caller then uses obvhs's traversal).
#[inline(always)]
pub fn closest(
    nodes: &[WideNode],
    ray: &NodeRay,
    tmax: f32,
    test: &mut impl LeafTest,
    leaf_address: impl Fn(u32) -> *const u8,
    counter: &mut impl Counter,
) -> Option<Option<(u32, f32)>> {
    let mut best_t = tmax;
    let mut best = None;
    let mut stack = Stack::new();
    let mut current = 0u32; // the root
    loop {
        if current & LEAF == 0 {
            let node = &nodes[current as usize];
            counter.node();
            let (entry, mut mask) = child_entries(node, ray, best_t);
            // Most nodes have one child hit or none (on the surface scene's rays, 44% and
            // 19%): those skip the sort and the stack.
            if mask != 0 && mask & (mask - 1) == 0 {
                current = node.children[mask.trailing_zeros() as usize];
                prefetch_child(nodes, current, &leaf_address);
                continue;
            }
            if mask != 0 {
                // Two or more children: sorted straight onto the stack, nearest on top, which
                // is then visited (the rest wait farthest first).
                let entries = stack.reserve()?;
                let mut n = 0;
                while mask != 0 {
                    let child = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let t = entry[child];
                    let code = node.children[child];
                    prefetch_child(nodes, code, &leaf_address);
                    // SAFETY (the reads): slots below `n` were written in this loop.
                    let mut k = n;
                    while k > 0 && unsafe { entries[k - 1].assume_init().1 } < t {
                        entries[k] = entries[k - 1];
                        k -= 1;
                    }
                    entries[k].write((code, t));
                    n += 1;
                }
                // SAFETY: n >= 2 slots were written.
                current = unsafe { entries[n - 1].assume_init().0 };
                stack.commit(n - 1);
                continue;
            }
        } else {
            for slot in leaf_slots(current) {
                counter.triangle();
                if let Some(t) = test.test(slot, best_t) {
                    best_t = t;
                    best = Some((slot, t));
                }
            }
        }
        // Next: the nearest stacked entry that starts before the closest hit.
        loop {
            let Some((code, t)) = stack.pop() else {
                return Some(best);
            };
            if t <= best_t * EXIT_SCALE {
                current = code;
                break;
            }
        }
    }
}

/// Every primitive slot whose child box the ray enters before `tmax`, visited in no particular
/// order (for all-hits queries).  Returns false if the tree was too deep for the fixed stack.
#[inline(always)]
pub fn every(nodes: &[WideNode], ray: &NodeRay, tmax: f32, mut visit: impl FnMut(u32)) -> bool {
    unordered(nodes, ray, tmax, |slot| {
        visit(slot);
        false
    })
}

/// Visits the primitive slots whose child boxes the ray enters, depth first in slot order,
/// until `visit` returns true. Returns false if the tree was too deep for the fixed stack
/// (and traversal stopped there), true otherwise.
#[inline(always)]
fn unordered(
    nodes: &[WideNode],
    ray: &NodeRay,
    tmax: f32,
    mut visit: impl FnMut(u32) -> bool,
) -> bool {
    let mut stack = Stack::new();
    stack.push_all(&[(0, 0.0)]); // the root
    while let Some((index, _)) = stack.pop() {
        let node = &nodes[index as usize];
        let (_, mask) = child_entries(node, ray, tmax);
        // Stack the inner nodes first and ask for their memory (they are visited later), then
        // test the leaves.
        let leaves = mask & node.leaf_mask();
        let mut inner = mask & !leaves;
        while inner != 0 {
            let code = node.children[inner.trailing_zeros() as usize];
            inner &= inner - 1;
            prefetch_node(&nodes[code as usize]);
            if !stack.push_all(&[(code, 0.0)]) {
                return false;
            }
        }
        let mut leaves = leaves;
        while leaves != 0 {
            let child = leaves.trailing_zeros() as usize;
            leaves &= leaves - 1;
            for slot in leaf_slots(node.children[child]) {
                if visit(slot) {
                    return true;
                }
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The 8-lane node test against the slab test on each child's box, done in f64: every
    /// box the exact test enters must be entered, and the entry distances agree. The AVX2
    /// version is checked against the portable one on the same rays.
    #[test]
    fn node_test_enters_every_box_the_exact_slab_test_enters() {
        let mesh = crate::geometry::mesh::Mesh::icosphere(3);
        let accel = super::super::Accel::build(&mesh.positions, &mesh.indices);
        let bvh = accel.bvh.as_ref().unwrap();
        let mut sampler = crate::math::Sampler::for_pixel(3, 0);
        let mut checked = 0;
        for k in 0..2000 {
            let o = Vec3::new(
                sampler.next_1d() * 4.0 - 2.0,
                sampler.next_1d() * 4.0 - 2.0,
                sampler.next_1d() * 4.0 - 2.0,
            );
            let mut d = crate::math::square_to_uniform_sphere(sampler.next_2d());
            // Axis-parallel rays too, where a reciprocal is clamped.
            if k % 5 == 0 {
                d = Vec3::new(0.0, if d.y < 0.0 { -1.0 } else { 1.0 }, 0.0);
            }
            let ray = NodeRay::new(o.into(), d.into());
            for (node, wide) in bvh.nodes.iter().zip(&accel.wide) {
                let (entry, mask) = child_entries(wide, &ray, 10.0);
                // The AVX2 version (where built) gives the portable version's bits.
                let (portable_entry, portable_mask) = child_entries_portable(wide, &ray, 10.0);
                assert_eq!(mask, portable_mask);
                for (child, (fast, portable)) in entry.iter().zip(&portable_entry).enumerate() {
                    if mask & (1 << child) != 0 {
                        assert_eq!(fast.to_bits(), portable.to_bits());
                    }
                }
                for child in 0..8 {
                    if node.is_child_empty(child) {
                        assert_eq!(mask & (1 << child), 0);
                        continue;
                    }
                    let lo_hi =
                        |a: usize| (wide.planes[2 * a][child], wide.planes[2 * a + 1][child]);
                    let (mut t0, mut t1) = (0.0f64, 10.0f64);
                    for a in 0..3 {
                        let (o, d) = (o[a] as f64, d[a] as f64);
                        let (lo, hi) = (lo_hi(a).0 as f64, lo_hi(a).1 as f64);
                        if d == 0.0 {
                            if o < lo || o > hi {
                                t1 = -1.0;
                            }
                            continue;
                        }
                        let (ta, tb) = ((lo - o) / d, (hi - o) / d);
                        t0 = t0.max(ta.min(tb));
                        t1 = t1.min(ta.max(tb));
                    }
                    if t0 <= t1 {
                        assert!(
                            mask & (1 << child) != 0,
                            "box {:?} missed by {o} + t {d} in [{t0}, {t1}]",
                            [0, 1, 2].map(lo_hi)
                        );
                        // The f32 slab distances are (plane − o)·(1/d): three roundings of
                        // the binding terms, at most about 10 here, so well under 1e-5.
                        assert!(
                            (entry[child] as f64 - t0).abs() <= 1e-5 * (1.0 + t0),
                            "entry {} against {t0}",
                            entry[child]
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 2000, "only {checked} boxes entered");
    }
}
