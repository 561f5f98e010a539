//! A top-down binned SAH builder for obvhs's binary BVH, converted to the CwBvh by obvhs itself.
//!
//! obvhs's own builder (PLOC: Meister & Bittner 2018) merges nodes that are each other's nearest
//! neighbour along the Morton order, and where neighbouring merge costs tie or fall monotonically
//! (20,000 copies of one triangle, the fan of a 600,000-gon) each pass merges a single pair: the
//! build becomes quadratic (60,000 fan triangles: 12 s). Binned SAH (Wald 2007, "On fast
//! construction of SAH-based bounding volume hierarchies") splits every node in linear time,
//! and a node whose centroids coincide, or one deeper than [`SAH_DEPTH`], is split at its
//! object median instead, so the depth is bounded and the build is O(n log n) for any input.

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::{Bvh2, node::Bvh2Node};

const BINS: usize = 16;
/// Below this depth splits follow the SAH; beyond it, object medians, which halve the count
/// and so bound the remaining depth by log₂ n whatever the distribution of centroids.
const SAH_DEPTH: usize = 48;

struct Builder<'a> {
    boxes: &'a [Aabb],
    centroids: Vec<Vec3A>,
    order: Vec<u32>,
    nodes: Vec<Bvh2Node>,
    max_depth: usize,
}

/// Builds a binary BVH over `boxes` with one primitive per leaf.
pub fn build_bvh2(boxes: &[Aabb]) -> Bvh2 {
    let mut b = Builder {
        boxes,
        centroids: boxes.iter().map(|a| a.center()).collect(),
        order: (0..boxes.len() as u32).collect(),
        nodes: Vec::with_capacity(2 * boxes.len()),
        max_depth: 0,
    };
    if !boxes.is_empty() {
        b.nodes.push(Bvh2Node::default());
        b.build(0, 0, boxes.len(), 0);
    }
    Bvh2 {
        nodes: b.nodes,
        primitive_indices: b.order,
        max_depth: b.max_depth.max(96),
        ..Bvh2::default()
    }
}

