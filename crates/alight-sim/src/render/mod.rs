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
mod fastmath;
mod film;
mod frame;
mod noise;
mod occupancy;
mod pattern;
mod rays;
mod road;
mod scene;
mod shadow;
mod texture;
mod tiles;

#[cfg(test)]
mod alloc_tests;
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
use film::Film;
use frame::Frame;
use noise::mix64;
use pattern::PatternDims;
use rays::Rays;
use road::RoadField;
use scene::{Scene, ID_GROUND, ID_OUTSIDE};
use texture::{GroundTexture, BATCH};
use tiles::{TileWork, Tiles};

/// Pixels per span of the silhouette-edge scan.
const EDGE_SPAN: usize = 32;

/// Whether a pixel of class `id` is on a silhouette edge: inside the image circle, with a
/// 4-neighbour of another class that is inside too.
#[inline(always)]
fn class_edge(id: u8, neighbours: [u8; 4]) -> bool {
    let mut edge = false;
    for n in neighbours {
        edge |= (n != id) & (n != ID_OUTSIDE);
    }
    edge & (id != ID_OUTSIDE)
}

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

/// The renderer: the precomputed rays, the scene, and the frame buffers.
#[derive(Debug, Clone)]
pub struct Renderer {
    config: RenderConfig,
    camera: FisheyeCamera,
    mount: CameraMount,
    seed: u64,
    width: usize,
    height: usize,
    /// Per pixel: the camera-frame ray, angular size and vignetting.
    rays: Rays,
    /// The tiles and their ray cones, for culling.
    tiles: Tiles,
    /// Each tile's work in the frame being traced.
    work: Vec<TileWork>,
    /// Whether tiles are culled (always, except in the tests that check culling changes
    /// nothing).
    culling: bool,
    scene: Scene,
    /// Image formation and noise.
    film: Film,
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
        let rays = Rays::new(camera, config.exposure.vignetting as f32);
        let tiles = Tiles::new(&rays, width, height);

