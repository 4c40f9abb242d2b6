//! Shadows cast by the sun: the UAV's (a horizontal disc and three arm bars) on a horizontal plane,
//! the car's on the ground (the convex hull of its footprint and its roof cast along the sun), and
//! the arena structures' on the ground and the roof (the hull of a box's corners cast along the
//! sun), all with a penumbra of the sun's angular size. Each has a reach circle outside which it
//! shadows nothing, so a pixel (or a whole tile of pixels) far from it skips the shape test.

use super::config::{ArenaStructure, UavShadowConfig, MAX_ARENA_STRUCTURES};
use super::pattern::{coverage, sdf_box};
use alight_msgs::{CarState, UavState, Vec3};

/// Angular diameter of the sun, rad (penumbra width per metre of shadow distance).
pub const SUN_ANGLE_RAD: f32 = 0.0093;

/// The UAV's shadow on one horizontal plane for one frame.
#[derive(Debug, Clone, Copy)]
pub struct ShadowDisc {
    cx: f32,
    cy: f32,
    /// Penumbra width, m.
    penumbra: f32,
    /// (cos, sin) of the three arm bars.
    arms: [(f32, f32); 3],
    body_r: f32,
    arm_half_len: f32,
    arm_half_w: f32,
    /// Radius beyond which nothing is shadowed, and its square.
    reach: f32,
    reach2: f32,
}

impl ShadowDisc {
    /// The shadow of `uav` on the plane `height` metres below it, for the sun direction `sun`
    /// (unit, toward the sun); `None` when the sun is down, the shadow disabled or the plane not
    /// below the UAV.
    pub fn cast(uav: &UavState, sun: &Vec3, height: f64, sc: &UavShadowConfig) -> Option<Self> {
        let lit = sun.z > 0.02;
        if !(lit && sc.enabled && height > 0.0) {
            return None;
        }
        let c = uav.p_w - sun * (height / sun.z);
        let heading = uav.heading();
        let arms = [30.0f64, 90.0, 150.0].map(|deg| {
            let a = heading + deg.to_radians();
            (a.cos() as f32, a.sin() as f32)
        });
        let penumbra = SUN_ANGLE_RAD * (height / sun.z) as f32;
        let reach = sc.arm_length_m.max(sc.body_radius_m) as f32 + 2.0 * penumbra + 0.5;
        Some(ShadowDisc {
            cx: c.x as f32,
            cy: c.y as f32,
            penumbra,
            arms,
            body_r: sc.body_radius_m as f32,
            arm_half_len: sc.arm_length_m as f32,
            arm_half_w: 0.5 * sc.arm_width_m as f32,
            reach,
            reach2: reach * reach,
        })
    }

    /// Whether the disc of radius `r` around (x, y) may be shadowed at all.
    #[inline]
    pub fn reaches(&self, x: f32, y: f32, r: f32) -> bool {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let lim = r + self.reach;
        dx * dx + dy * dy <= lim * lim
    }

    /// Fraction of the sun hidden at (x, y) for a footprint `w`.
    #[inline]
    pub fn occlusion(&self, x: f32, y: f32, w: f32) -> f32 {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let r2 = dx * dx + dy * dy;
        if r2 > self.reach2 {
            return 0.0;
        }
        let mut sdf = r2.sqrt() - self.body_r;
        for &(c, s) in &self.arms {
            let (a, b) = (dx * c + dy * s, -dx * s + dy * c);
            sdf = sdf.min(sdf_box(a, b, self.arm_half_len, self.arm_half_w));
        }
        coverage(sdf, w.max(self.penumbra))
    }

    /// [`ShadowDisc::occlusion`] without the early exit beyond the reach (the same value), so a
    /// batch of them vectorises.
    #[inline(always)]
    pub fn occlusion_blend(&self, x: f32, y: f32, w: f32) -> f32 {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let r2 = dx * dx + dy * dy;
        let mut sdf = r2.sqrt() - self.body_r;
        for &(c, s) in &self.arms {
            let (a, b) = (dx * c + dy * s, -dx * s + dy * c);
            sdf = sdf.min(sdf_box(a, b, self.arm_half_len, self.arm_half_w));
        }
        let covered = coverage(sdf, w.max(self.penumbra));
        if r2 > self.reach2 {
            0.0
        } else {
            covered
        }
    }
}

/// A box with vertical sides: the car, an arena structure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// Centre of the footprint, world (x, y), m.
    pub centre: [f64; 2],
    /// Half-length (along the yaw direction) and half-width, m.
    pub half: [f64; 2],
    /// Rotation of the length axis, rad counter-clockwise from east.
    pub yaw: f64,
    /// Bottom and top heights, m.
    pub z: [f64; 2],
}

impl OrientedBox {
    /// The box of an arena structure.
    pub fn structure(s: &ArenaStructure) -> Self {
        OrientedBox {
            centre: s.centre_m,
            half: [0.5 * s.size_m[0], 0.5 * s.size_m[1]],
            yaw: s.yaw_deg.to_radians(),
            z: [s.base_m, s.base_m + s.size_m[2]],
        }
    }
}

