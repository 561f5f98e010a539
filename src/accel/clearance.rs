//! Clearance queries: how far a point is from the nearest triangle. A random walk deep inside
//! a medium takes hundreds of short steps per millimetre; a ball around a scattering point that
//! holds no surface lets every step that stays inside it go without tracing a ray, since a
//! segment between two points of a ball lies in the ball (issue 14: a walk step should not
//! pay a traversal from the root when the next wall is known to be far).

use super::Accel;
use super::wide::{LEAF, WideNode, leaf_slots};
use glam::{Vec3, Vec3A};

/// Squared distance from `p` to the closest point of the triangle, by the Voronoi-region
/// classification of Ericson 2005 ("Real-Time Collision Detection", section 5.1.5,
/// ClosestPtPointTriangle).
fn triangle_distance2(p: Vec3A, [a, b, c]: &[Vec3A; 3]) -> f32 {
    let ab = *b - *a;
    let ac = *c - *a;
    let ap = p - *a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared(); // vertex a
    }
    let bp = p - *b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared(); // vertex b
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (ap - ab * v).length_squared(); // edge ab
    }
    let cp = p - *c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared(); // vertex c
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (ap - ac * w).length_squared(); // edge ac
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - (*c - *b) * w).length_squared(); // edge bc
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (ap - ab * v - ac * w).length_squared() // the face
}

/// Squared distances from `q` to the node's 8 child boxes (the exact bounds of their
/// triangles; an empty slot's box is empty, at infinite distance), axis by axis so that the
/// 8 lanes vectorize.
#[inline(always)]
fn child_box_distances2(node: &WideNode, q: Vec3A) -> [f32; 8] {
    let axis = |a: usize| {
        let (lo, hi, x) = (&node.planes[2 * a], &node.planes[2 * a + 1], q[a]);
        let mut d = [0.0f32; 8];
        for i in 0..8 {
            let g = (lo[i] - x).max(x - hi[i]).max(0.0);
            d[i] = g * g;
        }
        d
    };
    let (dx, dy, dz) = (axis(0), axis(1), axis(2));
    let mut d = [0.0f32; 8];
    for i in 0..8 {
        d[i] = dx[i] + dy[i] + dz[i];
    }
    d
}

/// A triangle that a clearance query found within its `min_useful` distance: the caller can
/// ask whether it is still that near to a later point ([`Accel::is_within`]), which costs one
/// triangle where a failing query searches many.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearTriangle(u32);

impl NearTriangle {
    /// A handle naming no triangle: its distance is infinite.
    const NONE: NearTriangle = NearTriangle(u32::MAX);
}

impl Accel {
    /// The radius of a ball around `p` that no triangle enters, at most `max_useful`, or
    /// Err(the triangle found) if some triangle lies within `min_useful` (the caller has no
    /// use for a smaller ball, and the search stops as soon as it finds one). The radius is a
    /// lower bound on the distance, not the distance: a leaf whose box lies at least
    /// `min_useful` away counts at its box's distance, without testing its triangles, since a
    /// ball that reaches `min_useful` is all the caller needs and the triangles cost more than
    /// the little radius they would add (the ball stays within a leaf's diagonal of the exact
    /// one). Any triangle within `min_useful` is still found. The radius is shrunk by a bound
    /// on the rounding of the distances, so that it is conservative.
    pub fn clearance(
        &self,
        p: Vec3,
        min_useful: f32,
        max_useful: f32,
    ) -> Result<f32, NearTriangle> {
        if self.wide.is_empty() {
            return Ok(max_useful);
        }
        let q = Vec3A::from(p);
        let min2 = min_useful * min_useful;
        let mut best2 = max_useful * max_useful;
        // (node, squared distance to its box) still to visit, depth first.
        let mut stack = super::traverse::Stack::new();
        stack.push_all(&[(0, 0.0)]); // the root
        while let Some((index, d2)) = stack.pop() {
            if d2 >= best2 {
                continue;
            }
            let node = &self.wide[index as usize];
            let mut inner = [(0u32, 0.0f32); 8];
            let mut n = 0;
            let child_d2 = child_box_distances2(node, q);
            for (&cd2, &code) in child_d2.iter().zip(&node.children) {
                if cd2 >= best2 {
                    continue;
                }
                if code & LEAF != 0 {
                    // No triangle of this leaf is nearer than its box, and none can make the
                    // query fail: the box's distance is a valid, cheaper bound.
                    if cd2 >= min2 {
                        best2 = cd2;
                        continue;
                    }
                    for slot in leaf_slots(code) {
                        let t2 = triangle_distance2(q, &self.triangles[slot as usize]);
                        if t2 < best2 {
                            best2 = t2;
                            if best2 < min2 {
                                return Err(NearTriangle(slot));
                            }
                        }
                    }
                } else {
                    super::traverse::prefetch_node(&self.wide[code as usize]);
                    inner[n] = (code, cd2);
                    n += 1;
                }
            }
            // The nearest child goes on top, so that it is searched first and shrinks the
            // radius that prunes the rest.
            if let Some(nearest) = (0..n).min_by(|&a, &b| inner[a].1.total_cmp(&inner[b].1)) {
                inner.swap(nearest, n - 1);
            }
            if !stack.push_all(&inner[..n]) {
                // Deeper than any tree lucent builds: no ball, not a wrong one.
                return Err(NearTriangle::NONE);
            }
        }
        // Rounding of the coordinates' differences and of the squared sums: a few ulps of the
        // largest magnitude involved.
        let radius = best2.sqrt();
        let slack = 16.0 * f32::EPSILON * (q.abs().max_element() + radius) + 1e-7;
        let safe = radius - slack;
        if safe >= min_useful {
            Ok(safe)
        } else {
            // Rounding alone took the ball below `min_useful`; the search kept no handle on
            // the triangle, so the caller will query again.
            Err(NearTriangle::NONE)
        }
    }

