//! # alight
//!
//! The command line of the alight stack.
//!
//! - `alight sim [--scenario NAME|FILE] [--seed N] [--json]` runs one simulated trial and prints a
//!   readable summary (or one JSON object with `--json`).
//! - `alight config` prints the full default scenario as TOML.
//!
//! Exit codes: 0 success, 2 bad input (a malformed scenario, an unknown key, a value out of range).

mod camera_file;
mod campaign;
mod detect;
mod eval;
mod json;
mod misses;
mod mission;
mod output;

use alight_sim::{Scenario, Trial, TrialResult};
use clap::{Parser, Subcommand};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "alight",
    version,
    about = "Find, follow and land on a moving car — simulator and tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one simulated trial.
    Sim {
        /// A built-in scenario name (mbzirc2017, mbzirc2017-wind, mbzirc2017-baseline,
        /// mbzirc2017-gantry, straight-road-50kmh, unknown-road, hover, step, follow, follow-wind, follow-estimated,
        /// spline-road) or a path to a TOML file.
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Seed of the trial's random streams.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object instead of the summary.
        #[arg(long)]
        json: bool,
        /// Write the trajectory log (CSV) and plots (PNG, SVG) of a mission into this directory.
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Where detections come from: `stand-in` (the scenario's default) or `rendered`
        /// (rendered images through the §4 detector).
        #[arg(long, value_name = "SOURCE", value_parser = ["stand-in", "rendered"])]
        camera: Option<String>,
    },
    /// Print the full default configuration (every key with its default) as TOML.
    Config,
    /// Run many seeded mission trials in parallel (resumable, shardable) and summarise; or merge
    /// result files.
    Campaign(campaign::CampaignArgs),
    /// Detect the landing pattern in image files (PNG, JPEG, PGM).
    Detect(detect::DetectArgs),
    /// Evaluate a component against ground truth.
    Eval {
        #[command(subcommand)]
        what: EvalCommand,
    },
}

#[derive(Subcommand)]
enum EvalCommand {
    /// The landing-pattern detector and localizer on rendered frames with ground truth.
    Vision {
        /// Number of frames.
        #[arg(long, default_value_t = 1000)]
        frames: u64,
        /// Seed of the frame generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
        /// Write every missed or wrong frame (PNG) and a `misses.csv` with its diagnosis here.
        #[arg(long, value_name = "DIR")]
        misses: Option<std::path::PathBuf>,
        /// Camera calibration: TOML (`K`, `D`, `image_width`, `image_height`), OpenCV YAML, or
        /// `mbzirc` for the built-in MBZIRC 2017 calibration (default: the equidistant camera).
        #[arg(long, value_name = "FILE")]
        camera: Option<std::path::PathBuf>,
        /// Render each frame on all cores, as `alight sim` does (the same images and detections;
        /// only `render_time_ms` changes).
        #[arg(long)]
        parallel_render: bool,
    },
    /// The car estimator variants (lkf, ukf, ukf+curvature, ukf+curvature+snap): estimate and
    /// prediction errors, following the car at 4 m and 8 m.
    Estimation {
        /// Scenario giving the road, car, camera and estimator settings.
        #[arg(long, default_value = "follow")]
        scenario: String,
        /// Number of seeds per altitude.
        #[arg(long, default_value_t = 10)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed0: u64,
        /// Altitudes to fly, m (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "4,8")]
        altitudes: Vec<f64>,
        /// Print one JSON object instead of tables.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Sim {
            scenario,
            seed,
            json,
            out,
            camera,
        } => sim(&scenario, seed, json, out.as_deref(), camera.as_deref()),
        Command::Campaign(args) => {
            if args.is_merge() {
                return campaign::run_merge_cli(&args);
            }
            let name = args.scenario.as_deref().unwrap_or("mbzirc2017");
            let mut scenario = match Scenario::load(name) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            set_camera(&mut scenario, args.camera.as_deref());
            if scenario.task != alight_sim::Task::Mission {
                eprintln!(
                    "error: campaigns run mission scenarios; `{}` is a `{:?}` task",
                    scenario.name, scenario.task
                );
                return ExitCode::from(2);
            }
            let run =
                |seed| alight_sim::mission::run_mission(&scenario, seed).map_err(|e| e.to_string());
            campaign::run_campaign_cli(&args, &run, &scenario.name)
        }
        Command::Detect(args) => detect::run(&args),
        Command::Config => {
            print!("{}", Scenario::default_toml());
            ExitCode::SUCCESS
        }
        Command::Eval {
            what:
                EvalCommand::Vision {
                    frames,
                    seed,
                    json,
                    misses,
                    camera,
                    parallel_render,
                },
        } => eval::vision(
            frames,
            seed,
            json,
            misses.as_deref(),
            camera.as_deref(),
            parallel_render,
        ),
        Command::Eval {
            what:
                EvalCommand::Estimation {
                    scenario,
                    seeds,
                    seed0,
                    altitudes,
                    json,
                },
        } => eval::estimation(&scenario, seeds, seed0, &altitudes, json),
    }
}