/// The shadows of the arena's structures on one horizontal plane (the ground, or the roof) for
/// one frame: a fixed-size array, so a frame holds them without allocating.
#[derive(Debug, Clone, Copy)]
pub struct ArenaShadows {
    hulls: [Option<ShadowHull>; MAX_ARENA_STRUCTURES],
    n: usize,
}

impl ArenaShadows {
    /// No shadows.
    pub const NONE: ArenaShadows = ArenaShadows {
        hulls: [None; MAX_ARENA_STRUCTURES],
        n: 0,
    };

    /// The shadows of `structures` (at most [`MAX_ARENA_STRUCTURES`]; more are ignored, which
    /// `RenderConfig::validate` rejects) on the plane z = `plane`, for the sun direction `sun`:
    /// none when the sun is down; a structure with no part above the plane casts nothing.
    pub fn cast(structures: &[ArenaStructure], plane: f64, sun: &Vec3) -> Self {
        let mut out = Self::NONE;
        if sun.z <= 0.02 {
            return out;
        }
        for s in structures.iter().take(MAX_ARENA_STRUCTURES) {
            if let Some(h) = ShadowHull::cast_box(&OrientedBox::structure(s), plane, sun) {
                out.hulls[out.n] = Some(h);
                out.n += 1;
            }
        }
        out
    }

    /// The shadows, in order (a bit `1 << i` of a mask selects the `i`-th).
    #[inline(always)]
    pub fn hulls(&self) -> impl Iterator<Item = &ShadowHull> {
        self.hulls[..self.n].iter().flatten()
    }

    /// Whether there are none.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The mask of the shadows that may reach the disc of radius `r` around (x, y) for
    /// footprints up to `w_max` ([`ShadowHull::reaches_polygon`]).
    #[inline]
    pub fn reaching(&self, x: f32, y: f32, r: f32, w_max: f32) -> u8 {
        let mut mask = 0u8;
        for (i, h) in self.hulls().enumerate() {
            if h.reaches_polygon(x, y, r, w_max) {
                mask |= 1 << i;
            }
        }
        mask
    }

    /// `shade` (fraction of the sun hidden, 0..=1) with the shadows selected by `mask` added at
    /// (x, y) for a footprint `w`, capped at 1.
    #[inline(always)]
    pub fn shade(&self, mask: u8, x: f32, y: f32, w: f32, shade: f32) -> f32 {
        let mut shade = shade;
        for (i, h) in self.hulls().enumerate() {
            if mask & (1 << i) != 0 {
                shade = (shade + h.occlusion_blend(x, y, w)).min(1.0);
            }
        }
        shade
    }

    /// [`ArenaShadows::shade`] of a batch of points (`x`, `y`, `w` at least as long as
    /// `shade`), shadow by shadow so that the points' loop vectorises: the same sums in the same
    /// order.
    #[inline(always)]
    pub fn shade_batch(&self, mask: u8, x: &[f32], y: &[f32], w: &[f32], shade: &mut [f32]) {
        let n = shade.len();
        let (x, y, w) = (&x[..n], &y[..n], &w[..n]);
        for (i, h) in self.hulls().enumerate() {
            if mask & (1 << i) != 0 {
                for k in 0..n {
                    shade[k] = (shade[k] + h.occlusion_blend(x[k], y[k], w[k])).min(1.0);
                }
            }
        }
    }
}

/// The car's (or a structure's) shadow on a horizontal plane: a convex polygon as half-planes (nx, ny, c), n · p − c ≤ 0
/// inside.
#[derive(Debug, Clone, Copy)]
pub struct ShadowHull {
    edges: [(f32, f32, f32); 8],
    n: usize,
    cx: f32,
    cy: f32,
    reach: f32,
    reach2: f32,
    penumbra: f32,
}

impl ShadowHull {
    /// The shadow of the car `c` (a box `2 hl` × `2 hw` up to the pad height) for the sun
    /// direction `sun` (unit, sun.z > 0).
    pub fn cast(c: &CarState, hl: f64, hw: f64, sun: &Vec3) -> Self {
        let top = c.p_w.z.max(0.05);
        let car = OrientedBox {
            centre: [c.p_w.x, c.p_w.y],
            half: [hl, hw],
            yaw: c.heading,
            z: [0.0, top],
        };
        Self::cast_box(&car, 0.0, sun).expect("the car's box rises above the ground (top ≥ 0.05 m)")
    }

