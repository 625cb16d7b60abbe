//! The Halton low-discrepancy sequence: the deterministic sample of the operating box used by
//! [`super::chain_bounds`] (`docs/chain_bounds.md`, "Method").

/// The first primes: one base per coordinate (a chain has at most this many joints here).
const PRIMES: [u32; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// Most coordinates a Halton point can have ([`PRIMES`]).
pub(crate) const MAX_DIM: usize = PRIMES.len();

/// The radical inverse of `index` in `base`: its base-`base` digits mirrored about the point,
/// a number in `[0, 1)`.
pub(crate) fn radical_inverse(mut index: u64, base: u32) -> f64 {
    let b = u64::from(base);
    let inv = 1.0 / f64::from(base);
    let (mut x, mut f) = (0.0, inv);
    while index > 0 {
        x += (index % b) as f64 * f;
        index /= b;
        f *= inv;
    }
    x
}

/// Point `index` of the `N`-dimensional Halton sequence in `[0, 1)^N` (`N ≤ 16`; coordinate `d`
/// uses the `d`-th prime). Index 0 is the origin; callers start at 1.
///
/// ```
/// use ppsmc_dynamics::bounds::halton_point;
/// assert_eq!(halton_point::<2>(1), [0.5, 1.0 / 3.0]);
/// assert_eq!(halton_point::<2>(2), [0.25, 2.0 / 3.0]);
/// ```
pub fn point<const N: usize>(index: u64) -> [f64; N] {
    core::array::from_fn(|d| radical_inverse(index, PRIMES[d % MAX_DIM]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_mirrors_the_digits() {
        // 6 = 110₂ → 0.011₂ = 0.375; 5 = 12₃ → 0.21₃ = 2/3 + 1/9.
        assert_eq!(radical_inverse(6, 2), 0.375);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
        assert_eq!(radical_inverse(0, 7), 0.0);
    }

    #[test]
    fn points_fill_each_coordinate_evenly() {
        // The first 2^k points of the base-2 coordinate hit every cell of width 2^-k once.
        let mut hit = [0u32; 64];
        for i in 0..64u64 {
            let p = point::<3>(i);
            hit[(p[0] * 64.0) as usize] += 1;
            assert!(p.iter().all(|&x| (0.0..1.0).contains(&x)));
        }
        assert!(hit.iter().all(|&h| h == 1));
    }
}
