//! Fisheye image renderer: the 8-bit grayscale image the down-facing camera would see
//! (DESIGN.md §3.1, §4), a pure function of (config, seed, time, UAV state, car state).
//!
//! Scene (world ENU, metres):
//! - the ground plane z = 0 with a procedural texture ([`GroundKind`]), the track's road (a grey
//!   band and/or white edge lines at ±`half_width_m` from the centre line, read from a
//!   precomputed distance field) and distractors painted on it ([`DistractorConfig`]);
//! - the car: a box `length_m` × `width_m` from the ground up to the pad height
//!   (`CarState::p_w.z`; `CarState::p_w` is the pad centre), oriented by `CarState::heading`,
//!   dark sides, the MBZIRC 2017 pattern on the roof (a white square with a black border, a black
//!   ring and a black "X" along the square's diagonals), the square's sides along the car's axes;
//! - the sun (direction moving linearly in time): direct light on surfaces facing it, ambient
//!   light everywhere; the UAV's shadow (a horizontal disc and three arm bars) on the ground and
//!   the roof, the car's shadow on the ground, with a penumbra of the sun's angular size; the sky
//!   (and a haze toward the horizon).
//!
//! Camera: the [`FisheyeCamera`] model through the [`CameraMount`]: every pixel's unit ray is
//! computed once in the camera frame ([`FisheyeCamera::unproject`] of the pixel centre) and
//! rotated per frame by R_wc = R_wb(q_wb) · R_bc. Each ray is tested against the car's box and
//! then the ground plane: one slab test (after a bounding-sphere rejection) and one plane
//! intersection per pixel. Painted edges (pattern, road lines, distractors, shadows) are
//! antialiased analytically (box filter over the pixel's footprint on the surface); silhouette
//! edges (car against ground, roof against side, ground against sky) are supersampled 2 × 2.
//!
//! Image formation: value = 255 · gain · exposure(t) · vignetting(θ) · radiance, radiance =
//! albedo · (ambient + direct · max(0, n · sun) · lit), plus seeded Gaussian sensor noise
//! (σ² = read² + shot · value), rounded and clamped to 0..=255 (linear, no gamma). Pixels
//! outside the valid image circle are black (plus noise). Motion blur averages up to 4
//! sub-poses extrapolated with the UAV's and the car's velocities.
//!
//! Randomness: the texture tile, the random distractors and the Gaussian table are drawn from
//! `rng::stream(seed, Stream::Render)` at construction; the per-pixel noise indexes the table by a
//! hash of (seed, frame time, pixel), so a frame depends on nothing but its inputs.
//! [`Renderer::render`] allocates nothing.

mod config;
mod distractor;
mod noise;
mod pattern;
mod road;
mod texture;

#[cfg(test)]
mod tests;

pub use config::{
    CarLookConfig, Distractor, DistractorConfig, DistractorKind, ExposureConfig, GroundKind,
    LightingConfig, MotionBlurConfig, NoiseConfig, PatternConfig, RenderConfig, RoadConfig,
    RoadStyle, UavShadowConfig,
};

use crate::rng::{stream, Stream};
use alight_msgs::road::Track;
use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_vision::{CameraMount, FisheyeCamera};
use distractor::Distractors;
use noise::{mix64, pixel_hash, GaussTable};
use pattern::{coverage, sdf_box, PatternDims};
use road::RoadField;
use texture::GroundTexture;

/// Angular diameter of the sun, rad (penumbra width per metre of shadow distance).
const SUN_ANGLE_RAD: f32 = 0.0093;

/// Pixel classes, for finding silhouette edges.
const ID_OUTSIDE: u8 = 0;
const ID_SKY: u8 = 1;
const ID_GROUND: u8 = 2;
const ID_ROOF: u8 = 3;
/// Sides: 4 + face index (back, front, right, left, bottom).
const ID_SIDE: u8 = 4;

/// Why a renderer could not be built or a frame not rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// A configuration value is unusable (the message names the key).
    #[error("invalid render configuration: {0}")]
    Config(String),
    /// The camera's image is too small.
    #[error("the camera image must be at least 2 × 2 pixels, got {0} × {1}")]
    ImageSize(u32, u32),
    /// The road is too large for the renderer's distance field.
    #[error("the track is too large to render its road (use road.style = \"none\")")]
    TrackTooLarge,
    /// The output buffer has the wrong length.
    #[error("output buffer has {got} bytes, the image needs {expected}")]
    BufferSize {
        /// width × height.
        expected: usize,
        /// The buffer's length.
        got: usize,
    },
    /// A state (UAV, car) or the time holds a non-finite value.
    #[error("non-finite {0} state")]
    NonFinite(&'static str),
}