impl Builder<'_> {
    fn bounds(&self, begin: usize, end: usize) -> (Aabb, Aabb) {
        let mut bounds = Aabb::empty();
        let mut centroid_bounds = Aabb::empty();
        for &p in &self.order[begin..end] {
            bounds = bounds.union(&self.boxes[p as usize]);
            centroid_bounds.extend(self.centroids[p as usize]);
        }
        (bounds, centroid_bounds)
    }

    fn build(&mut self, node: usize, begin: usize, end: usize, depth: usize) {
        self.max_depth = self.max_depth.max(depth + 1);
        let (bounds, centroid_bounds) = self.bounds(begin, end);
        if end - begin == 1 {
            self.nodes[node] = Bvh2Node::new(bounds, 1, begin as u32);
            return;
        }
        let mid = self
            .sah_split(begin, end, &centroid_bounds, depth)
            .unwrap_or_else(|| self.median_split(begin, end, &centroid_bounds));
        let left = self.nodes.len();
        self.nodes.push(Bvh2Node::default());
        self.nodes.push(Bvh2Node::default());
        self.nodes[node] = Bvh2Node::new(bounds, 0, left as u32);
        self.build(left, begin, mid, depth + 1);
        self.build(left + 1, mid, end, depth + 1);
    }

    /// The object median along the longest centroid axis (by index where the centroids
    /// coincide): both halves are non-empty for any n ≥ 2.
    fn median_split(&mut self, begin: usize, end: usize, centroid_bounds: &Aabb) -> usize {
        let axis = centroid_bounds.largest_axis();
        let mid = begin + (end - begin) / 2;
        let centroids = &self.centroids;
        self.order[begin..end].select_nth_unstable_by(mid - begin, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        mid
    }

    /// The cheapest of the bin boundaries on all three axes by the surface area heuristic, the
    /// range partitioned there; None where centroids coincide or the depth is past SAH_DEPTH.
    fn sah_split(
        &mut self,
        begin: usize,
        end: usize,
        centroid_bounds: &Aabb,
        depth: usize,
    ) -> Option<usize> {
        if depth >= SAH_DEPTH {
            return None;
        }
        let extent = centroid_bounds.diagonal();
        let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, last bin on the left)
        for axis in 0..3 {
            if !(extent[axis] > 0.0) {
                continue;
            }
            let scale = BINS as f32 / extent[axis];
            let mut counts = [0u32; BINS];
            let mut boxes = [Aabb::empty(); BINS];
            for &p in &self.order[begin..end] {
                let bin = self.bin(p, axis, centroid_bounds.min[axis], scale);
                counts[bin] += 1;
                boxes[bin] = boxes[bin].union(&self.boxes[p as usize]);
            }
            // Sweep from the right, then from the left: cost = Σ count × half area per side.
            let mut right_cost = [0.0f32; BINS];
            let (mut area, mut n) = (Aabb::empty(), 0u32);
            for i in (1..BINS).rev() {
                area = area.union(&boxes[i]);
                n += counts[i];
                right_cost[i] = if n > 0 {
                    n as f32 * area.half_area()
                } else {
                    0.0
                };
            }
            let (mut area, mut n) = (Aabb::empty(), 0u32);
            for i in 0..BINS - 1 {
                area = area.union(&boxes[i]);
                n += counts[i];
                if n == 0 || n as usize == end - begin {
                    continue;
                }
                let cost = n as f32 * area.half_area() + right_cost[i + 1];
                if cost.is_finite() && best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, axis, i));
                }
            }
        }
        let (_, axis, last_left) = best?;
        let scale = BINS as f32 / extent[axis];
        let min = centroid_bounds.min[axis];
        let (mut i, mut j) = (begin, end);
        while i < j {
            if self.bin(self.order[i], axis, min, scale) <= last_left {
                i += 1;
            } else {
                j -= 1;
                self.order.swap(i, j);
            }
        }
        (i > begin && i < end).then_some(i)
    }

    fn bin(&self, p: u32, axis: usize, min: f32, scale: f32) -> usize {
        (((self.centroids[p as usize][axis] - min) * scale) as usize).min(BINS - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf_primitives(bvh: &Bvh2, node: usize, out: &mut Vec<u32>, parent: Option<&Aabb>) {
        let n = &bvh.nodes[node];
        if let Some(p) = parent {
            // A child's box lies inside its parent's.
            assert!(n.aabb().min.cmpge(p.min).all() && n.aabb().max.cmple(p.max).all());
        }
        if n.prim_count > 0 {
            out.extend(&bvh.primitive_indices[n.first_index as usize..][..n.prim_count as usize]);
        } else {
            leaf_primitives(bvh, n.first_index as usize, out, Some(n.aabb()));
            leaf_primitives(bvh, n.first_index as usize + 1, out, Some(n.aabb()));
        }
    }

    #[test]
    fn every_primitive_lands_in_exactly_one_leaf_even_when_all_coincide() {
        let unit = Aabb::new(Vec3A::ZERO, Vec3A::ONE);
        for boxes in [
            vec![unit; 1000],
            (0..1000)
                .map(|i| {
                    let x = (i as f32 * 0.37).sin() * 10.0;
                    Aabb::new(Vec3A::new(x, 0.0, 0.0), Vec3A::new(x + 0.1, 1.0, 1.0))
                })
                .collect(),
            // Geometric spacing, which peels one primitive per SAH split.
            (0..1000)
                .map(|i| {
                    let x = 0.97f32.powi(i);
                    Aabb::new(Vec3A::splat(x), Vec3A::splat(x))
                })
                .collect(),
        ] {
            let bvh = build_bvh2(&boxes);
            let mut prims = Vec::new();
            leaf_primitives(&bvh, 0, &mut prims, None);
            prims.sort_unstable();
            assert_eq!(prims, (0..boxes.len() as u32).collect::<Vec<_>>());
            assert!(bvh.max_depth <= 96, "depth {}", bvh.max_depth);
        }
    }
}
