//! Camera stand-in: detections of the landing pattern made geometrically, without images, for
//! fast campaigns. Its error model is the detector's, measured on rendered frames (docs/camera.md).
//!
//! Each frame (at multiples of the frame period, [`CameraStandIn::capture`]):
//! 1. **Visibility.** The pad centre and 16 points of the ring's outer circle (the world's ring
//!    diameter, in the horizontal plane at the pad's height, centred on the pad) are projected
//!    with the fisheye model through the camera mount. The pattern is detectable only if all of
//!    them fall inside the image and the ring's apparent diameter (mean of the 8 projected
//!    diameters) is at least `min_ring_diameter_px`.
//! 2. **Pixel noise.** The measured centre is the true pixel plus isotropic Gaussian noise of
//!    σ_px = `pixel_noise_std_px` + `pixel_noise_per_diameter` · (apparent ring diameter, px):
//!    the larger the pattern, the less its projected centre is a point (ellipse fitting, blur,
//!    the fisheye's perspective shift of the ellipse centre).
//! 3. **Localizer.** The noisy pixel is unprojected with the camera model, rotated into the world
//!    with the UAV attitude perturbed by a random rotation (each axis N(0, σ_att²),
//!    σ_att = `attitude_error_std_deg`, independent per frame: the attitude the localizer uses is
//!    an estimate), started at the camera's optical centre (true UAV position), and intersected
//!    with the horizontal plane at the pad height the localizer assumes (the stack's belief,
//!    given at construction: a wrong belief misplaces the detections as it would on a vehicle). The claimed 1-σ horizontal error is
//!    `sigma_m` = R σ_ang √((1 + 1/cos²α) / 2), with R the range, α the ray's angle from the
//!    vertical and σ_ang = √((σ_px / (f · dθ_d/dθ))² + σ_att²): the per-axis RMS of the radial
//!    (R σ_ang / cos α) and tangential (R σ_ang) errors on the plane.
//!
//! Latency, dropouts and false positives are not the stand-in's: they are injected into any
//! detection stream by [`super::faults`]. A false positive there is localised by
//! [`DetectionSource::false_detection`] from the frame's perturbed pose, as step 3.
//!
//! Randomness: every draw comes from `rng::stream(seed, Stream::Camera)` in a fixed order per
//! frame (2 pixel-noise, 3 attitude, 1 ring-diameter). No heap allocation after [`CameraStandIn::new`].

use super::camera::{CameraSensorConfig, DetectionSource, FrameOutput};
use crate::rng::{stream, Stream};
use alight_msgs::{CarState, PadDetection, Quat, Time, UavState, Vec3};
use alight_vision::{CameraMount, FisheyeCamera};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Frames that can wait to be taken by the detection stream.
pub const FRAME_CAPACITY: usize = 8;
/// Points projected on the ring's outer circle (an even number: opposite pairs give diameters).
pub const RING_POINTS: usize = 16;

/// Why a stand-in could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraStandInError {
    /// The configuration is invalid; the problems name their keys.
    #[error("camera: {}", problems.join("; "))]
    Invalid {
        /// Each problem, naming its key.
        problems: Vec<String>,
    },
}

/// A frame with what only the evaluation may see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandInFrame {
    /// What the detection stream gets.
    pub output: FrameOutput,
    /// Ground truth: the pad centre at exposure, world frame, m.
    pub true_p_w: Vec3,
}

/// The geometric camera stand-in (module docs).
#[derive(Debug, Clone)]
pub struct CameraStandIn {
    config: CameraSensorConfig,
    camera: FisheyeCamera,
    mount: CameraMount,
    ring_diameter_m: f64,
    assumed_pad_height_m: f64,
    period: Time,
    attitude_std_rad: f64,
    rng: ChaCha8Rng,
    frames: [Option<StandInFrame>; FRAME_CAPACITY],
    head: usize,
    len: usize,
    overflow: u64,
}

impl CameraStandIn {
    /// A stand-in for the trial `seed` seeing a ring of `ring_diameter_m` and localising on the
    /// plane `assumed_pad_height_m` up. Errors if the configuration has problems.
    pub fn new(
        config: &CameraSensorConfig,
        ring_diameter_m: f64,
        assumed_pad_height_m: f64,
        seed: u64,
    ) -> Result<Self, CameraStandInError> {
        let mut problems = config.problems();
        if !(ring_diameter_m > 0.0 && ring_diameter_m.is_finite()) {
            problems.push(format!(
                "the ring's diameter must be > 0, got {ring_diameter_m}"
            ));
        }
        if !assumed_pad_height_m.is_finite() {
            problems.push(format!(
                "the assumed pad height must be finite, got {assumed_pad_height_m}"
            ));
        }
        let camera = match config.intrinsics.to_camera() {
            Ok(c) if problems.is_empty() => c,
            _ => return Err(CameraStandInError::Invalid { problems }),
        };
        Ok(CameraStandIn {
            config: config.clone(),
            camera,
            mount: config.mount,
            ring_diameter_m,
            assumed_pad_height_m,
            period: Time::period_of_hz(config.rate_hz),
            attitude_std_rad: config.attitude_error_std_deg.to_radians(),
            rng: stream(seed, Stream::Camera),
            frames: [None; FRAME_CAPACITY],
            head: 0,
            len: 0,
            overflow: 0,
        })
    }

