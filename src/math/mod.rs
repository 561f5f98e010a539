//! Frames, warps from the unit square, tabulated distributions and the per-pixel random stream.

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

mod distribution;

pub use distribution::{Distribution1D, Distribution2D};

/// The measure a pdf is expressed in. Estimators divide only by densities of the same measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Per steradian.
    SolidAngle,
    /// A probability mass on a single direction (delta lobes, delta lights).
    Discrete,
    /// Per unit area (scene units² or mm², as the caller states).
    Area,
    /// Per unit length (radii of diffusion profiles, in mm).
    Length,
}

/// An orthonormal frame; local z is the normal. Local coordinates are written `*_local`.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// Branchless basis from a unit normal: Duff et al. 2017, "Building an Orthonormal Basis,
    /// Revisited", JCGT 6(1), Listing 3.
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Shirley & Chiu 1997, "A Low Distortion Map Between Disk and Square", JGT 2(3), in the
/// polar form of pbrt-v4 (section A.5.1).
pub fn square_to_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Malley's method: project the concentric disk up to the hemisphere (pdf cos θ / π).
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) / PI
}

/// Uniform direction on the unit sphere (pdf 1 / 4π).
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// Barycentrics (b1, b2) uniform over a triangle: the square-root warp of Turk 1990,
/// "Generating Random Points in Triangles", Graphics Gems I.
pub fn square_to_triangle_barycentric(u: Vec2) -> (f32, f32) {
    let su = u.x.sqrt();
    (1.0 - su, u.y * su)
}

/// Veach 1997, thesis eq. 9.13 with β = 2: the power heuristic for two strategies.
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let a = pdf_a * pdf_a;
    let b = pdf_b * pdf_b;
    if a.is_infinite() {
        return 1.0;
    }
    if a + b == 0.0 { 0.0 } else { a / (a + b) }
}

pub use crate::sampler::Sampler;

