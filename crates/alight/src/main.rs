//! # alight
//!
//! The command line of the alight stack.
//!
//! - `alight sim [--scenario NAME|FILE] [--seed N] [--json] [--out DIR] [--camera SOURCE]` runs
//!   one simulated trial of any scenario and prints a readable summary (or one JSON object).
//!   `--log FILE.mcap` records the trial's flight log.
//! - `alight replay FILE.mcap [--stack F] [--json]` feeds a flight log's inputs into the stack
//!   and checks its outputs bit for bit (exit 0 identical, 1 diverged, 2 unreadable);
//!   `alight log info|plots FILE` shows what a log holds and derives the CSV and plots from it.
//! - `alight config [--scenario S] [--stack]` prints a scenario (default: the mission) with every
//!   key, or the part of it a vehicle's stack needs.
//! - `alight campaign`, `alight eval`, `alight detect`: see their `--help`.
//!
//! Exit codes: 0 success, 2 bad input (a malformed scenario, an unknown key, a value out of range).

mod camera;
mod camera_file;
mod campaign;
mod config;
mod detect;
mod eval;
mod eval_link;
mod fly;
mod json;
mod log_cmd;
mod misses;
mod output;
mod realtime;
mod replay;
mod serve;
mod sim;

use alight_harness::{Scenario, Task};
use clap::{Parser, Subcommand};
use std::process::ExitCode;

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
        /// Write the trajectory log (CSV) and plots (PNG, SVG) of the trial into this directory.
        #[arg(long)]
        out: Option<std::path::PathBuf>,
        /// Where detections come from: `stand-in` (the scenario's default) or `rendered`
        /// (rendered images through the §4 detector).
        #[arg(long, value_name = "SOURCE", value_parser = ["stand-in", "rendered"])]
        camera: Option<String>,
        /// Record the flight log (MCAP: the stack's inputs and outputs, the world's truth, the
        /// scene for a 3-D viewer) into this file.
        #[arg(long, value_name = "FILE.mcap")]
        log: Option<std::path::PathBuf>,
        /// With `--log` and the rendered camera: record its frames (PNG) on `/camera/image`.
        #[arg(long, requires = "log")]
        log_images: bool,
        /// With `--log`: record the car prediction and the MPC horizon every tick (default: when
        /// they change, at most 10 Hz).
        #[arg(long, requires = "log")]
        log_every_tick: bool,
        /// Serve the simulated vehicle over MAVLink here (`udpin:HOST:PORT`, `udpout:HOST:PORT`)
        /// and fly what a companion (`alight fly`) commands, in real time.
        #[arg(long, value_name = "ADDR", requires = "autopilot_as")]
        serve_mavlink: Option<String>,
        /// With `--serve-mavlink`: the autopilot whose rules the vehicle obeys.
        #[arg(long = "as", value_name = "AUTOPILOT", value_parser = ["px4", "ardupilot"])]
        autopilot_as: Option<String>,
        /// With `--serve-mavlink`: serve the camera's detections here (`udpin:HOST:PORT`).
        #[arg(long, value_name = "ADDR", requires = "serve_mavlink")]
        serve_camera: Option<String>,
        /// With `--serve-mavlink`: run the clock this many times real time.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// With `--serve-mavlink`: give up when no companion speaks within this long, s.
        #[arg(long, default_value_t = 60.0)]
        wait_s: f64,
        /// With `--serve-mavlink`: a scripted operator at the ground station: `precision-landing`
        /// arms, takes off, flies ahead of the car by sight and switches to the autopilot's
        /// precision landing (for `alight fly --output landing-target`).
        #[arg(long, value_name = "SCRIPT", value_parser = ["precision-landing"], requires = "serve_mavlink")]
        operator: Option<String>,
        /// With `--serve-mavlink`: MAVLink 2 message signing with this key (32 bytes as 64
        /// hexadecimal characters): frames sent are signed, only frames signed with it accepted.
        #[arg(long, value_name = "HEX", requires = "serve_mavlink")]
        signing_key: Option<String>,
    },
    /// Fly the stack against a flight controller over MAVLink (docs/mavlink.md).
    Fly {
        /// Where the flight controller is: `udpin:HOST:PORT` or `udpout:HOST:PORT`.
        #[arg(long, value_name = "ADDR")]
        connect: String,
        /// Its stack.
        #[arg(long, value_parser = ["px4", "ardupilot"])]
        autopilot: String,
        /// Camera source: `sim:HOST:PORT` (the simulator's `--serve-camera`), `dir:PATH` (frames
        /// with timestamps), `v4l2:/dev/videoN` (with the `v4l2` feature).
        #[arg(long, value_name = "SOURCE")]
        camera: Option<String>,
        /// The stack's configuration: a scenario (its stack tables and arena start).
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Run the clock this many times real time (the simulator's `--speed`).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Stop after this long on the (scaled) clock, s.
        #[arg(long, default_value_t = 900.0)]
        timeout_s: f64,
        /// What alight sends: `attitude` (it flies: attitude targets, arming, modes) or
        /// `landing-target` (LANDING_TARGET only, for the autopilot's own precision landing).
        #[arg(long, default_value = "attitude", value_parser = ["attitude", "landing-target"])]
        output: String,
        /// MAVLink 2 message signing with this key (32 bytes as 64 hexadecimal characters):
        /// frames sent are signed, only frames signed with it accepted.
        #[arg(long, value_name = "HEX")]
        signing_key: Option<String>,
        /// Record the flight log (MCAP: the stack's inputs and outputs every period, the
        /// autopilot's clock) into this file; `alight replay` re-runs it.
        #[arg(long, value_name = "FILE.mcap")]
        log: Option<std::path::PathBuf>,
        /// Print one JSON object instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Feed a flight log's recorded inputs into the stack and check every recorded output bit
    /// for bit (exit 0 identical, 1 diverged, 2 the log cannot be read).
    Replay {
        /// The flight log (`alight sim --log`).
        file: std::path::PathBuf,
        /// Replay into this stack configuration instead of the logged one (`alight config
        /// --stack` prints one; other tables are ignored with a warning) and report where the
        /// outputs diverge.
        #[arg(long, value_name = "FILE")]
        stack: Option<std::path::PathBuf>,
        /// Print one JSON object instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Look into a flight log.
    Log {
        #[command(subcommand)]
        what: LogCommand,
    },
    /// Print a scenario with every key (default: the MBZIRC 2017 mission) as TOML; with
    /// `--stack`, only the stack's configuration (what a vehicle needs, the beliefs resolved).
    Config {
        /// A built-in scenario name or a path to a TOML file.
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Print the stack's configuration only.
        #[arg(long)]
        stack: bool,
    },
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
enum LogCommand {
    /// Channels, message counts, duration and metadata of a flight log.
    Info {
        /// The flight log.
        file: std::path::PathBuf,
        /// Print one JSON object instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// The trajectory CSV and plots of `alight sim --out`, from a flight log.
    Plots {
        /// The flight log.
        file: std::path::PathBuf,
        /// Directory to write into.
        #[arg(long)]
        out: std::path::PathBuf,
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
    /// The UAV state estimator of §7 against the truth, beside the flight controller's odometry
    /// flown as it is, on a mission scenario and fault scenarios.
    UavEstimation {
        /// The baseline mission scenario.
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Fault scenarios (comma-separated; empty for none).
        #[arg(long, value_delimiter = ',', default_value = eval::UAV_FAULT_SCENARIOS)]
        faults: Vec<String>,
        /// Missions per scenario.
        #[arg(long, default_value_t = 20)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed0: u64,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The detector on image datasets with ground truth (a `ground_truth.txt` per sequence, the
    /// public MBZIRC 2017 set's layout), scored by the dataset's rule and a centre rule.
    Images {
        /// Sequence directories, or directories holding them.
        #[arg(required = true)]
        dirs: Vec<std::path::PathBuf>,
        /// Camera calibration (TOML, OpenCV YAML, `mbzirc`) of the images' size; without it a
        /// pinhole of `--focal-px` at the image centre.
        #[arg(long)]
        camera: Option<std::path::PathBuf>,
        /// Focal length of the pinhole used without `--camera`, px.
        #[arg(long, default_value_t = 370.0)]
        focal_px: f64,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Write one CSV row per frame (truth, detection, which rule it passed, and for a miss
        /// the last stage a candidate reached) to this file.
        #[arg(long)]
        frames_csv: Option<std::path::PathBuf>,
    },
    /// A stock precision landing (emulated PX4 AUTO.PRECLAND and ArduCopter LAND with
    /// PLND_ENABLED) fed alight's LANDING_TARGET, in the MAVLink loopback, at each car speed.
    PrecisionLanding {
        /// A mission scenario (its car's speed replaced by each of --speeds).
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Car speeds, km/h (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "0,5,15")]
        speeds: Vec<f64>,
        /// Flights per autopilot and speed.
        #[arg(long, default_value_t = 20)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed0: u64,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The loop's latency over a real link: `sim --serve-mavlink` and `fly` as two processes
    /// over UDP on this machine (ODOMETRY found → attitude target sent), one flight per seed.
    MavlinkLatency {
        /// The autopilot emulated.
        #[arg(long, default_value = "px4", value_parser = ["px4", "ardupilot"])]
        autopilot: String,
        /// Flights (each in real time, or --speed times it).
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed0: u64,
        /// Clock speed of both sides.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The cost of the stack's tick (`Autopilot::update`: estimator, predictor, state machine,
    /// MPC, SO(3)), call by call over whole missions: median, p99, maximum.
    TickCost {
        /// A mission scenario.
        #[arg(long, default_value = "mbzirc2017")]
        scenario: String,
        /// Missions to fly (one after another, one thread).
        #[arg(long, default_value_t = 20)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 1)]
        seed0: u64,
        /// Print one JSON object instead of a table.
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
            log,
            log_images,
            log_every_tick,
            serve_mavlink,
            autopilot_as,
            serve_camera,
            speed,
            wait_s,
            operator,
            signing_key,
        } => {
            if let Some(address) = serve_mavlink.as_deref() {
                let mut scenario = match load_scenario(&scenario) {
                    Ok(s) => s,
                    Err(code) => return code,
                };
                set_camera(&mut scenario, camera.as_deref());
                let args = serve::ServeArgs {
                    address,
                    kind: autopilot_kind(autopilot_as.as_deref()),
                    camera: serve_camera.as_deref(),
                    speed,
                    json,
                    wait_s,
                    operator: operator.is_some(),
                    signing_key: signing_key.as_deref(),
                };
                return serve::serve(&scenario, seed, &args);
            }
            let record = log.as_deref().map(|path| {
                (
                    path,
                    alight_harness::RecordOptions {
                        every_tick: log_every_tick,
                        images: log_images,
                    },
                )
            });
            sim_cli(
                &scenario,
                seed,
                json,
                out.as_deref(),
                camera.as_deref(),
                record,
            )
        }
        Command::Replay { file, stack, json } => replay::run(&file, stack.as_deref(), json),
        Command::Fly {
            connect,
            autopilot,
            camera,
            scenario,
            speed,
            timeout_s,
            output,
            signing_key,
            log,
            json,
        } => {
            let scenario = match load_scenario(&scenario) {
                Ok(s) => s,
                Err(code) => return code,
            };
            let args = fly::FlyArgs {
                connect: &connect,
                kind: autopilot_kind(Some(&autopilot)),
                camera: camera.as_deref(),
                speed,
                timeout_s,
                output: if output == "landing-target" {
                    alight_mission::companion::CompanionOutput::LandingTarget
                } else {
                    alight_mission::companion::CompanionOutput::AttitudeTargets
                },
                signing_key: signing_key.as_deref(),
                log: log.as_deref(),
                json,
            };
            fly::fly(&scenario, &args)
        }
        Command::Log {
            what: LogCommand::Info { file, json },
        } => log_cmd::info(&file, json),
        Command::Log {
            what: LogCommand::Plots { file, out },
        } => log_cmd::plots(&file, &out),
        Command::Campaign(args) => {
            if args.is_merge() {
                return campaign::run_merge_cli(&args);
            }
            let name = args.scenario.as_deref().unwrap_or("mbzirc2017");
            let mut scenario = match load_scenario(name) {
                Ok(s) => s,
                Err(code) => return code,
            };
            set_camera(&mut scenario, args.camera.as_deref());
            if scenario.task != Task::Mission {
                eprintln!(
                    "error: campaigns run mission scenarios; `{}` is a `{}` task (run it with \
                     `alight sim`)",
                    scenario.name,
                    scenario.task.name()
                );
                return ExitCode::from(2);
            }
            let options = alight_harness::TrialOptions::default();
            let logs = match args.log_selection() {
                Ok(l) => l,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            let run = |seed| {
                let record = |seed| {
                    let dir = logs.dir.as_deref()?;
                    Some(dir.join(format!("{}-seed{seed}.mcap", scenario.name)))
                };
                let recorded = |path: &std::path::Path| {
                    alight_harness::run_trial_recorded(
                        &scenario,
                        seed,
                        &options,
                        path,
                        alight_harness::RecordOptions::default(),
                    )
                };
                let result = match (record(seed), logs.records_before(seed)) {
                    (Some(path), true) => recorded(&path),
                    (path, _) => {
                        let r = alight_harness::run_trial(&scenario, seed, &options);
                        // A trial is a pure function of scenario and seed: a failure is run
                        // again with the recorder to log it.
                        match (path, &r) {
                            (Some(path), Ok((report, _)))
                                if logs.records_failures()
                                    && report.outcome != alight_harness::Outcome::Landed =>
                            {
                                recorded(&path)
                            }
                            _ => r,
                        }
                    }
                };
                result.map(|(report, _)| report).map_err(|e| e.to_string())
            };
            // What the results depend on besides the seed: the resolved scenario (after
            // `--camera`), the camera, this version.
            let fingerprint = campaign::Fingerprint::new(
                &scenario.name,
                &scenario.to_toml(),
                scenario.vision.source.name(),
            );
            campaign::run_campaign_cli(&args, &run, &fingerprint)
        }
        Command::Detect(args) => detect::run(&args),
        Command::Config { scenario, stack } => config::print(&scenario, stack),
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
        Command::Eval {
            what:
                EvalCommand::UavEstimation {
                    scenario,
                    faults,
                    seeds,
                    seed0,
                    json,
                },
        } => eval::uav_estimation(&scenario, &faults, seeds, seed0, json),
        Command::Eval {
            what:
                EvalCommand::TickCost {
                    scenario,
                    seeds,
                    seed0,
                    json,
                },
        } => eval::tick_cost(&scenario, seeds, seed0, json),
        Command::Eval {
            what:
                EvalCommand::PrecisionLanding {
                    scenario,
                    speeds,
                    seeds,
                    seed0,
                    json,
                },
        } => eval::precision_landing(&scenario, &speeds, seeds, seed0, json),
        Command::Eval {
            what:
                EvalCommand::Images {
                    dirs,
                    camera,
                    focal_px,
                    json,
                    frames_csv,
                },
        } => eval::images(
            &dirs,
            camera.as_deref(),
            focal_px,
            json,
            frames_csv.as_deref(),
        ),
        Command::Eval {
            what:
                EvalCommand::MavlinkLatency {
                    autopilot,
                    seeds,
                    seed0,
                    speed,
                    json,
                },
        } => eval_link::mavlink_latency(&autopilot, seeds, seed0, speed, json),
    }
}

/// A built-in scenario or a file; the error printed and exit code 2 when it cannot be loaded.
fn load_scenario(name: &str) -> Result<Scenario, ExitCode> {
    Scenario::load(name).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

/// The autopilot a command-line value names (clap has checked it).
fn autopilot_kind(name: Option<&str>) -> alight_mavlink::AutopilotKind {
    match name {
        Some("ardupilot") => alight_mavlink::AutopilotKind::Ardupilot,
        _ => alight_mavlink::AutopilotKind::Px4,
    }
}

/// Apply `--camera SOURCE` to a scenario.
fn set_camera(scenario: &mut Scenario, camera: Option<&str>) {
    use alight_sim::sensors::CameraSource;
    match camera {
        Some("rendered") => scenario.vision.source = CameraSource::Rendered,
        Some("stand-in") => scenario.vision.source = CameraSource::StandIn,
        _ => {}
    }
}

fn sim_cli(
    scenario: &str,
    seed: u64,
    json: bool,
    out: Option<&std::path::Path>,
    camera: Option<&str>,
    record: Option<(&std::path::Path, alight_harness::RecordOptions)>,
) -> ExitCode {
    let mut scenario = match load_scenario(scenario) {
        Ok(s) => s,
        Err(code) => return code,
    };
    set_camera(&mut scenario, camera);
    // One trial: its frames may use both cores (the same images).
    scenario.vision.parallel_render = true;
    sim::sim(&scenario, seed, json, out, record)
}
