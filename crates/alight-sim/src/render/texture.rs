//! Procedural ground textures: one periodic tile per material (value-noise octaves drawn from the
//! seeded stream at construction), stored with its mip chain, looked up bilinearly at the level
//! that matches the pixel's footprint. A second lookup of the same tile at a larger, incommensurate
//! scale adds low-frequency variation and hides the tiling.

use super::config::GroundKind;
use super::noise::periodic_value_noise;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Texels along a side of the finest tile level (a power of two).
const TILE: usize = 256;
/// Scale of the second, low-frequency lookup relative to the tile.
const COARSE_SCALE: f32 = 17.37;

/// A material's recipe.
struct Recipe {
    /// Mean reflectance.
    base: f32,
    /// Texel size at scale 1, m.
    texel_m: f32,
    /// (lattice period in texels, amplitude) of each octave.
    octaves: &'static [(usize, f32)],
    /// Amplitude of the sand ripples (0: none).
    ripples: f32,
    /// Weight of the low-frequency lookup.
    coarse: f32,
}

fn recipe(kind: GroundKind) -> Recipe {
    match kind {
        GroundKind::Concrete => Recipe {
            base: 0.55,
            texel_m: 0.02,
            octaves: &[(64, 0.05), (16, 0.035), (4, 0.025), (1, 0.03)],
            ripples: 0.0,
            coarse: 1.6,
        },
        GroundKind::Asphalt => Recipe {
            base: 0.2,
            texel_m: 0.012,
            octaves: &[(64, 0.02), (8, 0.02), (2, 0.03), (1, 0.04)],
            ripples: 0.0,
            coarse: 1.0,
        },
        GroundKind::Sand => Recipe {
            base: 0.62,
            texel_m: 0.03,
            octaves: &[(128, 0.05), (32, 0.02), (2, 0.015), (1, 0.015)],
            ripples: 0.035,
            coarse: 1.8,
        },
        GroundKind::Grass => Recipe {
            base: 0.3,
            texel_m: 0.02,
            octaves: &[(64, 0.06), (8, 0.07), (2, 0.07), (1, 0.06)],
            ripples: 0.0,
            coarse: 1.2,
        },
        GroundKind::Snow => Recipe {
            base: 0.88,
            texel_m: 0.03,
            octaves: &[(128, 0.03), (16, 0.012), (1, 0.012)],
            ripples: 0.0,
            coarse: 1.0,
        },
    }
}

/// Number of mip levels of a tile: `TILE >> l` texels a side for l in 0..LEVELS.
const LEVELS: usize = TILE.trailing_zeros() as usize + 1;

/// Offset of each level's first quad in [`GroundTexture::quads`].
const OFFSETS: [usize; LEVELS] = {
    let mut o = [0usize; LEVELS];
    let mut l = 1;
    while l < LEVELS {
        let n = TILE >> (l - 1);
        o[l] = o[l - 1] + n * n;
        l += 1;
    }
    o
};

/// Total number of quads over all levels.
const QUADS: usize = OFFSETS[LEVELS - 1] + 1;

/// Adding this to a float in [−2²², 2²²) rounds it to an integer held in the low mantissa bits
/// (offset by 2²², a multiple of every level's side): a branch- and conversion-free floor.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// A ground material ready for lookups.
#[derive(Debug, Clone)]
pub struct GroundTexture {
    /// Mip levels, finest first (level l has `TILE >> l` texels a side, starting at
    /// `OFFSETS[l]`), stored as bilinear quads: the entry of texel (i, j) holds texels (i, j),
    /// (i + 1, j), (i, j + 1), (i + 1, j + 1), wrapped, so a lookup is one 16-byte read.
    quads: Vec<[f32; 4]>,
    /// Reciprocal texel size of level 0, 1/m.
    inv_texel: f32,
    /// Mean reflectance of the tile.
    base: f32,
    /// Weight of the coarse lookup.
    coarse: f32,
}

