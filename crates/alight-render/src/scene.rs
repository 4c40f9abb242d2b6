//! The static scene and the radiance along one ray: the car's box (slab test after a
//! bounding-sphere rejection), the ground plane (texture, road, distractors, the UAV's, the car's
//! and the arena structures' shadows, haze) and
//! the sky (with the sun's glare).

use super::config::RoadStyle;
use super::distractor::{CellScratch, Distractors};
use super::frame::Frame;
use super::lane::Lane;
use super::pattern::{coverage_inv, PatternDims};
use super::road::{RoadField, RoadScratch, FIELD_ERROR_M, H_DIAGONAL};
use super::texture::{GroundTexture, TextureScratch, BATCH, MAX_BATCH};

/// Pixel classes, for finding silhouette edges.
pub const ID_OUTSIDE: u8 = 0;
/// The sky.
pub const ID_SKY: u8 = 1;
/// The ground plane.
pub const ID_GROUND: u8 = 2;
/// The car's roof.
pub const ID_ROOF: u8 = 3;
/// Sides: 4 + face index (back, front, right, left, bottom).
pub const ID_SIDE: u8 = 4;

/// Whether the world direction `d` from the camera of frame `f` meets the ground (it points
/// down from above the ground) rather than the sky.
#[inline(always)]
pub fn meets_ground(f: &Frame, d: [f32; 3]) -> bool {
    d[2] < -1e-6 && f.o[2] > 0.0
}

/// How a group of pixels needs the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadPart {
    /// No pixel is painted: each is farther from every marking than its footprint.
    Clear,
    /// Every pixel lies well inside the band, away from the lines: painted as such, without
    /// reading the distance field.
    Inside,
    /// The distance is read per pixel.
    Lookup,
}

/// How a group of pixels needs the distractors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DistractorPart {
    /// None can touch them.
    Clear,
    /// They all lie in this (non-empty) bin.
    Bin(usize),
    /// The bin is looked up per pixel.
    Lookup,
    /// Only these shapes (bit k for the k-th) can paint any of them; `one_bin`: the pixels
    /// all lie in one bin, which lists them all.
    Shapes {
        /// The shapes.
        mask: u64,
        /// Whether the pixels share a bin.
        one_bin: bool,
    },
}

/// Which parts of the ground shading a group of pixels may need: a part left out is known (from
/// a conservative bound on the pixels' ground footprint) to change none of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroundParts {
    /// The road.
    pub road: RoadPart,
    /// The distractors.
    pub distractors: DistractorPart,
    /// The UAV's shadow.
    pub uav_shadow: bool,
    /// The car's shadow.
    pub car_shadow: bool,
    /// The arena structures' shadows: bit `i` for the frame's `i`-th.
    pub arena_shadows: u8,
}

impl GroundParts {
    /// Everything (no bound known).
    pub const ALL: GroundParts = GroundParts {
        road: RoadPart::Lookup,
        distractors: DistractorPart::Lookup,
        uav_shadow: true,
        car_shadow: true,
        arena_shadows: u8::MAX,
    };
}

/// The static part of the scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The ground's texture.
    pub ground: GroundTexture,
    /// 1 / the ground's mean reflectance (≥ 10⁻³), for the band's tint.
    pub inv_base: f32,
    /// The road's distance field, when a road is drawn.
    pub road: Option<RoadField>,
    /// What is drawn of the road.
    pub road_style: RoadStyle,
    /// Whether the band and whether the lines are drawn, as weights 1.0 or 0.0 (from
    /// `road_style`).
    pub road_paint: (f32, f32),
    /// Distance of the lines' centres from the centre line, m.
    pub road_half_width: f32,
    /// Half a line's width, m.
    pub road_half_line: f32,
    /// Reflectance of the lines.
    pub line_albedo: f32,
    /// Reflectance of the band (on a ground of mean reflectance).
    pub band_albedo: f32,
    /// The distractors painted on the ground.
    pub distractors: Distractors,
    /// The landing pattern on the roof.
    pub pattern: PatternDims,
    /// Reflectance of the roof around the pattern.
    pub roof_albedo: f32,
    /// Reflectance of the car's sides.
    pub side_albedo: f32,
    /// Ambient irradiance.
    pub ambient: f32,
    /// Direct irradiance of the sun on a surface facing it.
    pub direct: f32,
    /// Radiance of the sky.
    pub sky: f32,
    /// Haze distance, m (0: none).
    pub haze_m: f32,
}