/// Apply `--camera SOURCE` to a scenario.
fn set_camera(scenario: &mut Scenario, camera: Option<&str>) {
    use alight_sim::rendered_camera::CameraSource;
    match camera {
        Some("rendered") => scenario.vision.source = CameraSource::Rendered,
        Some("stand-in") => scenario.vision.source = CameraSource::StandIn,
        _ => {}
    }
}

fn sim(
    scenario: &str,
    seed: u64,
    json: bool,
    out: Option<&std::path::Path>,
    camera: Option<&str>,
) -> ExitCode {
    let mut scenario = match Scenario::load(scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    set_camera(&mut scenario, camera);
    // One trial: its frames may use both cores (the same images).
    scenario.vision.parallel_render = true;
    if scenario.task == alight_sim::Task::Mission {
        return mission::sim_mission(&scenario, seed, json, out);
    }
    if out.is_some() {
        eprintln!(
            "error: --out writes the log of a mission; scenario {} is a `{:?}` task",
            scenario.name, scenario.task
        );
        return ExitCode::from(2);
    }
    let start = Instant::now();
    let result = match Trial::new(&scenario, seed) {
        Ok(trial) => trial.run(),
        Err(e) => {
            eprintln!("error: scenario {}: {e}", scenario.name);
            return ExitCode::from(2);
        }
    };
    let wall_time_s = start.elapsed().as_secs_f64();
    if json {
        if !crate::json::print_line(&SimReport::of(&result, wall_time_s)) {
            return ExitCode::FAILURE;
        }
    } else {
        print_summary(&result, wall_time_s);
    }
    ExitCode::SUCCESS
}

#[derive(serde::Serialize)]
struct SimReport<'a> {
    scenario: &'a str,
    seed: u64,
    sim_time_s: f64,
    wall_time_s: f64,
    metrics: &'a std::collections::BTreeMap<String, Option<f64>>,
}

impl<'a> SimReport<'a> {
    fn of(result: &'a TrialResult, wall_time_s: f64) -> Self {
        SimReport {
            scenario: &result.scenario,
            seed: result.seed,
            sim_time_s: result.sim_time_s,
            wall_time_s,
            metrics: &result.metrics,
        }
    }
}

fn print_summary(result: &TrialResult, wall_time_s: f64) {
    println!(
        "alight sim — scenario `{}`, seed {}",
        result.scenario, result.seed
    );
    println!(
        "  simulated {:.1} s in {:.3} s wall ({:.0}× real time)",
        result.sim_time_s,
        wall_time_s,
        result.sim_time_s / wall_time_s.max(1e-9)
    );
    for (name, value) in &result.metrics {
        match value {
            Some(v) => println!("  {name:<28} {v:>10.4}"),
            None => println!("  {name:<28} {:>10}", "—"),
        }
    }
}
