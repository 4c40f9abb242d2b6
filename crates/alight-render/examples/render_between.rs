//! Renderer frame time with and without other work between frames (docs/renderer.md, "Work
//! between frames slows the renderer"): one frame like those of `alight eval vision` (equidistant
//! camera, no road, the car 0.3 m off the axis) rendered N times, with between frames either
//! nothing (the caches stay warm, as in the bench), the landing-pattern detector on the frame, or
//! a read of one byte of every 64-byte line of M MB.
//!
//! `cargo run --release -p alight-sim --example render_between -- [--height H] [--tilt DEG]
//! [--frames N] [--parallel] [--between none|detector|sweep:M]` (`--tilt`: the UAV rolled by DEG
//! degrees, so that the camera sees toward the horizon as in the eval's tilted frames).
use alight_msgs::{CarState, Quat, Time, UavState, Vec3};
use alight_render::{RenderConfig, Renderer};
use alight_vision::{CameraMount, Detector, DetectorConfig, FisheyeCamera};
use std::time::Instant;

/// What runs between two frames.
enum Between {
    Nothing,
    Detector,
    Sweep(Vec<u8>),
}

struct Options {
    height: f64,
    tilt_deg: f64,
    frames: usize,
    parallel: bool,
    between: Between,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        height: 8.0,
        tilt_deg: 0.0,
        frames: 300,
        parallel: false,
        between: Between::Nothing,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--height" => o.height = value()?.parse().map_err(|e| format!("--height: {e}"))?,
            "--tilt" => o.tilt_deg = value()?.parse().map_err(|e| format!("--tilt: {e}"))?,
            "--frames" => o.frames = value()?.parse().map_err(|e| format!("--frames: {e}"))?,
            "--parallel" => o.parallel = true,
            "--between" => {
                let v = value()?;
                o.between = match v.as_str() {
                    "none" => Between::Nothing,
                    "detector" => Between::Detector,
                    s => match s.strip_prefix("sweep:").map(str::parse::<usize>) {
                        Some(Ok(mb)) => Between::Sweep(vec![1u8; mb << 20]),
                        _ => return Err(format!("--between: unknown {v:?}")),
                    },
                };
            }
            _ => return Err(format!("unknown argument {a:?}")),
        }
    }
    if o.frames == 0 || o.height.is_nan() || o.height <= 0.0 || !o.tilt_deg.is_finite() {
        return Err("--frames must be ≥ 1, --height > 0 and --tilt finite".into());
    }
    Ok(o)
}

fn run(o: Options) -> Result<(), String> {
    let camera = FisheyeCamera::default();
    let mut renderer = Renderer::new(
        &RenderConfig::default(),
        &camera,
        &CameraMount::default(),
        None,
        1,
    )
    .map_err(|e| e.to_string())?;
    renderer.set_parallel(o.parallel);
    let mut detector = Detector::new(&DetectorConfig::default(), camera.width(), camera.height())
        .map_err(|e| e.to_string())?;
    detector.prepare(&camera).map_err(|e| e.to_string())?;
    let mut uav = UavState::at_rest(Vec3::new(0.0, 0.0, 1.5 + o.height));
    uav.q_wb = Quat::from_axis_angle(&Vec3::z_axis(), 0.7)
        * Quat::from_axis_angle(&Vec3::x_axis(), o.tilt_deg.to_radians());
    let car = CarState {
        p_w: Vec3::new(0.24, 0.18, 1.5),
        heading: 1.0,
        curvature: 0.0,
        speed: 0.0,
        accel: 0.0,
    };
    let mut image = vec![0u8; renderer.width() * renderer.height()];
    let (mut render_s, mut found, mut checksum) = (0.0, 0usize, 0u64);
    for k in 0..o.frames {
        let start = Instant::now();
        renderer
            .render(Time::from_millis(k as i64), &uav, Some(&car), &mut image)
            .map_err(|e| e.to_string())?;
        render_s += start.elapsed().as_secs_f64();
        match &o.between {
            Between::Nothing => {}
            Between::Detector => {
                found += usize::from(detector.detect(&image, Some(o.height), &camera).is_some());
            }
            Between::Sweep(memory) => {
                for line in memory.chunks(64) {
                    checksum = checksum.wrapping_add(u64::from(line[0]));
                }
            }
        }
    }
    std::hint::black_box(checksum);
    println!(
        "{:.3} ms a frame (render only), {} frames, pattern found in {found}",
        render_s * 1e3 / o.frames as f64,
        o.frames,
    );
    Ok(())
}

fn main() {
    if let Err(e) = parse().and_then(run) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
