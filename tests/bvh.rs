//! The BVH queries against a brute-force loop over every triangle, on random rays.

use glam::Vec3;
use lucent::accel::{Accel, Ray, brute_force_hits, merge_coincident_hits};
use lucent::geometry::Mesh;
use lucent::math::{Sampler, square_to_uniform_sphere};

/// A closed icosphere plus a soup of random triangles of all sizes and orientations.
fn test_geometry() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let sphere = Mesh::icosphere(3);
    let mut positions = sphere.positions.clone();
    let mut indices = sphere.indices.clone();
    let mut s = Sampler::for_pixel(11, 0);
    for _ in 0..1500 {
        let c = (s.next_2d().extend(s.next_1d()) - 0.5) * 6.0;
        let size = 0.02 + 0.5 * s.next_1d();
        let base = positions.len() as u32;
        for _ in 0..3 {
            positions.push(c + square_to_uniform_sphere(s.next_2d()) * size);
        }
        indices.push([base, base + 1, base + 2]);
    }
    (positions, indices)
}

fn random_rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut s = Sampler::for_pixel(seed, 1);
    (0..n)
        .map(|i| {
            let origin = (s.next_2d().extend(s.next_1d()) - 0.5) * 8.0;
            let dir = square_to_uniform_sphere(s.next_2d());
            // Mix infinite rays and finite segments.
            let tmax = if i % 2 == 0 {
                f32::INFINITY
            } else {
                0.5 + 4.0 * s.next_1d()
            };
            Ray::new(origin, dir, tmax)
        })
        .collect()
}

#[test]
fn closest_hit_matches_brute_force() {
    let (p, idx) = test_geometry();
    let accel = Accel::build(&p, &idx);
    let mut hits = 0;
    for ray in random_rays(20_000, 5) {
        let brute = brute_force_hits(&p, &idx, &ray);
        let bvh = accel.intersect(&ray);
        match (brute.first(), bvh) {
            (None, None) => {}
            (Some(b), Some(h)) => {
                hits += 1;
                // Same triangle, or a tie at the same distance (both use the same test, so
                // the distances agree exactly).
                assert!(
                    b.triangle == h.triangle || b.t == h.t,
                    "ray {ray:?}: brute {b:?}, bvh {h:?}"
                );
                assert_eq!(b.t, h.t);
                if b.triangle == h.triangle {
                    assert_eq!((b.b1, b.b2), (h.b1, h.b2));
                }
            }
            (b, h) => panic!("ray {ray:?}: brute {b:?}, bvh {h:?}"),
        }
        assert_eq!(
            accel.occluded(&ray),
            !brute.is_empty(),
            "shadow query disagrees for {ray:?}"
        );
    }
    assert!(hits > 3000, "too few hits ({hits}) to test anything");
}

#[test]
fn all_hits_match_brute_force() {
    let (p, idx) = test_geometry();
    let accel = Accel::build(&p, &idx);
    let mut out = Vec::new();
    let mut multi = 0;
    for ray in random_rays(5_000, 9) {
        let mut brute = brute_force_hits(&p, &idx, &ray);
        merge_coincident_hits(&ray, &mut brute);
        accel.all_hits(&ray, |_| true, &mut out);
        assert_eq!(out.len(), brute.len(), "ray {ray:?}");
        for (a, b) in out.iter().zip(&brute) {
            assert_eq!(a.t, b.t);
        }
        multi += (out.len() > 1) as usize;
        // The filter sees every candidate: keeping only the sphere keeps only its hits.
        accel.all_hits(&ray, |t| (t as usize) < 1280, &mut out);
        assert!(out.iter().all(|h| h.triangle < 1280));
    }
    assert!(multi > 200, "too few rays with several hits ({multi})");
}

#[test]
fn lines_through_a_closed_mesh_cross_it_an_even_number_of_times() {
    // Through vertices (shared by five or six triangles), edge midpoints and random points of
    // a convex closed mesh: every chord from outside to outside crosses exactly twice.
    let m = Mesh::icosphere(2);
    let accel = Accel::build(&m.positions, &m.indices);
    let mut targets: Vec<Vec3> = m.positions.clone();
    for t in &m.indices {
        targets.push(0.5 * (m.positions[t[0] as usize] + m.positions[t[1] as usize]));
    }
    let mut s = Sampler::for_pixel(3, 3);
    let mut out = Vec::new();
    for target in targets {
        // A random direction into the mesh through `target`, starting outside it.
        let mut d = square_to_uniform_sphere(s.next_2d());
        if d.dot(target) > 0.0 {
            d = -d;
        }
        if d.dot(target).abs() < 0.2 {
            continue; // nearly tangent: the chord can graze a neighbouring face
        }
        let origin = target - d * 3.0;
        let ray = Ray::new(origin, d, 6.0);
        accel.all_hits(&ray, |_| true, &mut out);
        assert_eq!(out.len(), 2, "through {target}: {out:?}");
        assert!(accel.intersect(&ray).is_some());
    }
}

