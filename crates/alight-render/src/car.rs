//! The car's box along a ray: a bounding-sphere rejection, then the slab test in the car's
//! frame; the roof shows the landing pattern (antialiased by the footprint) under the UAV's
//! shadow and the arena structures', the sides are lit by the sun. Per ray, or per batch of rays whose passes vectorise
//! (the slab test, the pattern) around the per-ray classification; both give the same values.

use super::frame::{CarFrame, Frame};
use super::scene::{Scene, ID_ROOF, ID_SIDE};
use super::texture::BATCH;

/// Where a ray meets the car's box.
#[derive(Debug, Clone, Copy)]
struct Slab {
    /// Whether it does.
    hit: bool,
    /// Entry distance along the ray (≤ 0: the camera is inside the box).
    tn: f32,
    /// The entry face: 2k for the low side of axis k (u, v, z), 2k + 1 for the high side.
    face: u32,
    /// The ray in the car's frame.
    dl: [f32; 3],
}

/// Roof hits of a batch, one lane each: the ray's world direction (x, y, z), its hit parameter
/// and angular size, and the camera-relative direction in the car's frame (u, v).
#[derive(Default)]
struct RoofLanes {
    dx: [f32; BATCH],
    dy: [f32; BATCH],
    dz: [f32; BATCH],
    lu: [f32; BATCH],
    lv: [f32; BATCH],
    tn: [f32; BATCH],
    alpha: [f32; BATCH],
}

impl RoofLanes {
    #[inline(always)]
    fn set(&mut self, i: usize, d: [f32; 3], dl: [f32; 2], tn: f32, alpha: f32) {
        (self.dx[i], self.dy[i], self.dz[i]) = (d[0], d[1], d[2]);
        (self.lu[i], self.lv[i]) = (dl[0], dl[1]);
        (self.tn[i], self.alpha[i]) = (tn, alpha);
    }
}

/// Whether the ray `d` misses the car's bounding sphere.
#[inline(always)]
fn misses_sphere(car: &CarFrame, d: [f32; 3]) -> bool {
    let tc = d[0] * car.sc[0] + d[1] * car.sc[1] + d[2] * car.sc[2];
    // Non-short-circuit `|` and `&`: no branches, so a batch of them vectorises.
    (car.sc2 - tc * tc > car.sr2) | ((tc < 0.0) & (car.sc2 > car.sr2))
}

/// The world direction `d` in the car's frame (u forward, v left, z up).
#[inline(always)]
fn to_car_frame(car: &CarFrame, d: [f32; 3]) -> [f32; 3] {
    [
        d[0] * car.cos + d[1] * car.sin,
        -d[0] * car.sin + d[1] * car.cos,
        d[2],
    ]
}

/// The ray `d` against the car's box, without branches on the ray (so that a batch of them
/// vectorises): the three slabs, an axis the ray runs parallel to (|d| < 10⁻¹²) constraining
/// only the camera's position; `miss` (the bounding-sphere test) forces a miss.
#[inline(always)]
fn slab(car: &CarFrame, d: [f32; 3], miss: bool) -> Slab {
    let mut miss = miss;
    let dl = to_car_frame(car, d);
    let lo = [-car.hl, -car.hw, 0.0];
    let hi = [car.hl, car.hw, car.top];
    let (mut tn, mut tf, mut face) = (f32::NEG_INFINITY, f32::INFINITY, 0u32);
    for k in 0..3 {
        let flat = dl[k].abs() < 1e-12;
        miss |= flat & ((car.lo[k] < lo[k]) | (car.lo[k] > hi[k]));
        let inv = 1.0 / dl[k];
        let (t1, t2) = ((lo[k] - car.lo[k]) * inv, (hi[k] - car.lo[k]) * inv);
        // A flat axis leaves the interval as it is.
        let (t1, t2) = if flat {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            (t1, t2)
        };
        let (tmin, tmax, fk) = if t1 < t2 {
            (t1, t2, 2 * k as u32)
        } else {
            (t2, t1, 2 * k as u32 + 1)
        };
        if tmin > tn {
            tn = tmin;
            face = fk;
        }
        tf = tf.min(tmax);
    }
    Slab {
        hit: !miss & (tn <= tf) & (tf > 0.0),
        tn,
        face,
        dl,
    }
}

impl Scene {
    /// Radiance and class along `d` if it hits the car; `None` if it misses (or there is no car).
    #[inline(always)]
    pub fn car(&self, f: &Frame, d: [f32; 3], alpha: f32) -> Option<(f32, u8)> {
        let car = f.car.as_ref()?;
        if misses_sphere(car, d) {
            return None;
        }
        let s = slab(car, d, false);
        if !s.hit {
            return None;
        }
        if s.tn <= 0.0 {
            return Some(self.inside_car());
        }
        if s.face == 5 {
            return Some((self.roof(f, car, d, s.dl, s.tn, alpha), ID_ROOF));
        }
        Some((self.side(f, car, s.face as usize), ID_SIDE + s.face as u8))
    }