impl Scene {
    /// Radiance along the world direction `d` from the camera at `f.o`; `alpha` is the pixel's
    /// angular size (rad). Returns (radiance, pixel class). The one-ray reference that the
    /// tests hold the batched paths to.
    #[cfg(test)]
    pub fn trace(&self, f: &Frame, d: [f32; 3], alpha: f32) -> (f32, u8) {
        if let Some(hit) = self.car(f, d, alpha) {
            return hit;
        }
        if meets_ground(f, d) {
            return (self.ground(f, d, alpha, GroundParts::ALL), ID_GROUND);
        }
        (self.sky(f, d), ID_SKY)
    }

    /// [`Scene::trace`]'s radiance for up to `N` (at most [`MAX_BATCH`]) camera-frame rays
    /// (`[x, y, z, alpha]`, all inside the image circle; `out.len()` of them) at once, working
    /// in `s`: the car in batches of [`BATCH`], the rays that miss it and point down in one
    /// ground batch (all parts), the rest sky. The same values as one by one.
    #[inline(always)]
    pub fn trace_batch<const N: usize>(
        &self,
        f: &Frame,
        rays: [&[f32]; 4],
        out: &mut [f32],
        s: &mut GatherScratch,
    ) {
        const { assert!(N <= MAX_BATCH) };
        let n = out.len().min(N);
        let out = &mut out[..n];
        let rays = rays.map(|r| &r[..n]);
        let mut down = [0usize; N];
        let mut n_down = 0;
        for c in (0..n).step_by(BATCH) {
            let part = c..(c + BATCH).min(n);
            let mut ids = [0u8; BATCH];
            let mut miss = [0usize; BATCH];
            let chunk = rays.map(|r| &r[part.clone()]);
            let misses = self.car_batch(f, chunk, &mut out[part.clone()], &mut ids, &mut miss);
            for &k in &miss[..misses] {
                let k = c + k;
                let d = f.rotate([rays[0][k], rays[1][k], rays[2][k]]);
                if meets_ground(f, d) {
                    down[n_down] = k;
                    n_down += 1;
                } else {
                    out[k] = self.sky(f, d);
                }
            }
        }
        self.ground_gathered(f, GroundParts::ALL, rays, &down[..n_down], out, s);
    }

    /// [`Scene::ground_batch`] of the rays `which` (at most [`MAX_BATCH`]) of a batch
    /// (`rays`): gathered into `s`, shaded in one batch, their radiance written to `out` at
    /// their places.
    #[inline(always)]
    pub fn ground_gathered(
        &self,
        f: &Frame,
        parts: GroundParts,
        rays: [&[f32]; 4],
        which: &[usize],
        out: &mut [f32],
        s: &mut GatherScratch,
    ) {
        debug_assert!(
            which.len() <= MAX_BATCH,
            "a batch of at most MAX_BATCH rays"
        );
        let n = which.len().min(MAX_BATCH);
        let GatherScratch {
            lanes,
            radiance,
            ground,
        } = s;
        for (i, &k) in which[..n].iter().enumerate() {
            for (b, a) in lanes.iter_mut().zip(rays) {
                b[i] = a[k];
            }
        }
        let gathered = [0, 1, 2, 3].map(|a| &lanes[a][..n]);
        self.ground_batch(f, parts, gathered, &mut radiance[..n], ground);
        for (&k, &g) in which[..n].iter().zip(radiance.iter()) {
            out[k] = g;
        }
    }

    /// Radiance of the ground along `d` (which must point down from a camera above the ground:
    /// d.z < 0 < o.z), shading only the `parts` given (the tests' one-ray reference for
    /// [`Scene::ground_batch`]).
    #[cfg(test)]
    pub fn ground(&self, f: &Frame, d: [f32; 3], alpha: f32, parts: GroundParts) -> f32 {
        let o = f.o;
        let inv = 1.0 / d[2];
        let t = -o[2] * inv;
        let (x, y) = (o[0] + t * d[0], o[1] + t * d[1]);
        let w = t * alpha * (0.5 - 0.5 * inv);
        let mut a = self.ground.albedo(x, y, w);
        match parts.road {
            RoadPart::Clear => {}
            RoadPart::Inside => a = self.paint_covered(a, 1.0, 0.0),
            RoadPart::Lookup => {
                if let Some(road) = &self.road {
                    if let Some(dist) = road.distance(x, y) {
                        a = self.paint_road(a, dist, w);
                    }
                }
            }
        }
        if parts.distractors != DistractorPart::Clear {
            a = self.distractors.shade(x, y, w, a);
        }
        let mut shade = 0.0;
        if parts.uav_shadow {
            if let Some(s) = &f.ground_shadow {
                shade = s.occlusion(x, y, w);
            }
        }
        if parts.car_shadow {
            if let Some(s) = &f.car_shadow {
                shade = (shade + s.occlusion(x, y, w)).min(1.0);
            }
        }
        if parts.arena_shadows != 0 {
            shade = f.arena_shadows.shade(parts.arena_shadows, x, y, w, shade);
        }
        self.light(f, a, shade, t)
    }

