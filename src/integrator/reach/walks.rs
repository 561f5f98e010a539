//! Calibration of a profile on its object by random walks inside the mesh.
//!
//! A half-space profile misjudges a finite object in ways that no renormalization of its
//! integral mends: light that in the half-space would have wandered far and been absorbed
//! leaves a small object instead (Jensen et al. 2001's marble in a 10 mm sphere returns about
//! 9% more than the half-space under uniform light), and farther from where it entered (the
//! far side of a lit sphere). Both are functions of the distance between entry and exit on
//! this object. So before rendering, walks enter the object at normal incidence at points
//! spread over its area, the same brute-force transport as the reference (exponential
//! flights, Henyey-Greenstein, the smooth boundary's exact Fresnel reflectance, Russian
//! roulette), and tally where they leave by chord distance d; the probe estimator, at the same
//! points, tallies what the profile predicts there. The same is done on a half-space, by the
//! planar walk (`reference::random_walk`) against the profile's own ring integrals. The factor
//! on the profile at distance d is the ratio of the two ratios,
//!
//!   c(d) = [walk/profile on the object](d) / [walk/profile on the half-space](d),
//!
//! per side (exits whose normal faces the entry's, and exits on the far side, where normals
//! oppose: through a thin slab these are transmission, which the same distance on the entry
//! side says nothing about, and which no half-space has, so there the half-space ratio is 1
//! and the profile follows the walks), in distance bands holding enough object exits to be known to
//! about 3% (a side with fewer exits than one band keeps factor 1): it carries the
//! object's finite size over to the profile and leaves the model's own error on a half-space
//! as it was (so `lucent accuracy` still measures the model). Light scattered exactly once
//! (when the material adds single scattering itself) and light that crosses unscattered are
//! the renderer's own terms and are tallied by neither walk.

use crate::bssrdf::Subsurface;
use crate::math::Sampler;
use crate::profile::Coefficients;
use crate::profile::boundary::fresnel_inside;
use crate::reference::random_walk::{sample_hg_cos, scatter};
use crate::scene::Scene;
use glam::Vec3;

/// Distance bins before merging; bins are merged until each holds this many walk exits.
const BINS: usize = 96;
const EXITS_PER_BIN: f64 = 1000.0;
/// Events one calibration walk may take; longer walks are dropped and counted (the load line
/// says how many). It bounds the set-up: a chunk of points costs at most 16 × 48 of them.
pub(super) const MAX_STEPS: u32 = 20_000;
/// The range of a calibration factor.
const FACTOR_RANGE: (f64, f64) = (0.25, 4.0);

/// Slots of the tallies and factors: side·3 + channel, side 0 for exits facing the entry,
/// 1 for exits on the far side.
const SLOTS: usize = 6;

/// Per side and channel, the factor on the profile by chord distance (mm), linear between
/// the centres of the merged bins and constant beyond the first and last.
#[derive(Clone, Debug)]
pub struct Calibration {
    centres_mm: [Vec<f64>; SLOTS],
    factors: [Vec<f64>; SLOTS],
    pub walks: u64,
    pub steps: u64,
    pub dropped: u64,
}

impl Calibration {
    /// The factor at distance `d_mm`, for an exit on the far side (`opposite`) or not.
    pub fn factor(&self, d_mm: f64, opposite: bool) -> [f32; 3] {
        let side = if opposite { 3 } else { 0 };
        [0, 1, 2].map(|c| {
            let (x, y) = (&self.centres_mm[side + c], &self.factors[side + c]);
            if x.is_empty() {
                return 1.0;
            }
            let i = x.partition_point(|&v| v <= d_mm);
            if i == 0 {
                y[0] as f32
            } else if i == x.len() {
                y[x.len() - 1] as f32
            } else {
                let t = (d_mm - x[i - 1]) / (x[i] - x[i - 1]);
                (y[i - 1] + t * (y[i] - y[i - 1])) as f32
            }
        })
    }

    /// The smallest and largest factor over distances and sides, per channel.
    pub fn range(&self) -> ([f32; 3], [f32; 3]) {
        let all = |c: usize| self.factors[c].iter().chain(&self.factors[c + 3]).copied();
        let lo = [0, 1, 2].map(|c| all(c).fold(1.0, f64::min) as f32);
        let hi = [0, 1, 2].map(|c| all(c).fold(1.0, f64::max) as f32);
        (lo, hi)
    }
}

/// The half-space's walk and profile per channel and distance bin, per unit entered.
pub(super) struct HalfSpace {
    walk: [Vec<f64>; 3],
    profile: [Vec<f64>; 3],
}

