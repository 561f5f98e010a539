//! Owen-scrambled, index-shuffled Sobol points in one and two dimensions: the padded
//! construction of Burley 2020 ("Practical Hash-based Owen Scrambling", JCGT 9(4), sections 3
//! and 4). Each dimension pair takes the first two Sobol dimensions with its own scramble, and
//! shuffles the sample index with its own nested uniform scramble, so that pairs are
//! independent of each other while every pair keeps the (0, 2)-net stratification of its
//! points within one pixel.

/// The second Sobol dimension's generator matrix (primitive polynomial x + 1, direction
/// numbers v_1 = 2^31, v_{k+1} = v_k xor v_k >> 1; Joe & Kuo 2008), one column per index bit:
/// the reference the tests hold [`sobol1_reversed`] to.
#[cfg(test)]
const SOBOL_DIM1: [u32; 32] = {
    let mut v = [0u32; 32];
    v[0] = 1 << 31;
    let mut k = 1;
    while k < 32 {
        v[k] = v[k - 1] ^ (v[k - 1] >> 1);
        k += 1;
    }
    v
};

/// The hash-based Laine-Karras permutation with Vegdahl's constants ("Building a Better LK
/// Hash", 2021): for each bit, a flip decided by the bits below it only, which is what an Owen
/// scramble of the bit-reversed value needs.
#[inline(always)]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Owen scrambling of a 32-bit fixed-point value in [0, 1) (Burley 2020, listing 2).
#[inline(always)]
pub fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// The second Sobol dimension at `index`, bit reversed. Its generator matrix is Pascal's
/// triangle mod 2 (column k holds C(k, i) in bit 31 − i, from Joe & Kuo's direction numbers),
/// and by Lucas's theorem C(k, i) is odd exactly where i's bits are a subset of k's. So bit i
/// of the reversed value is the parity of the index's set bits k ⊇ i: the superset sum over
/// the 5 bits of a bit position, one masked shift per bit, with no table.
#[inline(always)]
fn sobol1_reversed(index: u32) -> u32 {
    let mut z = index;
    z ^= (z >> 1) & 0x5555_5555;
    z ^= (z >> 2) & 0x3333_3333;
    z ^= (z >> 4) & 0x0f0f_0f0f;
    z ^= (z >> 8) & 0x00ff_00ff;
    z ^ ((z >> 16) & 0x0000_ffff)
}

/// A 32-bit hash of two words, for per-dimension seeds: a two-round multiply-xorshift mixer
/// from Wellons' hash-prospector ("Prospecting for hash functions", 2018; the constants
/// 0x21f0aaad and 0x735a2d97 with shifts 16, 15, 15, a lower-bias successor of lowbias32's).
#[inline(always)]
pub fn hash2(a: u32, b: u32) -> u32 {
    let mut x = a ^ b.wrapping_mul(0x9e37_79b9);
    x ^= x >> 16;
    x = x.wrapping_mul(0x21f0_aaad);
    x ^= x >> 15;
    x = x.wrapping_mul(0x735a_2d97);
    x ^ (x >> 15)
}

/// A 32-bit word to [0, 1): its top 24 bits, exactly representable in f32 (the scrambled
/// points' and the PCG stream's conversion alike).
#[inline(always)]
pub fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The three scramble seeds of the dimension (or pair) seeded by `seed`: the index shuffle's,
/// the first coordinate's and the second's. They depend on the pixel and the dimension only,
/// so a render computes them once per pixel, not per sample.
pub fn dimension_seeds(seed: u32) -> [u32; 3] {
    [0x5eed_0001, 0x5eed_0002, 0x5eed_0003].map(|k| hash2(seed, k))
}

/// Sample `index` of the scrambled 2D sequence of a dimension pair with scramble seeds
/// (index shuffle, first coordinate, second coordinate). The first Sobol dimension is the
/// bit-reversed index, so its Owen scramble is the permutation alone, reversed once; a
/// dimension drawn alone takes the first coordinate.
#[inline(always)]
fn scrambled_point(index: u32, shuffle_seed: u32, x_seed: u32, y_seed: u32) -> (u32, u32) {
    let shuffled = nested_uniform_scramble(index, shuffle_seed);
    (
        laine_karras(shuffled, x_seed).reverse_bits(),
        laine_karras(sobol1_reversed(shuffled), y_seed).reverse_bits(),
    )
}