/// lucent's traversal against obvhs's own on the hard rays: axis-parallel directions (whose
/// reciprocals are clamped) and origins on a triangle, over a scene with a flat, axis-aligned
/// floor (child boxes of zero thickness). Both use the same triangle test, so the closest
/// distances must agree exactly and the shadow answers must be the same.
#[test]
fn traversal_agrees_with_obvhs_on_axis_parallel_rays_and_rays_from_surfaces() {
    let (mut p, mut idx) = test_geometry();
    let base = p.len() as u32;
    p.extend([
        Vec3::new(-5.0, 0.0, -5.0),
        Vec3::new(5.0, 0.0, -5.0),
        Vec3::new(5.0, 0.0, 5.0),
        Vec3::new(-5.0, 0.0, 5.0),
    ]);
    idx.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    let accel = Accel::build(&p, &idx);
    let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
    let mut s = Sampler::for_pixel(21, 0);
    let (mut hits, mut blocked) = (0, 0);
    for i in 0..20_000 {
        let tri = idx[(s.next_1d() * idx.len() as f32) as usize % idx.len()];
        let (u, v) = (s.next_1d(), s.next_1d());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let [a, b, c] = tri.map(|k| p[k as usize]);
        let origin = if i % 3 == 0 {
            (s.next_2d().extend(s.next_1d()) - 0.5) * 8.0
        } else {
            a + (b - a) * u + (c - a) * v
        };
        let dir = if i % 2 == 0 {
            axes[i / 2 % 6]
        } else {
            square_to_uniform_sphere(s.next_2d())
        };
        let tmax = if i % 4 < 2 {
            f32::INFINITY
        } else {
            3.0 * s.next_1d()
        };
        let ray = Ray::new(origin, dir, tmax);
        let ours = accel.intersect(&ray);
        let theirs = accel.intersect_by_obvhs(&ray);
        assert_eq!(
            ours.map(|h| h.t),
            theirs.map(|h| h.t),
            "ray {ray:?}: {ours:?} against obvhs {theirs:?}"
        );
        let brute = brute_force_hits(&p, &idx, &ray);
        assert_eq!(ours.map(|h| h.t), brute.first().map(|h| h.t), "ray {ray:?}");
        let occluded = accel.occluded(&ray);
        assert_eq!(occluded, accel.occluded_by_obvhs(&ray), "ray {ray:?}");
        hits += ours.is_some() as usize;
        blocked += occluded as usize;
    }
    assert!(
        hits > 5000 && blocked > 5000,
        "{hits} hits, {blocked} blocked"
    );
}

/// Every tree `lucent bench --builds` compares finds the brute-force closest hit, and the
/// counted search finds the same one as the renderer's, having tested at least the triangle
/// it reports.
#[test]
fn every_benchmarked_tree_finds_the_closest_hit() {
    let (p, idx) = test_geometry();
    let rays = random_rays(3_000, 17);
    for (name, method) in lucent::bench::build_methods() {
        let accel = Accel::build_with(&p, &idx, method);
        let mut counts = lucent::accel::TraversalCounts::default();
        let mut hits = 0;
        for ray in &rays {
            let brute = brute_force_hits(&p, &idx, ray);
            let before = counts;
            let counted = accel.intersect_counted(ray, &mut counts);
            assert_eq!(counted, accel.intersect(ray), "{name}: {ray:?}");
            assert_eq!(
                counted.map(|h| h.t),
                brute.first().map(|h| h.t),
                "{name}: {ray:?}"
            );
            if counted.is_some() {
                hits += 1;
                assert!(counts.nodes > before.nodes && counts.triangles > before.triangles);
            }
            assert_eq!(accel.occluded(ray), !brute.is_empty(), "{name}: {ray:?}");
        }
        assert!(hits > 500, "{name}: {hits} hits");
    }
}
