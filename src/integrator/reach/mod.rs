//! Energy of probe-sampled subsurface scattering on the object it is on.
//!
//! A radial profile is the response of a half-space (or an infinite slab): from an entry
//! point it spreads its total R (+ T) over a plane. On a finite object part of that plane is
//! missing, and the light that would have gone there is lost, although a medium that does not
//! absorb it must let it out somewhere: on Jensen et al. 2001's marble in a sphere of radius
//! 10 mm (red diffusion length 1/σtr ≈ 8.5 mm) the dipole loses 8% this way. (On a sphere of
//! radius a the surface within chord d of a point has area πd², so the profile's integral over
//! the sphere is exactly its planar integral cut at r = 2a.)
//!
//! So each object measures, before rendering, the profile's integral over the surface the
//! probes reach, K(p) = E[Σ_hits Sp/pdf] with the integrator's own probe estimator, at points
//! spread uniformly over its area, and averages it over a grid of cells about the size of the
//! profile's median radius (K varies on the scale of the profile's far tail, slower still).
//! An exit point pi then weighs its profile by (R + T)/K(pi): the light entering at pi leaves,
//! summed over the object, with the half-space total, as energy conservation asks. Where the
//! object holds more surface within reach than a plane (folds, thin sheets seen from both
//! sides), the factor falls below 1 by the same rule. Factors are bounded to [1/4, 4], so a
//! sliver that reaches almost no surface cannot turn into a firefly.
//!
//! That keeps the half-space's total, which a finite object does not have: light that would
//! have been absorbed deep in the half-space leaves a small object instead, and farther from
//! where it entered. With `normalization = "object"` (the default) random walks inside the
//! object then calibrate the profile by entry-exit distance (`walks`), for homogeneous media
//! under half-space models on objects smaller than 16 probe radii (a layer stack, a slab
//! model or a larger object keeps the surface normalization alone).

mod walks;

pub use walks::Calibration;

use crate::bssrdf::Subsurface;
use crate::math::{Frame, Sampler};
use crate::scene::Scene;
use crate::scene::desc::Normalization;
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// Surface points per object and probes per point; cells hold about 16 points on average.
const MAX_POINTS: usize = 8192;
const MIN_POINTS: usize = 1024;
const POINTS_PER_CELL: f32 = 16.0;
const PROBES_PER_POINT: u32 = 16;
const FACTOR_RANGE: (f32, f32) = (0.25, 4.0);
/// Points behind each factor: 256 × 16 probes, about 1% noise on a sphere of marble.
const MIN_POINTS_PER_FACTOR: u32 = 256;

/// Per object, the factor (R + T)/K per channel over a grid of cells, and the calibration by
/// distance if the object has one.
#[derive(Clone, Debug)]
pub struct ReachTable {
    origin: Vec3,
    cell: f32,
    factors: HashMap<[i32; 3], [f32; 3]>,
    pub calibration: Option<Calibration>,
    /// Surface points measured (each with `PROBES_PER_POINT` probes), and the time taken.
    pub points: usize,
    pub seconds: f64,
}

impl ReachTable {
    /// The surface factor at point `p` (1 where nothing was measured nearby).
    pub fn factor(&self, p: Vec3) -> [f32; 3] {
        self.factors.get(&self.key(p)).copied().unwrap_or([1.0; 3])
    }

    /// The whole factor on Sp between the point where light enters, `p_in` (outward normal
    /// `n_in`), and where it leaves, `p_out` (`n_out`), with `mm` per unit: the surface factor
    /// at `p_in`, times the calibration at their distance on the exit's side.
    pub fn weight(
        &self,
        (p_in, n_in): (Vec3, Vec3),
        (p_out, n_out): (Vec3, Vec3),
        mm: f64,
    ) -> [f32; 3] {
        let f = self.factor(p_in);
        match &self.calibration {
            Some(c) => {
                let d = (p_in - p_out).length() as f64 * mm;
                let k = c.factor(d, n_in.dot(n_out) < 0.0);
                [f[0] * k[0], f[1] * k[1], f[2] * k[2]]
            }
            None => f,
        }
    }

    fn key(&self, p: Vec3) -> [i32; 3] {
        let c = ((p - self.origin) / self.cell).floor();
        [c.x as i32, c.y as i32, c.z as i32]
    }

    /// The smallest and largest factor over the cells, per channel.
    pub fn range(&self) -> ([f32; 3], [f32; 3]) {
        self.factors
            .values()
            .fold(([f32::MAX; 3], [0.0; 3]), |(lo, hi), f| {
                (
                    [0, 1, 2].map(|c| lo[c].min(f[c])),
                    [0, 1, 2].map(|c| hi[c].max(f[c])),
                )
            })
    }
}

