//! Faults injected into any detection stream, as smoltcp's fault injector wraps any device: the
//! same scenario keys act on the stand-in, on rendered images through the stack's perception, and
//! on a real camera.
//!
//! For each frame a [`DetectionSource`] yields (in exposure order), [`DetectionFaults::poll`]
//! draws, in this fixed order from its own random stream:
//! 1. **Bursts.** A two-state (Gilbert) channel: in the good state a burst starts with probability
//!    `dropout_burst_per_min / 60 / rate_hz` per frame; in a burst every frame is lost, and the
//!    burst ends with probability `1 / (dropout_burst_mean_s · rate_hz)` per frame (geometric
//!    lengths with that mean).
//! 2. **Dropout.** Outside bursts, the frame's detection is lost with `dropout_probability`.
//! 3. **Latency.** L ~ U[`latency_min_s`, `latency_max_s`]: the frame's detections arrive at
//!    max(t_exposure + L, the previous arrival), so that they arrive in exposure order, never
//!    before they are available, and keep their exposure times.
//! 4. **False positive.** With `false_positive_rate`, one false detection in that frame, at a
//!    uniformly random pixel whose ray meets the pad's plane (up to 64 draws), placed by the
//!    source's own localizer ([`DetectionSource::false_detection`]).
//!
//! 5. **Ring confusion** (scripted, no draw). A frame exposed inside the `ring_confusion_s`
//!    window has its ring measured `ring_confusion_scale` times its size (the detector took an
//!    inner ring for the outer one): the ring diameter and the vision height it gives
//!    (÷ scale) are wrong, the position not; a §7 estimator that trusted it would step its height.
//!
//! Detections wait in a fixed ring of [`QUEUE_CAPACITY`]; when it is full the oldest is dropped
//! and counted. No allocation after [`DetectionFaults::new`].

use super::camera::DetectionSource;
use crate::rng::{stream, Stream};
use alight_msgs::{PadDetection, Time, Vec3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Detections that can wait for their arrival time.
pub const QUEUE_CAPACITY: usize = 16;
/// Draws of a false positive's pixel before giving up for that frame.
const FALSE_POSITIVE_TRIES: usize = 64;

/// The faults (the fault keys of `[camera]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultConfig {
    /// Frame rate, Hz (the burst probabilities are per frame).
    pub rate_hz: f64,
    /// Smallest latency, s.
    pub latency_min_s: f64,
    /// Largest latency, s.
    pub latency_max_s: f64,
    /// Probability of losing a frame's detection outside bursts.
    pub dropout_probability: f64,
    /// Bursts per minute.
    pub dropout_burst_per_min: f64,
    /// Mean burst length, s.
    pub dropout_burst_mean_s: f64,
    /// Fraction of frames with a false detection.
    pub false_positive_rate: f64,
    /// Frames exposed in `[start_s, end_s]` have their ring mis-measured (module docs, 5).
    pub ring_confusion_s: [f64; 2],
    /// … by this factor of its diameter.
    pub ring_confusion_scale: f64,
}

impl FaultConfig {
    /// No faults at all: every detection arrives at its exposure time.
    pub fn none(rate_hz: f64) -> Self {
        FaultConfig {
            rate_hz,
            latency_min_s: 0.0,
            latency_max_s: 0.0,
            dropout_probability: 0.0,
            dropout_burst_per_min: 0.0,
            dropout_burst_mean_s: 1.0,
            false_positive_rate: 0.0,
            ring_confusion_s: [0.0, 0.0],
            ring_confusion_scale: 1.0,
        }
    }
}

/// A detection handed to the stack, with what only an evaluation may know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// What the stack gets.
    pub detection: PadDetection,
    /// When it arrived.
    pub available_at: Time,
    /// Ground truth: an injected false positive.
    pub is_false_positive: bool,
}

/// What the faults did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Frames seen.
    pub frames: u64,
    /// Detections lost to dropouts (bursts included).
    pub dropped: u64,
    /// Frames lost inside bursts.
    pub in_bursts: u64,
    /// Bursts started.
    pub bursts: u64,
    /// False positives injected.
    pub false_positives: u64,
    /// Detections discarded because the queue was full.
    pub overflow: u64,
}

/// The fault injector (module docs).
#[derive(Debug, Clone)]
pub struct DetectionFaults {
    config: FaultConfig,
    rng: ChaCha8Rng,
    burst_start: f64,
    burst_end: f64,
    in_burst: bool,
    queue: [Option<Arrival>; QUEUE_CAPACITY],
    head: usize,
    len: usize,
    last_available: Time,
    stats: FaultStats,
}

impl DetectionFaults {
    /// Faults for the trial `seed` (its own random stream).
    pub fn new(config: &FaultConfig, seed: u64) -> Self {
        let rate = config.rate_hz.max(1e-9);
        DetectionFaults {
            config: *config,
            rng: stream(seed, Stream::CameraFaults),
            burst_start: (config.dropout_burst_per_min / 60.0 / rate).clamp(0.0, 1.0),
            burst_end: (1.0 / (config.dropout_burst_mean_s * rate)).clamp(0.0, 1.0),
            in_burst: false,
            queue: [None; QUEUE_CAPACITY],
            head: 0,
            len: 0,
            last_available: Time(i64::MIN),
            stats: FaultStats::default(),
        }
    }