    /// The shadow of the box `b` on the plane z = `plane` for the sun direction `sun` (unit,
    /// sun.z > 0): the convex hull of the corners of its part above the plane cast along the sun,
    /// with the penumbra of the sun's angular size at the distance from its top to the plane.
    /// `None` when no part of the box is above the plane.
    pub fn cast_box(b: &OrientedBox, plane: f64, sun: &Vec3) -> Option<Self> {
        let (z0, z1) = (b.z[0].max(plane), b.z[1]);
        if z1 <= plane {
            return None;
        }
        let (s, co) = b.yaw.sin_cos();
        let (hl, hw) = (b.half[0], b.half[1]);
        let shift = |z: f64| {
            let h = z - plane;
            (-sun.x * h / sun.z, -sun.y * h / sun.z)
        };
        let (lo, hi) = (shift(z0), shift(z1));
        let mut pts = [(0.0f64, 0.0f64); 8];
        for (k, (du, dv)) in [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
            .iter()
            .enumerate()
        {
            let x = b.centre[0] + du * co - dv * s;
            let y = b.centre[1] + du * s + dv * co;
            pts[k] = (x + lo.0, y + lo.1);
            pts[k + 4] = (x + hi.0, y + hi.1);
        }
        // Monotone chain, counter-clockwise.
        pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
            (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
        };
        let mut hull = [(0.0f64, 0.0f64); 17];
        let mut k = 0usize;
        for &p in pts.iter() {
            while k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 1e-12 {
                k -= 1;
            }
            hull[k] = p;
            k += 1;
        }
        let lower = k + 1;
        for &p in pts.iter().rev().skip(1) {
            while k >= lower && cross(hull[k - 2], hull[k - 1], p) <= 1e-12 {
                k -= 1;
            }
            hull[k] = p;
            k += 1;
        }
        let m = (k - 1).min(8);
        let mut edges = [(0.0f32, 0.0f32, f32::NEG_INFINITY); 8];
        let (mut cx, mut cy) = (0.0, 0.0);
        for i in 0..m {
            let (a, b) = (hull[i], hull[(i + 1) % m]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = dx.hypot(dy).max(1e-9);
            let (nx, ny) = (dy / len, -dx / len);
            edges[i] = (nx as f32, ny as f32, (nx * a.0 + ny * a.1) as f32);
            cx += a.0 / m as f64;
            cy += a.1 / m as f64;
        }
        // The unused entries repeat the first edge (the largest of the edges is unchanged), so
        // that `occlusion_blend` can take all eight without a variable trip count.
        for i in m..8 {
            edges[i] = edges[0];
        }
        let reach = hull[..m]
            .iter()
            .map(|p| (p.0 - cx).hypot(p.1 - cy))
            .fold(0.0, f64::max)
            + 1.0;
        Some(ShadowHull {
            edges,
            n: m,
            cx: cx as f32,
            cy: cy as f32,
            reach: reach as f32,
            reach2: (reach * reach) as f32,
            penumbra: SUN_ANGLE_RAD * ((z1 - plane) / sun.z) as f32,
        })
    }

    /// Whether the disc of radius `r` around (x, y) may be shadowed at all.
    #[inline]
    pub fn reaches(&self, x: f32, y: f32, r: f32) -> bool {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let lim = r + self.reach;
        dx * dx + dy * dy <= lim * lim
    }

    /// [`ShadowHull::reaches`], and whether the disc comes near enough the polygon to be
    /// shadowed by it with footprints up to `w_max` (what a long thin shadow's reach circle
    /// cannot tell): the polygon's signed distance (the largest of the edges', 1-Lipschitz) is
    /// at least its value at the centre less `r` over the disc, and [`ShadowHull::occlusion`] is
    /// 0 from half the filter width on.
    #[inline]
    pub fn reaches_polygon(&self, x: f32, y: f32, r: f32, w_max: f32) -> bool {
        if !self.reaches(x, y, r) {
            return false;
        }
        let mut sdf = f32::NEG_INFINITY;
        for &(nx, ny, c) in &self.edges[..self.n] {
            sdf = sdf.max(nx * x + ny * y - c);
        }
        sdf - r <= 0.5 * w_max.max(self.penumbra) + 0.01
    }

    /// Fraction of the sun hidden at (x, y) for a footprint `w` (the one-point reference for
    /// [`ShadowHull::occlusion_blend`]).
    #[cfg(test)]
    pub fn occlusion(&self, x: f32, y: f32, w: f32) -> f32 {
        let (dx, dy) = (x - self.cx, y - self.cy);
        if dx * dx + dy * dy > self.reach2 {
            return 0.0;
        }
        let mut sdf = f32::NEG_INFINITY;
        for &(nx, ny, c) in &self.edges[..self.n] {
            sdf = sdf.max(nx * x + ny * y - c);
        }
        coverage(sdf, w.max(self.penumbra))
    }

    /// [`ShadowHull::occlusion`] without the early exit beyond the reach and over all eight
    /// edges (the padding repeats the first): the same value, so a batch of them vectorises.
    #[inline(always)]
    pub fn occlusion_blend(&self, x: f32, y: f32, w: f32) -> f32 {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let mut sdf = f32::NEG_INFINITY;
        for &(nx, ny, c) in &self.edges {
            sdf = sdf.max(nx * x + ny * y - c);
        }
        let covered = coverage(sdf, w.max(self.penumbra));
        if dx * dx + dy * dy > self.reach2 {
            0.0
        } else {
            covered
        }
    }
}