/// Planar walks per channel for the half-space's side of the calibration, in parallel
/// chunks with their own streams.
const HALF_SPACE_WALKS: u64 = 40_000;
const HALF_SPACE_CHUNKS: u64 = 8;
/// Events the half-space's walks may take, all channels (a conservative medium's walks are
/// long: it ends them early, with fewer walks).
const HALF_SPACE_STEP_BUDGET: u64 = 60_000_000;

pub(super) fn half_space(ss: &Subsurface, medium: &[Coefficients; 3], bins: Bins) -> HalfSpace {
    HalfSpace {
        walk: half_space_walks(medium, bins, ss.single.is_some()),
        profile: half_space_profile(ss, bins),
    }
}

/// The planar walks' exits per bin, remembered per medium, extent and single-scattering
/// split for the life of the process (a scene rebuilt, or one medium on many objects, walks
/// once).
fn half_space_walks(medium: &[Coefficients; 3], bins: Bins, single_apart: bool) -> [Vec<f64>; 3] {
    use std::sync::{Mutex, OnceLock};
    type Key = (Vec<u64>, u64, bool);
    static CACHE: OnceLock<Mutex<std::collections::HashMap<Key, [Vec<f64>; 3]>>> = OnceLock::new();
    let key: Key = (
        medium
            .iter()
            .flat_map(|c| [c.sigma_a, c.sigma_s, c.g, c.eta].map(f64::to_bits))
            .collect(),
        bins.max_mm.to_bits(),
        single_apart,
    );
    let cache = CACHE.get_or_init(Default::default);
    if let Some(v) = cache.lock().ok().and_then(|m| m.get(&key).cloned()) {
        return v;
    }
    let v = walk_half_space(medium, bins, single_apart);
    if let Ok(mut m) = cache.lock() {
        m.insert(key, v.clone());
    }
    v
}

fn walk_half_space(medium: &[Coefficients; 3], bins: Bins, single_apart: bool) -> [Vec<f64>; 3] {
    use crate::reference::random_walk::{SlabMedium, simulate_within};
    use rayon::prelude::*;
    // Linear bins as fine as the first quadratic one, re-binned below.
    let fine = bins.edge(1).max(1e-12);
    let count = ((bins.max_mm / fine).ceil() as usize + 1).min(1 << 20);
    [0, 1, 2].map(|c| {
        let m = medium[c];
        if !(m.sigma_s > 0.0 && m.sigma_a >= 0.0) {
            return vec![0.0; BINS]; // nothing scatters: nothing to tally
        }
        let slab = SlabMedium {
            sigma_a: m.sigma_a,
            sigma_s: m.sigma_s,
            g: m.g,
            eta_top: m.eta,
            eta_bottom: m.eta,
            thickness_mm: f64::INFINITY,
        };
        // Rounds of two chunks in parallel until the walks or the budget run out, so the
        // result does not depend on thread timing.
        let per_chunk = HALF_SPACE_WALKS / HALF_SPACE_CHUNKS;
        let mut tallies = Vec::new();
        let mut steps = 0u64;
        for round in 0..HALF_SPACE_CHUNKS / 2 {
            let pair: Vec<_> = (0..2u64)
                .into_par_iter()
                .map(|j| {
                    let seed = 0x4a1f ^ ((round * 2 + j) * 3 + c as u64);
                    let (extent, max_steps) = (bins.max_mm, MAX_STEPS as u64);
                    simulate_within(&slab, per_chunk, seed, (fine, count), extent, max_steps)
                })
                .collect();
            steps += pair.iter().map(|t| t.bounces).sum::<u64>();
            tallies.extend(pair);
            if steps > HALF_SPACE_STEP_BUDGET / 3 {
                break;
            }
        }
        let walked = per_chunk * tallies.len() as u64;
        let mut out = vec![0.0; BINS];
        for t in &tallies {
            let entered = (1.0 - t.specular) * walked as f64;
            for (i, (all, single)) in t.radial.iter().zip(&t.radial_single).enumerate() {
                let kept = if single_apart { all - single } else { *all };
                out[bins.index((i as f64 + 0.5) * fine)] += kept / entered;
            }
        }
        out
    })
}

/// ∫ 2πr Sp(r) dr over each bin, by a 16-point midpoint rule.
fn half_space_profile(ss: &Subsurface, bins: Bins) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|c| {
        let ch = &ss.profile.channels[c];
        (0..BINS)
            .map(|b| {
                let (r0, r1) = (bins.edge(b), bins.edge(b + 1));
                (0..16)
                    .map(|j| {
                        let r = r0 + (j as f64 + 0.5) / 16.0 * (r1 - r0);
                        2.0 * std::f64::consts::PI * r * ch.reflectance(r) * (r1 - r0) / 16.0
                    })
                    .sum()
            })
            .collect()
    })
}

