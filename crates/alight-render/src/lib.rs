//! # alight-render
//!
//! Fisheye image renderer: the 8-bit grayscale image the down-facing camera would see
//! (paper §4), a pure function of (config, seed, time, UAV state, car state).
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
//!   (and a haze toward the horizon);
//! - arena structures ([`ArenaConfig`]: poles, the beams of a gantry; none by default): oriented
//!   boxes that are not drawn themselves (they stand outside the view or are thin), only their
//!   shadows: on the ground, the convex hull of the box's corners cast along the sun, and on the
//!   roof, that of its part above the roof, with the penumbra of the sun's angular size at the
//!   distance of the box's top.
//!
//! Camera: the [`FisheyeCamera`] model through the [`CameraMount`]: every pixel's unit ray is
//! computed once in the camera frame ([`FisheyeCamera::unproject`] of the pixel centre) and
//! rotated per frame by R_wc = R_wb(q_wb) · R_bc. Each ray is tested against the car's box and
//! then the ground plane: one slab test (after a bounding-sphere rejection) and one plane
//! intersection per pixel. Painted edges (pattern, road lines, distractors, shadows) are
//! antialiased analytically (box filter over the pixel's footprint on the surface); silhouette
//! edges (car against ground, roof against side, ground against sky) are supersampled 2 × 2.
//!
//! Speed (modules `tiles`, `trace`): the image is traced in 16 × 16 pixel tiles whose ray
//! cones are known from construction. Per frame, a cone tells conservatively whether the tile
//! can see the car (its bounding sphere, then its box, from the cone's discs on the roof's and
//! the ground's planes), only the car's roof, or the sky, and bounds its ground footprint, which
//! is tested against the road's distance field, the distractors' bins and the shadows' reach; a
//! tile then shades only what can touch it (the same values as the full trace, tested): the car
//! in batches of a tile's row (16 rays), the ground in one batch of the tile's ground rays (up to
//! 256, so that its table reads, vector gathers, overlap), in passes that vectorise (structure
//! of arrays, conversion-free float-to-integer maths, `fastmath`). Bands of tiles are independent, so
//! [`Renderer::set_parallel`] can run them on rayon's pool with bit-identical images.
//!
//! Image formation: value = 255 · gain · exposure(t) · vignetting(θ) · radiance, radiance =
//! albedo · (ambient + direct · max(0, n · sun) · lit), plus seeded Gaussian sensor noise
//! (σ² = read² + shot · value), rounded and clamped to 0..=255 (linear, no gamma). Pixels
//! outside the valid image circle are black (plus noise). Motion blur averages up to 4
//! sub-poses extrapolated with the UAV's and the car's velocities.
//!
//! Randomness: the texture tile, the random distractors and the Gaussian table are drawn from
//! `rng::render_stream(seed)` at construction; the per-pixel noise indexes the table by a
//! hash of (seed, frame time, pixel), so a frame depends on nothing but its inputs.
//! [`Renderer::render`] allocates nothing (on the calling thread; see [`Renderer::set_parallel`]).

mod car;
mod config;
mod distractor;
mod fastmath;
mod film;
mod frame;
pub mod isa;
mod lane;
mod noise;
mod occupancy;
mod pages;
mod pattern;
mod rays;
pub mod rng;
mod road;
mod scene;
mod shadow;
mod texture;
mod tiles;
mod trace;
mod workspace;

#[cfg(test)]
mod alloc_tests;
#[cfg(test)]
mod tests;

pub use config::{
    ArenaConfig, ArenaStructure, CarLookConfig, Distractor, DistractorConfig, DistractorKind,
    ExposureConfig, GroundKind, LightingConfig, MotionBlurConfig, NoiseConfig, PatternConfig,
    RenderConfig, RoadConfig, RoadStyle, UavShadowConfig, MAX_ARENA_STRUCTURES,
};

use crate::rng::render_stream;
use alight_msgs::road::Track;
use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_vision::{CameraMount, FisheyeCamera};
use distractor::Distractors;
use film::Film;
use frame::Frame;
use noise::mix64;
use pattern::PatternDims;
use rayon::prelude::*;
use rays::Rays;
use road::RoadField;
use scene::Scene;
use std::sync::Arc;
use texture::GroundTexture;
use tiles::{Tile, TileWork, Tiles, TILE};
use trace::{TraceScratch, Tracer};
pub use workspace::RenderWorkspace;

