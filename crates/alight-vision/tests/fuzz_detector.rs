//! Fuzzing the detector (stable Rust, fixed seeds): frames of random size and content built to
//! reach every stage — noise, flat fields, saturation, random rings, ellipses, bars and crosses,
//! ring arcs cut by the border, whole patterns corrupted by noise, stripes and blocks — with any
//! height (none, zero, negative, NaN, huge), through a fisheye and a pinhole camera, and with
//! detector configurations perturbed key by key. Every frame must give a detection, no detection
//! or an error, never a panic; a detection must be finite and inside the frame.
//!
//! A short run is part of the normal test suite; the long run:
//!
//! ```text
//! ALIGHT_FUZZ_CASES=10000 cargo test -p alight-vision --release --test fuzz_detector -- --nocapture
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

use alight_vision::{Camera, Detector, DetectorConfig, FisheyeCamera};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Frames per random test: `ALIGHT_FUZZ_CASES`, or a short run.
fn cases(default: usize) -> usize {
    std::env::var("ALIGHT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// SplitMix64: small, seedable, the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn byte(&mut self) -> u8 {
        (self.next() & 0xff) as u8
    }
}

/// A frame to draw into: background then shapes.
struct Frame {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Frame {
    fn new(w: usize, h: usize, fill: u8) -> Frame {
        Frame {
            w,
            h,
            px: vec![fill; w * h],
        }
    }

    /// Shade every pixel whose centre satisfies `inside` (a closure of image coordinates).
    fn paint(&mut self, shade: u8, inside: impl Fn(f64, f64) -> bool) {
        for v in 0..self.h {
            for u in 0..self.w {
                if inside(u as f64 + 0.5, v as f64 + 0.5) {
                    self.px[v * self.w + u] = shade;
                }
            }
        }
    }

    /// A ring: the band between two concentric ellipses (semi-axes a ≥ b, angle φ), width t.
    fn ring(&mut self, rng: &mut Rng, shade: u8) {
        let (cu, cv) = self.point_near(rng);
        let a = rng.range(2.0, self.w.max(self.h) as f64);
        let b = a * rng.range(0.05, 1.0);
        let t = rng.range(0.05, 0.4);
        let (s, c) = rng.range(0.0, std::f64::consts::PI).sin_cos();
        self.paint(shade, |u, v| {
            let (du, dv) = (u - cu, v - cv);
            let (x, y) = (c * du + s * dv, -s * du + c * dv);
            let r = ((x / a).powi(2) + (y / b).powi(2)).sqrt();
            (1.0 - t..=1.0).contains(&r)
        });
    }

    /// A bar (a rotated rectangle), and with it a second at an angle: a cross or an X.
    fn cross(&mut self, rng: &mut Rng, shade: u8) {
        let (cu, cv) = self.point_near(rng);
        let len = rng.range(1.0, self.w.max(self.h) as f64);
        let width = len * rng.range(0.02, 0.5);
        let phi = rng.range(0.0, std::f64::consts::PI);
        let between = rng.range(0.0, std::f64::consts::PI);
        for angle in [phi, phi + between] {
            let (s, c) = angle.sin_cos();
            self.paint(shade, |u, v| {
                let (du, dv) = (u - cu, v - cv);
                let (x, y) = (c * du + s * dv, -s * du + c * dv);
                x.abs() <= len / 2.0 && y.abs() <= width / 2.0
            });
        }
    }

    /// The whole pattern (white square, black border, ring and X) at a random place, size and
    /// foreshortening, as an affine image of the pad.
    fn pattern(&mut self, rng: &mut Rng) {
        let (cu, cv) = self.point_near(rng);
        let scale = rng.range(2.0, 1.5 * self.w.max(self.h) as f64); // px per 1.5 m side
        let squash = rng.range(0.1, 1.0);
        let (s, c) = rng.range(0.0, std::f64::consts::PI).sin_cos();
        let (white, black) = (rng.range(120.0, 255.0) as u8, rng.range(0.0, 110.0) as u8);
        let to_pad = move |u: f64, v: f64| {
            let (du, dv) = (u - cu, v - cv);
            let (x, y) = (c * du + s * dv, (-s * du + c * dv) / squash);
            (x * 1.5 / scale, y * 1.5 / scale)
        };
        for v in 0..self.h {
            for u in 0..self.w {
                let (x, y) = to_pad(u as f64 + 0.5, v as f64 + 0.5);
                if x.abs() > 0.75 || y.abs() > 0.75 {
                    continue;
                }
                let r = x.hypot(y);
                let (p, q) = ((x + y) / 2f64.sqrt(), (x - y) / 2f64.sqrt());
                let dark = x.abs() > 0.65
                    || y.abs() > 0.65
                    || (0.4..=0.5).contains(&r)
                    || (q.abs() <= 0.05 && p.abs() <= 0.38)
                    || (p.abs() <= 0.05 && q.abs() <= 0.38);
                self.px[v * self.w + u] = if dark { black } else { white };
            }
        }
    }

