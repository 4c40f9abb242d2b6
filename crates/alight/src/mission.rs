//! `alight sim` for mission scenarios: one landing trial, a readable summary or JSON, and with
//! `--out` the trajectory log and plots.

use alight_sim::mission::MissionTrial;
use alight_sim::report::MissionReport;
use alight_sim::Scenario;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Run one mission trial and report it.
pub fn sim_mission(scenario: &Scenario, seed: u64, json: bool, out: Option<&Path>) -> ExitCode {
    let start = Instant::now();
    let trial = match MissionTrial::new(scenario, seed, out.is_some()) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    let (mut report, log) = trial.run();
    report.wall_time_s = start.elapsed().as_secs_f64();
    if json {
        if !crate::json::print_line(&report) {
            return ExitCode::FAILURE;
        }
    } else {
        print_summary(&report);
    }
    if let (Some(dir), Some(log)) = (out, log) {
        if let Err(e) = write_outputs(scenario, &log, dir) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

fn write_outputs(
    scenario: &Scenario,
    log: &alight_sim::log::TrialLog,
    dir: &Path,
) -> Result<(), String> {
    let c = &scenario.car;
    let track = alight_sim::track::Track::of_kind(c.track, c.straight_length_m);
    let written =
        crate::output::write_trial_outputs(log, Some(&track), dir).map_err(|e| e.to_string())?;
    for path in written {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

fn print_summary(r: &MissionReport) {
    println!("alight sim — scenario `{}`, seed {}", r.scenario, r.seed);
    let fmt = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "—".to_string(), |x| format!("{x:.2} {unit}"))
    };
    println!("  outcome                {}", r.outcome.name());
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
    println!(
        "  simulated {:.1} s in {:.3} s wall ({:.0}× real time)",
        r.sim_time_s,
        r.wall_time_s,
        r.sim_time_s / r.wall_time_s.max(1e-9)
    );
    println!("  phases:");
    for (phase, seconds) in &r.phases {
        println!("    {phase:<22} {seconds:>7.2} s");
    }
}