/// One band's piece of [`Renderer::trace_all`]: its tiles and their work, its radiance and class
/// rows.
type BandJob<'a> = (
    (&'a [Tile], &'a mut [TileWork]),
    (&'a mut [f32], &'a mut [u8]),
);

/// Image rows per piece of work of the film pass.
const DEVELOP_ROWS: usize = 16;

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
    /// The workspace was made for frames of another size.
    #[error("the workspace is for {got:?} frames, the renderer's are {expected:?}")]
    WorkspaceSize {
        /// The renderer's (width, height).
        expected: (usize, usize),
        /// The workspace's.
        got: (usize, usize),
    },
}

/// The true landing pattern in an image, for evaluating detectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternTruth {
    /// The pad centre projected with the camera model, pixels.
    pub centre_px: [f64; 2],
    /// Apparent diameter of the ring's outer circle: the mean of 8 projected diameters, pixels.
    pub ring_diameter_px: f64,
    /// The smallest of those 8 diameters (the ring's minor axis, to within the 22.5° sampling),
    /// pixels.
    pub ring_minor_px: f64,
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
    /// Per pixel: the camera-frame ray, angular size and vignetting (shared by the renderers
    /// of [`Renderer::for_scene`]).
    rays: Arc<Rays>,
    /// The tiles and their ray cones, for culling (shared as `rays`).
    tiles: Arc<Tiles>,
    /// Whether frames are rendered on rayon's thread pool.
    parallel: bool,
    /// Whether tiles are culled (always, except in the tests that check culling changes
    /// nothing).
    culling: bool,
    scene: Scene,
    /// Image formation and noise.
    film: Film,
    /// The frame's working buffers.
    ws: RenderWorkspace,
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
        Self::build(config, camera, mount, track, seed, None)
    }

    /// A renderer of another scene (`config`, `track`, `seed` as in [`Renderer::new`]) through
    /// the same camera and mount, sharing this one's per-pixel tables (the rays in image and in
    /// tile order and the vignetting: 16 + 16 + 4 bytes a pixel, 13 MB at 752 × 480) when the
    /// vignetting is the same (they depend on nothing else of the configuration). The renderers of one camera then keep one copy of the tables in
    /// memory and in the caches; the images are those of [`Renderer::new`].
    pub fn for_scene(
        &self,
        config: &RenderConfig,
        track: Option<&Track>,
        seed: u64,
    ) -> Result<Self, RenderError> {
        let same = config.exposure.vignetting == self.config.exposure.vignetting;
        let tables = same.then(|| (Arc::clone(&self.rays), Arc::clone(&self.tiles)));
        Self::build(config, &self.camera, &self.mount, track, seed, tables)
    }

    /// [`Renderer::new`], with the per-pixel tables given (built for `camera` and the
    /// configuration's vignetting) or built.
    fn build(
        config: &RenderConfig,
        camera: &FisheyeCamera,
        mount: &CameraMount,
        track: Option<&Track>,
        seed: u64,
        tables: Option<(Arc<Rays>, Arc<Tiles>)>,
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
        let (rays, tiles) = match tables {
            Some(shared) => shared,
            None => {
                let rays = Rays::new(camera, config.exposure.vignetting as f32);
                let tiles = Tiles::new(&rays, width, height);
                (Arc::new(rays), Arc::new(tiles))
            }
        };

        let mut rng = render_stream(seed);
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
            inv_base: 1.0 / ground.base().max(1e-3),
            ground,
            road,
            road_style: road_cfg.style,
            road_paint: (
                f32::from(u8::from(matches!(
                    road_cfg.style,
                    RoadStyle::Band | RoadStyle::BandAndLines
                ))),
                f32::from(u8::from(matches!(
                    road_cfg.style,
                    RoadStyle::EdgeLines | RoadStyle::BandAndLines
                ))),
            ),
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
            ws: RenderWorkspace::new(width, height, tiles.tiles.len(), false),
            tiles,
            culling: true,
            parallel: false,
            scene,
            film,
        })
    }

    /// A new workspace for frames of this renderer's size ([`Renderer::render_in`]), with
    /// scratch for parallel frames if the renderer renders in parallel now (a workspace
    /// without it has a parallel renderer's frames rendered on the calling thread: the same
    /// images).
    pub fn workspace(&self) -> RenderWorkspace {
        RenderWorkspace::new(
            self.width,
            self.height,
            self.tiles.tiles.len(),
            self.parallel,
        )
    }

    /// [`Renderer::render`] working in `ws` instead of the renderer's own buffers: the same
    /// image. Renderers of one image size (say, those of [`Renderer::for_scene`]) that take
    /// turns with one workspace find it in cache, as a single renderer finds its own; each
    /// with buffers of its own would not. Errors (and leaves `out` untouched) for a workspace of
    /// another size, as `render` does for its own reasons.
    pub fn render_in(
        &mut self,
        ws: &mut RenderWorkspace,
        t: Time,
        uav: &UavState,
        car: Option<&CarState>,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        if !ws.fits(self.width, self.height, self.tiles.tiles.len()) {
            return Err(RenderError::WorkspaceSize {
                expected: (self.width, self.height),
                got: (ws.width, ws.height),
            });
        }
        std::mem::swap(&mut self.ws, ws);
        let rendered = self.render(t, uav, car, out);
        std::mem::swap(&mut self.ws, ws);
        rendered
    }

    /// Render frames on rayon's thread pool (bands of rows in parallel) or on the calling thread
    /// (the default). The images are bit-identical either way; only on the calling thread does
    /// [`Renderer::render`] never allocate (rayon's scheduler may).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
        if parallel {
            self.ws.make_parallel();
        }
    }

    /// Whether this frame runs on rayon's pool: asked for, and the workspace has scratch for
    /// every band.
    fn in_parallel(&self) -> bool {
        self.parallel && self.ws.serves_parallel()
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
        let mut last = None;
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
            if samples == 1 {
                last = Some(frame);
                break;
            }
            if self.config.edge_supersampling {
                self.supersample_edges(&frame);
            }
            let wgt = 1.0 / samples as f32;
            if k == 0 {
                for (a, r) in self.ws.accum.iter_mut().zip(self.ws.radiance.iter()) {
                    *a = r * wgt;
                }
            } else {
                for (a, r) in self.ws.accum.iter_mut().zip(self.ws.radiance.iter()) {
                    *a += r * wgt;
                }
            }
        }
        let gain = (255.0 * self.exposure(t)) as f32;
        let key = mix64(self.seed ^ mix64(t.as_nanos() as u64 ^ 0x5851_f42d_4c95_7f2d));
        // One sample: its silhouette edges re-rendered band by band, each band then developed
        // (one pass over the image). Motion blur: the sub-frames' edges were, the sum is
        // developed.
        let edges = last.filter(|_| self.config.edge_supersampling);
        self.develop_bands(edges.as_ref(), samples > 1, gain, key, out);
        Ok(())
    }

    /// Develop the radiance (`blurred`: the motion-blur sum) into `out` in bands of
    /// [`DEVELOP_ROWS`] rows, on rayon's pool when parallel; with `edges`, each band's silhouette
    /// edges are first re-rendered in that frame ([`Tracer::supersample_rows`], which reads only
    /// the classes and the rays, so the bands stay independent).
    fn develop_bands(
        &mut self,
        edges: Option<&Frame>,
        blurred: bool,
        gain: f32,
        key: u64,
        out: &mut [u8],
    ) {
        let (w, parallel) = (self.width, self.in_parallel());
        let band_len = DEVELOP_ROWS * w;
        let (rays, ids, film) = (&self.rays, &self.ws.ids, &self.film);
        let tracer = edges.map(|frame| Tracer {
            scene: &self.scene,
            frame,
            width: w,
        });
        let src = if blurred {
            &mut self.ws.accum
        } else {
            &mut self.ws.radiance
        };
        let band = |(c, (rad, out)): (usize, (&mut [f32], &mut [u8])), s: &mut TraceScratch| {
            let first = c * band_len;
            let vignette = &rays.vignette[first..first + rad.len()];
            if let Some(tracer) = &tracer {
                supersample_pass(tracer, rays, ids, c * DEVELOP_ROWS, rad, s);
            }
            develop_pass(film, rad, vignette, gain, key, first, out);
        };
        let scratch = &mut self.ws.scratch;
        if parallel {
            src.par_chunks_mut(band_len)
                .zip(out.par_chunks_mut(band_len))
                .enumerate()
                .zip(scratch.par_iter_mut())
                .for_each(|(job, s)| band(job, s));
        } else if let Some(s) = scratch.first_mut() {
            src.chunks_mut(band_len)
                .zip(out.chunks_mut(band_len))
                .enumerate()
                .for_each(|job| band(job, s));
        }
    }

    /// One sample per pixel centre, tile by tile: a tile that sees only the ground skips the car
    /// and sky tests and the parts of the ground shading that cannot reach it. Bands of tile rows
    /// are independent: on rayon's pool when parallel.
    fn trace_all(&mut self, f: &Frame) {
        let (scene, w, culling) = (&self.scene, self.width, self.culling);
        let (tiles, across, band_len) = (&self.tiles, self.tiles.across, TILE * w);
        let tracer = Tracer {
            scene,
            frame: f,
            width: w,
        };
        // Each band decides its tiles' work, then traces them.
        let band = |((band, works), (rad, ids)): BandJob<'_>, s: &mut TraceScratch| {
            trace_band_pass(&tracer, tiles, band, works, rad, ids, s, culling);
        };
        let parallel = self.in_parallel();
        let scratch = &mut self.ws.scratch;
        if parallel {
            let bands = tiles
                .tiles
                .par_chunks(across)
                .zip(self.ws.work.par_chunks_mut(across));
            let buffers = self
                .ws
                .radiance
                .par_chunks_mut(band_len)
                .zip(self.ws.ids.par_chunks_mut(band_len));
            bands
                .zip(buffers)
                .zip(scratch.par_iter_mut())
                .for_each(|(job, s)| band(job, s));
        } else if let Some(s) = scratch.first_mut() {
            let bands = tiles
                .tiles
                .chunks(across)
                .zip(self.ws.work.chunks_mut(across));
            let buffers = self
                .ws
                .radiance
                .chunks_mut(band_len)
                .zip(self.ws.ids.chunks_mut(band_len));
            bands.zip(buffers).for_each(|job| band(job, s));
        }
    }

    /// Re-render with 2 × 2 samples the pixels whose class differs from a 4-neighbour's, row by
    /// row (on rayon's pool when parallel).
    fn supersample_edges(&mut self, f: &Frame) {
        let (rays, ids, w) = (&self.rays, &self.ws.ids, self.width);
        let tracer = Tracer {
            scene: &self.scene,
            frame: f,
            width: w,
        };
        let rows = DEVELOP_ROWS * w;
        let band = |(c, rad): (usize, &mut [f32]), s: &mut TraceScratch| {
            supersample_pass(&tracer, rays, ids, c * DEVELOP_ROWS, rad, s);
        };
        let parallel = self.in_parallel();
        let scratch = &mut self.ws.scratch;
        if parallel {
            self.ws
                .radiance
                .par_chunks_mut(rows)
                .enumerate()
                .zip(scratch.par_iter_mut())
                .for_each(|(job, s)| band(job, s));
        } else if let Some(s) = scratch.first_mut() {
            self.ws
                .radiance
                .chunks_mut(rows)
                .enumerate()
                .for_each(|job| band(job, s));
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
        self.fraction_of_square(car, |p| {
            self.mount.world_to_pixel(&self.camera, uav, p).is_some()
        })
    }

    /// The fraction of a 16 × 16 grid of points on the pattern's white square (world points, at
    /// the pad's height) for which `test` holds.
    fn fraction_of_square(&self, car: &CarState, mut test: impl FnMut(&Vec3) -> bool) -> f64 {
        let (s, c) = car.heading.sin_cos();
        let half = 0.5 * self.config.pattern.square_m;
        const N: usize = 16;
        let mut inside = 0usize;
        for a in 0..N {
            for b in 0..N {
                let u = half * (2.0 * (a as f64 + 0.5) / N as f64 - 1.0);
                let v = half * (2.0 * (b as f64 + 0.5) / N as f64 - 1.0);
                if test(&(car.p_w + Vec3::new(u * c - v * s, u * s + v * c, 0.0))) {
                    inside += 1;
                }
            }
        }
        inside as f64 / (N * N) as f64
    }

    /// The fraction (0..=1) of the pattern's white square in the arena structures' shadows at
    /// time `t` (a 16 × 16 grid of points on the square, a point counting when more than half
    /// the sun is hidden there); 0 without structures or with the sun down.
    pub fn pattern_structure_shadow_fraction(&self, t: Time, car: &CarState) -> f64 {
        let top = car.p_w.z.max(0.05);
        let shadows =
            shadow::ArenaShadows::cast(&self.config.arena.structures, top, &self.sun_direction(t));
        if shadows.is_empty() {
            return 0.0;
        }
        self.fraction_of_square(car, |p| {
            shadows.shade(u8::MAX, p.x as f32, p.y as f32, 0.0, 0.0) > 0.5
        })
    }

    /// The true pattern centre pixel, ring size and in-view fraction; `None` when no part of the
    /// white square is in the image or the camera is not above the roof. With part of the pattern
    /// in view the centre may lie outside the image (a detector sees the rest and places it
    /// there).
    pub fn pattern_truth(&self, uav: &UavState, car: &CarState) -> Option<PatternTruth> {
        let o_w = uav.p_w + uav.q_wb * self.mount.offset_b;
        if o_w.z.partial_cmp(&car.p_w.z) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let in_view_fraction = self.pattern_in_view_fraction(uav, car);
        let centre = self
            .camera
            .project(&self.mount.world_to_camera(uav, &car.p_w))
            .filter(|&px| in_view_fraction > 0.0 || self.camera.in_image(px))?;
        let r = 0.5 * self.config.pattern.ring_outer_diameter_m;
        let project = |a: f64| {
            let p = car.p_w + Vec3::new(r * a.cos(), r * a.sin(), 0.0);
            self.camera
                .project(&self.mount.world_to_camera(uav, &p))
                .unwrap_or(centre)
        };
        let (mut diameter, mut minor) = (0.0, f64::INFINITY);
        for k in 0..8 {
            let a = std::f64::consts::PI * k as f64 / 8.0;
            let (p, q) = (project(a), project(a + std::f64::consts::PI));
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            diameter += d / 8.0;
            minor = minor.min(d);
        }
        Some(PatternTruth {
            centre_px: centre,
            ring_diameter_px: diameter,
            ring_minor_px: minor,
            in_view_fraction,
        })
    }
}

