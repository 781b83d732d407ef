//! Sobol' points (`sampling = "sobol"`): the digital sequence of Sobol'
//! (1967, doi:10.1016/0041-5553(67)90144-9) with the direction numbers of Joe
//! and Kuo (2008, doi:10.1137/070709359; the `new-joe-kuo-6.21201` set, its
//! first 31 dimensions), in Gray-code order as SciPy's `qmc.Sobol` draws
//! them, and scrambled per dimension by the hash-based Owen scrambling of
//! Burley (2020, "Practical Hash-based Owen Scrambling", JCGT 9(4)), keyed
//! by the study's seed.
//!
//! Point `i`, dimension `d` is a pure function of `(seed, i, d)`: the Gray
//! code of `i` selects which direction numbers are XORed, so no point depends
//! on another and every backend, chunk size, thread count and shard draws the
//! same bits.
//!
//! Balance: the first `2^k` points of every dimension hold one point in each
//! of the `2^k` intervals `[j/2^k, (j+1)/2^k)`, scrambled or not (Owen
//! scrambling permutes the intervals at every level). A population whose N is
//! not a power of two loses that exact balance for its last, partial block of
//! points; the estimates stay consistent, converging at the random rate for
//! that remainder, so choose `samples = 2^k` where the convergence rate
//! matters.

/// Number of dimensions with direction numbers here.
pub const MAX_DIMS: usize = 31;

/// Joe–Kuo `new-joe-kuo-6.21201`, dimensions 2 to 31: (degree s, coefficient
/// word a, initial direction numbers m_1 … m_s).
#[rustfmt::skip]
const JOE_KUO: [(u32, u32, &[u32]); MAX_DIMS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]),
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]),
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),
];

/// Bits per coordinate.
const BITS: usize = 32;

/// The 32 direction numbers `v_k · 2^32` of every dimension.
fn directions() -> &'static [[u32; BITS]; MAX_DIMS] {
    static V: std::sync::OnceLock<[[u32; BITS]; MAX_DIMS]> = std::sync::OnceLock::new();
    V.get_or_init(|| {
        let mut v = [[0u32; BITS]; MAX_DIMS];
        // dimension 1: all m = 1 (van der Corput)
        for (k, w) in v[0].iter_mut().enumerate() {
            *w = 1u32 << (BITS - 1 - k);
        }
        for (d, &(s, a, m)) in JOE_KUO.iter().enumerate() {
            let s = s as usize;
            let vd = &mut v[d + 1];
            for k in 0..BITS {
                vd[k] = if k < s {
                    m[k] << (BITS - 1 - k)
                } else {
                    // the recurrence of the primitive polynomial's coefficients
                    let mut x = vd[k - s] ^ (vd[k - s] >> s);
                    for j in 1..s {
                        if (a >> (s - 1 - j)) & 1 == 1 {
                            x ^= vd[k - j];
                        }
                    }
                    x
                };
            }
        }
        v
    })
}

/// Point `i` of dimension `d` (0-based), unscrambled, as a 32-bit fraction
/// (`x / 2^32`; point 0 is 0). SciPy's `qmc.Sobol(d, scramble=False)` draws
/// the same values in the same order.
pub fn point_bits(i: u64, d: usize) -> u32 {
    assert!(d < MAX_DIMS, "Sobol' dimension {d} >= {MAX_DIMS}");
    let v = &directions()[d];
    // gray code: consecutive points differ in one direction number
    let g = (i ^ (i >> 1)) as u32;
    let mut x = 0u32;
    let mut b = g;
    let mut k = 0;
    while b != 0 {
        if b & 1 == 1 {
            x ^= v[k];
        }
        b >>= 1;
        k += 1;
    }
    x
}

/// Burley's hash-based Owen scrambling of a 32-bit fraction: bits reversed,
/// the Laine–Karras permutation (each bit flipped by a hash of the bits above
/// it, so the permutation is nested like Owen's), reversed back.
fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v.reverse_bits()
}

