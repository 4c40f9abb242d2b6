//! Shadows cast by the sun: the UAV's (a horizontal disc and three arm bars) on a horizontal plane,
//! and the car's on the ground (the convex hull of its footprint and its roof cast along the sun),
//! both with a penumbra of the sun's angular size. Each has a reach circle outside which it
//! shadows nothing, so a pixel (or a whole tile of pixels) far from it skips the shape test.

use super::config::UavShadowConfig;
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

/// The car's shadow on the ground: a convex polygon as half-planes (nx, ny, c), n · p − c ≤ 0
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
        let (s, co) = c.heading.sin_cos();
        let top = c.p_w.z.max(0.05);
        let shift = (-sun.x * top / sun.z, -sun.y * top / sun.z);
        let mut pts = [(0.0f64, 0.0f64); 8];
        for (k, (du, dv)) in [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
            .iter()
            .enumerate()
        {
            let x = c.p_w.x + du * co - dv * s;
            let y = c.p_w.y + du * s + dv * co;
            pts[k] = (x, y);
            pts[k + 4] = (x + shift.0, y + shift.1);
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
        let reach = hull[..m]
            .iter()
            .map(|p| (p.0 - cx).hypot(p.1 - cy))
            .fold(0.0, f64::max)
            + 1.0;
        ShadowHull {
            edges,
            n: m,
            cx: cx as f32,
            cy: cy as f32,
            reach: reach as f32,
            reach2: (reach * reach) as f32,
            penumbra: SUN_ANGLE_RAD * (top / sun.z) as f32,
        }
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
        if dx * dx + dy * dy > self.reach2 {
            return 0.0;
        }
        let mut sdf = f32::NEG_INFINITY;
        for &(nx, ny, c) in &self.edges[..self.n] {
            sdf = sdf.max(nx * x + ny * y - c);
        }
        coverage(sdf, w.max(self.penumbra))
    }
}