    /// Radiance of a ground point of reflectance `a`, shadowed by `shade`, at distance `t`
    /// along the ray (the haze).
    #[inline(always)]
    fn light(&self, f: &Frame, a: f32, shade: f32, t: f32) -> f32 {
        let mut rad = a * (self.ambient + f.direct_z * (1.0 - shade));
        if self.haze_m > 0.0 {
            let h = t / (t + self.haze_m);
            rad += (0.9 * self.sky - rad) * h;
        }
        rad
    }

    /// [`Scene::ground`] for up to [`MAX_BATCH`] rays at once (`out.len()` of them), given by
    /// their camera-frame directions `x`, `y`, `z` and angular sizes `alpha`, all of which must
    /// point down from a camera above the ground, working in `s`. The same values, computed in
    /// passes that vectorise (ray–plane intersections, texture positions, lighting) with the
    /// parts that need lookups per point (road, distractors, shadows) run only when `parts`
    /// asks for them. Compiled for the CPU's instruction set ([`crate::isa`]).
    pub fn ground_batch(
        &self,
        f: &Frame,
        parts: GroundParts,
        rays: [&[f32]; 4],
        out: &mut [f32],
        s: &mut GroundScratch,
    ) {
        ground_batch_pass(self, f, parts, rays, out, s);
    }

    /// The body of [`Scene::ground_batch`].
    #[inline(always)]
    fn ground_batch_body(
        &self,
        f: &Frame,
        parts: GroundParts,
        rays: [&[f32]; 4],
        out: &mut [f32],
        s: &mut GroundScratch,
    ) {
        debug_assert!(out.len() <= MAX_BATCH, "a batch of at most MAX_BATCH rays");
        let n = out.len().min(MAX_BATCH);
        let out = &mut out[..n];
        let [rx, ry, rz, alpha] = rays.map(|r| &r[..n]);
        let o = f.o;
        let (t, x, y, w) = (&mut s.t[..n], &mut s.x[..n], &mut s.y[..n], &mut s.w[..n]);
        for k in 0..n {
            let d = f.rotate([rx[k], ry[k], rz[k]]);
            // One division: the same expressions as in [`Scene::ground`].
            let inv = 1.0 / d[2];
            t[k] = -o[2] * inv;
            x[k] = o[0] + t[k] * d[0];
            y[k] = o[1] + t[k] * d[1];
            w[k] = t[k] * alpha[k] * (0.5 - 0.5 * inv);
        }
        let (t, x, y, w) = (&*t, &*x, &*y, &*w);
        // The reflectance is built up in `out`, then lit in place.
        let a = out;
        self.ground.albedo_batch(x, y, w, a, &mut s.texture);
        match parts.road {
            RoadPart::Clear => {}
            RoadPart::Inside => {
                for a in a.iter_mut() {
                    *a = self.paint_covered(*a, 1.0, 0.0);
                }
            }
            RoadPart::Lookup => {
                if let Some(road) = &self.road {
                    let (dist, ok) = (&mut s.dist[..n], &mut s.ok[..n]);
                    road.distance_batch(x, y, dist, ok, &mut s.road);
                    for k in 0..n {
                        let painted = self.paint_road(a[k], dist[k], w[k]);
                        a[k] = if ok[k] { painted } else { a[k] };
                    }
                }
            }
        }
        let cells = &mut s.cells;
        match parts.distractors {
            DistractorPart::Clear => {}
            DistractorPart::Bin(b) => self.distractors.shade_bin(b, x, y, w, a),
            DistractorPart::Lookup => self.distractors.shade_batch(x, y, w, a, cells),
            DistractorPart::Shapes { mask, one_bin } => self
                .distractors
                .shade_shapes(mask, one_bin, x, y, w, a, cells),
        }
        let uav_shadow = f.ground_shadow.as_ref().filter(|_| parts.uav_shadow);
        let car_shadow = f.car_shadow.as_ref().filter(|_| parts.car_shadow);
        if uav_shadow.is_none() && car_shadow.is_none() && parts.arena_shadows == 0 {
            // No shadow can reach: lit with shade 0 (the same values).
            for k in 0..n {
                a[k] = self.light(f, a[k], 0.0, t[k]);
            }
            return;
        }
        let shade = &mut s.shade[..n];
        match uav_shadow {
            Some(u) => {
                for k in 0..n {
                    shade[k] = u.occlusion_blend(x[k], y[k], w[k]);
                }
            }
            None => shade.fill(0.0),
        }
        if let Some(c) = car_shadow {
            for k in 0..n {
                shade[k] = (shade[k] + c.occlusion_blend(x[k], y[k], w[k])).min(1.0);
            }
        }
        if parts.arena_shadows != 0 {
            let mask = parts.arena_shadows;
            f.arena_shadows.shade_batch(mask, x, y, w, shade);
        }
        for k in 0..n {
            a[k] = self.light(f, a[k], shade[k], t[k]);
        }
    }