isa::multiversion! {
    /// A band of tiles: each tile's work this frame (`culling`: decided from its ray cone, else
    /// everything), then the tiles traced ([`Tracer::band`]).
    fn trace_band_pass(
        tracer: &Tracer<'_>,
        tiles: &Tiles,
        band: &[Tile],
        works: &mut [TileWork],
        rad: &mut [f32],
        ids: &mut [u8],
        s: &mut TraceScratch,
        culling: bool,
    ) => trace_band_body;
}

#[inline(always)]
#[allow(clippy::too_many_arguments)] // trace_band_pass's body
fn trace_band_body(
    tracer: &Tracer<'_>,
    tiles: &Tiles,
    band: &[Tile],
    works: &mut [TileWork],
    rad: &mut [f32],
    ids: &mut [u8],
    s: &mut TraceScratch,
    culling: bool,
) {
    for (work, tile) in works.iter_mut().zip(band) {
        *work = if culling {
            tile.work(tracer.frame, tracer.scene)
        } else {
            TileWork::Full
        };
    }
    tracer.band(tiles, band, works, rad, ids, s);
}

isa::multiversion! {
    /// A band's silhouette edges re-rendered ([`Tracer::supersample_rows`]).
    fn supersample_pass(
        tracer: &Tracer<'_>,
        rays: &Rays,
        ids: &[u8],
        j0: usize,
        rad: &mut [f32],
        s: &mut TraceScratch,
    ) => supersample_body;
}

#[inline(always)]
fn supersample_body(
    tracer: &Tracer<'_>,
    rays: &Rays,
    ids: &[u8],
    j0: usize,
    rad: &mut [f32],
    s: &mut TraceScratch,
) {
    tracer.supersample_rows(rays, ids, j0, rad, s);
}

isa::multiversion! {
    /// A band developed ([`Film::develop`]).
    fn develop_pass(
        film: &Film,
        rad: &[f32],
        vignette: &[f32],
        gain: f32,
        key: u64,
        first: usize,
        out: &mut [u8],
    ) => develop_body;
}

#[inline(always)]
fn develop_body(
    film: &Film,
    rad: &[f32],
    vignette: &[f32],
    gain: f32,
    key: u64,
    first: usize,
    out: &mut [u8],
) {
    film.develop(rad, vignette, gain, key, first, out);
}
