//! Cheap deterministic randomness for per-pixel use: a 64-bit integer hash, and a table of
//! standard-normal samples (drawn once from the seeded ChaCha stream) indexed by that hash.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// log₂ of the number of entries of the Gaussian table.
const GAUSS_TABLE_BITS: u32 = 12;
/// Number of entries of the Gaussian table (a power of two).
pub const GAUSS_TABLE_LEN: usize = 1 << GAUSS_TABLE_BITS;

/// A strong 64-bit mixer (the finaliser of SplitMix64).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The per-pixel hash of the sensor noise: one multiply–xorshift round over a Weyl sequence
/// (`key ^ idx · φ`). `key` is already a strong hash of (seed, frame time), so one round is enough
/// to decorrelate neighbouring pixels and frames (lag-1, lag-row and frame-to-frame correlations
/// of the resulting Gaussian field are at the 1/√N level); it costs a third of a [`mix64`].
#[inline]
pub fn pixel_hash(key: u64, idx: usize) -> u64 {
    let x = key ^ (idx as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    (x ^ (x >> 32)).wrapping_mul(0xbf58_476d_1ce4_e5b9)
}

/// Standard-normal samples for the sensor noise.
#[derive(Debug, Clone)]
pub struct GaussTable {
    values: Box<[f32; GAUSS_TABLE_LEN]>,
}

impl GaussTable {
    /// [`GAUSS_TABLE_LEN`] samples of N(0, 1) from `rng`.
    pub fn new(rng: &mut ChaCha8Rng) -> Self {
        let mut values = Box::new([0.0f32; GAUSS_TABLE_LEN]);
        for v in values.iter_mut() {
            *v = rng.sample::<f64, _>(StandardNormal) as f32;
        }
        GaussTable { values }
    }

    /// The sample selected by the high bits of `h` (those a multiplicative hash mixes best).
    #[inline]
    pub fn get(&self, h: u64) -> f32 {
        self.values[(h >> (64 - GAUSS_TABLE_BITS)) as usize & (GAUSS_TABLE_LEN - 1)]
    }
}

/// A periodic value-noise field on an `n` × `n` grid of texels, lattice period `period` texels
/// (dividing `n`), values in [−1, 1], smoothstep interpolation; `period = 1` is white noise.
pub fn periodic_value_noise(rng: &mut ChaCha8Rng, n: usize, period: usize) -> Vec<f32> {
    let period = period.clamp(1, n);
    let cells = n / period;
    let lattice: Vec<f32> = (0..cells * cells)
        .map(|_| rng.random_range(-1.0f32..=1.0))
        .collect();
    let at = |i: usize, j: usize| lattice[(j % cells) * cells + (i % cells)];
    let mut out = vec![0.0f32; n * n];
    for j in 0..n {
        let (cj, fj) = (j / period, (j % period) as f32 / period as f32);
        let sj = fj * fj * (3.0 - 2.0 * fj);
        for i in 0..n {
            let (ci, fi) = (i / period, (i % period) as f32 / period as f32);
            let si = fi * fi * (3.0 - 2.0 * fi);
            let top = at(ci, cj) + si * (at(ci + 1, cj) - at(ci, cj));
            let bottom = at(ci, cj + 1) + si * (at(ci + 1, cj + 1) - at(ci, cj + 1));
            out[j * n + i] = top + sj * (bottom - top);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::render_stream;

    #[test]
    fn gauss_table_is_standard_normal() {
        let t = GaussTable::new(&mut render_stream(1));
        let n = GAUSS_TABLE_LEN as f64;
        let mean = t.values.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = t
            .values
            .iter()
            .map(|&v| (v as f64 - mean).powi(2))
            .sum::<f64>()
            / n;
        assert!(
            mean.abs() < 0.02 && (var - 1.0).abs() < 0.03,
            "{mean} {var}"
        );
    }

    #[test]
    fn value_noise_is_periodic_and_bounded() {
        let n = 64;
        let v = periodic_value_noise(&mut render_stream(2), n, 16);
        assert!(v.iter().all(|x| (-1.0..=1.0).contains(x)));
        // Continuity across the wrap: neighbours across the seam differ as little as inside.
        let seam = (0..n)
            .map(|j| (v[j * n] - v[j * n + n - 1]).abs())
            .fold(0.0, f32::max);
        assert!(seam < 0.5, "{seam}");
    }
}
