//! Camera stand-in: detections of the landing pattern produced geometrically, until the image
//! renderer and the paper's detector (§4) replace it.
//!
//! Each frame ([`CameraStandIn::capture`], at multiples of the frame period):
//! 1. **Visibility.** The pad centre and 16 points of the ring's outer circle (diameter
//!    `ring_diameter_m`, in the horizontal plane at the car's pad height, centred on the pad) are
//!    projected with the fisheye model through the camera mount. The pattern is detectable only if
//!    all of them fall inside the image and the ring's apparent diameter (mean of the 8 projected
//!    diameters) is at least `min_ring_diameter_px`.
//! 2. **Dropout.** A detectable pattern is missed with probability `dropout_probability`,
//!    independently per frame.
//! 3. **Pixel noise.** The measured centre is the true pixel plus isotropic Gaussian noise of
//!    σ_px = `pixel_noise_std_px` + `pixel_noise_per_diameter` · (apparent ring diameter, px):
//!    the larger the pattern, the less its projected centre is a point (ellipse fitting, blur,
//!    the fisheye's perspective shift of the ellipse centre).
//! 4. **Localizer.** The noisy pixel is unprojected with the camera model, rotated into the world
//!    with the UAV attitude perturbed by a random rotation (each axis N(0, σ_att²),
//!    σ_att = `attitude_error_std_deg`, independent per frame: the attitude the localizer uses is
//!    an estimate), started at the camera's optical centre (true UAV position — the UAV position
//!    error is modelled by the UAV estimator, not here), and intersected with the horizontal plane
//!    z = `pad_height_m` (the pad height is known). The claimed 1-σ horizontal error is
//!    `sigma_m` = R σ_ang √((1 + 1/cos²α) / 2), with R the range, α the ray's angle from the
//!    vertical and σ_ang = √((σ_px / (f · dθ_d/dθ))² + σ_att²): the per-axis RMS of the radial
//!    (R σ_ang / cos α) and tangential (R σ_ang) errors on the plane.
//! 5. **False positives.** With probability `false_positive_rate` per frame (independent of the
//!    above), one false detection at a uniformly random pixel of the image whose ray meets the pad
//!    plane ahead of the camera (up to 64 draws), localised the same way; its `ring_diameter_px`
//!    is what a real ring would span at that range, f · `ring_diameter_m` / R.
//! 6. **Latency.** A frame's detections become available at
//!    max(t_capture + L, availability of the previous frame), L ~ U[`latency_min_s`,
//!    `latency_max_s`] per frame: the detector processes frames in order, so detections are handed
//!    out in capture order and never before they are available. They wait in a fixed ring buffer
//!    of [`BUFFER_CAPACITY`] (the configuration is
//!    checked to fit: ⌈latency_max · rate⌉ ≤ 7); when it is full the oldest is discarded and counted
//!    ([`CameraStandIn::overflow_count`]).
//!
//! Randomness: every draw comes from `rng::stream(seed, Stream::Camera)` in a fixed order per
//! frame (dropout, latency, 2 pixel-noise, 3 attitude, false-positive draws, then the false
//! positive's pixel draws), so the same (seed, inputs) give bit-identical outputs.
//! No heap allocation after [`CameraStandIn::new`].

use crate::rng::{stream, Stream};
use alight_msgs::{CarState, PadDetection, Quat, Time, UavState, Vec3};
use alight_vision::{CameraMount, FisheyeCalibration, FisheyeCamera};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Detections that can wait in the stand-in's output buffer: enough for 93 fps with 60 ms of
/// latency and two detections (true + false) per frame; the configuration is checked against it.
pub const BUFFER_CAPACITY: usize = 16;
/// Points projected on the ring's outer circle (an even number: opposite pairs give diameters).
pub const RING_POINTS: usize = 16;
/// Draws of a false positive's pixel before giving up for that frame.
const FALSE_POSITIVE_TRIES: usize = 64;

