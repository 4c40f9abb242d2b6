//! Image formation: radiance to 8-bit values, value = radiance · vignetting · gain plus seeded
//! Gaussian sensor noise (σ² = read² + shot · value), rounded and clamped to 0..=255. Pixels are
//! developed in chunks: the arithmetic passes vectorise, only the noise-table reads are scalar.

use super::config::NoiseConfig;
use super::fastmath::to_u8;
use super::noise::{pixel_hash, GaussTable};
use rand_chacha::ChaCha8Rng;

/// Pixels per chunk.
const CHUNK: usize = 64;

/// The sensor's noise model.
#[derive(Debug, Clone)]
pub struct Film {
    gauss: GaussTable,
    /// Noise σ by 8-bit level.
    sigma: [f32; 256],
}

impl Film {
    /// The noise model of `noise`, its Gaussian table drawn from `rng`.
    pub fn new(noise: &NoiseConfig, rng: &mut ChaCha8Rng) -> Self {
        let gauss = GaussTable::new(rng);
        let mut sigma = [0.0f32; 256];
        for (v, s) in sigma.iter_mut().enumerate() {
            *s = (noise.read_std_dn * noise.read_std_dn + noise.shot_dn * v as f64).sqrt() as f32;
        }
        Film { gauss, sigma }
    }

    /// Develop `radiance` with the per-pixel `vignette` factors and `gain` into `out` (all the
    /// same length; pixel indices from `first`), the noise keyed by `key` (a hash of the seed and
    /// the frame time) and the pixel index, so any split of an image develops the same.
    #[inline(always)] // into the pass compiled for the CPU's instruction set (`isa`)
    pub fn develop(
        &self,
        radiance: &[f32],
        vignette: &[f32],
        gain: f32,
        key: u64,
        first: usize,
        out: &mut [u8],
    ) {
        let chunks = out
            .chunks_mut(CHUNK)
            .zip(radiance.chunks(CHUNK))
            .zip(vignette.chunks(CHUNK));
        for (c, ((out, rad), vig)) in chunks.enumerate() {
            let first = first + c * CHUNK;
            match (
                <&mut [u8; CHUNK]>::try_from(&mut *out),
                <&[f32; CHUNK]>::try_from(rad),
                <&[f32; CHUNK]>::try_from(vig),
            ) {
                (Ok(out), Ok(rad), Ok(vig)) => self.develop_chunk(rad, vig, gain, key, first, out),
                _ => {
                    // A short last chunk: padded (the padding's values are dropped).
                    let n = out.len().min(rad.len()).min(vig.len());
                    let (mut r, mut v, mut o) = ([0.0f32; CHUNK], [0.0f32; CHUNK], [0u8; CHUNK]);
                    r[..n].copy_from_slice(&rad[..n]);
                    v[..n].copy_from_slice(&vig[..n]);
                    self.develop_chunk(&r, &v, gain, key, first, &mut o);
                    out[..n].copy_from_slice(&o[..n]);
                }
            }
        }
    }

    /// [`Film::develop`] of one full chunk (pixel indices from `first`): fixed trip counts, so
    /// the passes vectorise without scalar remainders.
    #[inline(always)]
    fn develop_chunk(
        &self,
        rad: &[f32; CHUNK],
        vig: &[f32; CHUNK],
        gain: f32,
        key: u64,
        first: usize,
        out: &mut [u8; CHUNK],
    ) {
        let (mut value, mut level) = ([0.0f32; CHUNK], [0u8; CHUNK]);
        for k in 0..CHUNK {
            value[k] = rad[k] * vig[k] * gain;
            level[k] = to_u8(value[k]);
        }
        let mut noise = [0.0f32; CHUNK];
        for k in 0..CHUNK {
            let h = pixel_hash(key, first + k);
            noise[k] = self.sigma[level[k] as usize] * self.gauss.get(h);
        }
        for k in 0..CHUNK {
            // Round half up and clamp.
            out[k] = to_u8(value[k] + noise[k] + 0.5);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::render_stream;

    #[test]
    fn any_split_develops_the_same() {
        let film = Film::new(&NoiseConfig::default(), &mut render_stream(9));
        let n = 3 * CHUNK + 17;
        let radiance: Vec<f32> = (0..n).map(|k| (k % 29) as f32 * 0.04).collect();
        let vignette: Vec<f32> = (0..n).map(|k| 1.0 - (k % 7) as f32 * 0.03).collect();
        let (gain, key) = (230.0, 0x1234_5678_9abc_def0);
        let mut whole = vec![0u8; n];
        film.develop(&radiance, &vignette, gain, key, 500, &mut whole);
        // Full chunks and short ones (the padded path), from offsets off the chunk grid.
        let mut pieces = vec![0u8; n];
        for (a, b) in [(0, 37), (37, 37 + CHUNK), (37 + CHUNK, n - 5), (n - 5, n)] {
            film.develop(
                &radiance[a..b],
                &vignette[a..b],
                gain,
                key,
                500 + a,
                &mut pieces[a..b],
            );
        }
        assert_eq!(whole, pieces);
        // The noise is there: not every value is the noiseless one.
        let noiseless = radiance
            .iter()
            .zip(&vignette)
            .map(|(r, v)| to_u8(r * v * gain + 0.5));
        assert!(
            whole
                .iter()
                .zip(noiseless)
                .filter(|(a, b)| **a != *b)
                .count()
                > n / 2
        );
    }
}