        let mut rng = stream(seed, Stream::Render);
        let ground = GroundTexture::new(config.ground, config.ground_texture_scale, &mut rng);
        let distractors = Distractors::new(&config.distractors, &config.pattern, &mut rng);
        let film = Film::new(&config.noise, &mut rng);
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
        Ok(Renderer {
            config: config.clone(),
            camera: *camera,
            mount: *mount,
            seed,
            width,
            height,
            rays,
            work: vec![TileWork::Full; tiles.tiles.len()],
            tiles,
            culling: true,
            scene,
            film,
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
            let frame = Frame::new(&self.config, &self.mount, &uav_k, car_k.as_ref(), &sun);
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
        self.film.develop(src, &self.rays.vignette, gain, key, out);
        Ok(())
    }

    /// One sample per pixel centre, tile by tile: a tile that sees only the ground skips the car
    /// and sky tests and the parts of the ground shading that cannot reach it.
    fn trace_all(&mut self, f: &Frame) {
        let (scene, rays, w) = (&self.scene, &self.rays, self.width);
        for (work, tile) in self.work.iter_mut().zip(&self.tiles.tiles) {
            *work = if self.culling {
                tile.work(f, scene)
            } else {
                TileWork::Full
            };
        }
        // Image row by image row within each band of tiles, so that the per-pixel arrays are
        // read and written in memory order.
        let bands = self.tiles.tiles.chunks(self.tiles.across);
        for (band, works) in bands.zip(self.work.chunks(self.tiles.across)) {
            let Some(first) = band.first() else {
                continue;
            };
            for j in first.y0..first.y1 {
                for (tile, &work) in band.iter().zip(works) {
                    let row = j * w + tile.x0..j * w + tile.x1;
                    let rad = &mut self.radiance[row.clone()];
                    let ids = &mut self.ids[row.clone()];
                    let (x, y, z, alpha) = (
                        &rays.x[row.clone()],
                        &rays.y[row.clone()],
                        &rays.z[row.clone()],
                        &rays.alpha[row],
                    );
                    let all_valid = tile.all_valid;
                    match work {
                        TileWork::Outside => {
                            rad.fill(0.0);
                            ids.fill(ID_OUTSIDE);
                        }
                        TileWork::Ground(parts) if all_valid => {
                            for (c, r) in rad.chunks_mut(BATCH).enumerate() {
                                let span = c * BATCH..c * BATCH + r.len();
                                let rays = [x, y, z, alpha].map(|a| &a[span.clone()]);
                                scene.ground_batch(f, parts, rays, r);
                            }
                            ids.fill(ID_GROUND);
                        }
                        TileWork::Ground(parts) => {
                            for (k, (r, id)) in rad.iter_mut().zip(ids.iter_mut()).enumerate() {
                                if alpha[k] <= 0.0 {
                                    (*r, *id) = (0.0, ID_OUTSIDE);
                                    continue;
                                }
                                let d = f.rotate([x[k], y[k], z[k]]);
                                *r = scene.ground(f, d, alpha[k], parts);
                                *id = ID_GROUND;
                            }
                        }
                        TileWork::CarOrGround(parts) => {
                            // The car first; the rays that miss it are gathered and shaded as
                            // ground in one batch.
                            let mut miss = [0usize; BATCH];
                            let mut batch = [[0.0f32; BATCH]; 4];
                            for (c, r) in rad.chunks_mut(BATCH).enumerate() {
                                let ids = &mut ids[c * BATCH..c * BATCH + r.len()];
                                let mut n = 0;
                                for (k, (r, id)) in r.iter_mut().zip(ids.iter_mut()).enumerate() {
                                    let g = c * BATCH + k;
                                    if alpha[g] <= 0.0 {
                                        (*r, *id) = (0.0, ID_OUTSIDE);
                                        continue;
                                    }
                                    let ray = [x[g], y[g], z[g]];
                                    if let Some(hit) = scene.car(f, f.rotate(ray), alpha[g]) {
                                        (*r, *id) = hit;
                                        continue;
                                    }
                                    miss[n] = k;
                                    for (b, v) in batch.iter_mut().zip([x[g], y[g], z[g], alpha[g]])
                                    {
                                        b[n] = v;
                                    }
                                    n += 1;
                                }
                                let mut ground = [0.0f32; BATCH];
                                let rays = [0, 1, 2, 3].map(|a| &batch[a][..n]);
                                scene.ground_batch(f, parts, rays, &mut ground[..n]);
                                for (&k, &g) in miss[..n].iter().zip(&ground[..n]) {
                                    (r[k], ids[k]) = (g, ID_GROUND);
                                }
                            }
                        }
                        TileWork::Full => {
                            for (k, (r, id)) in rad.iter_mut().zip(ids.iter_mut()).enumerate() {
                                if alpha[k] <= 0.0 {
                                    (*r, *id) = (0.0, ID_OUTSIDE);
                                    continue;
                                }
                                let d = f.rotate([x[k], y[k], z[k]]);
                                (*r, *id) = scene.trace(f, d, alpha[k]);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Re-render with 2 × 2 samples the pixels whose class differs from a 4-neighbour's. The
    /// class rows are scanned in spans of [`EDGE_SPAN`] with a test that vectorises; only spans
    /// with an edge are visited pixel by pixel.
    fn supersample_edges(&mut self, f: &Frame) {
        let (w, h) = (self.width, self.height);
        for j in 1..h - 1 {
            let mut i0 = 1;
            while i0 < w - 1 {
                let i1 = (i0 + EDGE_SPAN).min(w - 1);
                let at = |dj: usize, di: isize| {
                    let start = ((j + dj - 1) * w + i0).wrapping_add_signed(di);
                    &self.ids[start..start + (i1 - i0)]
                };
                let (centre, left, right, up, down) =
                    (at(1, 0), at(1, -1), at(1, 1), at(0, 0), at(2, 0));
                let mut any = false;
                for k in 0..centre.len() {
                    any |= class_edge(centre[k], [left[k], right[k], up[k], down[k]]);
                }
                if any {
                    for i in i0..i1 {
                        self.supersample_pixel(f, j * w + i);
                    }
                }
                i0 = i1;
            }
        }
    }

    /// Re-render pixel `idx` (not on the image border) with 2 × 2 samples if it is on a class
    /// edge and its neighbours are all inside the image circle.
    #[inline]
    fn supersample_pixel(&mut self, f: &Frame, idx: usize) {
        let w = self.width;
        let ids = &self.ids;
        let neighbours = [ids[idx - 1], ids[idx + 1], ids[idx - w], ids[idx + w]];
        if !class_edge(ids[idx], neighbours) {
            return;
        }
        let rays = &self.rays;
        let (l, rr, u, dn) = (
            rays.get(idx - 1),
            rays.get(idx + 1),
            rays.get(idx - w),
            rays.get(idx + w),
        );
        if l[3] <= 0.0 || rr[3] <= 0.0 || u[3] <= 0.0 || dn[3] <= 0.0 {
            return;
        }
        let c = rays.get(idx);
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
            sum += self.scene.trace(f, f.rotate(p), 0.5 * c[3]).0;
        }
        self.radiance[idx] = 0.25 * sum;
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
