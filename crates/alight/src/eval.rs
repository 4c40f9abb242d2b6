//! `alight eval …`: component evaluations against ground truth.

use crate::misses::MissWriter;
use alight_harness::eval_estimation::{
    evaluate_estimation, EstimationReport, VariantReport, HORIZONS_S, VARIANTS,
};
use std::path::Path;
use std::process::ExitCode;

/// `alight eval estimation`.
pub fn estimation(
    scenario: &str,
    seeds: u64,
    seed0: u64,
    altitudes: &[f64],
    json: bool,
) -> ExitCode {
    let scenario = match crate::load_scenario(scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if seeds == 0 || altitudes.is_empty() || altitudes.iter().any(|a| !(2.0..=100.0).contains(a)) {
        eprintln!("error: --seeds must be ≥ 1 and every --altitudes value in [2, 100] m");
        return ExitCode::from(2);
    }
    let report = match evaluate_estimation(&scenario, seeds, seed0, altitudes) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    if json {
        if !crate::json::print_versioned(&report) {
            return ExitCode::FAILURE;
        }
    } else {
        print_tables(&report);
    }
    ExitCode::SUCCESS
}

fn cell(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |x| format!("{x:.3}"))
}

fn print_tables(report: &EstimationReport) {
    println!(
        "alight eval estimation — scenario `{}`, {} seeds per altitude, track prior {}",
        report.scenario,
        report.seeds,
        if report.prior_available {
            "available"
        } else {
            "not available (road unknown)"
        }
    );
    let mut groups: Vec<(String, &std::collections::BTreeMap<String, VariantReport>)> = report
        .by_altitude
        .iter()
        .map(|(a, m)| (format!("{a} m"), m))
        .collect();
    groups.push(("all altitudes".to_string(), &report.variants));
    for (label, variants) in groups {
        println!("\n{label}:");
        let horizons: Vec<String> = HORIZONS_S.iter().map(|h| format!("{h} s")).collect();
        println!(
            "  {:<20} {:>8} {:>8} {:>8}   prediction RMS, turns: {:<27} straights: {}",
            "variant",
            "pos m",
            "speed",
            "heading",
            horizons.join("  "),
            horizons.join("  ")
        );
        for (name, ..) in VARIANTS {
            let Some(v) = variants.get(name) else {
                continue;
            };
            let row = |m: &std::collections::BTreeMap<String, Option<f64>>| {
                HORIZONS_S
                    .iter()
                    .map(|h| format!("{:>5}", cell(m[&h.to_string()])))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            println!(
                "  {:<20} {:>8} {:>8} {:>8}   {:<46} {}",
                name,
                cell(v.position_rms_m),
                cell(v.speed_rms_mps),
                cell(v.heading_rms_rad),
                row(&v.prediction_error_m.turns),
                row(&v.prediction_error_m.straights)
            );
        }
    }
}

/// `alight eval vision`.
pub fn vision(
    frames: u64,
    seed: u64,
    json: bool,
    misses: Option<&Path>,
    camera: Option<&Path>,
    parallel_render: bool,
) -> ExitCode {
    if frames == 0 {
        eprintln!("error: --frames must be ≥ 1");
        return ExitCode::from(2);
    }
    let camera = match crate::camera_file::load_camera(camera) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut writer = match misses {
        Some(dir) => match MissWriter::create(dir, camera.width(), camera.height()) {
            Ok(w) => Some(w),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let result = alight_harness::eval_vision::evaluate_vision_on(
        frames,
        seed,
        &camera,
        parallel_render,
        |rec, image| {
            if let Some(w) = writer.as_mut() {
                w.frame(rec, image);
            }
        },
    );
    if let (Some(w), Some(dir)) = (writer, misses) {
        match w.finish() {
            Ok(n) => eprintln!("{n} missed or wrong frames written to {}", dir.display()),
            Err(e) => eprintln!("warning: {e} (later misses not written)"),
        }
    }
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if json {
        return crate::json::exit_versioned(&report);
    }
    let pct = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |x| format!("{:.1} %", 100.0 * x));
    let num = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |x| format!("{x:.3}"));
    println!(
        "alight eval vision — {} rendered frames, seed {seed}",
        report.frames
    );
    println!(
        "  recall, full view, range 1.5–10 m   {}",
        pct(report.recall_full_view)
    );
    println!(
        "  recall, full view, height 1.5–10 m  {} (any range)",
        pct(report.recall_full_view_by_height)
    );
    println!(
        "  recall, partial view (< 2 m)     {} ({} frames, centre in the image)",
        pct(report.recall_partial_view),
        report.partial_view_frames
    );
    println!(
        "  recall, partial view (< 2 m)     {} ({} frames, centre outside the image)",
        pct(report.recall_partial_view_centre_outside),
        report.partial_view_centre_outside_frames
    );
    println!(
        "  recall, full view, range 1.5–10 m, structure shadow on the pattern  {} ({} frames)",
        pct(report.recall_full_view_structure_shadow),
        report.structure_shadow_frames
    );
    println!(
        "  false positives per 1000 frames  {:.1}",
        report.false_positives_per_1000_frames
    );
    println!(
        "  localization error / range       median {} %, p95 {} %",
        num(report.localization_error_rel.median.map(|x| 100.0 * x)),
        num(report.localization_error_rel.p95.map(|x| 100.0 * x))
    );
    println!(
        "  ring minor axis / truth − 1      median {} %, |·| p95 {} %",
        num(report.ring_minor_axis_error_rel.median.map(|x| 100.0 * x)),
        num(report.ring_minor_axis_error_rel.p95.map(|x| 100.0 * x))
    );
    println!(
        "  detect time                      median {} ms, p99 {} ms (render: median {} ms)",
        num(report.detect_time_ms.median),
        num(report.detect_time_ms.p99),
        num(report.render_time_ms.median)
    );
    let c = &report.centre_error_px;
    println!(
        "  centre error                     median {} px, p95 {} px; per-axis σ ≈ {} + {} · D",
        num(c.median),
        num(c.p95),
        num(c.fit_std_px),
        num(c.fit_per_diameter)
    );
    for b in &c.by_ring_diameter {
        println!(
            "    ring {:>4.0}–{:<5} px  detections {:>5}  per-axis RMS {} px",
            b.from_px,
            if b.to_px > 1e8 {
                "…".to_string()
            } else {
                format!("{:.0}", b.to_px)
            },
            b.detections,
            num(b.rms_per_axis_px)
        );
    }
    for (title, bands) in [
        ("by height above the pad", &report.by_height),
        ("by range from the camera", &report.by_range),
    ] {
        println!("  {title} (whole pattern in view):");
        for b in bands {
            println!(
                "    {:>4.1}–{:<4.1} m  frames {:>5}  recall {:>8}  error/range {}",
                b.from_m,
                b.to_m,
                b.full_view_frames,
                pct(b.recall_full_view),
                num(b.localization_error_rel_median.map(|x| 100.0 * x)).to_string() + " %"
            );
        }
    }
    for (title, classes) in [
        (
            "by the ring's minor axis, px (whole pattern in view, any range)",
            &report.by_minor_axis_px,
        ),
        ("by view (any height)", &report.by_view),
        (
            "cut_centre_in by the ring's minor axis, px",
            &report.cut_centre_in_by_minor_axis_px,
        ),
        (
            "by motion blur, px (whole pattern in view, any range)",
            &report.by_blur_px,
        ),
    ] {
        println!("  {title}:");
        for c in classes {
            println!(
                "    {:<15} frames {:>5}  recall {:>8}",
                c.class,
                c.frames,
                pct(c.recall)
            );
        }
    }
    ExitCode::SUCCESS
}

/// `alight eval tick-cost`.
pub fn tick_cost(scenario: &str, seeds: u64, seed0: u64, json: bool) -> ExitCode {
    let scenario = match crate::load_scenario(scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if seeds == 0 || seeds > 100_000 {
        eprintln!("error: --seeds must be in 1..=100000");
        return ExitCode::from(2);
    }
    let report = match alight_harness::eval_tick::evaluate_tick_cost(&scenario, seeds, seed0) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    if json {
        return crate::json::exit_versioned(&report);
    }
    println!(
        "alight eval tick-cost — scenario `{}`, {} missions, one thread",
        report.scenario, report.seeds
    );
    println!(
        "  {:<22} {:>9} {:>10} {:>10} {:>10} {:>10}",
        "phase", "calls", "median µs", "p99 µs", "p99.9 µs", "max µs"
    );
    let row = |name: &str, c: &alight_harness::eval_tick::CallTimes| {
        println!(
            "  {name:<22} {:>9} {:>10.2} {:>10.2} {:>10.2} {:>10.1}",
            c.calls, c.median_us, c.p99_us, c.p999_us, c.max_us
        );
    };
    if let Some(all) = &report.all {
        row("all", all);
    }
    for phase in alight_mission::Phase::ALL {
        if let Some(c) = report.by_phase.get(phase.name()) {
            row(phase.name(), c);
        }
    }
    ExitCode::SUCCESS
}

/// `alight eval images`.
pub fn images(
    dirs: &[std::path::PathBuf],
    camera: Option<&std::path::Path>,
    focal_px: f64,
    json: bool,
    frames_csv: Option<&Path>,
) -> ExitCode {
    use alight_harness::eval_images::{evaluate_images_on, load_datasets};
    let frames = match load_datasets(dirs) {
        Ok(f) if !f.is_empty() => f,
        Ok(_) => {
            eprintln!("error: no frames in the ground truth");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let camera = match camera {
        Some(_) => match crate::camera_file::load_camera(camera) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
        None => {
            // The first frame that reads gives the size.
            let size = frames
                .iter()
                .find_map(|f| image::image_dimensions(&f.path).ok());
            let Some((w, h)) = size else {
                eprintln!("error: none of the frames can be read");
                return ExitCode::from(2);
            };
            if !(focal_px.is_finite() && focal_px > 0.0) {
                eprintln!("error: --focal-px must be positive");
                return ExitCode::from(2);
            }
            match alight_vision::FisheyeCamera::pinhole_centred(w, h, focal_px) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: the pinhole of --focal-px {focal_px}: {e}");
                    return ExitCode::from(2);
                }
            }
        }
    };
    let config = alight_vision::detector::DetectorConfig::default();
    let mut rows = match frames_csv {
        Some(path) => match csv::Writer::from_path(path) {
            Ok(w) => Some((w, path, None::<String>)),
            Err(e) => {
                eprintln!("error: cannot create {}: {e}", path.display());
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let result = evaluate_images_on(&frames, &camera, &config, |rec| {
        if let Some((w, _, failed @ None)) = rows.as_mut() {
            if let Err(e) = w.serialize(rec) {
                *failed = Some(e.to_string());
            }
        }
    });
    if let Some((mut w, path, failed)) = rows {
        let failed = failed.or_else(|| w.flush().err().map(|e| e.to_string()));
        if let Some(e) = failed {
            eprintln!(
                "warning: {}: {e} (later frames not written)",
                path.display()
            );
        }
    }
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: detector: {e}");
            return ExitCode::from(2);
        }
    };
    if json {
        return crate::json::exit_versioned(&r);
    }
    let pct = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{:.1} %", 100.0 * v));
    let num = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.2}"));
    println!(
        "alight eval images — {} frames ({} with the pattern, {} without, {} unreadable), no height given",
        r.frames, r.positives, r.negatives, r.unreadable
    );
    println!(
        "  recall {} (dataset rule), {} (centre rule); pattern centre in view {} / {}",
        pct(r.recall),
        pct(r.recall_centre_rule),
        pct(r.recall_centre_in_view),
        pct(r.recall_centre_in_view_centre_rule)
    );
    println!(
        "  false positives {} ({} on frames without the pattern, the rest off the pattern); {} on the pattern off its centre; centre error median {} px, p95 {} px",
        r.false_positives,
        r.false_positives_on_negatives,
        r.detections_off_centre,
        num(r.centre_error_px.median),
        num(r.centre_error_px.p95)
    );
    println!(
        "  detector {} ms median, {} ms p99 per frame",
        num(r.detect_time_ms.median),
        num(r.detect_time_ms.p99)
    );
    for (title, classes) in [("minor axis px", &r.by_minor_axis_px), ("view", &r.by_view)] {
        for c in classes {
            println!(
                "  {title:<14} {:<15} {:>5} frames  recall {:>7}  centre rule {:>5}",
                c.class,
                c.frames,
                pct(c.recall),
                c.found_centre_rule
            );
        }
    }
    for e in &r.errors {
        eprintln!("warning: {e}");
    }
    ExitCode::SUCCESS
}

/// `alight eval precision-landing`.
pub fn precision_landing(
    scenario: &str,
    speeds: &[f64],
    seeds: u64,
    seed0: u64,
    json: bool,
) -> ExitCode {
    let scenario = match crate::load_scenario(scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if seeds == 0 || seeds > 10_000 {
        eprintln!("error: --seeds must be in 1..=10000");
        return ExitCode::from(2);
    }
    if speeds.is_empty()
        || speeds
            .iter()
            .any(|v| !v.is_finite() || *v < 0.0 || *v > 200.0)
    {
        eprintln!("error: --speeds must be car speeds in [0, 200] km/h");
        return ExitCode::from(2);
    }
    let report = match alight_harness::eval_precland::evaluate_precision_landing(
        &scenario, speeds, seeds, seed0,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    if json {
        return crate::json::exit_versioned(&report);
    }
    println!(
        "alight eval precision-landing — scenario `{}`, seeds {}..{}, alight sends LANDING_TARGET only",
        report.scenario,
        seed0,
        seed0 + seeds - 1
    );
    println!(
        "  {:<10} {:>9} {:>7} {:>7} {:>8} {:>8} {:>11} {:>14} {:>10}",
        "autopilot",
        "car km/h",
        "trials",
        "landed",
        "crashed",
        "fell off",
        "not landed",
        "switch→td s",
        "error m"
    );
    let opt = |v: Option<f64>, d: usize| v.map_or("—".to_string(), |x| format!("{x:.d$}"));
    for c in &report.cells {
        println!(
            "  {:<10} {:>9.0} {:>7} {:>7} {:>8} {:>8} {:>11} {:>14} {:>10}",
            c.autopilot,
            c.car_speed_kmh,
            c.trials,
            c.landed,
            c.crashed,
            c.fell_off,
            c.not_landed,
            opt(c.median_switch_to_touchdown_s, 2),
            opt(c.median_touchdown_error_m, 3)
        );
    }
    ExitCode::SUCCESS
}

/// The fault scenarios `alight eval uav-estimation` runs by default.
pub const UAV_FAULT_SCENARIOS: &str = "uav-rtk-outage,uav-rtk-float,uav-baro-drift,uav-fc-reset,uav-rangefinder-blocked,uav-vision-height-step";

/// `alight eval uav-estimation`.
pub fn uav_estimation(
    scenario: &str,
    faults: &[String],
    seeds: u64,
    seed0: u64,
    json: bool,
) -> ExitCode {
    let base = match crate::load_scenario(scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut fault_scenarios = Vec::new();
    for name in faults.iter().filter(|n| !n.trim().is_empty()) {
        match crate::load_scenario(name.trim()) {
            Ok(s) => fault_scenarios.push(s),
            Err(code) => return code,
        }
    }
    let all = std::iter::once(&base).chain(&fault_scenarios);
    if let Some(s) = all
        .clone()
        .find(|s| s.task != alight_harness::Task::Mission)
    {
        eprintln!(
            "error: `{}` is a `{}` task; the estimator is evaluated on missions",
            s.name,
            s.task.name()
        );
        return ExitCode::from(2);
    }
    if seeds == 0 || seeds > 100_000 {
        eprintln!("error: --seeds must be in 1..=100000");
        return ExitCode::from(2);
    }
    let report = match alight_harness::eval_uav_estimation::evaluate(
        &base,
        &fault_scenarios,
        seeds,
        seed0,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if json {
        return if crate::json::print_line(&report) {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        };
    }
    use alight_harness::eval_uav_estimation::ErrorStats;
    println!(
        "alight eval uav-estimation — scenario `{}`, {} seeds each, flown on {} (the estimators watch)",
        report.scenario, report.seeds, report.flown_on
    );
    println!(
        "  {:<34} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9}",
        "", "horiz RMS", "horiz max", "vert RMS", "vert max", "above pad", "vel RMS"
    );
    let row = |name: &str, s: &ErrorStats| {
        let pad = s
            .height_above_pad_rms_m
            .map_or("—".to_string(), |v| format!("{v:.3}"));
        println!(
            "  {name:<34} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {pad:>10} {:>9.3}",
            s.horizontal_rms_m,
            s.horizontal_max_m,
            s.vertical_rms_m,
            s.vertical_max_m,
            s.velocity_rms_mps
        );
    };
    row("fused (§7)", &report.fused.all);
    row("naive (flight controller)", &report.naive.all);
    for phase in alight_mission::Phase::ALL {
        if let Some(s) = report.fused.by_phase.get(phase.name()) {
            row(&format!("  fused, {}", phase.name()), s);
        }
    }
    for (name, s) in &report.fused.by_fault {
        row(&format!("fused, {name}"), s);
        if let Some(n) = report.naive.by_fault.get(name) {
            row(&format!("naive, {name}"), n);
        }
    }
    println!(
        "  (m and m/s; \"above pad\": the vertical error in descend, align for landing, land)"
    );
    ExitCode::SUCCESS
}