/// The uniform of point `i`, dimension `d`, Owen-scrambled with the 32-bit
/// `key` of that dimension (the sampler derives it from the seed), in the
/// open interval (0, 1): the middle of its 2⁻³² cell.
pub fn uniform(key: u32, i: u64, d: usize) -> f64 {
    let x = owen_scramble(point_bits(i, d), key);
    (x as f64 + 0.5) / 4294967296.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_points_are_the_published_ones() {
        // Sobol' points in gray-code order (Joe & Kuo's table, SciPy's
        // qmc.Sobol(scramble=False)): 0, 1/2, 3/4, 1/4, 3/8, 7/8, 5/8, 1/8 in
        // dimension 1; 0, 1/2, 1/4, 3/4, 3/8, 7/8, 1/8, 5/8 in dimension 2
        let d1 = [0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125];
        let d2 = [0.0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625];
        for i in 0..8 {
            assert_eq!(point_bits(i, 0) as f64 / 4294967296.0, d1[i as usize]);
            assert_eq!(point_bits(i, 1) as f64 / 4294967296.0, d2[i as usize]);
        }
    }

    #[test]
    fn points_equal_scipys_unscrambled_sobol() {
        // tests/data/sobol_scipy.csv: tools/sobol_reference.py, SciPy's
        // qmc.Sobol(d=31, scramble=False), 1024 points, as x * 2^30
        let text = include_str!("../../tests/data/sobol_scipy.csv");
        let mut rows = 0;
        for (i, line) in text.lines().filter(|l| !l.starts_with('#')).enumerate() {
            for (d, w) in line.split(',').enumerate() {
                let want: u64 = w.parse().unwrap();
                let got = (point_bits(i as u64, d) >> 2) as u64;
                assert_eq!(got, want, "point {i}, dimension {d}: {got} vs scipy {want}");
            }
            rows += 1;
        }
        assert_eq!(rows, 1024);
    }

    #[test]
    fn every_dimension_is_balanced_on_powers_of_two() {
        // the first 2^k points hold one point in each interval of width 2^-k,
        // unscrambled and scrambled
        for d in 0..MAX_DIMS {
            for k in [4u32, 8, 10] {
                let n = 1u64 << k;
                for scrambled in [false, true] {
                    let mut seen = vec![false; n as usize];
                    for i in 0..n {
                        let x = if scrambled {
                            owen_scramble(point_bits(i, d), 0x9e37_79b9 ^ d as u32)
                        } else {
                            point_bits(i, d)
                        };
                        let cell = (x >> (32 - k)) as usize;
                        assert!(
                            !seen[cell],
                            "dimension {d}, 2^{k} points, scrambled {scrambled}: cell {cell} twice"
                        );
                        seen[cell] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn pairs_of_dimensions_are_balanced_on_elementary_intervals() {
        // (t, m, s)-net property for two dimensions: the first 2^6 points fill
        // every 2^-3 x 2^-3 box once (t = 0 holds for dimensions 1 and 2)
        let mut seen = [[false; 8]; 8];
        for i in 0..64 {
            let a = (point_bits(i, 0) >> 29) as usize;
            let b = (point_bits(i, 1) >> 29) as usize;
            assert!(!seen[a][b], "box ({a}, {b}) twice");
            seen[a][b] = true;
        }
    }

    #[test]
    fn scrambled_uniforms_depend_on_the_key_and_stay_inside() {
        let a: Vec<f64> = (0..64).map(|i| uniform(1, i, 3)).collect();
        let b: Vec<f64> = (0..64).map(|i| uniform(0x8000_0002, i, 3)).collect();
        assert_ne!(a, b);
        assert!(a.iter().all(|&u| u > 0.0 && u < 1.0));
        // a pure function of (seed, i, d)
        assert_eq!(uniform(1, 40, 3), a[40]);
        // mean of 2^12 points is 1/2 to within the cell structure
        let m: f64 = (0..4096).map(|i| uniform(0x1234_5678, i, 5)).sum::<f64>() / 4096.0;
        assert!((m - 0.5).abs() < 1e-3, "{m}");
    }
}