    /// The camera model.
    pub fn camera(&self) -> &FisheyeCamera {
        &self.camera
    }

    /// The frame period (integer nanoseconds).
    pub fn frame_period(&self) -> Time {
        self.period
    }

    /// Frames discarded because nobody took them.
    pub fn overflow_count(&self) -> u64 {
        self.overflow
    }

    /// Expose a frame at `t` with the UAV and car in the given true states; the frame waits to
    /// be taken ([`DetectionSource::next_frame`]). Returns it.
    pub fn capture(&mut self, t: Time, uav: &UavState, car: &CarState) -> StandInFrame {
        // Fixed draw order (module docs).
        let noise = [normal(&mut self.rng), normal(&mut self.rng)];
        let att = Vec3::new(
            normal(&mut self.rng),
            normal(&mut self.rng),
            normal(&mut self.rng),
        ) * self.attitude_std_rad;
        let diameter_error = 1.0 + self.config.ring_diameter_noise * normal(&mut self.rng);
        // The attitude the localizer believes: the truth perturbed in the world frame.
        let pose = UavState {
            q_wb: Quat::from_scaled_axis(att) * uav.q_wb,
            ..*uav
        };
        let detection = self
            .visible_pattern(uav, car)
            .and_then(|(pixel, diameter)| {
                let cfg = &self.config;
                let sigma_px = cfg.pixel_noise_std_px + cfg.pixel_noise_per_diameter * diameter;
                let noisy = [
                    pixel[0] + sigma_px * noise[0],
                    pixel[1] + sigma_px * noise[1],
                ];
                self.localize(noisy, &pose, sigma_px)
                    .map(|(p_w, sigma_m, _)| PadDetection {
                        t_capture: t,
                        p_w,
                        pixel: noisy,
                        ring_diameter_px: diameter * diameter_error.max(0.1),
                        sigma_m,
                        height_above_pad_m: None,
                    })
            });
        let frame = StandInFrame {
            output: FrameOutput {
                t_exposure: t,
                detection,
                pose,
            },
            true_p_w: car.p_w,
        };
        self.push(frame);
        frame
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
            *next = t_frame + self.period;
        }
    }

    /// The true pixel of the pad centre and the ring's apparent diameter, if the whole ring is in
    /// the image and large enough.
    pub fn visible_pattern(&self, uav: &UavState, car: &CarState) -> Option<([f64; 2], f64)> {
        let centre = self.mount.world_to_pixel(&self.camera, uav, &car.p_w)?;
        let radius = 0.5 * self.ring_diameter_m;
        let mut ring = [[0.0f64; 2]; RING_POINTS];
        for (i, px) in ring.iter_mut().enumerate() {
            let a = std::f64::consts::TAU * i as f64 / RING_POINTS as f64;
            let p = car.p_w + Vec3::new(radius * a.cos(), radius * a.sin(), 0.0);
            *px = self.mount.world_to_pixel(&self.camera, uav, &p)?;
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

    /// The localizer: pixel → world point on the assumed pad plane, the claimed 1-σ horizontal
    /// error (module docs, step 3) and the range.
    fn localize(
        &self,
        pixel: [f64; 2],
        pose: &UavState,
        sigma_px: f64,
    ) -> Option<(Vec3, f64, f64)> {
        let d_c = self.camera.unproject(pixel)?;
        let ray = self
            .mount
            .camera_ray_to_world_at(&pose.p_w, &pose.q_wb, &d_c);
        let p_w = ray.intersect_horizontal_plane(self.assumed_pad_height_m)?;
        let range = (p_w - ray.origin_w).norm();
        let theta = d_c.z.clamp(-1.0, 1.0).acos();
        let i = self.camera.intrinsics();
        let f = 0.5 * (i.fx + i.fy);
        let sigma_pixel_rad = sigma_px / (f * self.camera.dradius(theta));
        let sigma_ang = sigma_pixel_rad.hypot(self.attitude_std_rad);
        let cos_alpha = ray.dir_w.z.abs();
        let sigma_m = range * sigma_ang * ((1.0 + 1.0 / (cos_alpha * cos_alpha)) / 2.0).sqrt();
        Some((p_w, sigma_m, range))
    }

    fn push(&mut self, frame: StandInFrame) {
        if self.len == FRAME_CAPACITY {
            self.head = (self.head + 1) % FRAME_CAPACITY;
            self.len -= 1;
            self.overflow += 1;
        }
        let tail = (self.head + self.len) % FRAME_CAPACITY;
        self.frames[tail] = Some(frame);
        self.len += 1;
    }

    /// The oldest frame waiting, with its truth, if exposed by `now`.
    pub fn next_frame_with_truth(&mut self, now: Time) -> Option<StandInFrame> {
        let frame =
            self.frames[self.head].filter(|f| self.len > 0 && f.output.t_exposure <= now)?;
        self.frames[self.head] = None;
        self.head = (self.head + 1) % FRAME_CAPACITY;
        self.len -= 1;
        Some(frame)
    }
}

impl DetectionSource for CameraStandIn {
    fn next_frame(&mut self, now: Time) -> Option<FrameOutput> {
        self.next_frame_with_truth(now).map(|f| f.output)
    }

    fn false_detection(&self, frame: &FrameOutput, pixel: [f64; 2]) -> Option<PadDetection> {
        let sigma_px = self.config.pixel_noise_std_px;
        let (p_w, sigma_m, range) = self.localize(pixel, &frame.pose, sigma_px)?;
        let f = self.camera.intrinsics().fx;
        Some(PadDetection {
            t_capture: frame.t_exposure,
            p_w,
            pixel,
            ring_diameter_px: f * self.ring_diameter_m / range,
            sigma_m,
            height_above_pad_m: None,
        })
    }

    fn image_size(&self) -> [u32; 2] {
        [self.camera.width(), self.camera.height()]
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

    fn standin(seed: u64) -> CameraStandIn {
        CameraStandIn::new(&CameraSensorConfig::default(), 1.0, 1.5, seed).expect("valid")
    }

    /// Capture `frames` frames, taking each; returns the frames with a detection.
    fn run(
        cam: &mut CameraStandIn,
        frames: i64,
        uav: impl Fn(i64) -> UavState,
        car: &CarState,
    ) -> Vec<StandInFrame> {
        let mut out = Vec::new();
        for k in 0..frames {
            let t = Time(k * cam.frame_period().as_nanos());
            cam.capture(t, &uav(k), car);
            while let Some(f) = cam.next_frame_with_truth(t) {
                if f.output.detection.is_some() {
                    out.push(f);
                }
            }
        }
        assert_eq!(cam.overflow_count(), 0);
        out
    }

    #[test]
    fn bad_values_name_their_key() {
        assert!(CameraSensorConfig::default().problems().is_empty());
        let bad = CameraSensorConfig {
            rate_hz: 120.0,
            latency_max_s: 0.01,
            dropout_probability: 1.5,
            ..CameraSensorConfig::default()
        };
        let p = bad.problems();
        assert!(p.contains(&"camera.rate_hz must be in (0, 93], got 120".to_string()));
        assert!(p.iter().any(|s| s.starts_with("camera.latency_max_s")));
        assert!(p
            .iter()
            .any(|s| s.starts_with("camera.dropout_probability")));
        assert!(CameraStandIn::new(&bad, 1.0, 1.5, 1).is_err());
        assert!(CameraStandIn::new(&CameraSensorConfig::default(), 0.0, 1.5, 1).is_err());
        let mut cal = CameraSensorConfig::default();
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
        let cfg: CameraSensorConfig = toml::from_str(text).unwrap();
        assert!(cfg.problems().is_empty(), "{:?}", cfg.problems());
        let cam = CameraStandIn::new(&cfg, 1.0, 1.5, 3).unwrap();
        assert_eq!(
            cam.camera().distortion(),
            alight_vision::Distortion::KannalaBrandt(alight_vision::MBZIRC_DISTORTION)
        );
        assert_eq!(cam.frame_period(), Time(16_666_667));
        let text = toml::to_string(&CameraSensorConfig::default()).unwrap();
        let back: CameraSensorConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, CameraSensorConfig::default());
        for (text, key) in [
            ("[intrinsics]\nK = [233.0, 0.0]\n", "K"),
            ("[intrinsics]\nimage_width = -3\n", "image_width"),
            ("[intrinsics]\nfocal = 3\n", "focal"),
            ("ratehz = 3\n", "ratehz"),
            ("pad_height_m = 1.2\n", "pad_height_m"),
        ] {
            let e = toml::from_str::<CameraSensorConfig>(text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{key}: {e}");
        }
        // Three coefficients read (the length is the distortion model's to judge), and are
        // refused for the equidistant model by the checks, naming D.
        let three: CameraSensorConfig =
            toml::from_str("[intrinsics]\nD = [0.0, 0.0, 0.0]\n").unwrap();
        let problems = three.problems().join("; ");
        assert!(problems.contains("D"), "{problems}");
    }

    #[test]
    fn nothing_is_detected_out_of_view_or_too_small() {
        let car = car_at(8.0, 0.0);
        // UAV at 3 m heading east, car 8 m ahead: 79° off the axis, beyond the image's top edge.
        let uav = UavState::at_rest(Vec3::new(0.0, 0.0, 3.0));
        let mut cam = standin(1);
        assert!(run(&mut cam, 100, |_| uav, &car).is_empty());
        // Yawed north, the car is to the right, inside the image's wider axis: detected.
        let yawed = UavState {
            q_wb: Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
            ..uav
        };
        let out = run(&mut cam, 100, |_| yawed, &car);
        assert_eq!(out.len(), 100);
        let d = out[0].output.detection.expect("detected");
        assert!(d.pixel[0] > 376.0 + 250.0, "{d:?}");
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

    /// Error statistics of the detections with the UAV hovering at `height`.
    fn statistics(height: f64) -> (Vec3, Vec3, f64, f64) {
        let mut cam = standin(42);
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
        let (mut mean, mut sq, mut sigma) = (Vec3::zeros(), Vec3::zeros(), 0.0);
        for f in &out {
            let d = f.output.detection.expect("kept only detections");
            let e = d.p_w - f.true_p_w;
            mean += e / n;
            sq += e.component_mul(&e) / n;
            sigma += d.sigma_m / n;
        }
        (mean, sq.map(f64::sqrt), sigma, n / frames as f64)
    }

    #[test]
    fn detection_errors_are_unbiased_and_grow_with_height() {
        let (m4, r4, s4, recall4) = statistics(4.0);
        let (m8, r8, s8, recall8) = statistics(8.0);
        for (m, r) in [(m4, r4), (m8, r8)] {
            // Unbiased: |mean| within 5 standard errors (20 000 samples).
            assert!(m.x.abs() < 5.0 * r.x / 140.0 && m.y.abs() < 5.0 * r.y / 140.0);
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
        // Dropouts are the faults' business: the stand-in sees every visible pattern.
        assert_eq!((recall4, recall8), (1.0, 1.0));
    }

    #[test]
    fn a_wrong_pad_height_belief_misplaces_the_detections() {
        let car = car_at(0.0, 0.0);
        let uav = UavState::at_rest(Vec3::new(0.5, 0.0, 6.5));
        let mut right = standin(3);
        let mut wrong = CameraStandIn::new(&CameraSensorConfig::default(), 1.0, 1.2, 3).unwrap();
        let a = right
            .capture(Time::ZERO, &uav, &car)
            .output
            .detection
            .unwrap();
        let b = wrong
            .capture(Time::ZERO, &uav, &car)
            .output
            .detection
            .unwrap();
        assert!((a.p_w.z - 1.5).abs() < 1e-12 && (b.p_w.z - 1.2).abs() < 1e-12);
        // The ray through the pad, followed 0.3 m further down, lands farther out.
        assert!(b.p_w.x.abs() > a.p_w.x.abs() + 0.02, "{a:?} {b:?}");
    }

    #[test]
    fn false_detections_lie_on_the_assumed_plane_where_the_ray_points() {
        let cam = standin(1);
        let frame = FrameOutput {
            t_exposure: Time::from_millis(5),
            detection: None,
            pose: UavState::at_rest(Vec3::new(2.0, 3.0, 6.6)),
        };
        let d = cam.false_detection(&frame, [376.0, 240.0]).unwrap();
        assert!((d.p_w - Vec3::new(2.0, 3.0, 1.5)).norm() < 1e-9, "{d:?}");
        assert_eq!(d.t_capture, Time::from_millis(5));
        // 5 m of range: a 1 m ring spans f / 5 px.
        assert!((d.ring_diameter_px - 233.0 / 5.0).abs() < 0.1, "{d:?}");
        assert_eq!(cam.image_size(), [752, 480]);
    }

    #[test]
    fn same_seed_same_detections() {
        let car = car_at(2.0, 1.0);
        let uav = |k: i64| UavState::at_rest(Vec3::new(0.01 * k as f64, 0.0, 7.0));
        let a = run(&mut standin(11), 2000, uav, &car);
        let b = run(&mut standin(11), 2000, uav, &car);
        let c = run(&mut standin(12), 2000, uav, &car);
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