    /// The car along a batch of up to [`BATCH`] rays (camera-frame `[x, y, z, alpha]`, all inside
    /// the image circle, `rad.len()` of them): the radiance and class of those that hit it are
    /// written to `rad` and `ids`; the indices of those that miss go to `miss`, their number is
    /// returned. The same values as [`Scene::car`].
    #[inline(always)]
    pub fn car_batch(
        &self,
        f: &Frame,
        [x, y, z, alpha]: [&[f32]; 4],
        rad: &mut [f32],
        ids: &mut [u8],
        miss: &mut [usize; BATCH],
    ) -> usize {
        let n = rad.len().min(ids.len()).min(BATCH);
        let Some(car) = &f.car else {
            for (k, m) in miss[..n].iter_mut().enumerate() {
                *m = k;
            }
            return n;
        };
        // Structure of arrays over all BATCH lanes (those past `n` are zero rays, computed and
        // ignored), so that the passes below vectorise.
        let mut ray = [[0.0f32; BATCH]; 3];
        for (c, src) in ray.iter_mut().zip([x, y, z]) {
            c[..n].copy_from_slice(&src[..n]);
        }
        let alpha = &alpha[..n];
        // The bounding sphere first, for all (cheap): most rays of a tile that may see the car
        // miss it, and need no slab test.
        let (mut d, mut near) = ([[0.0f32; BATCH]; 3], [false; BATCH]);
        for k in 0..BATCH {
            let dk = f.rotate([ray[0][k], ray[1][k], ray[2][k]]);
            (d[0][k], d[1][k], d[2][k]) = (dk[0], dk[1], dk[2]);
            near[k] = !misses_sphere(car, dk);
        }
        if !near[..n].iter().any(|&v| v) {
            for (k, m) in miss[..n].iter_mut().enumerate() {
                *m = k;
            }
            return n;
        }
        // The slab test for all (the rays far from the car are misses whatever it finds).
        let (mut hit, mut tn, mut face) = ([false; BATCH], [0.0f32; BATCH], [0u32; BATCH]);
        let (mut lu, mut lv) = ([0.0f32; BATCH], [0.0f32; BATCH]);
        for k in 0..BATCH {
            let s = slab(car, [d[0][k], d[1][k], d[2][k]], !near[k]);
            (hit[k], tn[k], face[k], lu[k], lv[k]) = (s.hit, s.tn, s.face, s.dl[0], s.dl[1]);
        }
        let (mut misses, mut roofs) = (0, 0);
        let mut roof = [0usize; BATCH];
        for k in 0..n {
            if !hit[k] {
                miss[misses] = k;
                misses += 1;
            } else if tn[k] <= 0.0 {
                (rad[k], ids[k]) = self.inside_car();
            } else if face[k] == 5 {
                roof[roofs] = k;
                roofs += 1;
            } else {
                let fk = face[k] as usize;
                (rad[k], ids[k]) = (self.side(f, car, fk), ID_SIDE + fk as u8);
            }
        }
        // The roof hits, gathered into lanes (structure of arrays, fixed length) so that the
        // pattern, the shadow and the light vectorise: the same expressions as `roof`, in the
        // same order, so the same values; lanes past `roofs` are computed and ignored.
        if roofs > 0 {
            let mut lanes = RoofLanes::default();
            for (i, &k) in roof[..roofs].iter().enumerate() {
                let dk = [d[0][k], d[1][k], d[2][k]];
                lanes.set(i, dk, [lu[k], lv[k]], tn[k], alpha[k]);
            }
            let shaded = self.roof_lanes(f, car, &lanes, roofs);
            for (&k, &r) in roof[..roofs].iter().zip(&shaded) {
                (rad[k], ids[k]) = (r, ID_ROOF);
            }
        }
        misses
    }

    /// The roof along a batch of up to [`BATCH`] camera-frame rays (`[x, y, z, alpha]`,
    /// `rad.len()` of them) that all enter the car's box through it (a tile of
    /// [`super::tiles::TileWork::Roof`]): their radiance, the same values as [`Scene::car`]'s,
    /// without the box test. (That also skips the bounding-sphere test, which a ray entering
    /// through the roof passes: the sphere runs through the roof's corners, slightly enlarged,
    /// and on a roof-only tile every ray enters ≥ 1 mm inside the roof's edges, a margin in the
    /// squared distance far above f32 rounding at the heights where such tiles occur.) Writes
    /// nothing without a car.
    #[inline(always)]
    pub fn roof_batch(&self, f: &Frame, [x, y, z, alpha]: [&[f32]; 4], rad: &mut [f32]) {
        let n = rad.len().min(BATCH);
        let Some(car) = &f.car else {
            return;
        };
        let mut lanes = RoofLanes::default();
        for k in 0..n {
            let d = f.rotate([x[k], y[k], z[k]]);
            let dl = to_car_frame(car, d);
            // The entry through the roof: the slab test's expression for its top.
            let tn = (car.top - car.lo[2]) * (1.0 / dl[2]);
            lanes.set(k, d, [dl[0], dl[1]], tn, alpha[k]);
        }
        let shaded = self.roof_lanes(f, car, &lanes, n);
        rad[..n].copy_from_slice(&shaded[..n]);
    }

