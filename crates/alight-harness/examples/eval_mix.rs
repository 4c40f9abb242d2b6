//! Render times of `alight eval vision`'s frames, by kind of frame: with and without
//! distractors and structure shadows, by tilt, by height, without the car. The frames are the
//! eval's own (seed 1), rendered on this thread; the detector runs between them as in the eval.
//!
//!     cargo run --release -p alight-harness --example eval_mix -- [FRAMES]
//!
//! Prints, per group: the number of frames, the median and the mean render time (ms).

use alight_harness::eval_vision::{evaluate_vision_with, FrameRecord};

fn main() {
    let frames: u64 = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 1000,
        Some(Ok(n)) => n,
        Some(Err(e)) => {
            eprintln!("eval_mix: FRAMES must be a whole number: {e}");
            std::process::exit(2);
        }
    };
    let mut records: Vec<FrameRecord> = Vec::new();
    if let Err(e) = evaluate_vision_with(frames, 1, |r, _| {
        let mut r = r.clone();
        r.attempts.clear();
        records.push(r);
    }) {
        eprintln!("eval_mix: {e}");
        std::process::exit(1);
    }
    let group = |name: &str, keep: &dyn Fn(&FrameRecord) -> bool| {
        let mut t: Vec<f64> = records
            .iter()
            .filter(|r| keep(r))
            .map(|r| r.render_ms)
            .collect();
        if t.is_empty() {
            return;
        }
        t.sort_by(f64::total_cmp);
        let mean = t.iter().sum::<f64>() / t.len() as f64;
        println!(
            "{name:<32} {:>5} frames  median {:.3} ms  mean {:.3} ms",
            t.len(),
            t[t.len() / 2],
            mean
        );
    };
    group("all", &|_| true);
    for d in [false, true] {
        for a in [false, true] {
            group(&format!("distractors {d}, arena {a}"), &|r| {
                r.distractors == d && r.arena_shadows == a
            });
        }
    }
    for (lo, hi) in [(0.0, 10.0), (10.0, 20.0), (20.0, 30.0)] {
        group(&format!("tilt {lo}-{hi} deg"), &|r| {
            (lo..hi).contains(&r.tilt_deg)
        });
    }
    for (lo, hi) in [(1.0, 3.0), (3.0, 6.0), (6.0, 9.0), (9.0, 12.0)] {
        group(&format!("height {lo}-{hi} m"), &|r| {
            (lo..hi).contains(&r.height_m)
        });
    }
    group("no car", &|r| r.range_m.is_nan());
}
