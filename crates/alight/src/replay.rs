//! `alight replay FILE.mcap [--stack F] [--json]`: feed a flight log's recorded inputs into the
//! stack and check its recorded outputs bit for bit.
//!
//! Exit codes: 0 identical, 1 the outputs diverge, 2 the log (or the stack file) cannot be read.

use alight_harness::replay::{replay, ReplayReport};
use alight_log::FlightLog;
use alight_mission::StackConfig;
use std::path::Path;
use std::process::ExitCode;

/// The top-level tables of a stack configuration (`alight config --stack`).
const STACK_TABLES: [&str; 9] = [
    "mission",
    "mpc",
    "controller",
    "estimator",
    "camera",
    "vision",
    "pad",
    "airframe",
    "road",
];

/// Read a changed stack from `path`: its stack tables; any other table (a world's or a trial's)
/// is ignored with a warning.
pub fn read_stack(path: &Path) -> Result<StackConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e| format!("stack configuration {}: {e}", path.display()))?;
    let ignored: Vec<String> = table
        .keys()
        .filter(|k| !STACK_TABLES.contains(&k.as_str()))
        .cloned()
        .collect();
    if !ignored.is_empty() {
        eprintln!(
            "warning: {}: replay ignores what is not the stack's: {}",
            path.display(),
            ignored.join(", ")
        );
        for k in &ignored {
            table.remove(k);
        }
    }
    let text = toml::to_string(&table).map_err(|e| e.to_string())?;
    StackConfig::from_toml(&text, &path.display().to_string()).map_err(|e| e.to_string())
}

/// Run `alight replay`.
pub fn run(file: &Path, stack: Option<&Path>, json: bool) -> ExitCode {
    let log = match FlightLog::open(file) {
        Ok(log) => log,
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let stack = match stack.map(read_stack).transpose() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let report = match replay(&log, stack.as_ref()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    if json {
        if !crate::json::print_line(&report) {
            return ExitCode::FAILURE;
        }
    } else {
        print_summary(file, &report);
    }
    if report.identical {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn print_summary(file: &Path, r: &ReplayReport) {
    let which = if r.logged_stack {
        "the logged stack"
    } else {
        "the changed stack"
    };
    if let Some(why) = &r.truncation {
        println!(
            "{}: the log is truncated ({why}); replaying its complete chunks",
            file.display()
        );
    }
    if r.identical {
        println!(
            "{}: identical over {} ticks ({which}; {} predictions and {} horizons compared)",
            file.display(),
            r.ticks,
            r.predictions_compared,
            r.horizons_compared
        );
        return;
    }
    let first = r.first_divergence_tick.unwrap_or(0);
    println!(
        "{}: diverges at tick {first} (t = {:.2} s) over {} ticks ({which})",
        file.display(),
        first as f64 * 0.01,
        r.ticks
    );
    println!("  {:<28} {:>10} {:>14}", "output", "ticks", "max |diff|");
    for (name, n) in &r.mismatched_ticks {
        let d = r.max_abs_diff.get(name).copied().unwrap_or(0.0);
        println!("  {name:<28} {n:>10} {d:>14.6e}");
    }
}