/// Tallies per channel and distance bin: walk exits (weight, count) and profile prediction.
pub(super) struct Tally {
    walk: [Vec<f64>; SLOTS],
    exits: [Vec<f64>; SLOTS],
    profile: [Vec<f64>; SLOTS],
    walks: u64,
    pub(super) steps: u64,
    dropped: u64,
}

impl Tally {
    pub(super) fn new() -> Tally {
        let z = || std::array::from_fn(|_| vec![0.0; BINS]);
        Tally {
            walk: z(),
            exits: z(),
            profile: z(),
            walks: 0,
            steps: 0,
            dropped: 0,
        }
    }

    pub(super) fn merge(mut self, o: Tally) -> Tally {
        for c in 0..SLOTS {
            for b in 0..BINS {
                self.walk[c][b] += o.walk[c][b];
                self.exits[c][b] += o.exits[c][b];
                self.profile[c][b] += o.profile[c][b];
            }
        }
        self.walks += o.walks;
        self.steps += o.steps;
        self.dropped += o.dropped;
        self
    }
}

/// Bins over [0, `max_mm`], quadratic in distance so that the near field, where most light
/// leaves, is resolved finely.
#[derive(Clone, Copy)]
pub(super) struct Bins {
    pub max_mm: f64,
}

impl Bins {
    fn index(&self, d_mm: f64) -> usize {
        (((d_mm / self.max_mm).max(0.0).sqrt()) * BINS as f64).min(BINS as f64 - 1.0) as usize
    }
    fn edge(&self, k: usize) -> f64 {
        self.max_mm * (k as f64 / BINS as f64).powi(2)
    }
}

/// At entry point `p` (outward normal `n`): `walks` walks per channel, and the profile's
/// prediction from the probe sums `predicted` ((distance mm, far side, Sp/pdf · factor per
/// channel) per crossing).
#[allow(clippy::too_many_arguments)]
pub(super) fn tally_point(
    scene: &Scene,
    object: u32,
    ss: &Subsurface,
    medium: &[Coefficients; 3],
    p: Vec3,
    n: Vec3,
    triangle: u32,
    walks: u32,
    predicted: &[(f64, bool, [f64; 3])],
    probes: u32,
    bins: Bins,
    rng: &mut Sampler,
    tally: &mut Tally,
) {
    let mm = ss.scale_mm_per_unit;
    for (d, opposite, w) in predicted {
        let (b, side) = (bins.index(*d), if *opposite { 3 } else { 0 });
        for c in 0..3 {
            tally.profile[side + c][b] += w[c] / probes as f64;
        }
    }
    for (c, medium) in medium.iter().enumerate() {
        for _ in 0..walks {
            tally.walks += 1;
            match walk(
                scene,
                object,
                medium,
                ss.single.is_some(),
                (p, n, triangle),
                mm,
                rng,
            ) {
                Walk::Exit {
                    at,
                    normal,
                    weight,
                    steps,
                } => {
                    tally.steps += steps as u64;
                    let b = bins.index(((at - p).length() as f64) * mm);
                    let slot = if normal.dot(n) < 0.0 { 3 + c } else { c };
                    tally.walk[slot][b] += weight / walks as f64;
                    tally.exits[slot][b] += 1.0;
                }
                Walk::Ended { steps } => tally.steps += steps as u64,
                Walk::Dropped => {
                    tally.steps += MAX_STEPS as u64;
                    tally.dropped += 1;
                }
            }
        }
    }
}

enum Walk {
    /// Left the object at `at` (outward shading normal `normal`) with `weight` (per unit
    /// that entered).
    Exit {
        at: Vec3,
        normal: Vec3,
        weight: f64,
        steps: u32,
    },
    /// Absorbed (roulette), left by a term the renderer computes itself, or lost.
    Ended {
        steps: u32,
    },
    Dropped,
}

