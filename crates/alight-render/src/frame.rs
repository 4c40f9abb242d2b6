//! The per-(sub-)frame geometry: the camera pose, the sun, the car's box in the camera's terms and
//! the shadows (the UAV's, the car's, the arena structures'), computed once per frame in f64 and handed to the per-pixel code in f32.

use super::config::RenderConfig;
use super::shadow::{ArenaShadows, ShadowDisc, ShadowHull};
use alight_msgs::{CarState, UavState, Vec3};
use alight_vision::CameraMount;

/// The car for one frame.
#[derive(Debug, Clone, Copy)]
pub struct CarFrame {
    /// cos and sin of the heading.
    pub cos: f32,
    pub sin: f32,
    /// Half length and half width of the box, m.
    pub hl: f32,
    pub hw: f32,
    /// Roof height, m.
    pub top: f32,
    /// The camera origin in the car's frame (u forward, v left, z up; origin on the ground under
    /// the pad centre).
    pub lo: [f32; 3],
    /// The box's centre relative to the camera, and squared radius of its bounding sphere.
    pub sc: [f32; 3],
    /// |sc|².
    pub sc2: f32,
    /// Squared bounding-sphere radius (slightly enlarged).
    pub sr2: f32,
    /// The UAV's shadow on the roof plane.
    pub roof_shadow: Option<ShadowDisc>,
    /// The shadows of the arena structures that rise above the roof, on the roof plane.
    pub arena_roof: ArenaShadows,
}

/// Everything that changes per (sub-)frame.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// The camera's optical centre, world.
    pub o: [f32; 3],
    /// Rows of R_wc.
    pub r: [[f32; 3]; 3],
    /// Unit vector toward the sun.
    pub sun: [f32; 3],
    /// Cosine of the sun's glare radius in the sky.
    pub sun_glare_cos: f32,
    /// direct · max(0, sun_z).
    pub direct_z: f32,
    /// The car, when there is one.
    pub car: Option<CarFrame>,
    /// The UAV's shadow on the ground.
    pub ground_shadow: Option<ShadowDisc>,
    /// The car's shadow on the ground.
    pub car_shadow: Option<ShadowHull>,
    /// The arena structures' shadows on the ground.
    pub arena_shadows: ArenaShadows,
}

impl Frame {
    /// The geometry for the UAV and car poses and the sun direction `sun`.
    pub fn new(
        config: &RenderConfig,
        mount: &CameraMount,
        uav: &UavState,
        car: Option<&CarState>,
        sun: &Vec3,
    ) -> Frame {
        let f32v = |v: &Vec3| [v.x as f32, v.y as f32, v.z as f32];
        let o_w = uav.p_w + uav.q_wb * mount.offset_b;
        let r_wc = uav.q_wb.to_rotation_matrix().into_inner() * CameraMount::r_bc();
        let mut r = [[0.0f32; 3]; 3];
        for (a, row) in r.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = r_wc[(a, b)] as f32;
            }
        }
        let l = &config.lighting;
        let sun_z = sun.z.max(0.0);
        let direct_z = (l.direct * sun_z) as f32;
        let lit = sun.z > 0.02;
        let (hl, hw) = (0.5 * config.car.length_m, 0.5 * config.car.width_m);
        let car_frame = car.map(|c| {
            let (s, co) = c.heading.sin_cos();
            let top = c.p_w.z.max(0.05);
            let rel = o_w - Vec3::new(c.p_w.x, c.p_w.y, 0.0);
            let centre = Vec3::new(c.p_w.x, c.p_w.y, 0.5 * top) - o_w;
            let sr2 = hl * hl + hw * hw + 0.25 * top * top;
            CarFrame {
                cos: co as f32,
                sin: s as f32,
                hl: hl as f32,
                hw: hw as f32,
                top: top as f32,
                lo: [
                    (rel.x * co + rel.y * s) as f32,
                    (-rel.x * s + rel.y * co) as f32,
                    rel.z as f32,
                ],
                sc: f32v(&centre),
                sc2: centre.norm_squared() as f32,
                sr2: (sr2 * 1.0001 + 1e-4) as f32,
                roof_shadow: ShadowDisc::cast(uav, sun, uav.p_w.z - top, &config.uav_shadow),
                arena_roof: ArenaShadows::cast(&config.arena.structures, top, sun),
            }
        });
        let car_shadow = match car {
            Some(c) if lit && config.car_shadow => Some(ShadowHull::cast(c, hl, hw, sun)),
            _ => None,
        };
        Frame {
            o: f32v(&o_w),
            r,
            sun: f32v(sun),
            sun_glare_cos: 0.9990,
            direct_z,
            car: car_frame,
            ground_shadow: ShadowDisc::cast(uav, sun, uav.p_w.z, &config.uav_shadow),
            car_shadow,
            arena_shadows: ArenaShadows::cast(&config.arena.structures, 0.0, sun),
        }
    }

    /// The camera-frame direction `p` rotated into the world frame: R_wc · p.
    #[inline(always)]
    pub fn rotate(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.r;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2],
        ]
    }
}