/// The tables of every object whose material is probe-sampled and normalizes to its object.
pub fn build(scene: &Scene, seed: u64) -> Vec<Option<ReachTable>> {
    (0..scene.objects.len())
        .map(|o| {
            let material = &scene.materials[scene.objects[o].material as usize];
            let ss = material.subsurface.as_ref()?;
            (ss.normalization != Normalization::HalfSpace && material.volume.is_none())
                .then(|| measure(scene, o as u32, ss, seed))
                .flatten()
        })
        .collect()
}

fn measure(scene: &Scene, object: u32, ss: &Subsurface, seed: u64) -> Option<ReachTable> {
    let start = std::time::Instant::now();
    let g = &scene.geometry;
    let triangles: Vec<usize> = (0..g.shading.len())
        .filter(|&t| g.shading[t].object == object)
        .collect();
    let area_of = |t: usize| {
        let [a, b, c] = g.shading[t].p;
        0.5 * (b - a).cross(c - a).length()
    };
    let cumulative: Vec<f64> = triangles
        .iter()
        .scan(0.0f64, |s, &t| {
            *s += area_of(t) as f64;
            Some(*s)
        })
        .collect();
    let area = *cumulative.last()?;
    if !(area > 0.0) {
        return None;
    }
    // Cells about the median radius of the most compact channel, coarser if the object
    // would need more points than MAX_POINTS.
    let median_units = (0..3)
        .map(|c| ss.profile.channels[c].r_max(0.5))
        .fold(f64::INFINITY, f64::min)
        / ss.scale_mm_per_unit;
    let cell = (median_units as f32)
        .max((area as f32 * POINTS_PER_CELL / MAX_POINTS as f32).sqrt())
        .max(1e-6);
    let points =
        ((area as f32 / (cell * cell) * POINTS_PER_CELL) as usize).clamp(MIN_POINTS, MAX_POINTS);
    let target: [f64; 3] = [0, 1, 2].map(|c| {
        let ch = &ss.profile.channels[c];
        ch.total_reflectance() + ch.total_transmittance()
    });
    let origin = g.shading[triangles[0]].p[0];
    let key = |p: Vec3| {
        let c = ((p - origin) / cell).floor();
        [c.x as i32, c.y as i32, c.z as i32]
    };
    // K at each point, from its own random streams (so the table is the same every build).
    let (located, samples): (Vec<(Vec3, Vec3, u32)>, Vec<([i32; 3], [f64; 3])>) = (0..points)
        .into_par_iter()
        .map_init(Vec::new, |hits, i| {
            let mut rng = Sampler::for_sample(seed, i as u64, 0);
            let u = rng.next_1d() as f64 * area;
            let k_tri = cumulative
                .partition_point(|&c| c < u)
                .min(triangles.len() - 1);
            let tri = &g.shading[triangles[k_tri]];
            let (mut b1, mut b2) = (rng.next_1d(), rng.next_1d());
            if b1 + b2 > 1.0 {
                (b1, b2) = (1.0 - b1, 1.0 - b2);
            }
            let b0 = 1.0 - b1 - b2;
            let p = tri.p[0] * b0 + tri.p[1] * b1 + tri.p[2] * b2;
            let n = (tri.n[0] * b0 + tri.n[1] * b1 + tri.n[2] * b2).normalize_or_zero();
            let k = reach(scene, ss, object, p, n, PROBES_PER_POINT, &mut rng, hits);
            ((p, n, triangles[k_tri] as u32), (key(p), k))
        })
        .unzip();
    // Mean K per cell, then over each cell's 3×3×3 neighbourhood (filling the empty cells next
    // to measured ones, where surface points may still fall).
    let mut cells: HashMap<[i32; 3], ([f64; 3], u32)> = HashMap::new();
    for (key, k) in &samples {
        let e = cells.entry(*key).or_insert(([0.0; 3], 0));
        for c in 0..3 {
            e.0[c] += k[c];
        }
        e.1 += 1;
    }
    // Each cell next to a measured one gets the mean K of the points in the smallest cube of
    // cells around it (3³, else 5³, else 7³) that holds MIN_POINTS_PER_FACTOR points.
    let neighbourhood = |at: [i32; 3], r: i32| {
        let (mut sum, mut n) = ([0.0; 3], 0u32);
        for ex in -r..=r {
            for ey in -r..=r {
                for ez in -r..=r {
                    if let Some((s, m)) = cells.get(&[at[0] + ex, at[1] + ey, at[2] + ez]) {
                        for c in 0..3 {
                            sum[c] += s[c];
                        }
                        n += m;
                    }
                }
            }
        }
        (sum, n)
    };
    let mut factors = HashMap::new();
    for key in cells.keys() {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let at = [key[0] + dx, key[1] + dy, key[2] + dz];
                    factors.entry(at).or_insert_with(|| {
                        let (sum, n) = (1..=3)
                            .map(|r| neighbourhood(at, r))
                            .find(|&(_, n)| n >= MIN_POINTS_PER_FACTOR)
                            .unwrap_or_else(|| neighbourhood(at, 3));
                        [0, 1, 2].map(|c| {
                            let k = sum[c] / n.max(1) as f64;
                            if target[c] > 0.0 && k > 0.0 {
                                ((target[c] / k) as f32).clamp(FACTOR_RANGE.0, FACTOR_RANGE.1)
                            } else {
                                1.0
                            }
                        })
                    });
                }
            }
        }
    }
    let mut table = ReachTable {
        origin,
        cell,
        factors,
        calibration: None,
        points,
        seconds: 0.0,
    };
    if ss.normalization == Normalization::Object {
        if let Some(medium) = &ss.medium_per_mm {
            // An object many probe radii across is a half-space to its profile nearly
            // everywhere: the calibration would be 1 but for its noise, at its full cost.
            let (lo, hi) = located.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(lo, hi), (p, _, _)| (lo.min(*p), hi.max(*p)),
            );
            let size_mm = (hi - lo).length() as f64 * ss.scale_mm_per_unit;
            let reach_mm = ss.r_max_mm.iter().copied().fold(0.0, f64::max);
            // Slab models answer for an infinite slab (R and T), which the half-space walks
            // that calibrate do not describe: they keep the surface normalization only.
            if size_mm < CALIBRATED_SIZE * reach_mm && !ss.slab {
                table.calibration = Some(calibrate(
                    scene, object, ss, medium, &located, size_mm, &table, seed,
                ));
            }
        }
    }
    table.seconds = start.elapsed().as_secs_f64();
    Some(table)
}