impl GroundTexture {
    /// The tile of `kind` at `scale` (texel size × scale), drawn from `rng`.
    pub fn new(kind: GroundKind, scale: f64, rng: &mut ChaCha8Rng) -> Self {
        let r = recipe(kind);
        let mut tile = vec![r.base; TILE * TILE];
        for &(period, amp) in r.octaves {
            let noise = periodic_value_noise(rng, TILE, period);
            for (t, n) in tile.iter_mut().zip(&noise) {
                *t += amp * n;
            }
        }
        if r.ripples > 0.0 {
            // Ripples: a few whole periods across the tile, their phase wobbled by noise.
            let wobble = periodic_value_noise(rng, TILE, 64);
            let k = rng.random_range(9..14) as f32;
            for j in 0..TILE {
                for i in 0..TILE {
                    let x = (i as f32 + 0.6 * j as f32) / TILE as f32;
                    let ph = std::f32::consts::TAU * (k * x) + 2.5 * wobble[j * TILE + i];
                    tile[j * TILE + i] += r.ripples * ph.sin();
                }
            }
        }
        for t in &mut tile {
            *t = t.clamp(0.0, 1.0);
        }
        let mut levels = vec![tile];
        let mut n = TILE;
        while n > 1 {
            let prev = &levels[levels.len() - 1];
            let m = n / 2;
            let mut next = vec![0.0f32; m * m];
            for j in 0..m {
                for i in 0..m {
                    let s = prev[2 * j * n + 2 * i]
                        + prev[2 * j * n + 2 * i + 1]
                        + prev[(2 * j + 1) * n + 2 * i]
                        + prev[(2 * j + 1) * n + 2 * i + 1];
                    next[j * m + i] = 0.25 * s;
                }
            }
            levels.push(next);
            n = m;
        }
        let mean = levels[levels.len() - 1][0];
        let mut quads = Vec::with_capacity(QUADS);
        for level in &levels {
            let n = (level.len() as f64).sqrt() as usize;
            for j in 0..n {
                let j1 = (j + 1) % n;
                for i in 0..n {
                    let i1 = (i + 1) % n;
                    quads.push([
                        level[j * n + i],
                        level[j * n + i1],
                        level[j1 * n + i],
                        level[j1 * n + i1],
                    ]);
                }
            }
        }
        debug_assert_eq!(quads.len(), QUADS);
        GroundTexture {
            quads,
            inv_texel: 1.0 / (r.texel_m * scale as f32),
            base: mean,
            coarse: r.coarse,
        }
    }

    /// Mean reflectance of the material's tile.
    pub fn base(&self) -> f32 {
        self.base
    }

    /// Bilinear lookup in tile coordinates (texels of level 0) with footprint `fp` texels, at
    /// the level ⌊log₂ fp⌋ (clamped). Exact for |coordinates| < 2²² texels of the level; beyond,
    /// the result is still a finite texel blend.
    #[inline(always)]
    fn lookup(&self, tu: f32, tv: f32, fp: f32) -> f32 {
        // Level from the float's exponent; `max` also maps NaN to level 0.
        let e = ((fp.max(1.0).to_bits() >> 23) - 127).min(LEVELS as u32 - 1);
        // 2^−e, built from its exponent bits.
        let s = f32::from_bits((127 - e) << 23);
        let mask = (TILE >> e) - 1;
        // Texel centres at integers: x = t · s − ½; the quad's corner is ⌊x⌋ and the weight
        // x − ⌊x⌋. ROUND_MAGIC rounds (x − ½) to the nearest integer, which is ⌊x⌋ (at exact
        // ties it may be ⌊x⌋ − 1 with weight 1: the same bilinear value).
        let (mu, mv) = (tu * s + (ROUND_MAGIC - 1.0), tv * s + (ROUND_MAGIC - 1.0));
        let (au, av) = (
            tu * s - 0.5 - (mu - ROUND_MAGIC),
            tv * s - 0.5 - (mv - ROUND_MAGIC),
        );
        let i0 = mu.to_bits() as usize & mask;
        let j0 = mv.to_bits() as usize & mask;
        let q = self.quads[OFFSETS[e as usize] + (j0 << (TILE.trailing_zeros() - e)) + i0];
        let top = q[0] + au * (q[1] - q[0]);
        let bottom = q[2] + au * (q[3] - q[2]);
        top + av * (bottom - top)
    }

    /// Reflectance at ground point (x, y), m, for a pixel footprint of `footprint_m`.
    #[inline]
    pub fn albedo(&self, x: f32, y: f32, footprint_m: f32) -> f32 {
        // Wrap in f64-free arithmetic: coordinates are modulo the tile anyway; keep them small.
        let (tu, tv) = (x * self.inv_texel, y * self.inv_texel);
        let fp = footprint_m * self.inv_texel;
        let fine = self.lookup(tu, tv, fp);
        let k = 1.0 / COARSE_SCALE;
        let coarse = self.lookup(tv * k + 37.0, -tu * k + 91.0, fp * k);
        (fine + self.coarse * (coarse - self.base)).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};

    #[test]
    fn every_material_averages_near_its_base_and_stays_in_range() {
        for kind in [
            GroundKind::Concrete,
            GroundKind::Asphalt,
            GroundKind::Sand,
            GroundKind::Grass,
            GroundKind::Snow,
        ] {
            let t = GroundTexture::new(kind, 1.0, &mut stream(3, Stream::Render));
            let mut sum = 0.0;
            for i in 0..1000 {
                let a = t.albedo(i as f32 * 0.37 - 100.0, i as f32 * 0.11 - 50.0, 0.01);
                assert!((0.0..=1.0).contains(&a));
                sum += a;
            }
            assert!(
                (sum / 1000.0 - t.base()).abs() < 0.08,
                "{kind:?} {}",
                sum / 1000.0
            );
            // A huge footprint gives the tile mean.
            let far = t.albedo(3.0, 4.0, 1e6);
            assert!((far - t.base()).abs() < 0.05, "{kind:?} {far}");
        }
    }
}