/// Sample `index` of the scrambled 2D sequence of a dimension pair with scramble seeds `seeds`.
pub fn sample_2d(index: u32, seeds: &[u32; 3]) -> (u32, u32) {
    scrambled_point(index, seeds[0], seeds[1], seeds[2])
}

/// Sample `index` of every dimension at once, from each dimension's seeds in three arrays
/// (index shuffle, first coordinate, second coordinate): the first and second coordinates
/// that [`sample_2d`] gives each. One loop over the dimensions, which vectorizes: a sample's
/// points cost a few vector instructions each instead of a scalar hash chain per draw.
#[inline(always)]
pub fn sample_all<const N: usize>(index: u32, seeds: &[[u32; N]; 3]) -> ([u32; N], [u32; N]) {
    let (mut x, mut y) = ([0u32; N], [0u32; N]);
    for d in 0..N {
        (x[d], y[d]) = scrambled_point(index, seeds[0][d], seeds[1][d], seeds[2][d]);
    }
    (x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference the fast paths are checked against: Sobol values straight from the
    /// generator matrices, scrambled by reversal, permutation and reversal.
    fn sobol1(mut index: u32) -> u32 {
        let mut x = 0;
        let mut k = 0;
        while index != 0 {
            if index & 1 != 0 {
                x ^= SOBOL_DIM1[k];
            }
            index >>= 1;
            k += 1;
        }
        x
    }

    #[test]
    fn fast_paths_match_the_generator_matrices() {
        let mut h = 1u32;
        for i in 0..100_000u32 {
            h = hash2(h, i);
            let index = if i < 1000 { i } else { h };
            assert_eq!(sobol1_reversed(index), sobol1(index).reverse_bits());
            let seed = hash2(i, 77);
            let seeds = dimension_seeds(seed);
            let shuffled = nested_uniform_scramble(index, hash2(seed, 0x5eed_0001));
            let (x, y) = sample_2d(index, &seeds);
            assert_eq!(
                x,
                nested_uniform_scramble(shuffled.reverse_bits(), hash2(seed, 0x5eed_0002))
            );
            assert_eq!(
                y,
                nested_uniform_scramble(sobol1(shuffled), hash2(seed, 0x5eed_0003))
            );
            let (xs, ys) = sample_all(index, &[[seeds[0]; 3], [seeds[1]; 3], [seeds[2]; 3]]);
            assert_eq!((xs, ys), ([x; 3], [y; 3]));
        }
        // The first points of the second dimension in index order (not Gray-code order), by
        // hand from its direction numbers 1/2, 3/4, 5/8: point i XORs those of i's set bits.
        let expect = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, e) in expect.iter().enumerate() {
            assert_eq!(sobol1(i as u32) as f64 / 4294967296.0, *e, "point {i}");
        }
    }

    /// An Owen scramble permutes the elementary intervals of every level among themselves, so
    /// the first 2^m points of each scrambled pair are a (0, m, 2)-net: every one of the
    /// 2^m boxes of size 2^-j by 2^-(m-j) holds exactly one point.
    #[test]
    fn scrambled_pairs_are_nets_in_every_pixel() {
        for seed in [1u32, 0xdead_beef, 12345] {
            for m in [4u32, 8] {
                let n = 1u32 << m;
                let seeds = dimension_seeds(seed);
                let points: Vec<(u32, u32)> = (0..n).map(|i| sample_2d(i, &seeds)).collect();
                for j in 0..=m {
                    let mut seen = vec![false; n as usize];
                    for &(x, y) in &points {
                        let bx = if j == 0 { 0 } else { x >> (32 - j) };
                        let by = if j == m { 0 } else { y >> (32 - (m - j)) };
                        let cell = (bx << (m - j)) | by;
                        assert!(
                            !seen[cell as usize],
                            "seed {seed}, m {m}, j {j}: cell {cell} twice"
                        );
                        seen[cell as usize] = true;
                    }
                }
                // And each coordinate alone is stratified: one point per 1/n interval.
                let mut xs: Vec<u32> = points.iter().map(|p| p.0 >> (32 - m)).collect();
                xs.sort();
                assert_eq!(xs, (0..n).collect::<Vec<_>>());
            }
        }
    }
}
