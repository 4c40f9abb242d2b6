//! `alight log info FILE` and `alight log plots FILE --out DIR`: what a flight log holds, and
//! the CSV and plots of `alight sim --out` derived from it.

use alight_harness::replay::{trajectory_from_log, LoggedRun};
use alight_log::FlightLog;
use serde::Serialize;
use std::path::Path;
use std::process::ExitCode;

fn open(file: &Path) -> Result<FlightLog, ExitCode> {
    FlightLog::open(file).map_err(|e| {
        eprintln!("error: {}: {e}", file.display());
        ExitCode::from(2)
    })
}

#[derive(Serialize)]
struct ChannelRow<'a> {
    topic: &'a str,
    schema: &'a str,
    encoding: &'a str,
    messages: u64,
    rate_hz: Option<f64>,
}

#[derive(Serialize)]
struct Info<'a> {
    schema_version: u32,
    file: String,
    bytes: u64,
    chunks: u64,
    truncated: bool,
    truncation: Option<&'a str>,
    duration_s: f64,
    messages: usize,
    metadata: std::collections::BTreeMap<&'a str, &'a str>,
    channels: Vec<ChannelRow<'a>>,
}

/// `alight log info`.
pub fn info(file: &Path, json: bool) -> ExitCode {
    let log = match open(file) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let duration_s = log.span_ns().map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9);
    let channels: Vec<ChannelRow> = log
        .channels
        .values()
        .map(|c| ChannelRow {
            topic: &c.topic,
            schema: &c.schema_name,
            encoding: &c.message_encoding,
            messages: c.messages,
            rate_hz: c.span_ns.and_then(|(a, b)| {
                (b > a && c.messages > 1).then(|| (c.messages - 1) as f64 / ((b - a) as f64 * 1e-9))
            }),
        })
        .collect();
    // The long entries (the scenario and stack TOML) are shown by `alight log info --json`.
    let metadata = log
        .metadata
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let info = Info {
        schema_version: alight_harness::SCHEMA_VERSION,
        file: file.display().to_string(),
        bytes: log.bytes,
        chunks: log.chunks,
        truncated: log.truncated.is_some(),
        truncation: log.truncated.as_deref(),
        duration_s,
        messages: log.messages.len(),
        metadata,
        channels,
    };
    if json {
        return if crate::json::print_line(&info) {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        };
    }
    println!("{}", info.file);
    println!(
        "  {} bytes, {} chunks, {} messages over {:.2} s{}",
        info.bytes,
        info.chunks,
        info.messages,
        info.duration_s,
        info.truncation
            .map(|t| format!("; truncated: {t}"))
            .unwrap_or_default()
    );
    for (k, v) in &info.metadata {
        if !v.contains('\n') {
            println!("  {k:<20} {v}");
        } else {
            println!("  {k:<20} ({} lines of TOML)", v.lines().count());
        }
    }
    println!(
        "  {:<22} {:<26} {:>9} {:>9}",
        "topic", "schema", "messages", "rate Hz"
    );
    for c in &info.channels {
        let rate = c.rate_hz.map_or("—".to_string(), |r| format!("{r:.1}"));
        println!(
            "  {:<22} {:<26} {:>9} {:>9}",
            c.topic, c.schema, c.messages, rate
        );
    }
    ExitCode::SUCCESS
}

/// `alight log plots`.
pub fn plots(file: &Path, out: &Path) -> ExitCode {
    let log = match open(file) {
        Ok(l) => l,
        Err(code) => return code,
    };
    if let Some(t) = &log.truncated {
        eprintln!(
            "warning: {}: truncated ({t}); plotting its complete chunks",
            file.display()
        );
    }
    let (trajectory, run) =
        match trajectory_from_log(&log).and_then(|t| Ok((t, LoggedRun::of(&log)?))) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("error: {}: {e}", file.display());
                return ExitCode::from(2);
            }
        };
    let track = run.scenario.world().track();
    match crate::output::write_trial_outputs(&trajectory, Some(&track), out) {
        Ok(written) => {
            for path in written {
                eprintln!("wrote {}", path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
