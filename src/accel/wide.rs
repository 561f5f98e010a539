//! obvhs's compressed-wide nodes decoded once, at build time, into the form lucent's traversal
//! tests (issue 14: obvhs stays the BVH, used at its best). A CwBvh node stores its 8 child
//! boxes as bytes on a per-node grid (Ylitie, Karras & Laine 2017, "Efficient incoherent ray
//! traversal on GPUs through compressed wide BVHs", section 3.1), which keeps a node in 80
//! bytes but makes every visit widen, convert and scale 48 bytes before the slab test; its
//! children's indices and leaf ranges are decoded from per-child meta bytes on every visit too.
//! A [`WideNode`] holds the same tree, node for node, with the boxes as f32 planes and each
//! child's traversal code ready: the layout of Embree's 8-wide nodes (Wald et al. 2014,
//! "Embree: a kernel framework for efficient CPU ray tracing", section 4.1). Four cache lines a
//! node instead of two: for the surface scenes' trees the shorter node test is worth more.

use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::node::CwBvhNode;

/// A stack code's mark for a leaf: the code is then the leaf's first primitive slot shifted
/// by 2, with its primitive count (1 to 3) in the low bits; without it, a node index.
pub const LEAF: u32 = 1 << 31;

/// One node's 8 child boxes and children.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct WideNode {
    /// The child boxes' planes, 8 children per row: row 2a holds the minima along axis a and
    /// row 2a + 1 the maxima. An empty child slot has minima +∞ and maxima −∞, which every
    /// slab test rejects (its entry is +∞ and its exit −∞, whatever the ray), so no test needs
    /// a mask of occupied slots.
    pub planes: [[f32; 8]; 6],
    /// Each child's traversal code (a node index, or [`LEAF`] with its primitives); 0 for an
    /// empty slot, which is never entered.
    pub children: [u32; 8],
}

impl WideNode {
    /// The node's child boxes as f32 planes, each rounded outward from the grid's exact value
    /// (p + e·q, a CwBvh node's box for child byte q), so that no decoded box is smaller
    /// than the box obvhs's own traversal tests.
    pub fn from_cwbvh(node: &CwBvhNode) -> WideNode {
        let e = node.compute_extent();
        let p = glam::Vec3A::from(node.p);
        let bytes = [
            (&node.child_min_x, &node.child_max_x),
            (&node.child_min_y, &node.child_max_y),
            (&node.child_min_z, &node.child_max_z),
        ];
        let mut planes = [[f32::INFINITY; 8], [f32::NEG_INFINITY; 8]].repeat(3);
        let mut children = [0u32; 8];
        for child in 0..8 {
            if node.is_child_empty(child) {
                continue;
            }
            for (axis, (min, max)) in bytes.iter().enumerate() {
                // Exact in f64 up to far below an f32 ulp (e is a power of two and q < 256).
                let grid = |q: u8| p[axis] as f64 + e[axis] as f64 * q as f64;
                planes[2 * axis][child] = round_down(grid(min[child]));
                planes[2 * axis + 1][child] = round_up(grid(max[child]));
            }
            children[child] = child_code(node, child);
        }
        WideNode {
            planes: planes.try_into().expect("6 rows"),
            children,
        }
    }
}

impl WideNode {
    /// Bit i set where child i is a leaf (an empty slot, code 0, counts as a node, but no
    /// ray enters it).
    #[inline(always)]
    pub fn leaf_mask(&self) -> u32 {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        // SAFETY: AVX2 is enabled for the whole build (the cfg above); the load reads the 8
        // codes (unaligned form).
        unsafe {
            use std::arch::x86_64::*;
            // A leaf's code has its sign bit set ([`LEAF`]): one mask extraction.
            let codes = _mm256_loadu_si256(self.children.as_ptr().cast());
            _mm256_movemask_ps(_mm256_castsi256_ps(codes)) as u32
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            let mut mask = 0;
            for (i, code) in self.children.iter().enumerate() {
                mask |= ((code & LEAF != 0) as u32) << i;
            }
            mask
        }
    }
}

/// The largest f32 not above `x`.
fn round_down(x: f64) -> f32 {
    let r = x as f32;
    if r as f64 > x { r.next_down() } else { r }
}

/// The smallest f32 not below `x`.
fn round_up(x: f64) -> f32 {
    let r = x as f32;
    if (r as f64) < x { r.next_up() } else { r }
}

/// A child's traversal code, from obvhs's encoding (obvhs 0.4, `cwbvh/node.rs`): an inner
/// child's node comes after the node's inner children in lower slots, from `child_base_idx`;
/// a leaf's meta byte holds its first primitive's offset from `primitive_base_idx` in its low
/// 5 bits and its count in unary in its high 3.
fn child_code(node: &CwBvhNode, child: usize) -> u32 {
    if node.is_leaf(child) {
        let (first, count) = node.child_primitives(child);
        LEAF | (first << 2) | count
    } else {
        node.child_node_index(child)
    }
}

/// Every CwBvh node decoded, in the same order (so node indices carry over), on huge pages
/// like the rest of the tree.
pub fn decode(bvh: &CwBvh) -> Vec<WideNode> {
    crate::system::collect_on_huge_pages(bvh.nodes.iter().map(WideNode::from_cwbvh))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each decoded box contains the box obvhs decodes (its `child_aabb`, the box its own
    /// traversal tests) and exceeds it by at most an f32 rounding; each code names the node
    /// or primitives obvhs's accessors name; empty slots are empty.
    #[test]
    fn decoded_nodes_hold_obvhs_boxes_and_children() {
        let mesh = crate::geometry::mesh::Mesh::icosphere(3);
        let accel = super::super::Accel::build(&mesh.positions, &mesh.indices);
        let bvh = accel.bvh.as_ref().unwrap();
        let mut leaves = 0;
        for (node, wide) in bvh.nodes.iter().zip(&decode(bvh)) {
            for child in 0..8 {
                if node.is_child_empty(child) {
                    for axis in 0..3 {
                        assert_eq!(wide.planes[2 * axis][child], f32::INFINITY);
                        assert_eq!(wide.planes[2 * axis + 1][child], f32::NEG_INFINITY);
                    }
                    continue;
                }
                let b = node.child_aabb(child);
                for axis in 0..3 {
                    let (lo, hi) = (
                        wide.planes[2 * axis][child],
                        wide.planes[2 * axis + 1][child],
                    );
                    let tol = 4.0 * f32::EPSILON * b.min[axis].abs().max(b.max[axis].abs());
                    assert!(lo <= b.min[axis] && b.min[axis] - lo <= tol, "{lo} {b:?}");
                    assert!(hi >= b.max[axis] && hi - b.max[axis] <= tol, "{hi} {b:?}");
                }
                let code = wide.children[child];
                if node.is_leaf(child) {
                    let (first, count) = node.child_primitives(child);
                    assert_eq!(
                        (code & LEAF, (code & !LEAF) >> 2, code & 3),
                        (LEAF, first, count)
                    );
                    leaves += 1;
                } else {
                    assert_eq!(code, node.child_node_index(child));
                }
            }
        }
        assert!(leaves * 3 >= mesh.indices.len());
    }
}
