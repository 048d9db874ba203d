//! The unit points of a dispersion: seeded pseudo-random (a counter-based hash of seed, index
//! and dimension) or a scrambled Sobol sequence (Joe-Kuo direction numbers, Owen-scrambled and
//! index-shuffled by seed: `sobol_burley`), each reproducible from (seed, index) alone.

use serde::{Deserialize, Serialize};

/// How the points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// Independent pseudo-random points.
    #[default]
    Random,
    /// A scrambled Sobol sequence (quasi-Monte Carlo).
    Sobol,
}

impl Sampling {
    /// `random` or `sobol`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Sobol => "sobol",
        }
    }
}

/// The longest Sobol sequence (`sobol_burley` shuffles 16 bits of the index).
pub const MAX_SOBOL_SAMPLES: usize = 1 << 16;

/// The most unit dimensions a point has (`sobol_burley` has 256; the pick-freeze estimator
/// needs two sets).
pub const MAX_DIMENSIONS: usize = 128;

/// SplitMix64's finaliser: a bijective 64-bit mix.
const fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Coordinate `dim` of point `index`, in (0, 1) (never 0 or 1, so that every quantile is
/// finite).
pub fn unit(sampling: Sampling, seed: u64, index: usize, dim: usize) -> f64 {
    match sampling {
        Sampling::Random => {
            let h = mix(mix(mix(seed) ^ index as u64) ^ dim as u64);
            // The top 53 bits, centred in their cell.
            #[allow(clippy::cast_precision_loss)]
            let v = ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
            v
        }
        Sampling::Sobol => {
            use sobol_burley::parts::{hash, owen_scramble_rev, sobol_rev};
            // Both below their limits by the campaign's validation.
            #[allow(clippy::cast_possible_truncation)]
            let (index, dim) = (index as u32, dim as u32);
            #[allow(clippy::cast_possible_truncation)]
            let seed = (seed ^ (seed >> 32)) as u32;
            // As `sobol_burley::sample`, with 32 bits kept instead of an f32's 24.
            let shuffled = owen_scramble_rev(index.reverse_bits(), hash(seed ^ 0x79c6_8e4a));
            let sobol = sobol_rev(shuffled, dim);
            let scramble = (dim >> 2)
                ^ seed.wrapping_mul(0x9c8f_2d3b)
                ^ [0x912f_69ba, 0x174f_18ab, 0x691e_72ca, 0xb40c_c1b8][dim as usize & 3];
            let v = owen_scramble_rev(sobol, hash(scramble)).reverse_bits();
            (f64::from(v) + 0.5) / 4_294_967_296.0
        }
    }
}

/// Coordinate `dim` of point `index` of the unscrambled Sobol sequence, in [0, 1) (natural
/// order: point i XORs the direction numbers of i's set bits).
pub fn sobol_unscrambled(index: u32, dim: u32) -> f64 {
    let v = sobol_burley::parts::sobol_rev(index.reverse_bits(), dim).reverse_bits();
    f64::from(v) / 4_294_967_296.0
}