    /// What the faults did so far.
    pub fn stats(&self) -> &FaultStats {
        &self.stats
    }

    /// Detections waiting for their arrival.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// The next detection arrived by `now`, after taking every frame `source` has processed by
    /// then.
    pub fn poll<S: DetectionSource + ?Sized>(
        &mut self,
        source: &mut S,
        now: Time,
    ) -> Option<Arrival> {
        while let Some(frame) = source.next_frame(now) {
            self.frame(source, &frame);
        }
        let head = self.queue[self.head]?;
        if self.len == 0 || head.available_at > now {
            return None;
        }
        self.queue[self.head] = None;
        self.head = (self.head + 1) % QUEUE_CAPACITY;
        self.len -= 1;
        Some(head)
    }

    fn frame<S: DetectionSource + ?Sized>(
        &mut self,
        source: &S,
        frame: &super::camera::FrameOutput,
    ) {
        let c = self.config;
        self.stats.frames += 1;
        // Fixed draw order (module docs).
        let burst_draw: f64 = self.rng.random();
        let drop_draw: f64 = self.rng.random();
        let latency_draw: f64 = self.rng.random();
        let fp_draw: f64 = self.rng.random();
        if self.in_burst {
            self.in_burst = burst_draw >= self.burst_end;
        } else if burst_draw < self.burst_start {
            self.in_burst = true;
            self.stats.bursts += 1;
        }
        let latency = c.latency_min_s + latency_draw * (c.latency_max_s - c.latency_min_s);
        let available_at =
            (frame.t_exposure + Time::from_secs_f64(latency)).max(self.last_available);
        let mut queued = false;
        let [from, to] = c.ring_confusion_s;
        let confused = (from..to).contains(&frame.t_exposure.as_secs_f64());
        if let Some(mut d) = frame.detection {
            if confused {
                let scale = c.ring_confusion_scale;
                d.ring_diameter_px *= scale;
                d.height_above_pad_m = d.height_above_pad_m.map(|h| h / scale);
            }
            if self.in_burst {
                self.stats.dropped += 1;
                self.stats.in_bursts += 1;
            } else if drop_draw < c.dropout_probability {
                self.stats.dropped += 1;
            } else {
                self.push(d, available_at, false);
                queued = true;
            }
        } else if self.in_burst {
            self.stats.in_bursts += 1;
        }
        if fp_draw < c.false_positive_rate {
            let [w, h] = source.image_size();
            let (w, h) = (f64::from(w.max(1) - 1), f64::from(h.max(1) - 1));
            for _ in 0..FALSE_POSITIVE_TRIES {
                let pixel = [self.rng.random::<f64>() * w, self.rng.random::<f64>() * h];
                if let Some(d) = source.false_detection(frame, pixel) {
                    self.stats.false_positives += 1;
                    self.push(d, available_at, true);
                    queued = true;
                    break;
                }
            }
        }
        if queued {
            self.last_available = available_at;
        }
    }

    fn push(&mut self, detection: PadDetection, available_at: Time, fp: bool) {
        if self.len == QUEUE_CAPACITY {
            self.head = (self.head + 1) % QUEUE_CAPACITY;
            self.len -= 1;
            self.stats.overflow += 1;
        }
        let tail = (self.head + self.len) % QUEUE_CAPACITY;
        self.queue[tail] = Some(Arrival {
            detection,
            available_at,
            is_false_positive: fp,
        });
        self.len += 1;
    }
}

