//! Procedural ground textures: one periodic tile per material (value-noise octaves drawn from the
//! seeded stream at construction), stored with its mip chain, looked up bilinearly at the level
//! that matches the pixel's footprint. A second lookup of the same tile at a larger, incommensurate
//! scale adds low-frequency variation and hides the tiling.

use super::config::GroundKind;
use super::fastmath::{small_int, ROUND_MAGIC};
use super::lane::Lane;
use super::noise::periodic_value_noise;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Texels along a side of the finest tile level (a power of two).
const TILE: usize = 256;
/// Rays per batch of the tracing passes: a tile's row.
pub const BATCH: usize = 16;
/// The most rays of one batch of the ground's shading (a tile's): the size of the scratch
/// arrays the batches work in.
pub const MAX_BATCH: usize = 256;

/// The working arrays of [`GroundTexture::albedo_batch`], one entry per point.
#[derive(Debug, Clone, Default)]
pub struct TextureScratch {
    qf: Lane<u32>,
    uf: Lane<f32>,
    vf: Lane<f32>,
    qc: Lane<u32>,
    uc: Lane<f32>,
    vc: Lane<f32>,
    tf: Lane<u32>,
    tc: Lane<u32>,
}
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

/// log₂ [`TILE`]: every level's rows are stored [`TILE`] quads apart.
const ROW_BITS: u32 = TILE.trailing_zeros();

/// Offset of each level's first quad in [`GroundTexture::quads`]: its rows follow the finer
/// levels' rows, each row [`TILE`] quads long (a level narrower than the tile pads its rows), so
/// a texel's index is `offset + (j << ROW_BITS) + i`, with no multiplication by the level's side
/// (SSE2 has no lane-wise 32-bit multiply).
const OFFSETS: [usize; LEVELS] = {
    let mut o = [0usize; LEVELS];
    let mut l = 1;
    while l < LEVELS {
        o[l] = o[l - 1] + (TILE >> (l - 1)) * TILE;
        l += 1;
    }
    o
};

/// Total number of quads over all levels, with the rows' padding.
const QUADS: usize = OFFSETS[LEVELS - 1] + TILE;
/// The quads' storage: the next power of two, so that a masked index needs no bounds check (the
/// padding is never read; its pages are never touched).
const STORE: usize = QUADS.next_power_of_two();

/// The corners of a packed quad (corner `c` in byte `c`), as floats in 0..=255.
#[inline(always)]
fn unpack(q: u32) -> [f32; 4] {
    [0, 8, 16, 24].map(|shift| ((q >> shift) & 0xff) as f32)
}

/// The bilinear blend of the quad `q` (corners (0, 0), (1, 0), (0, 1), (1, 1)) at (au, av).
#[inline(always)]
fn lerp2(q: [f32; 4], au: f32, av: f32) -> f32 {
    let top = q[0] + au * (q[1] - q[0]);
    let bottom = q[2] + au * (q[3] - q[2]);
    top + av * (bottom - top)
}