/// Camera stand-in parameters (scenario key `camera`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraStandInConfig {
    /// Frame rate, Hz (the camera runs up to 93 fps, §4).
    pub rate_hz: f64,
    /// Smallest detection latency (exposure → available to the estimator), s.
    pub latency_min_s: f64,
    /// Largest detection latency, s (uniform between the two, per frame).
    pub latency_max_s: f64,
    /// Pixel noise σ of the detected centre, constant part, pixels.
    pub pixel_noise_std_px: f64,
    /// Pixel noise σ growth per pixel of apparent ring diameter (dimensionless).
    pub pixel_noise_per_diameter: f64,
    /// σ of the attitude error the localizer suffers, per axis, degrees.
    pub attitude_error_std_deg: f64,
    /// Probability a detectable pattern is missed, per frame.
    pub dropout_probability: f64,
    /// Fraction of frames with one false detection somewhere in view.
    pub false_positive_rate: f64,
    /// Smallest apparent ring diameter the detector finds, pixels.
    pub min_ring_diameter_px: f64,
    /// Outer diameter of the pattern's ring, m (MBZIRC 2017: 1.0).
    pub ring_diameter_m: f64,
    /// Side of the pad's white square, m (MBZIRC 2017: 1.5; the stand-in checks the ring fits).
    pub pad_size_m: f64,
    /// Height of the pad above the ground the localizer assumes, m (MBZIRC 2017: 1.5).
    pub pad_height_m: f64,
    /// Camera intrinsics (OpenCV-style fisheye calibration; default: equidistant, f = 233 px).
    pub intrinsics: FisheyeCalibration,
    /// Camera pose on the body.
    pub mount: CameraMount,
}

impl Default for CameraStandInConfig {
    fn default() -> Self {
        CameraStandInConfig {
            rate_hz: 30.0,
            latency_min_s: 0.030,
            latency_max_s: 0.060,
            pixel_noise_std_px: 0.07,
            pixel_noise_per_diameter: 0.0064,
            attitude_error_std_deg: 0.3,
            dropout_probability: 0.05,
            false_positive_rate: 0.01,
            min_ring_diameter_px: 15.0,
            ring_diameter_m: 1.0,
            pad_size_m: 1.5,
            pad_height_m: 1.5,
            intrinsics: FisheyeCalibration::default(),
            mount: CameraMount::default(),
        }
    }
}

impl CameraStandInConfig {
    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.rate_hz > 0.0 && self.rate_hz <= 93.0) {
            out.push(format!(
                "camera.rate_hz must be in (0, 93], got {}",
                self.rate_hz
            ));
        }
        if !(0.0..=1.0).contains(&self.latency_min_s) {
            out.push(format!(
                "camera.latency_min_s must be in [0, 1], got {}",
                self.latency_min_s
            ));
        }
        if !(self.latency_min_s..=1.0).contains(&self.latency_max_s) {
            out.push(format!(
                "camera.latency_max_s must be in [latency_min_s, 1] = [{}, 1], got {}",
                self.latency_min_s, self.latency_max_s
            ));
        }
        // Frames in flight: ⌈latency_max · rate⌉ + 1, each with up to 2 detections.
        let in_flight = (self.latency_max_s * self.rate_hz).ceil() + 1.0;
        if 2.0 * in_flight > BUFFER_CAPACITY as f64 {
            out.push(format!(
                "camera.latency_max_s × camera.rate_hz must be ≤ {}, got {} × {} (the output \
                 buffer holds {BUFFER_CAPACITY} detections)",
                BUFFER_CAPACITY / 2 - 1,
                self.latency_max_s,
                self.rate_hz
            ));
        }
        let nonneg = [
            ("pixel_noise_std_px", self.pixel_noise_std_px, 100.0),
            (
                "pixel_noise_per_diameter",
                self.pixel_noise_per_diameter,
                1.0,
            ),
            ("attitude_error_std_deg", self.attitude_error_std_deg, 10.0),
            ("dropout_probability", self.dropout_probability, 1.0),
            ("false_positive_rate", self.false_positive_rate, 1.0),
            ("min_ring_diameter_px", self.min_ring_diameter_px, 10_000.0),
        ];
        for (key, value, max) in nonneg {
            if !(0.0..=max).contains(&value) {
                out.push(format!("camera.{key} must be in [0, {max}], got {value}"));
            }
        }
        if !(self.ring_diameter_m > 0.0 && self.ring_diameter_m <= 100.0) {
            out.push(format!(
                "camera.ring_diameter_m must be in (0, 100], got {}",
                self.ring_diameter_m
            ));
        }
        if !(self.pad_size_m >= self.ring_diameter_m && self.pad_size_m <= 100.0) {
            out.push(format!(
                "camera.pad_size_m must be in [ring_diameter_m, 100] = [{}, 100], got {}",
                self.ring_diameter_m, self.pad_size_m
            ));
        }
        if !(0.0..=100.0).contains(&self.pad_height_m) {
            out.push(format!(
                "camera.pad_height_m must be in [0, 100], got {}",
                self.pad_height_m
            ));
        }
        if let Err(e) = self.intrinsics.to_camera() {
            out.push(match e {
                alight_vision::CameraError::Missing(k) => {
                    format!("camera.intrinsics.{k} is missing")
                }
                alight_vision::CameraError::Invalid { key, reason } => {
                    format!("camera.intrinsics.{key}: {reason}")
                }
            });
        }
        let o = self.mount.offset_b;
        if !(o.iter().all(|c| c.is_finite()) && o.norm() <= 5.0) {
            out.push(format!(
                "camera.mount.offset_b must be finite and within 5 m of the centre of mass, got {:?}",
                [o.x, o.y, o.z]
            ));
        }
        out
    }
}