/// Walks per point and channel, the most points that walk, and the probes per point that
/// predict the profile's distribution of exits; walking stops early past `STEP_BUDGET`
/// events (all channels), leaving fewer, wider distance bins. The points are independent
/// uniform draws, so stopping early keeps an unbiased subset.
const WALKS_PER_POINT: u32 = 16;
const WALK_POINTS: usize = 2048;
const CHUNK: usize = 16;
const PREDICTION_PROBES: u32 = 16;
const STEP_BUDGET: u64 = 15_000_000;
/// Objects smaller than this many probe radii (99.9% of the profile's energy) across are
/// calibrated; on a marble sphere of radius 100 mm (10 radii across) the half-space dipole
/// is still 2-4% low, at 1000 mm 1-2% (issue 12's measurements).
const CALIBRATED_SIZE: f64 = 16.0;

#[allow(clippy::too_many_arguments)]
fn calibrate(
    scene: &Scene,
    object: u32,
    ss: &Subsurface,
    medium: &[crate::profile::Coefficients; 3],
    located: &[(Vec3, Vec3, u32)],
    size_mm: f64,
    table: &ReachTable,
    seed: u64,
) -> Calibration {
    let bins = walks::Bins {
        max_mm: size_mm.max(1e-9),
    };
    let chosen = &located[..located.len().min(WALK_POINTS)];
    // In chunks, the budget checked between them, so the points walked (and the table) do
    // not depend on thread timing; a chunk overruns it by at most 16 points × 48 walks ×
    // MAX_STEPS events.
    let mut tally = walks::Tally::new();
    for (k, points) in chosen.chunks(CHUNK).enumerate() {
        let part = points
            .par_iter()
            .enumerate()
            .map_init(Vec::new, |hits, (i, &(p, n, tri))| {
                let index = (k * CHUNK + i) as u64;
                let mut rng = Sampler::for_sample(seed ^ 0xca11, index, 1);
                let predicted = predict(scene, ss, object, p, n, table, &mut rng, hits);
                let mut t = walks::Tally::new();
                walks::tally_point(
                    scene,
                    object,
                    ss,
                    medium,
                    p,
                    n,
                    tri,
                    WALKS_PER_POINT,
                    &predicted,
                    PREDICTION_PROBES,
                    bins,
                    &mut rng,
                    &mut t,
                );
                t
            })
            .reduce(walks::Tally::new, walks::Tally::merge);
        tally = tally.merge(part);
        if tally.steps > STEP_BUDGET {
            break;
        }
    }
    let half = walks::half_space(ss, medium, bins);
    walks::calibration(&tally, &half, bins)
}