/// A ground material ready for lookups.
#[derive(Debug, Clone)]
pub struct GroundTexture {
    /// Mip levels, finest first (level l has `TILE >> l` texels a side, its rows `TILE` apart from
    /// `OFFSETS[l]`), stored as bilinear quads: the entry of texel (i, j) holds texels (i, j),
    /// (i + 1, j), (i, j + 1), (i + 1, j + 1), wrapped, one byte each (reflectance
    /// `low + step · byte`), so a lookup is one 4-byte read, and a batch's lookups one gather.
    quads: Vec<u32>,
    /// Reflectance of byte 0.
    low: f32,
    /// Reflectance step per byte value.
    step: f32,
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
        // 8 bits over the finest level's range (the coarser levels are averages, inside it):
        // steps of at most 1/255 of the reflectance, well below the sensor noise.
        let (low, high) = levels[0]
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let step = ((high - low) / 255.0).max(1e-6);
        let byte = |v: f32| ((v - low) / step).round().clamp(0.0, 255.0) as u32;
        let mut quads = vec![0u32; STORE];
        for (level, &offset) in levels.iter().zip(&OFFSETS) {
            let n = (level.len() as f64).sqrt() as usize;
            for j in 0..n {
                let j1 = (j + 1) % n;
                for i in 0..n {
                    let i1 = (i + 1) % n;
                    quads[offset + j * TILE + i] = byte(level[j * n + i])
                        | byte(level[j * n + i1]) << 8
                        | byte(level[j1 * n + i]) << 16
                        | byte(level[j1 * n + i1]) << 24;
                }
            }
        }
        GroundTexture {
            quads,
            low,
            step,
            inv_texel: 1.0 / (r.texel_m * scale as f32),
            base: mean,
            coarse: r.coarse,
        }
    }

    /// Mean reflectance of the material's tile.
    pub fn base(&self) -> f32 {
        self.base
    }

    /// Where a bilinear lookup in tile coordinates (texels of level 0) with footprint `fp`
    /// texels reads, at the level ⌊log₂ fp⌋ (clamped): the quad's index and the weights along u
    /// and v. Integer and float arithmetic only, without branches or table reads, so a batch of
    /// them vectorises. Exact for |coordinates| < 2²² texels of the level; beyond, still a valid
    /// index and finite weights.
    #[inline(always)]
    fn locate(tu: f32, tv: f32, fp: f32) -> (u32, f32, f32) {
        // Level from the float's exponent; `max` also maps NaN to level 0.
        let e = ((fp.max(1.0).to_bits() >> 23) as i32 - 127).min(LEVELS as i32 - 1);
        // 2^−e, built from its exponent bits; the level's side; its first quad, after the
        // Σ_{l<e} side_l = 2 (TILE − side) rows of the finer levels.
        let s = f32::from_bits(((127 - e) << 23) as u32);
        let side = small_int(TILE as f32 * s);
        let offset = (2 * (TILE as i32 - side)) << ROW_BITS;
        // Texel centres at integers: x = t · s − ½; the quad's corner is ⌊x⌋ and the weight
        // x − ⌊x⌋. ROUND_MAGIC rounds (x − ½) to the nearest integer, which is ⌊x⌋ (at exact
        // ties it may be ⌊x⌋ − 1 with weight 1: the same bilinear value).
        let (mu, mv) = (tu * s + (ROUND_MAGIC - 1.0), tv * s + (ROUND_MAGIC - 1.0));
        let (au, av) = (
            tu * s - 0.5 - (mu - ROUND_MAGIC),
            tv * s - 0.5 - (mv - ROUND_MAGIC),
        );
        let i0 = mu.to_bits() as i32 & (side - 1);
        let j0 = mv.to_bits() as i32 & (side - 1);
        ((offset + (j0 << ROW_BITS) + i0) as u32, au, av)
    }

    /// The quads as a fixed-size array (their storage has exactly [`STORE`] entries).
    #[inline(always)]
    fn store(&self) -> Option<&[u32; STORE]> {
        self.quads[..].try_into().ok()
    }

    /// The bilinear blend of the quad at index `q` with weights (au, av).
    #[inline(always)]
    fn blend(&self, q: u32, au: f32, av: f32) -> f32 {
        self.reflectance(
            self.quads.get(q as usize).copied().unwrap_or_default(),
            au,
            av,
        )
    }

    /// The reflectance of the packed quad `quad` blended with weights (au, av).
    #[inline(always)]
    fn reflectance(&self, quad: u32, au: f32, av: f32) -> f32 {
        self.low + self.step * lerp2(unpack(quad), au, av)
    }

    /// The fine and the coarse lookups' positions for ground point (x, y) and footprint
    /// `footprint_m`.
    #[inline(always)]
    fn locate_both(&self, x: f32, y: f32, footprint_m: f32) -> [(u32, f32, f32); 2] {
        let (tu, tv) = (x * self.inv_texel, y * self.inv_texel);
        let fp = footprint_m * self.inv_texel;
        let k = 1.0 / COARSE_SCALE;
        [
            Self::locate(tu, tv, fp),
            Self::locate(tv * k + 37.0, -tu * k + 91.0, fp * k),
        ]
    }

    /// The reflectance from the fine and the coarse lookups.
    #[inline(always)]
    fn combine(&self, fine: f32, coarse: f32) -> f32 {
        (fine + self.coarse * (coarse - self.base)).clamp(0.0, 1.0)
    }

    /// Reflectance at ground point (x, y), m, for a pixel footprint of `footprint_m`.
    #[cfg(test)]
    pub fn albedo(&self, x: f32, y: f32, footprint_m: f32) -> f32 {
        let [(qf, uf, vf), (qc, uc, vc)] = self.locate_both(x, y, footprint_m);
        self.combine(self.blend(qf, uf, vf), self.blend(qc, uc, vc))
    }

    /// [`GroundTexture::albedo`] for up to [`MAX_BATCH`] points at once (`out.len()` of them;
    /// the inputs at least as long), working in `s`: the same values, computed in passes that
    /// vectorise (positions, blends, combination) around the texel reads.
    #[inline(always)]
    pub fn albedo_batch(
        &self,
        x: &[f32],
        y: &[f32],
        footprint_m: &[f32],
        out: &mut [f32],
        s: &mut TextureScratch,
    ) {
        let n = out.len().min(MAX_BATCH);
        let (x, y, fp, out) = (&x[..n], &y[..n], &footprint_m[..n], &mut out[..n]);
        // Structure of arrays, so that the position pass vectorises.
        let (qf, uf, vf) = (&mut s.qf[..n], &mut s.uf[..n], &mut s.vf[..n]);
        let (qc, uc, vc) = (&mut s.qc[..n], &mut s.uc[..n], &mut s.vc[..n]);
        for k in 0..n {
            let [f, c] = self.locate_both(x[k], y[k], fp[k]);
            (qf[k], uf[k], vf[k]) = f;
            (qc[k], uc[k], vc[k]) = c;
        }
        // The texel reads (masked indices into the fixed-size store: no bounds checks), then
        // the blends, which vectorise.
        let Some(store) = self.store() else {
            for (k, o) in out.iter_mut().enumerate() {
                *o = self.combine(
                    self.blend(qf[k], uf[k], vf[k]),
                    self.blend(qc[k], uc[k], vc[k]),
                );
            }
            return;
        };
        let (tf, tc) = (&mut s.tf[..n], &mut s.tc[..n]);
        for k in 0..n {
            tf[k] = store[qf[k] as usize & (STORE - 1)];
            tc[k] = store[qc[k] as usize & (STORE - 1)];
        }
        for (k, o) in out.iter_mut().enumerate() {
            let fine = self.reflectance(tf[k], uf[k], vf[k]);
            *o = self.combine(fine, self.reflectance(tc[k], uc[k], vc[k]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::render_stream;

    #[test]
    fn lookups_read_each_level_where_it_is_stored() {
        for (e, &offset) in OFFSETS.iter().enumerate() {
            let scale = (1u32 << e) as f32;
            // Texel (0, 0) with weights ¼ at footprint 1.5 · 2^e.
            let (q, au, av) = GroundTexture::locate(0.75 * scale, 0.75 * scale, 1.5 * scale);
            assert_eq!((q as usize, au, av), (offset, 0.25, 0.25), "level {e}");
            // Texel (side − 1, 1), wrapped from the left.
            let side = TILE >> e;
            let (q, ..) = GroundTexture::locate(-0.25 * scale, 1.75 * scale, 1.5 * scale);
            let row = if side > 1 { TILE } else { 0 };
            assert_eq!(q as usize, offset + row + side - 1, "level {e}");
        }
        let t = GroundTexture::new(GroundKind::Sand, 1.0, &mut render_stream(4));
        let (x, y, w): (Vec<f32>, Vec<f32>, Vec<f32>) = (0..BATCH)
            .map(|k| {
                (
                    k as f32 * 0.731 - 3.0,
                    k as f32 * -0.377,
                    0.001 * (k * k) as f32,
                )
            })
            .fold(
                (vec![], vec![], vec![]),
                |(mut a, mut b, mut c), (p, q, r)| {
                    a.push(p);
                    b.push(q);
                    c.push(r);
                    (a, b, c)
                },
            );
        let mut out = [0.0; BATCH];
        t.albedo_batch(
            &x,
            &y,
            &w,
            &mut out[..BATCH - 3],
            &mut TextureScratch::default(),
        );
        for k in 0..BATCH - 3 {
            assert_eq!(out[k], t.albedo(x[k], y[k], w[k]));
        }
        assert_eq!(out[BATCH - 1], 0.0);
    }

    #[test]
    fn every_material_averages_near_its_base_and_stays_in_range() {
        for kind in [
            GroundKind::Concrete,
            GroundKind::Asphalt,
            GroundKind::Sand,
            GroundKind::Grass,
            GroundKind::Snow,
        ] {
            let t = GroundTexture::new(kind, 1.0, &mut render_stream(3));
            let mut sum = 0.0;
            let mut values = vec![];
            for i in 0..1000 {
                let a = t.albedo(i as f32 * 0.37 - 100.0, i as f32 * 0.11 - 50.0, 0.01);
                assert!((0.0..=1.0).contains(&a));
                sum += a;
                values.push(a.to_bits());
            }
            // The 8-bit quads keep the texture's values: the coarsest level (one texel, the
            // tile's mean, computed before packing) decodes within half a step of that mean,
            // and the bilinear blends between the bytes take many values.
            let mean = t.blend(OFFSETS[LEVELS - 1] as u32, 0.5, 0.5);
            assert!(
                (mean - t.base()).abs() <= 0.5 * t.step + 1e-6,
                "{kind:?}: {mean} against {} (step {})",
                t.base(),
                t.step
            );
            values.sort_unstable();
            values.dedup();
            assert!(values.len() > 500, "{kind:?}: {} values", values.len());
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