/// One walk of a channel entering at `p` (on `triangle`) along −`n`, in scene units with
/// lengths in mm.
#[allow(clippy::too_many_arguments)]
fn walk(
    scene: &Scene,
    object: u32,
    c: &Coefficients,
    single_apart: bool,
    (p, n, triangle): (Vec3, Vec3, u32),
    mm: f64,
    rng: &mut Sampler,
) -> Walk {
    let sigma_t = c.sigma_t();
    if !(sigma_t > 0.0) {
        return Walk::Ended { steps: 0 };
    }
    let albedo = c.sigma_s / sigma_t;
    let mut rnd = || rng.next_1d() as f64 + rng.next_1d() as f64 * (1.0 / 16_777_216.0);
    let mut pos = p.as_dvec3();
    let mut dir = -n.as_dvec3();
    let mut skip: Option<u32> = Some(triangle);
    let mut weight = 1.0;
    let (mut scatterings, mut reflected_since) = (0u32, false);
    for step in 0..MAX_STEPS {
        let t_mm = -(1.0 - rnd()).ln() / sigma_t;
        let ray = crate::accel::Ray::new(pos.as_vec3(), dir.as_vec3(), (t_mm / mm) as f32);
        let hit = match skip {
            Some(s) => scene.intersect_skipping(&ray, s),
            None => scene.intersect(&ray),
        };
        if let Some(hit) = hit {
            let y = scene.surface(&hit);
            if y.object != object {
                return Walk::Ended { steps: step }; // into another object: not this one's light
            }
            let ng = y.ng.as_dvec3();
            let cos = dir.dot(ng);
            if rnd() < fresnel_inside(cos.abs(), c.eta) {
                dir -= 2.0 * cos * ng;
                pos = y.p.as_dvec3();
                skip = Some(hit.triangle);
                reflected_since = true;
                continue;
            }
            if scatterings == 0 || (single_apart && scatterings == 1 && !reflected_since) {
                return Walk::Ended { steps: step };
            }
            return Walk::Exit {
                at: y.p,
                normal: y.ns,
                weight,
                steps: step,
            };
        }
        pos += dir * (t_mm / mm);
        skip = None;
        scatterings += 1;
        reflected_since = false;
        weight *= albedo;
        if weight < 0.1 {
            let q = weight / 0.1;
            if rnd() >= q {
                return Walk::Ended { steps: step };
            }
            weight /= q;
        }
        dir = scatter(
            dir,
            sample_hg_cos(c.g, rnd()),
            2.0 * std::f64::consts::PI * rnd(),
        );
    }
    Walk::Dropped
}

/// The factors from a whole object's tally: bins merged from the near end until each holds
/// `EXITS_PER_BIN` walk exits (a short last group joins the one before), factor = (object
/// walk / object profile) / (half-space walk / half-space profile) over the group.
pub(super) fn calibration(t: &Tally, half: &HalfSpace, bins: Bins) -> Calibration {
    let mut centres_mm: [Vec<f64>; SLOTS] = Default::default();
    let mut factors: [Vec<f64>; SLOTS] = Default::default();
    for c in 0..SLOTS {
        if t.exits[c].iter().sum::<f64>() < EXITS_PER_BIN {
            continue; // too few exits on this side to say anything: factor 1
        }
        // Bin ranges [lo, hi) of the groups.
        let mut groups: Vec<(usize, usize)> = Vec::new();
        let (mut exits, mut lo) = (0.0, 0usize);
        for b in 0..BINS {
            exits += t.exits[c][b];
            if exits >= EXITS_PER_BIN || b + 1 == BINS {
                groups.push((lo, b + 1));
                (exits, lo) = (0.0, b + 1);
            }
        }
        if groups.len() >= 2 && exits < EXITS_PER_BIN {
            let (_, hi) = groups.pop().unwrap_or_default();
            if let Some(g) = groups.last_mut() {
                g.1 = hi;
            }
        }
        let sum = |v: &[f64], (lo, hi): (usize, usize)| v[lo..hi].iter().sum::<f64>();
        // Exits where the profile predicts none (beyond its probe radius) cannot be reached by
        // probes: their light goes to the nearest group before that can, so it is not lost.
        let mut kept: Vec<((usize, usize), f64)> = Vec::new();
        for g in groups {
            let w = sum(&t.walk[c], g);
            if sum(&t.profile[c], g) > 0.0 {
                kept.push((g, w));
            } else if let Some(last) = kept.last_mut() {
                last.1 += w;
            }
        }
        for (g, w) in kept {
            let (hw, hp) = (sum(&half.walk[c % 3], g), sum(&half.profile[c % 3], g));
            // Where the half-space has no exits (beyond its reach) it says nothing; nor on the
            // far side, which a half-space does not have: there the model's R(d) is only a
            // stand-in, and the walks' own answer is kept.
            let half_ratio = if c < 3 && hw > 0.0 && hp > 0.0 {
                hw / hp
            } else {
                1.0
            };
            centres_mm[c].push(0.5 * (bins.edge(g.0) + bins.edge(g.1)));
            // Bounded as the surface factors are: where a profile predicts almost nothing
            // (a short profile's far side, a crease) a large ratio would be fireflies.
            let factor = w / sum(&t.profile[c], g) / half_ratio;
            factors[c].push(factor.clamp(FACTOR_RANGE.0, FACTOR_RANGE.1));
        }
    }
    Calibration {
        centres_mm,
        factors,
        walks: t.walks,
        steps: t.steps,
        dropped: t.dropped,
    }
}
