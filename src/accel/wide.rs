//! obvhs's compressed-wide nodes decoded once, at build time, into the form lucent's traversal
//! tests (issue 14: obvhs stays the BVH, used at its best). A CwBvh node stores its 8 child
//! boxes as bytes on a per-node grid (Ylitie, Karras & Laine 2017, "Efficient incoherent ray
//! traversal on GPUs through compressed wide BVHs", section 3.1), which keeps a node in 80
//! bytes but makes every visit widen, convert and scale 48 bytes before the slab test; its
//! children's indices and leaf ranges are decoded from per-child meta bytes on every visit too.
//! A [`WideNode`] holds the same tree, node for node, with each child's box as f32 planes and
//! its traversal code ready: the layout of Embree's 8-wide nodes (Wald et al. 2014, "Embree: a
//! kernel framework for efficient CPU ray tracing", section 4.1). The boxes are not obvhs's
//! grid boxes but the exact bounds of the triangles under each child ([`tighten`]), which the
//! grid rounds outward by up to 1/255 of a node's extent. Four cache lines a node instead of
//! two: for the surface scenes' trees the shorter node test is worth more.

use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::node::CwBvhNode;

/// A stack code's mark for a leaf: the code is then the leaf's first primitive slot shifted
/// by 2, with its primitive count (1 to 3) in the low bits; without it, a node index.
pub const LEAF: u32 = 1 << 31;

/// The primitive slots of leaf code `code` (one with [`LEAF`] set).
#[inline(always)]
pub fn leaf_slots(code: u32) -> std::ops::Range<u32> {
    let first = (code & !LEAF) >> 2;
    first..first + (code & 3)
}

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
    /// The node's children's codes, its empty slots marked empty; the boxes are filled in by
    /// [`tighten`].
    fn from_cwbvh(node: &CwBvhNode) -> WideNode {
        let mut planes = [[0.0; 8]; 6];
        let mut children = [0u32; 8];
        for child in 0..8 {
            if node.is_child_empty(child) {
                for axis in 0..3 {
                    planes[2 * axis][child] = f32::INFINITY;
                    planes[2 * axis + 1][child] = f32::NEG_INFINITY;
                }
            } else {
                children[child] = child_code(node, child);
            }
        }
        WideNode { planes, children }
    }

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

/// Every CwBvh node decoded, in the same order (so node indices carry over), with each
/// child's exact box, on huge pages like the rest of the tree. `triangles` are the tree's
/// triangles in primitive slot order.
pub fn decode(bvh: &CwBvh, triangles: &[[glam::Vec3A; 3]]) -> Vec<WideNode> {
    let mut nodes: Vec<WideNode> = bvh.nodes.iter().map(WideNode::from_cwbvh).collect();
    if !nodes.is_empty() {
        tighten(&mut nodes, 0, triangles);
    }
    crate::system::collect_on_huge_pages(nodes.into_iter())
}

/// Sets node `index`'s child boxes, and those below it, to the exact bounds of the triangles
/// under each child (minima and maxima of vertex coordinates, so no rounding): obvhs's grid
/// rounds every box outward by up to a step, 1/255 of the node's extent, and a ray that only
/// enters a box's rounding costs a node or triangle test for nothing. Returns the node's own
/// bounds. Recursion is as deep as the tree (a few tens of levels).
fn tighten(
    nodes: &mut [WideNode],
    index: usize,
    triangles: &[[glam::Vec3A; 3]],
) -> (glam::Vec3A, glam::Vec3A) {
    use glam::Vec3A;
    let mut bounds = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
    for child in 0..8 {
        if nodes[index].planes[0][child] > nodes[index].planes[1][child] {
            continue; // an empty slot
        }
        let code = nodes[index].children[child];
        let (lo, hi) = if code & LEAF != 0 {
            let slots = leaf_slots(code);
            triangles[slots.start as usize..slots.end as usize]
                .iter()
                .flatten()
                .fold(
                    (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
                    |(lo, hi), v| (lo.min(*v), hi.max(*v)),
                )
        } else {
            tighten(nodes, code as usize, triangles)
        };
        for axis in 0..3 {
            nodes[index].planes[2 * axis][child] = lo[axis];
            nodes[index].planes[2 * axis + 1][child] = hi[axis];
        }
        bounds = (bounds.0.min(lo), bounds.1.max(hi));
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The triangle slots under child `child` of CwBvh node `node`, by obvhs's accessors.
    fn slots_under(bvh: &CwBvh, node: usize, child: usize, out: &mut Vec<u32>) {
        let n = &bvh.nodes[node];
        if n.is_leaf(child) {
            let (first, count) = n.child_primitives(child);
            out.extend(first..first + count);
        } else {
            let inner = n.child_node_index(child) as usize;
            for c in 0..8 {
                if !bvh.nodes[inner].is_child_empty(c) {
                    slots_under(bvh, inner, c, out);
                }
            }
        }
    }

    /// Each child's box is the exact bounds of the triangles obvhs's tree puts under it
    /// (found by obvhs's own accessors) and lies inside the box obvhs's grid gives it (its
    /// `child_aabb`); each code names the node or primitives obvhs's accessors name; empty
    /// slots are empty.
    #[test]
    fn decoded_nodes_hold_exact_boxes_and_obvhs_children() {
        let mesh = crate::geometry::mesh::Mesh::icosphere(3);
        let accel = super::super::Accel::build(&mesh.positions, &mesh.indices);
        let bvh = accel.bvh.as_ref().unwrap();
        let mut leaves = 0;
        let mut tighter = 0;
        for (index, (node, wide)) in bvh
            .nodes
            .iter()
            .zip(&decode(bvh, &accel.triangles))
            .enumerate()
        {
            for child in 0..8 {
                if node.is_child_empty(child) {
                    for axis in 0..3 {
                        assert_eq!(wide.planes[2 * axis][child], f32::INFINITY);
                        assert_eq!(wide.planes[2 * axis + 1][child], f32::NEG_INFINITY);
                    }
                    continue;
                }
                let mut slots = Vec::new();
                slots_under(bvh, index, child, &mut slots);
                let b = node.child_aabb(child);
                for axis in 0..3 {
                    let coords = || {
                        slots
                            .iter()
                            .flat_map(|&s| accel.triangles[s as usize].map(|v| v[axis]))
                    };
                    let lo = coords().fold(f32::INFINITY, f32::min);
                    let hi = coords().fold(f32::NEG_INFINITY, f32::max);
                    assert_eq!(wide.planes[2 * axis][child], lo);
                    assert_eq!(wide.planes[2 * axis + 1][child], hi);
                    // obvhs's decoded box rounds once (p + e·q in f32).
                    let tol = 2.0 * f32::EPSILON * b.min[axis].abs().max(b.max[axis].abs());
                    assert!(b.min[axis] - tol <= lo && hi <= b.max[axis] + tol, "{b:?}");
                    tighter += (b.min[axis] < lo || hi < b.max[axis]) as usize;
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
        // The grid's rounding is real: most boxes shrink.
        assert!(tighter > leaves, "{tighter} of {leaves} leaves");
    }
}