    /// Radiance of the sky along `d`.
    #[inline]
    pub fn sky(&self, f: &Frame, d: [f32; 3]) -> f32 {
        let glare = d[0] * f.sun[0] + d[1] * f.sun[1] + d[2] * f.sun[2];
        if glare > f.sun_glare_cos {
            4.0 * self.sky
        } else {
            self.sky * (0.8 + 0.2 * d[2].max(0.0))
        }
    }

    /// Reflectance `a` with the road painted at distance `dist` from its centre line, for a
    /// footprint `w`.
    #[inline(always)]
    fn paint_road(&self, a: f32, dist: f32, w: f32) -> f32 {
        let edge = self.road_half_width + self.road_half_line;
        let inv_w = 1.0 / w;
        let band = coverage_inv(dist - edge, inv_w);
        let line = coverage_inv(
            (dist - self.road_half_width).abs() - self.road_half_line,
            inv_w,
        );
        self.paint_covered(a, band, line)
    }

    /// Reflectance `a` with the band and the lines painted at coverages `band` and `line`.
    #[inline(always)]
    fn paint_covered(&self, a: f32, band: f32, line: f32) -> f32 {
        // The style as weights of 0 or 1 rather than branches, so that a batch vectorises: a
        // weight of 1 leaves the coverage as it is, one of 0 adds (±)0 to the reflectance.
        let (band_on, lines_on) = self.road_paint;
        let albedo = self.band_albedo * (a * self.inv_base).min(1.5);
        let a = a + (albedo - a) * (band * band_on);
        a + (self.line_albedo - a) * (line * lines_on)
    }

    /// How the pixels whose ground points lie within `r` of (x, y), with footprints of at most
    /// `w_max`, need the road. The field differs from the distance to the centre line by at
    /// most [`FIELD_ERROR_M`] and the distance changes by at most `r` over the disc, so the
    /// field read at the centre bounds the field at every pixel.
    pub fn road_part(&self, x: f32, y: f32, r: f32, w_max: f32) -> RoadPart {
        let Some(road) = &self.road else {
            return RoadPart::Clear;
        };
        if !road.occupancy().any_in(x - r, x + r, y - r, y + r) {
            return RoadPart::Clear;
        }
        let margin = r + 2.0 * FIELD_ERROR_M + 1e-3;
        let half = 0.5 * w_max + 1e-3;
        let (hw, hl) = (self.road_half_width, self.road_half_line);
        // Nearer than this, something is painted: the band's edge or the outer side of a line.
        let outer = hw + hl + half;
        match road.distance(x, y) {
            Some(dc) if dc - margin >= outer => RoadPart::Clear,
            Some(dc)
                if dc + margin <= hw - hl - half
                    && matches!(self.road_style, RoadStyle::Band | RoadStyle::BandAndLines) =>
            {
                RoadPart::Inside
            }
            Some(_) => RoadPart::Lookup,
            // Far (a node within H·√2 is beyond the stamped radius) or in an empty block (beyond
            // the radius).
            None if road.radius() - H_DIAGONAL - margin >= outer => RoadPart::Clear,
            None => RoadPart::Lookup,
        }
    }
}

/// The working arrays of [`Scene::ground_batch`] (one entry per ray of a batch, at most
/// [`MAX_BATCH`]), kept across batches so that a batch starts without clearing them.
#[derive(Debug, Clone, Default)]
pub struct GroundScratch {
    t: Lane<f32>,
    x: Lane<f32>,
    y: Lane<f32>,
    w: Lane<f32>,
    dist: Lane<f32>,
    ok: Lane<bool>,
    shade: Lane<f32>,
    texture: TextureScratch,
    road: RoadScratch,
    cells: CellScratch,
}

/// [`GroundScratch`] with the lanes that [`Scene::ground_gathered`] gathers rays into and
/// shades them from.
#[derive(Debug, Clone, Default)]
pub struct GatherScratch {
    lanes: [Lane<f32>; 4],
    radiance: Lane<f32>,
    pub(super) ground: GroundScratch,
}

crate::isa::multiversion! {
    /// [`Scene::ground_batch`] on the CPU's instruction set.
    fn ground_batch_pass(
        scene: &Scene,
        f: &Frame,
        parts: GroundParts,
        rays: [&[f32]; 4],
        out: &mut [f32],
        s: &mut GroundScratch,
    ) => Scene::ground_batch_body;
}