    /// A point in the frame or a little outside it (shapes cut by the border).
    fn point_near(&self, rng: &mut Rng) -> (f64, f64) {
        let (w, h) = (self.w as f64, self.h as f64);
        (rng.range(-0.3 * w, 1.3 * w), rng.range(-0.3 * h, 1.3 * h))
    }

    /// Corruption over what is drawn: noise, salt and pepper, stripes, blocks, saturation.
    fn corrupt(&mut self, rng: &mut Rng) {
        match rng.below(6) {
            0 => {
                let amp = rng.range(0.0, 120.0);
                for p in &mut self.px {
                    let n = (rng.unit() - 0.5) * amp;
                    *p = (f64::from(*p) + n).clamp(0.0, 255.0) as u8;
                }
            }
            1 => {
                let fraction = rng.range(0.0, 0.5);
                for p in &mut self.px {
                    if rng.unit() < fraction {
                        *p = if rng.unit() < 0.5 { 0 } else { 255 };
                    }
                }
            }
            2 => {
                let period = 1 + rng.below(16);
                let shade = rng.byte();
                for v in (0..self.h).step_by(period) {
                    self.px[v * self.w..(v + 1) * self.w].fill(shade);
                }
            }
            3 => {
                for _ in 0..1 + rng.below(8) {
                    let (bw, bh) = (1 + rng.below(self.w), 1 + rng.below(self.h));
                    let (u0, v0) = (rng.below(self.w), rng.below(self.h));
                    let shade = rng.byte();
                    for v in v0..(v0 + bh).min(self.h) {
                        for u in u0..(u0 + bw).min(self.w) {
                            self.px[v * self.w + u] = shade;
                        }
                    }
                }
            }
            4 => {
                // Overexposure: everything pushed toward 254.
                let gain = rng.range(1.0, 8.0);
                for p in &mut self.px {
                    *p = (f64::from(*p) * gain).min(254.0) as u8;
                }
            }
            _ => {}
        }
    }
}

/// A random frame of `w` × `h`.
fn frame(rng: &mut Rng, w: usize, h: usize) -> Vec<u8> {
    let mut f = Frame::new(w, h, rng.byte());
    match rng.below(4) {
        0 => f.px.iter_mut().for_each(|p| *p = 0), // filled in below by noise, or left flat
        1 => {
            let period = 1 + rng.below(64);
            let (a, b) = (rng.byte(), rng.byte());
            for v in 0..h {
                for u in 0..w {
                    f.px[v * w + u] = if (u / period + v / period) % 2 == 0 {
                        a
                    } else {
                        b
                    };
                }
            }
        }
        2 => {
            for (i, p) in f.px.iter_mut().enumerate() {
                *p = ((i % w) * 255 / w.max(1)) as u8;
            }
        }
        _ => {}
    }
    for _ in 0..rng.below(6) {
        let shade = rng.byte();
        match rng.below(3) {
            0 => f.ring(rng, shade),
            1 => f.cross(rng, shade),
            _ => f.pattern(rng),
        }
    }
    if rng.unit() < 0.7 {
        f.corrupt(rng);
    }
    f.px
}

fn height(rng: &mut Rng) -> Option<f64> {
    match rng.below(8) {
        0 => None,
        1 => Some(0.0),
        2 => Some(-rng.range(0.0, 100.0)),
        3 => Some(f64::NAN),
        4 => Some(f64::INFINITY),
        5 => Some(rng.range(1e3, 1e12)),
        _ => Some(rng.range(0.05, 30.0)),
    }
}

/// Run one frame; panics are caught and reported with the case that made them.
fn check(det: &mut Detector, img: &[u8], h: Option<f64>, cam: &Camera, w: usize, hh: usize) {
    let result = catch_unwind(AssertUnwindSafe(|| det.try_detect(img, h, cam)));
    let Ok(result) = result else {
        panic!("the detector panicked on a {w} x {hh} frame, height {h:?}");
    };
    if let Ok(Some(d)) = result {
        let [u, v] = d.centre_px;
        assert!(
            u.is_finite() && v.is_finite(),
            "a detection with a non-finite centre: {d:?}"
        );
        assert!(
            (-0.5 * w as f64..=1.5 * w as f64).contains(&u)
                && (-0.5 * hh as f64..=1.5 * hh as f64).contains(&v),
            "a detection far outside the {w} x {hh} frame: {d:?}"
        );
    }
}

#[test]
fn random_frames_of_any_size_never_panic() {
    let mut rng = Rng(0x0a11_6417);
    let n = cases(300);
    let fisheye = FisheyeCamera::default();
    for case in 0..n {
        let (w, h) = match rng.below(4) {
            0 => (752, 480),
            1 => (16 + rng.below(48), 16 + rng.below(48)),
            _ => (16 + rng.below(300), 16 + rng.below(300)),
        };
        let Ok(mut det) = Detector::new(&DetectorConfig::default(), w as u32, h as u32) else {
            panic!("case {case}: no detector for {w} x {h}");
        };
        let img = frame(&mut rng, w, h);
        let pinhole = Camera::pinhole_centred(w as u32, h as u32, rng.range(0.3, 3.0) * w as f64)
            .expect("a pinhole of any size");
        for cam in [&fisheye, &pinhole] {
            let hgt = height(&mut rng);
            check(&mut det, &img, hgt, cam, w, h);
        }
    }
}

#[test]
fn perturbed_configurations_never_panic() {
    // Every numeric key of the detector's configuration scaled by a random factor (or set to
    // an edge value); those the detector accepts are run on random frames.
    let base = toml::Value::try_from(DetectorConfig::default()).unwrap();
    let keys: Vec<(Option<String>, String)> = base
        .as_table()
        .unwrap()
        .iter()
        .flat_map(|(k, v)| match v {
            toml::Value::Table(t) => t
                .keys()
                .map(|kk| (Some(k.clone()), kk.clone()))
                .collect::<Vec<_>>(),
            _ => vec![(None, k.clone())],
        })
        .collect();
    let mut rng = Rng(0x00de_7ec7);
    let n = cases(200);
    let (w, h) = (160usize, 120usize);
    let cam = Camera::pinhole_centred(w as u32, h as u32, 120.0).unwrap();
    let mut accepted = 0usize;
    for _ in 0..n {
        let mut value = base.clone();
        for _ in 0..1 + rng.below(3) {
            let (table, key) = &keys[rng.below(keys.len())];
            let root = value.as_table_mut().unwrap();
            let slot = match table {
                Some(t) => root.get_mut(t).and_then(|t| t.as_table_mut()).unwrap(),
                None => root,
            };
            let factor = match rng.below(6) {
                0 => 0.0,
                1 => -1.0,
                2 => 1e6,
                3 => rng.range(0.0, 0.5),
                _ => rng.range(0.5, 4.0),
            };
            let new = match slot.get(key) {
                Some(toml::Value::Float(x)) => toml::Value::Float(x * factor),
                Some(toml::Value::Integer(i)) => {
                    toml::Value::Integer(((*i as f64) * factor).clamp(-1e9, 1e9) as i64)
                }
                Some(other) => other.clone(),
                None => continue,
            };
            slot.insert(key.clone(), new);
        }
        let Ok(config) = value.try_into::<DetectorConfig>() else {
            continue; // a negative count does not parse: that is the TOML layer's error
        };
        let built = catch_unwind(AssertUnwindSafe(|| {
            Detector::new(&config, w as u32, h as u32)
        }));
        let Ok(built) = built else {
            panic!("Detector::new panicked on {config:?}");
        };
        let Ok(mut det) = built else { continue };
        accepted += 1;
        for _ in 0..3 {
            let img = frame(&mut rng, w, h);
            let hgt = height(&mut rng);
            let result = catch_unwind(AssertUnwindSafe(|| det.try_detect(&img, hgt, &cam)));
            assert!(result.is_ok(), "the detector panicked with {config:?}");
        }
    }
    // The perturbations must leave most configurations usable, or the test runs nothing.
    assert!(
        accepted * 4 >= n,
        "only {accepted} of {n} configurations accepted"
    );
}
