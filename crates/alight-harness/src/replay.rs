//! Replay: a flight log's recorded inputs fed back into the stack, its outputs checked bit for
//! bit (`alight replay FILE.mcap`).
//!
//! The pilot is built as the trial built it, from the log's metadata (the resolved scenario for
//! the task and the world's part a pilot needs, e.g. the car's true trajectory for the follow
//! task on truth; the stack's configuration as it flew, or a changed one). Then, tick by tick,
//! the recorded `/alight/input` goes into the stack and what comes out is compared with the
//! recorded `/alight/output`; where the log holds a prediction or a horizon for the tick, those
//! too. From log format 2 on, the input holds §7's raw sensor messages: the state source (the UAV
//! state estimator) runs on them and its state is checked against the one the pilot was given
//! (`uav.*`), and the pilot flies on the replayed state, so a changed estimator's effect shows.
//! Perception is not replayed (the log holds its detections, not always its images).
//!
//! A flight through MAVLink (`alight fly --log`, metadata `source = mavlink`) replays the same
//! way: its periods without an output (before the companion commands) run the state source only.
//!
//! Bit-exact holds for the same binary on the same target; across machines or builds the report
//! says where and by how much the outputs differ.

use crate::scenario::Scenario;
use crate::trial::{setup, Setup};
use crate::TrialError;
use alight_control::mpc::MpcTracker;
use alight_log::messages::{HorizonMsg, InputMsg, OutputRecord, PredictionMsg, V3};
use alight_log::num::same_bits;
use alight_log::{FlightLog, LogError, Topic};
use alight_mission::{
    Phase, Pilot, PilotInputs, PilotOutput, StackConfig, StateSource, UavSensors,
};
use alight_msgs::{FcOdometry, GnssFix, PadDetection, Time, Vec3};
use serde::Serialize;
use std::collections::BTreeMap;

/// Why a log could not be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log could not be read or decoded.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The metadata's scenario or stack does not load.
    #[error("log metadata: {0}")]
    Metadata(String),
    /// The pilot could not be built.
    #[error(transparent)]
    Trial(#[from] TrialError),
}

/// What a replay found (`alight replay --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// Version of the JSON layout.
    pub schema_version: u32,
    /// Ticks replayed (inputs with a recorded output).
    pub ticks: u64,
    /// Every compared output equal bit for bit.
    pub identical: bool,
    /// The log ended early (cut or crashed): the replay covers its complete chunks.
    pub truncated: bool,
    /// Why the log ends early.
    pub truncation: Option<String>,
    /// The first tick whose outputs differ.
    pub first_divergence_tick: Option<u64>,
    /// Largest absolute difference per output field over the replay (0 where identical; a
    /// present/absent mismatch or a NaN against a number counts as infinite).
    pub max_abs_diff: BTreeMap<String, f64>,
    /// Ticks on which each output field differs.
    pub mismatched_ticks: BTreeMap<String, u64>,
    /// Predictions compared.
    pub predictions_compared: u64,
    /// Horizons compared.
    pub horizons_compared: u64,
    /// Whether the stack was the log's (false: a changed stack, `--stack`).
    pub logged_stack: bool,
}

/// The pieces a replay needs from a log's metadata.
pub struct LoggedRun {
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The stack as it flew.
    pub stack: StackConfig,
    /// The seed.
    pub seed: u64,
}

impl LoggedRun {
    /// Read the metadata of `log`.
    pub fn of(log: &FlightLog) -> Result<Self, ReplayError> {
        let scenario = Scenario::from_toml(log.meta("scenario")?, "the log's scenario")
            .map_err(|e| ReplayError::Metadata(e.to_string()))?;
        let stack = StackConfig::from_toml(log.meta("stack")?, "the log's stack")
            .map_err(|e| ReplayError::Metadata(e.to_string()))?;
        let seed = log
            .meta("seed")?
            .parse()
            .map_err(|e| ReplayError::Metadata(format!("seed: {e}")))?;
        Ok(LoggedRun {
            scenario,
            stack,
            seed,
        })
    }
}

/// `None` when `a` and `b` are the same bits, else |a − b| (infinite against a NaN).
fn bit_diff(a: f64, b: f64) -> Option<f64> {
    (!same_bits(a, b)).then(|| {
        let d = (a - b).abs();
        if d.is_nan() {
            f64::INFINITY
        } else {
            d
        }
    })
}