/// The profile's exits from `p` as the integrator weighs them (with the surface factor at
/// the exit, where the light enters): (chord distance mm, far side, Sp/pdf·factor per
/// channel) per crossing of `PREDICTION_PROBES` probes.
#[allow(clippy::too_many_arguments)]
fn predict(
    scene: &Scene,
    ss: &Subsurface,
    object: u32,
    p: Vec3,
    n: Vec3,
    table: &ReachTable,
    rng: &mut Sampler,
    hits: &mut Vec<crate::accel::Hit>,
) -> Vec<(f64, bool, [f64; 3])> {
    let mut out = Vec::new();
    let probes = PREDICTION_PROBES;
    for_each_exit(scene, ss, object, (p, n), probes, rng, hits, |exit, w| {
        let f = table.factor(exit.p);
        let d = (exit.p - p).length() as f64 * ss.scale_mm_per_unit;
        let opposite = exit.ns.dot(n) < 0.0;
        out.push((d, opposite, [0, 1, 2].map(|c| w[c] * f[c] as f64)));
    });
    out
}

/// K(p) per channel: the mean over `probes` probes of Σ over every crossing of Sp/pdf, which
/// is what the integrator's choice of one crossing among them has as expectation.
#[allow(clippy::too_many_arguments)]
pub fn reach(
    scene: &Scene,
    ss: &Subsurface,
    object: u32,
    p: Vec3,
    n: Vec3,
    probes: u32,
    rng: &mut Sampler,
    hits: &mut Vec<crate::accel::Hit>,
) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for_each_exit(scene, ss, object, (p, n), probes, rng, hits, |_, w| {
        for c in 0..3 {
            sum[c] += w[c];
        }
    });
    sum.map(|s| s / probes.max(1) as f64)
}

/// Proposes `probes` probes from `p` (outward normal `n`) as the integrator does, traces
/// them, and calls `f` with every crossing of the object and its Sp/pdf per channel (the
/// density as if that crossing were the only one: summing over crossings undoes the
/// integrator's uniform choice among them).
#[allow(clippy::too_many_arguments)]
fn for_each_exit(
    scene: &Scene,
    ss: &Subsurface,
    object: u32,
    (p, n): (Vec3, Vec3),
    probes: u32,
    rng: &mut Sampler,
    hits: &mut Vec<crate::accel::Hit>,
    mut f: impl FnMut(&crate::scene::SurfaceHit, [f64; 3]),
) {
    if n == Vec3::ZERO {
        return;
    }
    let frame = Frame::from_normal(n);
    for _ in 0..probes {
        let (ua, ur, uphi) = (rng.next_1d(), rng.next_1d(), rng.next_1d());
        let Some(probe) = ss.propose(&crate::bssrdf::Local::Uniform, p, &frame, ua, ur, uphi, 0.0)
        else {
            continue;
        };
        let chord = crate::accel::Ray::new(probe.origin, probe.dir, probe.length);
        scene.accel.all_hits(
            &chord,
            |t| scene.geometry.shading[t as usize].object == object,
            hits,
        );
        for hit in hits.iter() {
            let exit = scene.surface(hit);
            let pdf = ss.pdf_mm2(
                &crate::bssrdf::Local::Uniform,
                p,
                &frame,
                exit.p,
                exit.ng,
                1,
            );
            if !(pdf > 0.0) {
                continue;
            }
            let sp = ss.profile_rgb(
                &crate::bssrdf::Local::Uniform,
                &crate::bssrdf::Local::Uniform,
                p,
                n,
                exit.p,
                exit.ns,
            );
            f(&exit, sp.map(|v| v / pdf));
        }
    }
}

/// One line per renormalized object: its factors' range per channel and what measuring cost.
pub fn summary(scene: &Scene) -> Vec<String> {
    let range = |(lo, hi): ([f32; 3], [f32; 3])| {
        format!(
            "R {:.3}-{:.3}, G {:.3}-{:.3}, B {:.3}-{:.3}",
            lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
        )
    };
    scene
        .reach
        .iter()
        .enumerate()
        .filter_map(|(o, r)| {
            let r = r.as_ref()?;
            let calibration = r.calibration.as_ref().map_or(String::new(), |c| {
                format!(
                    "; calibrated by distance against {} walks inside it ({:.1} M events, {} dropped at {} events), factors {}",
                    c.walks,
                    c.steps as f64 / 1e6,
                    c.dropped,
                    walks::MAX_STEPS,
                    range(c.range())
                )
            });
            Some(format!(
                "reach: object `{}` keeps its profile's total on its own surface, factors {} ({} points x {} probes){calibration}; {:.2} s",
                scene.objects[o].name,
                range(r.range()),
                r.points,
                PROBES_PER_POINT,
                r.seconds
            ))
        })
        .collect()
}