/// A detection at `p_w` of a frame exposed at `t` (tests and fakes).
pub fn detection_at(t: Time, p_w: Vec3) -> PadDetection {
    PadDetection {
        t_capture: t,
        p_w,
        pixel: [0.0; 2],
        ring_diameter_px: 50.0,
        sigma_m: 0.05,
        height_above_pad_m: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::camera::FrameOutput;
    use alight_msgs::UavState;

    /// A source with a detection in every frame at 30 Hz, processed the moment it is exposed.
    struct Every {
        next: i64,
        period: Time,
    }

    impl DetectionSource for Every {
        fn next_frame(&mut self, now: Time) -> Option<FrameOutput> {
            let t = Time(self.next * self.period.as_nanos());
            (t <= now).then(|| {
                self.next += 1;
                FrameOutput {
                    t_exposure: t,
                    detection: Some(PadDetection {
                        height_above_pad_m: Some(3.5),
                        ..detection_at(t, Vec3::new(1.0, 2.0, 1.5))
                    }),
                    pose: UavState::at_rest(Vec3::new(0.0, 0.0, 5.0)),
                }
            })
        }
        fn false_detection(&self, frame: &FrameOutput, pixel: [f64; 2]) -> Option<PadDetection> {
            // Half of the image "misses the plane".
            (pixel[1] > 240.0).then(|| detection_at(frame.t_exposure, Vec3::new(-9.0, 0.0, 1.5)))
        }
        fn image_size(&self) -> [u32; 2] {
            [752, 480]
        }
    }

    fn config() -> FaultConfig {
        FaultConfig {
            rate_hz: 30.0,
            latency_min_s: 0.03,
            latency_max_s: 0.06,
            dropout_probability: 0.05,
            dropout_burst_per_min: 0.0,
            dropout_burst_mean_s: 0.5,
            false_positive_rate: 0.01,
            ..FaultConfig::none(30.0)
        }
    }

    #[test]
    fn ring_confusion_mis_sizes_the_ring_inside_its_window_only() {
        let c = FaultConfig {
            ring_confusion_s: [1.0, 2.0],
            ring_confusion_scale: 0.5,
            ..FaultConfig::none(30.0)
        };
        let (arrived, _) = run(&c, 1, 3);
        assert!(!arrived.is_empty());
        for (_, a) in &arrived {
            let d = a.detection;
            let inside = (1.0..2.0).contains(&d.t_capture.as_secs_f64());
            let expect = if inside { 25.0 } else { 50.0 };
            assert_eq!(d.ring_diameter_px, expect, "{d:?}");
            assert_eq!(d.height_above_pad_m, Some(if inside { 7.0 } else { 3.5 }));
        }
    }

    /// Poll every millisecond for `seconds`; everything that arrived, with its arrival time.
    fn run(c: &FaultConfig, seed: u64, seconds: i64) -> (Vec<(Time, Arrival)>, FaultStats) {
        let mut faults = DetectionFaults::new(c, seed);
        let mut source = Every {
            next: 0,
            period: Time::period_of_hz(c.rate_hz),
        };
        let mut out = Vec::new();
        for ms in 0..seconds * 1000 {
            let now = Time::from_millis(ms);
            while let Some(a) = faults.poll(&mut source, now) {
                out.push((now, a));
            }
        }
        (out, *faults.stats())
    }

    #[test]
    fn latency_is_bounded_and_order_is_kept() {
        let (out, stats) = run(&config(), 3, 60);
        assert_eq!(stats.overflow, 0);
        for (now, a) in &out {
            let latency = a.available_at - a.detection.t_capture;
            assert!(latency >= Time::from_millis(30) && latency <= Time::from_millis(60));
            assert!(a.available_at <= *now && *now - a.available_at < Time::from_millis(1));
        }
        for w in out.windows(2) {
            assert!(w[0].1.detection.t_capture <= w[1].1.detection.t_capture);
            assert!(w[0].1.available_at <= w[1].1.available_at);
        }
    }

    #[test]
    fn dropout_and_false_positive_rates_match_the_configuration() {
        let (out, stats) = run(&config(), 5, 3000);
        let frames = stats.frames as f64;
        assert!(frames > 89_000.0);
        let fp = out.iter().filter(|(_, a)| a.is_false_positive).count() as f64;
        let true_ones = out.len() as f64 - fp;
        // 4 standard errors.
        assert!((true_ones / frames - 0.95).abs() < 4.0 * (0.05 * 0.95 / frames).sqrt());
        assert!(
            (fp / frames - 0.01).abs() < 4.0 * (0.01 * 0.99 / frames).sqrt(),
            "{fp}"
        );
        assert!(out
            .iter()
            .filter(|(_, a)| a.is_false_positive)
            .all(|(_, a)| a.detection.p_w.x == -9.0));
    }

    #[test]
    fn bursts_have_the_configured_rate_and_length() {
        let c = FaultConfig {
            dropout_probability: 0.0,
            false_positive_rate: 0.0,
            dropout_burst_per_min: 6.0,
            dropout_burst_mean_s: 0.5,
            ..config()
        };
        let (out, stats) = run(&c, 7, 3000);
        // 6 per minute over the 47.5 of the 50 minutes spent outside bursts: ≈ 285.
        let bursts = stats.bursts as f64;
        assert!((bursts - 285.0).abs() < 4.0 * 285f64.sqrt(), "{stats:?}");
        let mean_len_s = stats.in_bursts as f64 / bursts / 30.0;
        assert!((mean_len_s - 0.5).abs() < 0.08, "{mean_len_s} s");
        // Lost frames come in runs: the longest gap between arrivals is a burst, not a frame.
        let longest = out
            .windows(2)
            .map(|w| w[1].1.detection.t_capture - w[0].1.detection.t_capture)
            .max()
            .unwrap_or(Time::ZERO);
        assert!(longest > Time::from_millis(1000), "{longest:?}");
        assert_eq!(stats.dropped, stats.in_bursts);
    }

    #[test]
    fn no_faults_pass_everything_at_its_exposure() {
        let (out, stats) = run(&FaultConfig::none(30.0), 1, 10);
        assert_eq!(out.len() as u64, stats.frames);
        assert!(out
            .iter()
            .all(|(_, a)| a.available_at == a.detection.t_capture));
    }

    #[test]
    fn same_seed_same_stream() {
        let a = run(&config(), 11, 20).0;
        let b = run(&config(), 11, 20).0;
        let c = run(&config(), 12, 20).0;
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