/// Non-negative least squares, min ‖Ax − b‖ subject to x ≥ 0, from the normal equations
/// (`gram` = AᵀA, n × n row-major, `atb` = Aᵀb): Lawson & Hanson 1974, "Solving Least Squares
/// Problems", chapter 23 (the active-set algorithm NNLS). For small n (a few dozen at most).
pub fn nnls(gram: &[f64], atb: &[f64]) -> Vec<f64> {
    let n = atb.len();
    assert_eq!(gram.len(), n * n);
    // A gradient component this small is zero (rounding of the normal equations).
    let tol = 1e-13 * atb.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut x = vec![0.0; n];
    let mut passive = vec![false; n];
    // The unconstrained solution on the passive set, zero elsewhere.
    let solve_passive = |passive: &[bool]| -> Vec<f64> {
        let idx: Vec<usize> = (0..n).filter(|&i| passive[i]).collect();
        let m = idx.len();
        let mut a: Vec<f64> = idx
            .iter()
            .flat_map(|&i| idx.iter().map(move |&j| gram[i * n + j]))
            .collect();
        let mut b: Vec<f64> = idx.iter().map(|&i| atb[i]).collect();
        // Gaussian elimination with partial pivoting.
        for col in 0..m {
            let piv = (col..m)
                .max_by(|&p, &q| a[p * m + col].abs().total_cmp(&a[q * m + col].abs()))
                .unwrap();
            if piv != col {
                for k in 0..m {
                    a.swap(col * m + k, piv * m + k);
                }
                b.swap(col, piv);
            }
            let d = a[col * m + col];
            if d.abs() < 1e-300 {
                continue;
            }
            for row in col + 1..m {
                let f = a[row * m + col] / d;
                for k in col..m {
                    a[row * m + k] -= f * a[col * m + k];
                }
                b[row] -= f * b[col];
            }
        }
        let mut s = vec![0.0; m];
        for row in (0..m).rev() {
            let tail: f64 = (row + 1..m).map(|k| a[row * m + k] * s[k]).sum();
            let d = a[row * m + row];
            s[row] = if d.abs() < 1e-300 {
                0.0
            } else {
                (b[row] - tail) / d
            };
        }
        let mut out = vec![0.0; n];
        for (k, &i) in idx.iter().enumerate() {
            out[i] = s[k];
        }
        out
    };
    for _ in 0..3 * n + 10 {
        // The negative gradient of ½‖Ax − b‖²: Aᵀb − AᵀA x.
        let w: Vec<f64> = (0..n)
            .map(|i| atb[i] - (0..n).map(|j| gram[i * n + j] * x[j]).sum::<f64>())
            .collect();
        let Some(j) = (0..n)
            .filter(|&i| !passive[i] && w[i] > tol)
            .max_by(|&p, &q| w[p].total_cmp(&w[q]))
        else {
            break;
        };
        passive[j] = true;
        loop {
            let s = solve_passive(&passive);
            if (0..n).all(|i| !passive[i] || s[i] > 0.0) {
                x = s;
                break;
            }
            // Step from x towards s until the first passive variable reaches zero.
            let alpha = (0..n)
                .filter(|&i| passive[i] && s[i] <= 0.0)
                .map(|i| x[i] / (x[i] - s[i]))
                .fold(f64::INFINITY, f64::min);
            let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                x[i] += alpha * (s[i] - x[i]);
                if passive[i] && x[i] <= 1e-14 * largest {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
            if !passive.iter().any(|&p| p) {
                break;
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nnls_finds_the_best_non_negative_solution() {
        // Against brute force over every support set (the optimum is the best feasible
        // unconstrained solution on one of them), on random 5-variable problems.
        let mut rng = Sampler::for_pixel(17, 3);
        for _ in 0..200 {
            let (rows, n) = (9, 5);
            let a: Vec<f64> = (0..rows * n).map(|_| rng.next_1d() as f64 - 0.3).collect();
            let b: Vec<f64> = (0..rows).map(|_| rng.next_1d() as f64 - 0.5).collect();
            let gram: Vec<f64> = (0..n * n)
                .map(|k| (0..rows).map(|r| a[r * n + k / n] * a[r * n + k % n]).sum())
                .collect();
            let atb: Vec<f64> = (0..n)
                .map(|i| (0..rows).map(|r| a[r * n + i] * b[r]).sum())
                .collect();
            let objective = |x: &[f64]| -> f64 {
                (0..rows)
                    .map(|r| ((0..n).map(|i| a[r * n + i] * x[i]).sum::<f64>() - b[r]).powi(2))
                    .sum()
            };
            let x = nnls(&gram, &atb);
            assert!(x.iter().all(|v| *v >= 0.0), "{x:?}");
            let mut best = objective(&vec![0.0; n]);
            for mask in 1u32..(1 << n) {
                // The least-squares solution on the columns of `mask`, by the same routine
                // without the constraint binding: solve the normal equations directly.
                let idx: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
                let m = idx.len();
                let gram = &gram;
                let g: Vec<f64> = idx
                    .iter()
                    .flat_map(|&i| idx.iter().map(move |&j| gram[i * n + j]))
                    .collect();
                let h: Vec<f64> = idx.iter().map(|&i| atb[i]).collect();
                // Gauss-Seidel converges for a symmetric positive definite Gram matrix.
                let mut s = vec![0.0; m];
                for _ in 0..2000 {
                    for r in 0..m {
                        let off: f64 = (0..m)
                            .filter(|&c| c != r)
                            .map(|c| g[r * m + c] * s[c])
                            .sum();
                        s[r] = (h[r] - off) / g[r * m + r];
                    }
                }
                if s.iter().all(|v| *v >= 0.0) {
                    let mut full = vec![0.0; n];
                    for (k, &i) in idx.iter().enumerate() {
                        full[i] = s[k];
                    }
                    best = best.min(objective(&full));
                }
            }
            assert!(objective(&x) <= best + 1e-9, "{} vs {best}", objective(&x));
        }
    }

    #[test]
    fn frame_is_orthonormal_for_all_normals() {
        let mut s = Sampler::for_pixel(1, 2);
        for _ in 0..1000 {
            let n = square_to_uniform_sphere(s.next_2d());
            let f = Frame::from_normal(n);
            assert!((f.s.length() - 1.0).abs() < 1e-5);
            assert!((f.t.length() - 1.0).abs() < 1e-5);
            assert!(
                f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5 && f.t.dot(n).abs() < 1e-5
            );
            let v = square_to_uniform_sphere(s.next_2d());
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }

    #[test]
    fn power_heuristic_limits() {
        assert_eq!(power_heuristic(1.0, 0.0), 1.0);
        assert_eq!(power_heuristic(0.0, 0.0), 0.0);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
        assert!((power_heuristic(1.0, 1.0) - 0.5).abs() < 1e-7);
    }
}