/// Why a stand-in could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraStandInError {
    /// The configuration is invalid; the problems name their keys.
    #[error("camera stand-in: {}", problems.join("; "))]
    Invalid {
        /// Each problem, naming its key.
        problems: Vec<String>,
    },
}

/// One detection with what only the evaluation may see. The estimator gets [`StandInFrame::detection`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandInFrame {
    /// What the estimator sees.
    pub detection: PadDetection,
    /// When the detection becomes available (t_capture + latency, kept in capture order).
    pub available_at: Time,
    /// Ground truth: this detection is a false positive.
    pub is_false_positive: bool,
    /// Ground truth: the pad centre at capture time, world frame, m.
    pub true_p_w: Vec3,
}

/// The geometric camera stand-in (module docs).
#[derive(Debug, Clone)]
pub struct CameraStandIn {
    config: CameraStandInConfig,
    camera: FisheyeCamera,
    period: Time,
    attitude_std_rad: f64,
    rng: ChaCha8Rng,
    buffer: [StandInFrame; BUFFER_CAPACITY],
    head: usize,
    len: usize,
    last_available: Time,
    overflow: u64,
}

impl CameraStandIn {
    /// A stand-in for the trial `seed`. Errors if the configuration has problems.
    pub fn new(config: &CameraStandInConfig, seed: u64) -> Result<Self, CameraStandInError> {
        let problems = config.problems();
        let camera = match config.intrinsics.to_camera() {
            Ok(c) if problems.is_empty() => c,
            _ => return Err(CameraStandInError::Invalid { problems }),
        };
        let empty = StandInFrame {
            detection: PadDetection {
                t_capture: Time::ZERO,
                p_w: Vec3::zeros(),
                pixel: [0.0; 2],
                ring_diameter_px: 0.0,
                sigma_m: 0.0,
            },
            available_at: Time::ZERO,
            is_false_positive: false,
            true_p_w: Vec3::zeros(),
        };
        Ok(CameraStandIn {
            config: config.clone(),
            camera,
            period: Time::period_of_hz(config.rate_hz),
            attitude_std_rad: config.attitude_error_std_deg.to_radians(),
            rng: stream(seed, Stream::Camera),
            buffer: [empty; BUFFER_CAPACITY],
            head: 0,
            len: 0,
            last_available: Time(i64::MIN),
            overflow: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CameraStandInConfig {
        &self.config
    }

    /// The camera model.
    pub fn camera(&self) -> &FisheyeCamera {
        &self.camera
    }

    /// The frame period (integer nanoseconds).
    pub fn frame_period(&self) -> Time {
        self.period
    }

    /// Whether `t` is a frame time (a multiple of the frame period).
    pub fn is_frame_time(&self, t: Time) -> bool {
        t.as_nanos().rem_euclid(self.period.as_nanos()) == 0
    }

    /// Detections waiting in the buffer.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Detections discarded because the buffer was full.
    pub fn overflow_count(&self) -> u64 {
        self.overflow
    }

    /// Expose a frame at `t` (a frame time) with the UAV and car in the given true states. Queues
    /// 0, 1 or 2 detections (true and/or false) and returns how many.
    pub fn capture(&mut self, t: Time, uav: &UavState, car: &CarState) -> usize {
        let cfg = &self.config;
        // Fixed draw order (module docs).
        let drop_draw: f64 = self.rng.random();
        let latency_draw: f64 = self.rng.random();
        let noise = [normal(&mut self.rng), normal(&mut self.rng)];
        let att = Vec3::new(
            normal(&mut self.rng),
            normal(&mut self.rng),
            normal(&mut self.rng),
        ) * self.attitude_std_rad;
        let fp_draw: f64 = self.rng.random();

        let latency_s = cfg.latency_min_s + latency_draw * (cfg.latency_max_s - cfg.latency_min_s);
        let available_at = (t + Time::from_secs_f64(latency_s)).max(self.last_available);
        // The attitude the localizer believes: the truth perturbed in the world frame.
        let q_est = Quat::from_scaled_axis(att) * uav.q_wb;
        let mut queued = 0;

        if let Some((pixel, diameter)) = self.visible_pattern(uav, car) {
            if drop_draw >= cfg.dropout_probability {
                let sigma_px = cfg.pixel_noise_std_px + cfg.pixel_noise_per_diameter * diameter;
                let noisy = [
                    pixel[0] + sigma_px * noise[0],
                    pixel[1] + sigma_px * noise[1],
                ];
                if let Some((p_w, sigma_m, _)) = self.localize(noisy, &uav.p_w, &q_est, sigma_px) {
                    let det = PadDetection {
                        t_capture: t,
                        p_w,
                        pixel: noisy,
                        ring_diameter_px: diameter,
                        sigma_m,
                    };
                    self.push(det, available_at, false, car.p_w);
                    queued += 1;
                }
            }
        }

        if fp_draw < self.config.false_positive_rate {
            let (w, h) = (
                (self.camera.width() - 1) as f64,
                (self.camera.height() - 1) as f64,
            );
            for _ in 0..FALSE_POSITIVE_TRIES {
                let pixel = [self.rng.random::<f64>() * w, self.rng.random::<f64>() * h];
                let sigma_px = self.config.pixel_noise_std_px;
                if let Some((p_w, sigma_m, range)) =
                    self.localize(pixel, &uav.p_w, &q_est, sigma_px)
                {
                    let f = self.camera.intrinsics().fx;
                    let det = PadDetection {
                        t_capture: t,
                        p_w,
                        pixel,
                        ring_diameter_px: f * self.config.ring_diameter_m / range,
                        sigma_m,
                    };
                    self.push(det, available_at, true, car.p_w);
                    queued += 1;
                    break;
                }
            }
        }
        if queued > 0 {
            self.last_available = available_at;
        }
        queued
    }

    /// Expose every frame due by `now` (frames at multiples of the frame period, from `*next`):
    /// the UAV state is the one at `now`, at most one physics step after the exposure.
    pub fn capture_due(
        &mut self,
        next: &mut Time,
        now: Time,
        uav: &UavState,
        car: &crate::car::CarTrajectory,
    ) {
        while *next <= now {
            let t_frame = *next;
            self.capture(t_frame, uav, &car.interpolated_state(t_frame));
            *next = t_frame + self.frame_period();
        }
    }

    /// The next detection available at `now`, in capture order; `None` if there is none yet.
    pub fn poll(&mut self, now: Time) -> Option<StandInFrame> {
        if self.len == 0 || self.buffer[self.head].available_at > now {
            return None;
        }
        let out = self.buffer[self.head];
        self.head = (self.head + 1) % BUFFER_CAPACITY;
        self.len -= 1;
        Some(out)
    }

    /// The true pixel of the pad centre and the ring's apparent diameter, if the whole ring is in
    /// the image and large enough.
    fn visible_pattern(&self, uav: &UavState, car: &CarState) -> Option<([f64; 2], f64)> {
        let mount = &self.config.mount;
        let centre = mount.world_to_pixel(&self.camera, uav, &car.p_w)?;
        let radius = 0.5 * self.config.ring_diameter_m;
        let mut ring = [[0.0f64; 2]; RING_POINTS];
        for (i, px) in ring.iter_mut().enumerate() {
            let a = std::f64::consts::TAU * i as f64 / RING_POINTS as f64;
            let p = car.p_w + Vec3::new(radius * a.cos(), radius * a.sin(), 0.0);
            *px = mount.world_to_pixel(&self.camera, uav, &p)?;
        }
        let half = RING_POINTS / 2;
        let diameter = (0..half)
            .map(|i| {
                let (a, b) = (ring[i], ring[i + half]);
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .sum::<f64>()
            / half as f64;
        (diameter >= self.config.min_ring_diameter_px).then_some((centre, diameter))
    }

    /// The localizer: pixel → world point on the plane z = pad height, the claimed 1-σ
    /// horizontal error (module docs, step 4) and the range.
    fn localize(
        &self,
        pixel: [f64; 2],
        p_w_uav: &Vec3,
        q_wb: &Quat,
        sigma_px: f64,
    ) -> Option<(Vec3, f64, f64)> {
        let d_c = self.camera.unproject(pixel)?;
        let ray = self
            .config
            .mount
            .camera_ray_to_world_at(p_w_uav, q_wb, &d_c);
        let p_w = ray.intersect_horizontal_plane(self.config.pad_height_m)?;
        let range = (p_w - ray.origin_w).norm();
        let theta = d_c.z.clamp(-1.0, 1.0).acos();
        let i = self.camera.intrinsics();
        let f = 0.5 * (i.fx + i.fy);
        let sigma_pixel_rad = sigma_px / (f * self.camera.dtheta_d(theta));
        let sigma_ang = sigma_pixel_rad.hypot(self.attitude_std_rad);
        let cos_alpha = ray.dir_w.z.abs();
        let sigma_m = range * sigma_ang * ((1.0 + 1.0 / (cos_alpha * cos_alpha)) / 2.0).sqrt();
        Some((p_w, sigma_m, range))
    }

    fn push(&mut self, detection: PadDetection, available_at: Time, fp: bool, true_p_w: Vec3) {
        if self.len == BUFFER_CAPACITY {
            self.head = (self.head + 1) % BUFFER_CAPACITY;
            self.len -= 1;
            self.overflow += 1;
        }
        let tail = (self.head + self.len) % BUFFER_CAPACITY;
        self.buffer[tail] = StandInFrame {
            detection,
            available_at,
            is_false_positive: fp,
            true_p_w,
        };
        self.len += 1;
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car_at(x: f64, y: f64) -> CarState {
        CarState {
            p_w: Vec3::new(x, y, 1.5),
            heading: 0.0,
            curvature: 0.0,
            speed: 0.0,
            accel: 0.0,
        }
    }

    fn quiet() -> CameraStandInConfig {
        CameraStandInConfig {
            dropout_probability: 0.0,
            false_positive_rate: 0.0,
            ..CameraStandInConfig::default()
        }
    }

    /// Capture `frames` frames, polling after each; returns everything handed out.
    fn run(
        cam: &mut CameraStandIn,
        frames: i64,
        uav: impl Fn(i64) -> UavState,
        car: &CarState,
    ) -> Vec<StandInFrame> {
        let mut out = Vec::new();
        for k in 0..frames {
            let t = Time(k * cam.frame_period().as_nanos());
            assert!(cam.is_frame_time(t));
            cam.capture(t, &uav(k), car);
            while let Some(f) = cam.poll(t) {
                out.push(f);
            }
        }
        while let Some(f) = cam.poll(Time(i64::MAX)) {
            out.push(f);
        }
        assert_eq!(cam.overflow_count(), 0);
        out
    }

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_key() {
        assert!(CameraStandInConfig::default().problems().is_empty());
        let bad = CameraStandInConfig {
            rate_hz: 120.0,
            latency_max_s: 0.01,
            dropout_probability: 1.5,
            ..CameraStandInConfig::default()
        };
        let p = bad.problems();
        assert!(p.contains(&"camera.rate_hz must be in (0, 93], got 120".to_string()));
        assert!(p.iter().any(|s| s.starts_with("camera.latency_max_s")));
        assert!(p
            .iter()
            .any(|s| s.starts_with("camera.dropout_probability")));
        assert!(CameraStandIn::new(&bad, 1).is_err());
        let mut cal = CameraStandInConfig::default();
        cal.intrinsics.image_width = 0;
        assert!(cal.problems()[0].starts_with("camera.intrinsics.image_width"));
    }

    #[test]
    fn config_loads_from_toml_with_an_opencv_calibration() {
        let text = r#"
            rate_hz = 60
            [intrinsics]
            K = [233.0, 0.0, 376.0, 0.0, 233.0, 240.0, 0.0, 0.0, 1.0]
            D = [-0.0448, 0.0686053, -0.072277, 0.027011955]
            image_width = 752
            image_height = 480
            max_theta_d_rad = 1.55
            [mount]
            offset_b = [0.05, 0.0, -0.12]
        "#;
        let cfg: CameraStandInConfig = toml::from_str(text).unwrap();
        assert!(cfg.problems().is_empty(), "{:?}", cfg.problems());
        let cam = CameraStandIn::new(&cfg, 3).unwrap();
        assert_eq!(cam.camera().distortion(), alight_vision::MBZIRC_DISTORTION);
        assert_eq!(cam.frame_period(), Time(16_666_667));
        // Rows layout of K, and the default written out and read back.
        let rows =
            "[intrinsics]\nK = [[233.0, 0.0, 376.0], [0.0, 233.0, 240.0], [0.0, 0.0, 1.0]]\n";
        let cfg: CameraStandInConfig = toml::from_str(rows).unwrap();
        assert_eq!(
            cfg.intrinsics.to_camera().unwrap(),
            FisheyeCamera::default()
        );
        let text = toml::to_string(&CameraStandInConfig::default()).unwrap();
        let back: CameraStandInConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, CameraStandInConfig::default());
        // Bad input: errors naming the key, never a panic.
        for (text, key) in [
            ("[intrinsics]\nK = [233.0, 0.0]\n", "K"),
            ("[intrinsics]\nD = [0.0, 0.0, 0.0]\n", "D"),
            ("[intrinsics]\nimage_width = -3\n", "image_width"),
            ("[intrinsics]\nfocal = 3\n", "focal"),
            ("ratehz = 3\n", "ratehz"),
        ] {
            let e = toml::from_str::<CameraStandInConfig>(text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{key}: {e}");
        }
    }

    #[test]
    fn nothing_is_detected_out_of_view_or_too_small() {
        let car = car_at(8.0, 0.0);
        // UAV at 3 m heading east, car 8 m ahead: 79° off the axis, beyond the image's top edge.
        let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 3.0));
        let mut cam = CameraStandIn::new(&quiet(), 1).unwrap();
        assert!(run(&mut cam, 100, |_| uav, &car).is_empty());
        // Yawed north, the car is to the right, inside the image's wider axis: detected.
        let yawed = UavState {
            q_wb: Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
            ..uav
        };
        let out = run(&mut cam, 100, |_| yawed, &car);
        assert_eq!(out.len(), 100);
        assert!(out[0].detection.pixel[0] > 376.0 + 250.0, "{:?}", out[0]);
        // At 100 m the ring spans ~2 px.
        let high = UavState::at_rest(Vec3::new(8.0, 0.0, 100.0));
        assert!(run(&mut cam, 100, |_| high, &car).is_empty());
        // Where the limit of 15 px is: directly above, about 15.5 m of range.
        let diameter = |h: f64| {
            let uav = UavState::at_rest(Vec3::new(8.0, 0.0, h));
            cam.visible_pattern(&uav, &car).map(|(_, d)| d)
        };
        assert!(diameter(16.5).is_some() && diameter(17.5).is_none());
    }

    /// Error statistics of the true detections with the UAV hovering at `height`.
    fn statistics(height: f64) -> (Vec3, Vec3, f64, f64, f64) {
        let cfg = CameraStandInConfig {
            false_positive_rate: 0.0,
            ..CameraStandInConfig::default()
        };
        let mut cam = CameraStandIn::new(&cfg, 42).unwrap();
        let car = car_at(10.0, -3.0);
        let frames = 20_000;
        // Hover roughly above the car, small horizontal offsets and tilts.
        let uav = |k: i64| {
            let a = k as f64 * 0.37;
            UavState {
                q_wb: Quat::from_euler_angles(0.1 * a.sin(), 0.1 * (1.3 * a).cos(), a),
                ..UavState::at_rest(Vec3::new(10.0 + a.cos(), -3.0 + a.sin(), height))
            }
        };
        let out = run(&mut cam, frames, uav, &car);
        let n = out.len() as f64;
        let mut mean = Vec3::zeros();
        let mut sq = Vec3::zeros();
        let (mut sigma, mut diam) = (0.0, 0.0);
        for f in &out {
            assert!(!f.is_false_positive);
            let e = f.detection.p_w - f.true_p_w;
            mean += e / n;
            sq += e.component_mul(&e) / n;
            sigma += f.detection.sigma_m / n;
            diam += f.detection.ring_diameter_px / n;
        }
        let rms = sq.map(f64::sqrt);
        let recall = n / frames as f64;
        println!(
            "height {height} m: recall {recall:.3}, ring {diam:.1} px, mean error ({:+.4}, {:+.4}) m, \
             RMS ({:.4}, {:.4}) m, claimed σ {sigma:.4} m",
            mean.x, mean.y, rms.x, rms.y
        );
        (mean, rms, sigma, recall, diam)
    }

    #[test]
    fn detection_errors_are_unbiased_and_grow_with_height() {
        let (m4, r4, s4, recall4, _) = statistics(4.0);
        let (m8, r8, s8, recall8, _) = statistics(8.0);
        for (m, r) in [(m4, r4), (m8, r8)] {
            // Unbiased: |mean| within 5 standard errors (≈ 19 000 samples).
            assert!(m.x.abs() < 5.0 * r.x / 130.0 && m.y.abs() < 5.0 * r.y / 130.0);
            assert!(m.z.abs() < 1e-9, "on the pad plane");
        }
        assert!(r8.x > 1.5 * r4.x && r8.y > 1.5 * r4.y);
        // The claimed σ matches the measured per-axis RMS within 25 %.
        for (r, s) in [(r4, s4), (r8, s8)] {
            let measured = ((r.x * r.x + r.y * r.y) / 2.0).sqrt();
            assert!(
                (measured / s - 1.0).abs() < 0.25,
                "measured {measured}, claimed {s}"
            );
        }
        for recall in [recall4, recall8] {
            assert!((recall - 0.95).abs() < 0.01, "recall {recall}");
        }
    }

    #[test]
    fn latency_is_bounded_and_order_is_kept() {
        let cfg = CameraStandInConfig {
            rate_hz: 93.0,
            false_positive_rate: 0.2,
            ..CameraStandInConfig::default()
        };
        let mut cam = CameraStandIn::new(&cfg, 5).unwrap();
        let car = car_at(0.0, 0.0);
        let uav = UavState::at_rest(Vec3::new(0.5, 0.0, 6.0));
        let period = cam.frame_period().as_nanos();
        let mut out: Vec<(Time, StandInFrame)> = Vec::new();
        let (mut next_frame, mut frames) = (0i64, 0);
        // Poll every millisecond; capture at the frame times.
        for ms in 0..20_000i64 {
            let now = Time::from_millis(ms);
            while next_frame * period <= now.as_nanos() {
                cam.capture(Time(next_frame * period), &uav, &car);
                next_frame += 1;
                frames += 1;
            }
            while let Some(f) = cam.poll(now) {
                out.push((now, f));
            }
        }
        assert!(out.len() as f64 > 0.9 * frames as f64);
        let (lo, hi) = (Time::from_millis(30), Time::from_millis(60));
        let mut worst_wait = Time::ZERO;
        for (now, f) in &out {
            let latency = f.available_at - f.detection.t_capture;
            assert!(latency >= lo && latency <= hi, "{latency:?}");
            assert!(f.available_at <= *now && *now - f.available_at < Time::from_millis(1));
            worst_wait = worst_wait.max(*now - f.detection.t_capture);
        }
        for w in out.windows(2) {
            assert!(w[0].1.detection.t_capture <= w[1].1.detection.t_capture);
            assert!(w[0].1.available_at <= w[1].1.available_at);
        }
        assert!(worst_wait <= Time::from_millis(61));
        assert_eq!(cam.overflow_count(), 0);
        // Unpolled, the buffer keeps the newest BUFFER_CAPACITY detections.
        let mut cam = CameraStandIn::new(&quiet(), 5).unwrap();
        for k in 0..20 {
            cam.capture(Time(k * cam.frame_period().as_nanos()), &uav, &car);
        }
        assert_eq!(cam.pending(), BUFFER_CAPACITY);
        assert_eq!(cam.overflow_count(), 20 - BUFFER_CAPACITY as u64);
        let first = cam.poll(Time(i64::MAX)).unwrap();
        let oldest_kept = 20 - BUFFER_CAPACITY as i64;
        assert_eq!(
            first.detection.t_capture,
            Time(oldest_kept * cam.frame_period().as_nanos())
        );
    }

    #[test]
    fn false_positive_and_dropout_rates_match_the_configuration() {
        let cfg = CameraStandInConfig::default();
        let mut cam = CameraStandIn::new(&cfg, 9).unwrap();
        let frames = 100_000;
        // The car far out of view: every detection is a false positive.
        let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 8.0));
        let out = run(&mut cam, frames, |_| uav, &car_at(200.0, 0.0));
        assert!(out.iter().all(|f| f.is_false_positive));
        let rate = out.len() as f64 / frames as f64;
        println!("false-positive rate {rate:.4} (configured 0.01)");
        assert!((rate - 0.01).abs() < 0.0013, "{rate}"); // 4 standard errors
        for f in &out {
            assert!(cam.camera().in_image(f.detection.pixel));
            assert!((f.detection.p_w.z - 1.5).abs() < 1e-9);
            assert!(f.detection.sigma_m > 0.0 && f.detection.ring_diameter_px > 0.0);
        }
        // Car in view, no false positives: 5 % dropouts.
        let cfg = CameraStandInConfig {
            false_positive_rate: 0.0,
            ..CameraStandInConfig::default()
        };
        let mut cam = CameraStandIn::new(&cfg, 9).unwrap();
        let out = run(&mut cam, frames, |_| uav, &car_at(1.0, 0.0));
        let recall = out.len() as f64 / frames as f64;
        assert!((recall - 0.95).abs() < 0.003, "{recall}");
    }

    #[test]
    fn same_seed_same_detections() {
        let cfg = CameraStandInConfig {
            false_positive_rate: 0.3,
            ..CameraStandInConfig::default()
        };
        let car = car_at(2.0, 1.0);
        let uav = |k: i64| UavState::at_rest(Vec3::new(0.01 * k as f64, 0.0, 7.0));
        let a = run(&mut CameraStandIn::new(&cfg, 11).unwrap(), 2000, uav, &car);
        let b = run(&mut CameraStandIn::new(&cfg, 11).unwrap(), 2000, uav, &car);
        let c = run(&mut CameraStandIn::new(&cfg, 12).unwrap(), 2000, uav, &car);
        assert_eq!(a, b);
        let bits = |v: &[StandInFrame]| {
            v.iter()
                .flat_map(|f| {
                    f.detection
                        .p_w
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(a, c);
    }
}
