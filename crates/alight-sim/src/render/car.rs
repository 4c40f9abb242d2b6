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
    face: usize,
    /// The ray in the car's frame.
    dl: [f32; 3],
}

/// Whether the ray `d` misses the car's bounding sphere.
#[inline(always)]
fn misses_sphere(car: &CarFrame, d: [f32; 3]) -> bool {
    let tc = d[0] * car.sc[0] + d[1] * car.sc[1] + d[2] * car.sc[2];
    car.sc2 - tc * tc > car.sr2 || (tc < 0.0 && car.sc2 > car.sr2)
}

/// The ray `d` against the car's box, without branches on the ray (so that a batch of them
/// vectorises): the three slabs, an axis the ray runs parallel to (|d| < 10⁻¹²) constraining
/// only the camera's position; `miss` (the bounding-sphere test) forces a miss.
#[inline(always)]
fn slab(car: &CarFrame, d: [f32; 3], miss: bool) -> Slab {
    let mut miss = miss;
    let dl = [
        d[0] * car.cos + d[1] * car.sin,
        -d[0] * car.sin + d[1] * car.cos,
        d[2],
    ];
    let lo = [-car.hl, -car.hw, 0.0];
    let hi = [car.hl, car.hw, car.top];
    let (mut tn, mut tf, mut face) = (f32::NEG_INFINITY, f32::INFINITY, 0usize);
    for k in 0..3 {
        let flat = dl[k].abs() < 1e-12;
        miss |= flat & (car.lo[k] < lo[k] || car.lo[k] > hi[k]);
        let inv = 1.0 / dl[k];
        let (t1, t2) = ((lo[k] - car.lo[k]) * inv, (hi[k] - car.lo[k]) * inv);
        // A flat axis leaves the interval as it is.
        let (t1, t2) = if flat {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            (t1, t2)
        };
        let (tmin, tmax, fk) = if t1 < t2 {
            (t1, t2, 2 * k)
        } else {
            (t2, t1, 2 * k + 1)
        };
        if tmin > tn {
            tn = tmin;
            face = fk;
        }
        tf = tf.min(tmax);
    }
    Slab {
        hit: !miss && tn <= tf && tf > 0.0,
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
            return Some((self.roof(f, car, d, s.dl, s.tn, alpha, false), ID_ROOF));
        }
        Some((self.side(f, car, s.face), ID_SIDE + s.face as u8))
    }

    /// The car along a batch of up to [`BATCH`] rays (camera-frame `[x, y, z, alpha]`, all inside
    /// the image circle, `rad.len()` of them): the radiance and class of those that hit it are
    /// written to `rad` and `ids`; the indices of those that miss go to `miss`, their number is
    /// returned. The same values as [`Scene::car`].
    #[inline]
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
        let (x, y, z, alpha) = (&x[..n], &y[..n], &z[..n], &alpha[..n]);
        // The bounding sphere first, for all (cheap, vectorises): most rays of a tile that may
        // see the car miss it, and need no slab test.
        let (mut d, mut near) = ([[0.0f32; 3]; BATCH], [false; BATCH]);
        for k in 0..n {
            d[k] = f.rotate([x[k], y[k], z[k]]);
            near[k] = !misses_sphere(car, d[k]);
        }
        if !near[..n].iter().any(|&v| v) {
            for (k, m) in miss[..n].iter_mut().enumerate() {
                *m = k;
            }
            return n;
        }
        // The slab test for all (structure of arrays, so that it vectorises; the rays far from
        // the car are misses whatever it finds).
        let (mut hit, mut tn, mut face) = ([false; BATCH], [0.0f32; BATCH], [0usize; BATCH]);
        let mut dl = [[0.0f32; 3]; BATCH];
        for k in 0..n {
            let s = slab(car, d[k], !near[k]);
            (hit[k], tn[k], face[k], dl[k]) = (s.hit, s.tn, s.face, s.dl);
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
                (rad[k], ids[k]) = (self.side(f, car, face[k]), ID_SIDE + face[k] as u8);
            }
        }
        // The roof hits, gathered so that the pattern and the shadow vectorise.
        let (mut rd, mut rl, mut rt, mut ra) = (
            [[0.0f32; 3]; BATCH],
            [[0.0f32; 3]; BATCH],
            [0.0f32; BATCH],
            [0.0f32; BATCH],
        );
        for (i, &k) in roof[..roofs].iter().enumerate() {
            (rd[i], rl[i], rt[i], ra[i]) = (d[k], dl[k], tn[k], alpha[k]);
        }
        let mut shaded = [0.0f32; BATCH];
        for i in 0..roofs {
            shaded[i] = self.roof(f, car, rd[i], rl[i], rt[i], ra[i], true);
        }
        for (&k, &r) in roof[..roofs].iter().zip(&shaded) {
            (rad[k], ids[k]) = (r, ID_ROOF);
        }
        misses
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
        batch: bool,
    ) -> f32 {
        let (u, v) = (car.lo[0] + tn * dl[0], car.lo[1] + tn * dl[1]);
        let w = tn * alpha * (0.5 + 0.5 / d[2].abs().max(1e-3));
        let (x, y) = (f.o[0] + tn * d[0], f.o[1] + tn * d[1]);
        // One ray at a time, the early exits outside the square and beyond the shadow's reach
        // pay; in a batch, the branch-free forms vectorise. The values are the same.
        let (a, shade) = if batch {
            let a = self.pattern.albedo_blend(u, v, w, self.roof_albedo);
            (
                a,
                car.roof_shadow.map_or(0.0, |s| s.occlusion_blend(x, y, w)),
            )
        } else {
            let a = self.pattern.albedo(u, v, w, self.roof_albedo);
            (a, car.roof_shadow.map_or(0.0, |s| s.occlusion(x, y, w)))
        };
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