/// The larger of two differences (`None`: none).
fn worse(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// The largest difference between a logged vector and a replayed one.
fn vector_diff(logged: &V3, now: &Vec3) -> Option<f64> {
    (0..3).fold(None, |w, k| worse(w, bit_diff(logged[k].0, now[k])))
}

/// Differences accumulated over the replay.
#[derive(Default)]
struct Diffs {
    max_abs: BTreeMap<String, f64>,
    mismatched: BTreeMap<String, u64>,
    first: Option<u64>,
}

impl Diffs {
    fn field(&mut self, tick: u64, name: &str, diff: Option<f64>) {
        let d = diff.unwrap_or(0.0);
        let slot = self.max_abs.entry(name.to_string()).or_insert(0.0);
        *slot = slot.max(d);
        if diff.is_some() {
            *self.mismatched.entry(name.to_string()).or_insert(0) += 1;
            self.first.get_or_insert(tick);
        }
    }

    fn scalar(&mut self, tick: u64, name: &str, logged: f64, now: f64) {
        self.field(tick, name, bit_diff(logged, now));
    }

    fn vector(&mut self, tick: u64, name: &str, logged: &V3, now: &Vec3) {
        self.field(tick, name, vector_diff(logged, now));
    }

    fn flag(&mut self, tick: u64, name: &str, same: bool) {
        self.field(tick, name, (!same).then_some(f64::INFINITY));
    }
}

fn compare_output(d: &mut Diffs, tick: u64, logged: &OutputRecord, out: &PilotOutput) {
    let c = &logged.command;
    let q = out.command.q_wb.as_ref().coords;
    d.scalar(tick, "command.q_wb.x", c.q_wb.x.0, q.x);
    d.scalar(tick, "command.q_wb.y", c.q_wb.y.0, q.y);
    d.scalar(tick, "command.q_wb.z", c.q_wb.z.0, q.z);
    d.scalar(tick, "command.q_wb.w", c.q_wb.w.0, q.w);
    d.vector(tick, "command.omega_b", &c.omega_b, &out.command.omega_b);
    d.scalar(tick, "command.thrust_n", c.thrust_n.0, out.command.thrust_n);
    d.flag(tick, "motors_on", logged.motors_on == out.motors_on);
    d.flag(
        tick,
        "phase",
        logged.phase.as_deref() == out.phase.map(Phase::name),
    );
    let r = &logged.reference;
    d.vector(tick, "reference.p_w", &r.p_w, &out.reference.p_w);
    d.vector(tick, "reference.v_w", &r.v_w, &out.reference.v_w);
    d.vector(tick, "reference.a_w", &r.a_w, &out.reference.a_w);
    d.vector(tick, "reference.j_w", &r.j_w, &out.reference.j_w);
    d.scalar(
        tick,
        "reference.heading",
        r.heading.0,
        out.reference.heading,
    );
    d.scalar(
        tick,
        "reference.heading_rate",
        r.heading_rate.0,
        out.reference.heading_rate,
    );
    match (&logged.car_estimate, &out.car_estimate) {
        (Some(a), Some(b)) => {
            d.vector(tick, "car_estimate.p_w", &a.p_w, &b.p_w);
            d.scalar(tick, "car_estimate.heading", a.heading.0, b.heading);
            d.scalar(tick, "car_estimate.curvature", a.curvature.0, b.curvature);
            d.scalar(tick, "car_estimate.speed", a.speed.0, b.speed);
            d.scalar(tick, "car_estimate.accel", a.accel.0, b.accel);
        }
        (None, None) => d.flag(tick, "car_estimate.present", true),
        _ => d.flag(tick, "car_estimate.present", false),
    }
    d.flag(tick, "accepted", logged.accepted == out.accepted);
}

fn compare_prediction(d: &mut Diffs, tick: u64, logged: &PredictionMsg, pilot: &dyn Pilot) {
    let points = pilot
        .car_tracker()
        .map(|t| t.prediction().points())
        .unwrap_or(&[]);
    if points.len() != logged.points.len() {
        d.flag(tick, "prediction.len", false);
        return;
    }
    d.flag(tick, "prediction.len", true);
    let (mut worst, mut times) = (None::<f64>, true);
    for (a, b) in logged.points.iter().zip(points) {
        times &= a.t_ns == b.t.as_nanos();
        for (x, y) in [(&a.p_w, &b.p_w), (&a.v_w, &b.v_w), (&a.a_w, &b.a_w)] {
            worst = worse(worst, vector_diff(x, y));
        }
        for (x, y) in [
            (a.heading.0, b.heading),
            (a.curvature.0, b.curvature),
            (a.lateral_sigma_m.0, b.lateral_sigma_m),
        ] {
            worst = worse(worst, bit_diff(x, y));
        }
    }
    d.flag(tick, "prediction.t", times);
    d.field(tick, "prediction.state", worst);
}

fn compare_horizon(d: &mut Diffs, tick: u64, logged: &HorizonMsg, mpc: Option<&MpcTracker>) {
    let Some(mpc) = mpc else {
        d.flag(tick, "horizon.len", logged.points.is_empty());
        return;
    };
    let solution = mpc.last_solution();
    let mut worst = None::<f64>;
    for (k, point) in logged.points.iter().enumerate() {
        for axis in 0..3 {
            let s = solution.predicted_state(axis, k);
            for (x, y) in [
                (point.p_w[axis].0, s[0]),
                (point.v_w[axis].0, s[1]),
                (point.a_w[axis].0, s[2]),
            ] {
                worst = worse(worst, bit_diff(x, y));
            }
        }
    }
    d.field(tick, "horizon.state", worst);
}

/// Replay `log` into the stack it was recorded with, or into `stack` when given.
pub fn replay(log: &FlightLog, stack: Option<&StackConfig>) -> Result<ReplayReport, ReplayError> {
    let run = LoggedRun::of(log)?;
    let flying = stack.unwrap_or(&run.stack);
    let Setup {
        mut pilot, world, ..
    } = setup(&run.scenario, flying, run.stack.pad.height_m, run.seed)?;
    // Logs from format 2 on hold §7's raw sensor messages: the state source (the estimator)
    // is replayed too, and its output checked against the state the pilot was given.
    let with_sensors = log
        .meta("log_format_version")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .is_some_and(|v| v >= 2);
    let mut source = StateSource::new(
        &flying.estimator.uav,
        world.uav_state().p_w,
        flying.pad.height_m,
    );
    // The state source takes the detections of the previous period (as the trial does).
    let mut previous_detections: Vec<PadDetection> = Vec::with_capacity(64);
    let mut previous: Option<PilotOutput> = None;
    let mut odometry: Vec<FcOdometry> = Vec::with_capacity(16);
    let mut fixes: Vec<GnssFix> = Vec::with_capacity(16);
    let inputs: Vec<InputMsg> = log.decode(Topic::Input)?;
    let outputs: Vec<OutputRecord> = log.decode(Topic::Output)?;
    let predictions: BTreeMap<u64, PredictionMsg> = log
        .decode::<PredictionMsg>(Topic::Prediction)?
        .into_iter()
        .map(|p| (p.tick, p))
        .collect();
    let horizons: BTreeMap<u64, HorizonMsg> = log
        .decode::<HorizonMsg>(Topic::Horizon)?
        .into_iter()
        .map(|h| (h.tick, h))
        .collect();
    let outputs: BTreeMap<u64, OutputRecord> = outputs.into_iter().map(|o| (o.tick, o)).collect();
    let mut diffs = Diffs::default();
    let mut detections: Vec<PadDetection> = Vec::with_capacity(64);
    let (mut ticks, mut predictions_compared, mut horizons_compared) = (0u64, 0u64, 0u64);
    // A flight through MAVLink records an output only where the pilot ran (while commanding):
    // its other periods run the state source alone.
    let field = log.meta("source").is_ok_and(|s| s == "mavlink");
    for input in &inputs {
        let logged = outputs.get(&input.tick);
        if logged.is_none() && !field {
            break;
        }
        std::mem::swap(&mut previous_detections, &mut detections);
        detections.clear();
        detections.extend(input.detections.iter().map(|d| d.detection()));
        let logged_state = input.uav.state();
        let t = Time::from_nanos(input.t_ns);
        let range_m = input.range_m.map(|r| r.0);
        let state = if with_sensors {
            odometry.clear();
            odometry.extend(input.odometry.iter().map(|m| m.odometry()));
            fixes.clear();
            fixes.extend(input.fixes.iter().map(|f| f.fix()));
            let sensors = UavSensors {
                odometry: &odometry,
                fixes: &fixes,
                range_m,
                detections: &previous_detections,
            };
            let phase = previous.and_then(|o| o.phase);
            let car = previous.and_then(|o| o.car_estimate);
            // `truth` is the logged state: the `truth` source hands it on unchanged.
            let state = source.update(t, &sensors, phase, car.as_ref(), &logged_state);
            let l = &input.uav;
            diffs.vector(input.tick, "uav.p_w", &l.p_w, &state.p_w);
            diffs.vector(input.tick, "uav.v_w", &l.v_w, &state.v_w);
            let q = state.q_wb.as_ref().coords;
            diffs.scalar(input.tick, "uav.q_wb.x", l.q_wb.x.0, q.x);
            diffs.scalar(input.tick, "uav.q_wb.y", l.q_wb.y.0, q.y);
            diffs.scalar(input.tick, "uav.q_wb.z", l.q_wb.z.0, q.z);
            diffs.scalar(input.tick, "uav.q_wb.w", l.q_wb.w.0, q.w);
            state
        } else {
            logged_state
        };
        let Some(logged) = logged else {
            ticks += 1;
            continue;
        };
        let out = pilot.update(&PilotInputs {
            t,
            uav: &state,
            detections: &detections,
            range_m,
        });
        previous = Some(out);
        compare_output(&mut diffs, input.tick, logged, &out);
        if let Some(p) = predictions.get(&input.tick) {
            compare_prediction(&mut diffs, input.tick, p, pilot.as_ref());
            predictions_compared += 1;
        }
        if let Some(h) = horizons.get(&input.tick) {
            compare_horizon(&mut diffs, input.tick, h, pilot.mpc());
            horizons_compared += 1;
        }
        ticks += 1;
    }
    Ok(ReplayReport {
        schema_version: crate::SCHEMA_VERSION,
        ticks,
        identical: diffs.first.is_none(),
        truncated: log.truncated.is_some(),
        truncation: log.truncated.clone(),
        first_divergence_tick: diffs.first,
        max_abs_diff: diffs.max_abs,
        mismatched_ticks: diffs.mismatched,
        predictions_compared,
        horizons_compared,
        logged_stack: stack.is_none(),
    })
}

/// The trajectory log (`trajectory.csv`'s rows) of a recorded trial, from its `/world/truth`,
/// `/alight/input` and `/alight/output`: the same rows `alight sim --out` writes for the run.
pub fn trajectory_from_log(log: &FlightLog) -> Result<crate::log::TrialLog, ReplayError> {
    use crate::log::{LogRow, TrialLog};
    let run = LoggedRun::of(log)?;
    let inputs: Vec<InputMsg> = log.decode(Topic::Input)?;
    let outputs: BTreeMap<u64, OutputRecord> = log
        .decode::<OutputRecord>(Topic::Output)?
        .into_iter()
        .map(|o| (o.tick, o))
        .collect();
    let truths: BTreeMap<u64, alight_log::messages::TruthMsg> = log
        .decode::<alight_log::messages::TruthMsg>(Topic::Truth)?
        .into_iter()
        .map(|t| (t.tick, t))
        .collect();
    let mission = run.scenario.task == crate::Task::Mission;
    let phase_names: Vec<&'static str> = if mission {
        Phase::ALL.iter().map(|p| p.name()).collect()
    } else {
        vec![run.scenario.task.name()]
    };
    let mut rows = Vec::with_capacity(inputs.len());
    for input in &inputs {
        let (Some(out), Some(truth)) = (outputs.get(&input.tick), truths.get(&input.tick)) else {
            break;
        };
        let uav = truth.uav.state();
        let car = truth.car.state();
        let r = out.reference.reference();
        let phase = out
            .phase
            .as_deref()
            .and_then(|name| Phase::ALL.iter().position(|p| p.name() == name))
            .unwrap_or(0) as u8;
        rows.push(LogRow {
            t_s: Time::from_nanos(input.t_ns).as_secs_f64(),
            uav_p: [uav.p_w.x, uav.p_w.y, uav.p_w.z],
            uav_v: [uav.v_w.x, uav.v_w.y, uav.v_w.z],
            ref_p: [r.p_w.x, r.p_w.y, r.p_w.z],
            car_p: [car.p_w.x, car.p_w.y, car.p_w.z],
            car_heading: car.heading,
            estimate_p: out.car_estimate.map(|e| [e.p_w[0].0, e.p_w[1].0]),
            phase,
            tracking_error_m: (uav.p_w - car.p_w).xy().norm(),
            range_m: input.range_m.map(|r| r.0),
            tilt_deg: uav.tilt_deg(),
        });
    }
    Ok(TrialLog {
        scenario: run.scenario.name.clone(),
        seed: run.seed,
        phase_names,
        rows,
    })
}