    /// [`Scene::roof`] (batch form) of the first `n` lanes, in lane order.
    #[inline(always)]
    fn roof_lanes(&self, f: &Frame, car: &CarFrame, l: &RoofLanes, n: usize) -> [f32; BATCH] {
        let (mut u, mut v, mut w) = ([0.0f32; BATCH], [0.0f32; BATCH], [0.0f32; BATCH]);
        let (mut x, mut y) = ([0.0f32; BATCH], [0.0f32; BATCH]);
        for i in 0..BATCH {
            let tn = l.tn[i];
            (u[i], v[i]) = (car.lo[0] + tn * l.lu[i], car.lo[1] + tn * l.lv[i]);
            w[i] = tn * l.alpha[i] * (0.5 + 0.5 / l.dz[i].abs().max(1e-3));
            (x[i], y[i]) = (f.o[0] + tn * l.dx[i], f.o[1] + tn * l.dy[i]);
        }
        let mut a = [0.0f32; BATCH];
        for i in 0..BATCH {
            a[i] = self
                .pattern
                .albedo_blend(u[i], v[i], w[i], self.roof_albedo);
        }
        let mut shade = [0.0f32; BATCH];
        if let Some(s) = &car.roof_shadow {
            for i in 0..BATCH {
                shade[i] = s.occlusion_blend(x[i], y[i], w[i]);
            }
        }
        if !car.arena_roof.is_empty() {
            let n = n.min(BATCH);
            car.arena_roof
                .shade_batch(u8::MAX, &x, &y, &w, &mut shade[..n]);
        }
        let mut out = [0.0f32; BATCH];
        for i in 0..BATCH {
            out[i] = a[i] * (self.ambient + f.direct_z * (1.0 - shade[i]));
        }
        out
    }

    /// Radiance and class seen from inside the box.
    #[inline(always)]
    fn inside_car(&self) -> (f32, u8) {
        (self.side_albedo * self.ambient, ID_SIDE)
    }

    /// Radiance of the roof where the ray `d` (`dl` in the car's frame) enters it at `tn`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // The pieces of one ray–roof hit.
    fn roof(
        &self,
        f: &Frame,
        car: &CarFrame,
        d: [f32; 3],
        dl: [f32; 3],
        tn: f32,
        alpha: f32,
    ) -> f32 {
        let (u, v) = (car.lo[0] + tn * dl[0], car.lo[1] + tn * dl[1]);
        let w = tn * alpha * (0.5 + 0.5 / d[2].abs().max(1e-3));
        let (x, y) = (f.o[0] + tn * d[0], f.o[1] + tn * d[1]);
        // One ray at a time, the early exits outside the square and beyond the shadow's reach
        // pay (`roof_lanes` is the batch form, branch-free, the same values).
        let a = self.pattern.albedo(u, v, w, self.roof_albedo);
        let shade = car.roof_shadow.map_or(0.0, |s| s.occlusion(x, y, w));
        let shade = if car.arena_roof.is_empty() {
            shade
        } else {
            car.arena_roof.shade(u8::MAX, x, y, w, shade)
        };
        a * (self.ambient + f.direct_z * (1.0 - shade))
    }

    /// Radiance of side face `face` (0 back (−u), 1 front (+u), 2 right (−v), 3 left (+v),
    /// 4 bottom).
    #[inline(always)]
    fn side(&self, f: &Frame, car: &CarFrame, face: usize) -> f32 {
        let (nu, nv, nz) = match face {
            0 => (-1.0, 0.0, 0.0),
            1 => (1.0, 0.0, 0.0),
            2 => (0.0, -1.0, 0.0),
            3 => (0.0, 1.0, 0.0),
            _ => (0.0, 0.0, -1.0),
        };
        let n = [nu * car.cos - nv * car.sin, nu * car.sin + nv * car.cos, nz];
        let lambert = (n[0] * f.sun[0] + n[1] * f.sun[1] + n[2] * f.sun[2]).max(0.0);
        self.side_albedo * (self.ambient + self.direct * lambert)
    }
}
