//! `alight sim`: one trial of any scenario — a readable summary or one JSON object, and with
//! `--out` the trajectory log and plots.

use alight_harness::report::TrialReport;
use alight_harness::{run_trial, run_trial_recorded, RecordOptions, Scenario, TrialOptions};
use std::path::Path;
use std::process::ExitCode;

/// Run one trial and report it; with `record`, write its flight log.
pub fn sim(
    scenario: &Scenario,
    seed: u64,
    json: bool,
    out: Option<&Path>,
    record: Option<(&Path, RecordOptions)>,
) -> ExitCode {
    let options = TrialOptions {
        log: out.is_some(),
        ..TrialOptions::default()
    };
    let result = match record {
        None => run_trial(scenario, seed, &options),
        Some((path, record)) => run_trial_recorded(scenario, seed, &options, path, record),
    };
    let (report, log) = match result {
        Ok(r) => r,
        Err(alight_harness::TrialError::Log(e)) => {
            eprintln!("error: flight log: {e}");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    if let Some((path, _)) = record {
        eprintln!("wrote {}", path.display());
    }
    if json {
        if !crate::json::print_line(&report) {
            return ExitCode::FAILURE;
        }
    } else {
        print_summary(&report);
    }
    if let (Some(dir), Some(log)) = (out, log) {
        let track = scenario.world().track();
        match crate::output::write_trial_outputs(&log, Some(&track), dir) {
            Ok(written) => {
                for path in written {
                    eprintln!("wrote {}", path.display());
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

fn print_summary(r: &TrialReport) {
    println!(
        "alight sim — scenario `{}` ({}), seed {}, camera {}, UAV state {}",
        r.scenario, r.task, r.seed, r.camera, r.uav_state_source
    );
    let fmt = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "—".to_string(), |x| format!("{x:.2} {unit}"))
    };
    println!("  outcome                {}", r.outcome.name());
    if r.task == "mission" {
        println!("  landing time           {}", fmt(r.landing_time_s, "s"));
        println!(
            "  oracle lower bound     {}",
            fmt(r.oracle_landing_time_s, "s")
        );
        println!("  touchdown error        {}", fmt(r.touchdown_error_m, "m"));
        println!(
            "  touchdown rel. speed   {}",
            fmt(r.touchdown_relative_speed_mps, "m/s")
        );
    }
    if let Some(f) = &r.fall {
        let broke: Vec<&str> = [
            (f.off_pad, "off the pad"),
            (f.too_fast_across, "too fast across"),
            (f.too_fast_down, "too fast down"),
            (f.too_tilted, "too tilted"),
        ]
        .iter()
        .filter(|(b, _)| *b)
        .map(|(_, s)| *s)
        .collect();
        println!(
            "  fell off               {} (error {:.2} m, across {:.2} m/s, down {:.2} m/s, tilt {:.1}°)",
            broke.join(", "),
            f.error_m,
            f.horizontal_speed_mps,
            f.descent_speed_mps,
            f.tilt_deg
        );
    }
    for (key, value) in &r.belief_overrides {
        println!("  belief override        {key} = {value}");
    }
    println!(
        "  simulated {:.1} s in {:.3} s wall ({:.0}× real time)",
        r.sim_time_s,
        r.wall_time_s,
        r.sim_time_s / r.wall_time_s.max(1e-9)
    );
    if !r.phase_sequence.is_empty() {
        println!("  phases, in order:");
        for p in &r.phase_sequence {
            println!(
                "    {:<22} {:>7.2} s  (from {:.2} s)",
                p.phase, p.duration_s, p.start_s
            );
        }
    }
    let task_metrics: Vec<_> = r.metrics.iter().collect();
    if !task_metrics.is_empty() {
        println!("  metrics:");
        for (name, value) in task_metrics {
            match value {
                Some(v) => println!("    {name:<28} {v:>10.4}"),
                None => println!("    {name:<28} {:>10}", "—"),
            }
        }
    }
}