/// The true landing pattern in an image, for evaluating detectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternTruth {
    /// The pad centre projected with the camera model, pixels.
    pub centre_px: [f64; 2],
    /// Apparent diameter of the ring's outer circle: the mean of 8 projected diameters, pixels.
    pub ring_diameter_px: f64,
    /// Fraction of the white square inside the image ([`Renderer::pattern_in_view_fraction`]).
    pub in_view_fraction: f64,
}

/// The UAV's shadow on one plane for one frame.
#[derive(Debug, Clone, Copy)]
struct ShadowDisc {
    cx: f32,
    cy: f32,
    /// Penumbra width, m.
    penumbra: f32,
    /// (cos, sin) of the three arm bars.
    arms: [(f32, f32); 3],
    body_r: f32,
    arm_half_len: f32,
    arm_half_w: f32,
    /// Squared radius beyond which nothing is shadowed.
    reach2: f32,
}

impl ShadowDisc {
    /// Fraction of the sun hidden at (x, y) for a footprint `w`.
    #[inline]
    fn occlusion(&self, x: f32, y: f32, w: f32) -> f32 {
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
}

/// The car's shadow on the ground: a convex polygon as half-planes (nx, ny, c), n · p − c ≤ 0
/// inside.
#[derive(Debug, Clone, Copy)]
struct ShadowHull {
    edges: [(f32, f32, f32); 8],
    n: usize,
    cx: f32,
    cy: f32,
    reach2: f32,
    penumbra: f32,
}

impl ShadowHull {
    #[inline]
    fn occlusion(&self, x: f32, y: f32, w: f32) -> f32 {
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

/// The car for one frame.
#[derive(Debug, Clone, Copy)]
struct CarFrame {
    cos: f32,
    sin: f32,
    hl: f32,
    hw: f32,
    top: f32,
    /// The camera origin in the car's frame (u forward, v left, z up; origin on the ground under
    /// the pad centre).
    lo: [f32; 3],
    /// The box's centre relative to the camera, and squared radius of its bounding sphere.
    sc: [f32; 3],
    sc2: f32,
    sr2: f32,
    /// The UAV's shadow on the roof plane.
    roof_shadow: Option<ShadowDisc>,
}

/// Everything that changes per (sub-)frame.
#[derive(Debug, Clone, Copy)]
struct Frame {
    o: [f32; 3],
    /// Rows of R_wc.
    r: [[f32; 3]; 3],
    sun: [f32; 3],
    /// Cosine of the sun's glare radius in the sky.
    sun_glare_cos: f32,
    /// direct · max(0, sun_z).
    direct_z: f32,
    car: Option<CarFrame>,
    ground_shadow: Option<ShadowDisc>,
    car_shadow: Option<ShadowHull>,
}

/// The static part of the scene.
#[derive(Debug, Clone)]
struct Scene {
    ground: GroundTexture,
    road: Option<RoadField>,
    road_style: RoadStyle,
    road_half_width: f32,
    road_half_line: f32,
    line_albedo: f32,
    band_albedo: f32,
    distractors: Distractors,
    pattern: PatternDims,
    roof_albedo: f32,
    side_albedo: f32,
    ambient: f32,
    direct: f32,
    sky: f32,
    haze_m: f32,
}

impl Scene {
    /// Radiance along the world direction `d` from the camera at `f.o`; `alpha` is the pixel's
    /// angular size (rad). Returns (radiance, pixel class).
    #[inline]
    fn trace(&self, f: &Frame, d: [f32; 3], alpha: f32) -> (f32, u8) {
        if let Some(car) = &f.car {
            if let Some(hit) = self.trace_car(f, car, d, alpha) {
                return hit;
            }
        }
        let o = f.o;
        if d[2] < -1e-6 && o[2] > 0.0 {
            let t = -o[2] / d[2];
            let (x, y) = (o[0] + t * d[0], o[1] + t * d[1]);
            let w = t * alpha * (0.5 - 0.5 / d[2]);
            let mut a = self.ground.albedo(x, y, w);
            if let Some(road) = &self.road {
                if let Some(dist) = road.distance(x, y) {
                    a = self.paint_road(a, dist, w);
                }
            }
            a = self.distractors.shade(x, y, w, a);
            let mut shade = 0.0;
            if let Some(s) = &f.ground_shadow {
                shade = s.occlusion(x, y, w);
            }
            if let Some(s) = &f.car_shadow {
                shade = (shade + s.occlusion(x, y, w)).min(1.0);
            }
            let mut rad = a * (self.ambient + f.direct_z * (1.0 - shade));
            if self.haze_m > 0.0 {
                let h = t / (t + self.haze_m);
                rad += (0.9 * self.sky - rad) * h;
            }
            return (rad, ID_GROUND);
        }
        let glare = d[0] * f.sun[0] + d[1] * f.sun[1] + d[2] * f.sun[2];
        let rad = if glare > f.sun_glare_cos {
            4.0 * self.sky
        } else {
            self.sky * (0.8 + 0.2 * d[2].max(0.0))
        };
        (rad, ID_SKY)
    }

    #[inline]
    fn paint_road(&self, a: f32, dist: f32, w: f32) -> f32 {
        let mut a = a;
        if matches!(self.road_style, RoadStyle::Band | RoadStyle::BandAndLines) {
            let edge = self.road_half_width + self.road_half_line;
            let c = coverage(dist - edge, w);
            let band = self.band_albedo * (a / self.ground.base().max(1e-3)).min(1.5);
            a += (band - a) * c;
        }
        if matches!(
            self.road_style,
            RoadStyle::EdgeLines | RoadStyle::BandAndLines
        ) {
            let c = coverage((dist - self.road_half_width).abs() - self.road_half_line, w);
            a += (self.line_albedo - a) * c;
        }
        a
    }

    /// The ray against the car's box: `None` if it misses.
    #[inline]
    fn trace_car(&self, f: &Frame, car: &CarFrame, d: [f32; 3], alpha: f32) -> Option<(f32, u8)> {
        let tc = d[0] * car.sc[0] + d[1] * car.sc[1] + d[2] * car.sc[2];
        if car.sc2 - tc * tc > car.sr2 || (tc < 0.0 && car.sc2 > car.sr2) {
            return None;
        }
        let dl = [
            d[0] * car.cos + d[1] * car.sin,
            -d[0] * car.sin + d[1] * car.cos,
            d[2],
        ];
        let lo = [-car.hl, -car.hw, 0.0];
        let hi = [car.hl, car.hw, car.top];
        let (mut tn, mut tf, mut face) = (f32::NEG_INFINITY, f32::INFINITY, 0usize);
        for k in 0..3 {
            if dl[k].abs() < 1e-12 {
                if car.lo[k] < lo[k] || car.lo[k] > hi[k] {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / dl[k];
            let (t1, t2) = ((lo[k] - car.lo[k]) * inv, (hi[k] - car.lo[k]) * inv);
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
        if !(tn <= tf && tf > 0.0) {
            return None;
        }
        if tn <= 0.0 {
            // The camera is inside the box.
            return Some((self.side_albedo * self.ambient, ID_SIDE));
        }
        if face == 5 {
            let (u, v) = (car.lo[0] + tn * dl[0], car.lo[1] + tn * dl[1]);
            let w = tn * alpha * (0.5 + 0.5 / d[2].abs().max(1e-3));
            let a = self.pattern.albedo(u, v, w, self.roof_albedo);
            let shade = match &car.roof_shadow {
                Some(s) => s.occlusion(f.o[0] + tn * d[0], f.o[1] + tn * d[1], w),
                None => 0.0,
            };
            return Some((a * (self.ambient + f.direct_z * (1.0 - shade)), ID_ROOF));
        }
        // Side faces: 0 back (−u), 1 front (+u), 2 right (−v), 3 left (+v), 4 bottom.
        let (nu, nv, nz) = match face {
            0 => (-1.0, 0.0, 0.0),
            1 => (1.0, 0.0, 0.0),
            2 => (0.0, -1.0, 0.0),
            3 => (0.0, 1.0, 0.0),
            _ => (0.0, 0.0, -1.0),
        };
        let n = [nu * car.cos - nv * car.sin, nu * car.sin + nv * car.cos, nz];
        let lambert = (n[0] * f.sun[0] + n[1] * f.sun[1] + n[2] * f.sun[2]).max(0.0);
        let rad = self.side_albedo * (self.ambient + self.direct * lambert);
        Some((rad, ID_SIDE + face as u8))
    }
}

/// The renderer: the precomputed rays, the scene, and the frame buffers.
#[derive(Debug, Clone)]
pub struct Renderer {
    config: RenderConfig,
    camera: FisheyeCamera,
    mount: CameraMount,
    seed: u64,
    width: usize,
    height: usize,
    /// Per pixel: the camera-frame unit ray and the pixel's angular size (rad); size 0 marks a
    /// pixel outside the valid image circle.
    rays: Vec<[f32; 4]>,
    /// Per pixel: the vignetting factor (0 outside the valid image circle).
    vignette: Vec<f32>,
    scene: Scene,
    gauss: GaussTable,
    /// Noise σ by 8-bit level.
    sigma: [f32; 256],
    radiance: Vec<f32>,
    accum: Vec<f32>,
    ids: Vec<u8>,
}

impl Renderer {
    /// Build the renderer: validate the configuration, precompute every pixel's ray, the ground
    /// texture, the road's distance field (when `track` is given and the road style draws
    /// something) and the distractors. `seed` selects the random streams.
    pub fn new(
        config: &RenderConfig,
        camera: &FisheyeCamera,
        mount: &CameraMount,
        track: Option<&Track>,
        seed: u64,
    ) -> Result<Self, RenderError> {
        config.validate().map_err(RenderError::Config)?;
        if !mount.offset_b.iter().all(|v| v.is_finite()) {
            return Err(RenderError::Config(
                "camera mount offset must be finite".to_string(),
            ));
        }
        let (width, height) = (camera.width() as usize, camera.height() as usize);
        if width < 2 || height < 2 {
            return Err(RenderError::ImageSize(camera.width(), camera.height()));
        }
        let mut rays: Vec<[f32; 4]> = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let r = camera.unproject([i as f64, j as f64]);
                rays.push(match r {
                    Some(r) => [r.x as f32, r.y as f32, r.z as f32, 0.0],
                    None => [0.0, 0.0, 1.0, 0.0],
                });
            }
        }
        // Angular size: the mean chord to the neighbours (the other side at the edges).
        let valid = |i: usize, j: usize| camera.unproject([i as f64, j as f64]).is_some();
        let mut alphas = vec![0.0f32; width * height];
        for j in 0..height {
            for i in 0..width {
                if !valid(i, j) {
                    continue;
                }
                let idx = j * width + i;
                let chord = |a: usize, b: usize| {
                    let (p, q) = (rays[a], rays[b]);
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                };
                let ui = if i + 1 < width { idx + 1 } else { idx - 1 };
                let vi = if j + 1 < height {
                    idx + width
                } else {
                    idx - width
                };
                alphas[idx] = (0.5 * (chord(idx, ui) + chord(idx, vi))).max(1e-6);
            }
        }
        for (r, a) in rays.iter_mut().zip(&alphas) {
            r[3] = *a;
        }
        let cos_max = camera.max_theta().cos() as f32;
        let vignette_scale = 1.0 / (1.0 - cos_max).max(1e-3);
        let vig = config.exposure.vignetting as f32;
        let vignette = rays
            .iter()
            .map(|ray| {
                let x = (1.0 - ray[2]) * vignette_scale;
                if ray[3] > 0.0 {
                    1.0 - vig * x * x
                } else {
                    0.0
                }
            })
            .collect();

        let mut rng = stream(seed, Stream::Render);
        let ground = GroundTexture::new(config.ground, config.ground_texture_scale, &mut rng);
        let distractors = Distractors::new(&config.distractors, &config.pattern, &mut rng);
        let gauss = GaussTable::new(&mut rng);
        let road_cfg = &config.road;
        let road = match (track, road_cfg.style) {
            (Some(t), style) if style != RoadStyle::None => Some(
                RoadField::new(t, road_cfg.half_width_m + road_cfg.line_width_m + 1.0)
                    .ok_or(RenderError::TrackTooLarge)?,
            ),
            _ => None,
        };
        let l = &config.lighting;
        let scene = Scene {
            ground,
            road,
            road_style: road_cfg.style,
            road_half_width: road_cfg.half_width_m as f32,
            road_half_line: 0.5 * road_cfg.line_width_m as f32,
            line_albedo: road_cfg.line_albedo as f32,
            band_albedo: road_cfg.band_albedo as f32,
            distractors,
            pattern: PatternDims::new(&config.pattern, 1.0),
            roof_albedo: config.car.roof_albedo as f32,
            side_albedo: config.car.side_albedo as f32,
            ambient: l.ambient as f32,
            direct: l.direct as f32,
            sky: l.sky as f32,
            haze_m: l.haze_distance_m as f32,
        };
        let n = &config.noise;
        let mut sigma = [0.0f32; 256];
        for (v, s) in sigma.iter_mut().enumerate() {
            *s = (n.read_std_dn * n.read_std_dn + n.shot_dn * v as f64).sqrt() as f32;
        }
        Ok(Renderer {
            config: config.clone(),
            camera: *camera,
            mount: *mount,
            seed,
            width,
            height,
            rays,
            vignette,
            scene,
            gauss,
            sigma,
            radiance: vec![0.0; width * height],
            accum: vec![0.0; width * height],
            ids: vec![0; width * height],
        })
    }

    /// Image width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// The camera model.
    pub fn camera(&self) -> &FisheyeCamera {
        &self.camera
    }

    /// Sun direction (unit, toward the sun, world ENU) at time `t`.
    pub fn sun_direction(&self, t: Time) -> Vec3 {
        let l = &self.config.lighting;
        let s = t.as_secs_f64();
        let el = (l.sun_elevation_deg + l.sun_elevation_rate_deg_per_s * s)
            .clamp(-90.0, 90.0)
            .to_radians();
        let az = (l.sun_azimuth_deg + l.sun_azimuth_rate_deg_per_s * s).to_radians();
        Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
    }

    /// Exposure factor at time `t`: gain × the keyframe profile.
    pub fn exposure(&self, t: Time) -> f64 {
        let e = &self.config.exposure;
        let s = t.as_secs_f64();
        let k = &e.keyframes;
        let profile = match (k.first(), k.last()) {
            (Some(first), Some(last)) => {
                if s <= first[0] {
                    first[1]
                } else if s >= last[0] {
                    last[1]
                } else {
                    let i = k.partition_point(|kf| kf[0] <= s).clamp(1, k.len() - 1);
                    let (a, b) = (k[i - 1], k[i]);
                    a[1] + (b[1] - a[1]) * (s - a[0]) / (b[0] - a[0])
                }
            }
            _ => 1.0,
        };
        e.gain * profile
    }

    /// Render the frame at time `t` into `out` (row-major, width × height bytes). Allocates
    /// nothing. Errors (and leaves `out` untouched) for a buffer of the wrong size or a
    /// non-finite state.
    pub fn render(
        &mut self,
        t: Time,
        uav: &UavState,
        car: Option<&CarState>,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        let n = self.width * self.height;
        if out.len() != n {
            return Err(RenderError::BufferSize {
                expected: n,
                got: out.len(),
            });
        }
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        if !(finite(&uav.p_w)
            && finite(&uav.v_w)
            && finite(&uav.omega_b)
            && uav.q_wb.coords.iter().all(|x| x.is_finite()))
        {
            return Err(RenderError::NonFinite("UAV"));
        }
        if let Some(c) = car {
            if !(finite(&c.p_w)
                && c.heading.is_finite()
                && c.speed.is_finite()
                && c.curvature.is_finite())
            {
                return Err(RenderError::NonFinite("car"));
            }
        }
        let blur = &self.config.motion_blur;
        let samples = if blur.exposure_time_s > 0.0 {
            blur.samples.max(1) as usize
        } else {
            1
        };
        let exposure_time = blur.exposure_time_s;
        let sun = self.sun_direction(t);
        for k in 0..samples {
            let tau = if samples > 1 {
                exposure_time * ((k as f64 + 0.5) / samples as f64 - 0.5)
            } else {
                0.0
            };
            let uav_k = UavState {
                p_w: uav.p_w + uav.v_w * tau,
                q_wb: uav.q_wb * Quat::from_scaled_axis(uav.omega_b * tau),
                ..*uav
            };
            let car_k = car.map(|c| CarState {
                p_w: c.p_w + c.v_w() * tau,
                heading: c.heading + c.speed * c.curvature * tau,
                ..*c
            });
            let frame = self.frame(&uav_k, car_k.as_ref(), &sun);
            self.trace_all(&frame);
            if self.config.edge_supersampling {
                self.supersample_edges(&frame);
            }
            if samples > 1 {
                let wgt = 1.0 / samples as f32;
                if k == 0 {
                    for (a, r) in self.accum.iter_mut().zip(&self.radiance) {
                        *a = r * wgt;
                    }
                } else {
                    for (a, r) in self.accum.iter_mut().zip(&self.radiance) {
                        *a += r * wgt;
                    }
                }
            }
        }
        let gain = (255.0 * self.exposure(t)) as f32;
        let src = if samples > 1 {
            &self.accum
        } else {
            &self.radiance
        };
        let key = mix64(self.seed ^ mix64(t.as_nanos() as u64 ^ 0x5851_f42d_4c95_7f2d));
        for (idx, ((o, &rad), &g)) in out.iter_mut().zip(src).zip(&self.vignette).enumerate() {
            let value = rad * g * gain;
            // `as u8` saturates: the level is in 0..=255, so the σ lookup needs no bounds check.
            let level = value as u8;
            let noisy = value + self.sigma[level as usize] * self.gauss.get(pixel_hash(key, idx));
            *o = (noisy + 0.5) as u8;
        }
        Ok(())
    }

    /// The per-frame geometry for the UAV and car poses.
    fn frame(&self, uav: &UavState, car: Option<&CarState>, sun: &Vec3) -> Frame {
        let f32v = |v: &Vec3| [v.x as f32, v.y as f32, v.z as f32];
        let o_w = uav.p_w + uav.q_wb * self.mount.offset_b;
        let r_wc = uav.q_wb.to_rotation_matrix().into_inner() * CameraMount::r_bc();
        let mut r = [[0.0f32; 3]; 3];
        for (a, row) in r.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v = r_wc[(a, b)] as f32;
            }
        }
        let l = &self.config.lighting;
        let sun_z = sun.z.max(0.0);
        let direct_z = (l.direct * sun_z) as f32;
        let lit = sun.z > 0.02;
        let heading = uav.heading();
        let sc = &self.config.uav_shadow;
        let disc = |height: f64| -> Option<ShadowDisc> {
            if !(lit && sc.enabled && height > 0.0) {
                return None;
            }
            let c = uav.p_w - sun * (height / sun.z);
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
                reach2: reach * reach,
            })
        };
        let car_frame = car.map(|c| {
            let (s, co) = c.heading.sin_cos();
            let top = c.p_w.z.max(0.05);
            let rel = o_w - Vec3::new(c.p_w.x, c.p_w.y, 0.0);
            let (hl, hw) = (
                0.5 * self.config.car.length_m,
                0.5 * self.config.car.width_m,
            );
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
                roof_shadow: disc(uav.p_w.z - top),
            }
        });
        let car_shadow = match car {
            Some(c) if lit && self.config.car_shadow => Some(self.car_shadow(c, sun)),
            _ => None,
        };
        Frame {
            o: f32v(&o_w),
            r,
            sun: f32v(sun),
            sun_glare_cos: 0.9990,
            direct_z,
            car: car_frame,
            ground_shadow: disc(uav.p_w.z),
            car_shadow,
        }
    }

    /// The car's shadow on the ground: the convex hull of its footprint and its roof corners
    /// cast along the sun (sun.z > 0).
    fn car_shadow(&self, c: &CarState, sun: &Vec3) -> ShadowHull {
        let (s, co) = c.heading.sin_cos();
        let top = c.p_w.z.max(0.05);
        let (hl, hw) = (
            0.5 * self.config.car.length_m,
            0.5 * self.config.car.width_m,
        );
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
            reach2: (reach * reach) as f32,
            penumbra: SUN_ANGLE_RAD * (top / sun.z) as f32,
        }
    }

    /// One sample per pixel centre.
    fn trace_all(&mut self, f: &Frame) {
        let r = f.r;
        for ((ray, rad), id) in self
            .rays
            .iter()
            .zip(self.radiance.iter_mut())
            .zip(self.ids.iter_mut())
        {
            if ray[3] <= 0.0 {
                *rad = 0.0;
                *id = ID_OUTSIDE;
                continue;
            }
            let d = [
                r[0][0] * ray[0] + r[0][1] * ray[1] + r[0][2] * ray[2],
                r[1][0] * ray[0] + r[1][1] * ray[1] + r[1][2] * ray[2],
                r[2][0] * ray[0] + r[2][1] * ray[1] + r[2][2] * ray[2],
            ];
            (*rad, *id) = self.scene.trace(f, d, ray[3]);
        }
    }

    /// Re-render with 2 × 2 samples the pixels whose class differs from a 4-neighbour's.
    fn supersample_edges(&mut self, f: &Frame) {
        let (w, h) = (self.width, self.height);
        let r = f.r;
        for j in 1..h - 1 {
            for i in 1..w - 1 {
                let idx = j * w + i;
                let id = self.ids[idx];
                if id == ID_OUTSIDE {
                    continue;
                }
                let differs = |n: usize| {
                    let o = self.ids[n];
                    o != id && o != ID_OUTSIDE
                };
                if !(differs(idx - 1) || differs(idx + 1) || differs(idx - w) || differs(idx + w)) {
                    continue;
                }
                let (l, rr, u, dn) = (
                    self.rays[idx - 1],
                    self.rays[idx + 1],
                    self.rays[idx - w],
                    self.rays[idx + w],
                );
                if l[3] <= 0.0 || rr[3] <= 0.0 || u[3] <= 0.0 || dn[3] <= 0.0 {
                    continue;
                }
                let c = self.rays[idx];
                let mut sum = 0.0;
                for (su, sv) in [
                    (-0.25f32, -0.25f32),
                    (0.25, -0.25),
                    (-0.25, 0.25),
                    (0.25, 0.25),
                ] {
                    let mut p = [0.0f32; 3];
                    for k in 0..3 {
                        p[k] = c[k] + 0.5 * su * (rr[k] - l[k]) + 0.5 * sv * (dn[k] - u[k]);
                    }
                    let d = [
                        r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2],
                        r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2],
                        r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2],
                    ];
                    sum += self.scene.trace(f, d, 0.5 * c[3]).0;
                }
                self.radiance[idx] = 0.25 * sum;
            }
        }
    }

    /// The fraction (0..=1) of the pattern's white square that lies inside the image, seen from
    /// above the roof (a 16 × 16 grid of points on the square, projected with the camera model);
    /// 0 when the camera is below the roof.
    pub fn pattern_in_view_fraction(&self, uav: &UavState, car: &CarState) -> f64 {
        let o_w = uav.p_w + uav.q_wb * self.mount.offset_b;
        if o_w.z.partial_cmp(&car.p_w.z) != Some(std::cmp::Ordering::Greater) {
            return 0.0;
        }
        let (s, c) = car.heading.sin_cos();
        let half = 0.5 * self.config.pattern.square_m;
        const N: usize = 16;
        let mut inside = 0usize;
        for a in 0..N {
            for b in 0..N {
                let u = half * (2.0 * (a as f64 + 0.5) / N as f64 - 1.0);
                let v = half * (2.0 * (b as f64 + 0.5) / N as f64 - 1.0);
                let p = car.p_w + Vec3::new(u * c - v * s, u * s + v * c, 0.0);
                if self.mount.world_to_pixel(&self.camera, uav, &p).is_some() {
                    inside += 1;
                }
            }
        }
        inside as f64 / (N * N) as f64
    }

    /// The true pattern centre pixel, ring size and in-view fraction; `None` when the centre is
    /// not in the image or the camera is not above the roof.
    pub fn pattern_truth(&self, uav: &UavState, car: &CarState) -> Option<PatternTruth> {
        let o_w = uav.p_w + uav.q_wb * self.mount.offset_b;
        if o_w.z.partial_cmp(&car.p_w.z) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let centre = self.mount.world_to_pixel(&self.camera, uav, &car.p_w)?;
        let r = 0.5 * self.config.pattern.ring_outer_diameter_m;
        let project = |a: f64| {
            let p = car.p_w + Vec3::new(r * a.cos(), r * a.sin(), 0.0);
            self.camera
                .project(&self.mount.world_to_camera(uav, &p))
                .unwrap_or(centre)
        };
        let mut diameter = 0.0;
        for k in 0..8 {
            let a = std::f64::consts::PI * k as f64 / 8.0;
            let (p, q) = (project(a), project(a + std::f64::consts::PI));
            diameter += (p[0] - q[0]).hypot(p[1] - q[1]) / 8.0;
        }
        Some(PatternTruth {
            centre_px: centre,
            ring_diameter_px: diameter,
            in_view_fraction: self.pattern_in_view_fraction(uav, car),
        })
    }
}