    /// Whether a triangle that a clearance query found lies within `radius` of `p` (never
    /// for a handle that names none), computed as the query computes it: if so, a query at
    /// `p` with `min_useful = radius` would fail.
    pub fn is_within(&self, near: NearTriangle, p: Vec3, radius: f32) -> bool {
        self.triangles
            .get(near.0 as usize)
            .is_some_and(|t| triangle_distance2(p.into(), t) < radius * radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    /// The triangles' distances by brute force: every triangle, densely sampled points on it.
    fn sampled_distance(p: Vec3, positions: &[Vec3], indices: &[[u32; 3]]) -> f32 {
        let mut best = f32::INFINITY;
        let n = 40;
        for t in indices {
            let [a, b, c] = t.map(|k| positions[k as usize]);
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                    let x = a + (b - a) * u + (c - a) * v;
                    best = best.min(x.distance(p));
                }
            }
        }
        best
    }

    #[test]
    fn point_triangle_distance_matches_sampling_in_every_region() {
        let tri = [
            Vec3A::new(0.0, 0.0, 0.0),
            Vec3A::new(2.0, 0.0, 0.0),
            Vec3A::new(0.5, 1.5, 0.0),
        ];
        let positions = tri.map(Vec3::from);
        let mut sampler = Sampler::for_pixel(7, 0);
        for _ in 0..300 {
            let p = Vec3::new(
                sampler.next_1d() * 5.0 - 1.5,
                sampler.next_1d() * 5.0 - 1.5,
                sampler.next_1d() * 2.0 - 1.0,
            );
            let exact = triangle_distance2(p.into(), &tri).sqrt();
            let sampled = sampled_distance(p, &positions, &[[0, 1, 2]]);
            // The sampled minimum is above the exact one by at most the lattice spacing's
            // half-diagonal (2.0/40 at most along an edge).
            assert!(
                exact <= sampled + 1e-5 && sampled - exact < 0.06,
                "at {p}: {exact} against sampled {sampled}"
            );
        }
    }

    #[test]
    fn clearance_lies_within_a_leaf_diagonal_below_the_nearest_triangle() {
        let mesh = crate::geometry::mesh::Mesh::icosphere(3);
        let (positions, indices) = (&mesh.positions, &mesh.indices);
        let accel = Accel::build(positions, indices);
        // Leaves beyond `min_useful` count at their boxes' distance, which no triangle in the
        // box exceeds by more than the box's diagonal: the clearance lies within the largest
        // leaf diagonal below the exact distance.
        let diagonal = accel
            .wide
            .iter()
            .flat_map(|n| {
                (0..8).filter(|&c| n.children[c] & LEAF != 0).map(|c| {
                    let extent = |a: usize| n.planes[2 * a + 1][c] - n.planes[2 * a][c];
                    Vec3::new(extent(0), extent(1), extent(2)).length()
                })
            })
            .fold(0.0f32, f32::max);
        assert!(diagonal > 0.0 && diagonal < 0.5, "leaf diagonal {diagonal}");
        let mut sampler = Sampler::for_pixel(11, 0);
        let mut balls = 0;
        for _ in 0..300 {
            let p = Vec3::new(
                sampler.next_1d() * 3.0 - 1.5,
                sampler.next_1d() * 3.0 - 1.5,
                sampler.next_1d() * 3.0 - 1.5,
            );
            let exact = indices
                .iter()
                .map(|t| triangle_distance2(p.into(), &t.map(|k| positions[k as usize].into())))
                .fold(f32::INFINITY, f32::min)
                .sqrt();
            match accel.clearance(p, 0.05, 10.0) {
                Ok(r) => {
                    assert!(
                        r <= exact && exact - r <= diagonal + 1e-5,
                        "at {p}: clearance {r} against {exact}"
                    );
                    balls += 1;
                }
                Err(near) => {
                    assert!(exact < 0.05 + 1e-5, "at {p}: none, but {exact} away");
                    // The triangle it names is the one that made the query fail, and no
                    // triangle is nearer than the nearest.
                    assert!(
                        accel.is_within(near, p, 0.05),
                        "at {p}: {near:?} not within"
                    );
                    assert!(!accel.is_within(near, p, exact * 0.999), "at {p}: {near:?}");
                }
            }
            // A cap below every leaf's distance is returned as it is.
            if exact > 0.1 + diagonal {
                let r = accel.clearance(p, 0.05, 0.1).unwrap();
                assert!(r <= 0.1 && r > 0.1 - 1e-5, "at {p}: capped clearance {r}");
            }
        }
        assert!(balls > 200, "{balls} balls");
    }
}
