//! Recording a trial into a flight log (`alight sim --log FILE.mcap`): every control period the
//! stack's inputs and outputs and the world's truth, the car prediction and the MPC's horizon
//! when they change (at most 10 Hz unless every tick is asked for), the frames for the viewer,
//! phase changes as log lines, the contact that ended the flight and, with `images`, the
//! rendered camera's frames as PNG. The metadata record holds what replay needs: the resolved
//! scenario (stack and world), the stack's configuration, the seed, alight's version and commit.
//!
//! The recorder's buffers are allocated when it starts; writing a message still allocates
//! inside the MCAP writer, so a recorded trial is not allocation-free (a trial without a recorder
//! is: the recorder is an `Option` the loop skips).

use crate::scenario::Scenario;
use crate::trial::CONTROL_PERIOD;
use alight_control::mpc::HORIZON_LEN;
use alight_estimation::predictor::PredictedPoint;
use alight_log::foxglove::Pose as FoxPose;
use alight_log::foxglove::{
    Color, CompressedImage, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms,
    LinePrimitive, Log, PoseInFrame, Quaternion, SceneEntity, SceneUpdate, Timestamp, Vector3,
    LINE_LOOP, LINE_STRIP, LOG_INFO, LOG_WARNING,
};
use alight_log::messages::{
    v3, CarStateMsg, CommandMsg, ContactMsg, DetectionMsg, FixMsg, HorizonMsg, HorizonPointMsg,
    InputMsg, OdometryMsg, OutputMsg, PredictedPointMsg, PredictionMsg, ReferenceMsg, TruthMsg,
    UavStateMsg,
};
use alight_log::num::F;
use alight_log::{LogError, LogWriter, Topic};
use alight_mission::{Phase, Pilot, PilotOutput, UavSensors};
use alight_msgs::{PadDetection, Time, UavState};
use alight_sim::contact::Contact;
use alight_sim::{ContactEvent, World};
use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::Path;

/// What to record beyond the every-tick channels.
#[derive(Debug, Clone, Copy, Default)]
pub struct RecordOptions {
    /// The prediction and the horizon every tick instead of at most 10 Hz.
    pub every_tick: bool,
    /// The rendered camera's frames (PNG) on `/camera/image`.
    pub images: bool,
}

/// Frames the rendered camera's images were copied into during one tick (for `/camera/image`).
#[derive(Debug, Default)]
pub struct ImageTap {
    frames: Vec<(Time, Vec<u8>)>,
    len: usize,
    /// Image width and height, px.
    pub size: [u32; 2],
}

impl ImageTap {
    fn new(size: [u32; 2]) -> Self {
        let bytes = size[0] as usize * size[1] as usize;
        ImageTap {
            frames: (0..4)
                .map(|_| (Time::ZERO, Vec::with_capacity(bytes)))
                .collect(),
            len: 0,
            size,
        }
    }

    /// Keep a copy of `image`, exposed at `t` (beyond four in one tick, the oldest are kept).
    pub fn keep(&mut self, t: Time, image: &[u8]) {
        if let Some((at, buf)) = self.frames.get_mut(self.len) {
            *at = t;
            buf.clear();
            buf.extend_from_slice(image);
            self.len += 1;
        }
    }
}

/// Geometry the scene shows, from the world's configuration.
struct SceneGeometry {
    road: Vec<Vector3>,
    closed_road: bool,
    car_length_m: f64,
    car_width_m: f64,
    pad_size_m: f64,
    pad_height_m: f64,
}

/// The log and the first error writing it (after which nothing more is written).
struct Sink {
    log: LogWriter<BufWriter<std::fs::File>>,
    error: Option<LogError>,
}

impl Sink {
    fn put<M: serde::Serialize>(&mut self, topic: Topic, t: Time, m: &M) {
        if self.error.is_none() {
            if let Err(e) = self.log.write(topic, t.as_nanos(), m) {
                self.error = Some(e);
            }
        }
    }

    fn line(&mut self, t: Time, level: u8, name: &'static str, message: String) {
        let m = Log {
            timestamp: Timestamp::from_nanos(t.as_nanos()),
            level,
            message,
            name,
            file: "",
            line: 0,
        };
        self.put(Topic::Log, t, &m);
    }
}

/// `/alight/input` with its buffers reserved (filled by [`fill_input`] every period).
pub(crate) fn empty_input() -> InputMsg {
    InputMsg {
        tick: 0,
        t_ns: 0,
        uav: UavStateMsg::of(&UavState::at_rest(alight_msgs::Vec3::zeros())),
        detections: Vec::with_capacity(32),
        range_m: None,
        odometry: Vec::with_capacity(8),
        fixes: Vec::with_capacity(8),
    }
}

/// `input` for one period: the state the pilot was given, its detections, the §7 sensor
/// messages (the simulated trial and a MAVLink flight record the same).
pub(crate) fn fill_input(
    input: &mut InputMsg,
    tick: u64,
    t_ns: i64,
    state: &UavState,
    detections: &[PadDetection],
    sensors: &UavSensors,
) {
    input.tick = tick;
    input.t_ns = t_ns;
    input.uav = UavStateMsg::of(state);
    input.detections.clear();
    input
        .detections
        .extend(detections.iter().map(DetectionMsg::of));
    input.range_m = sensors.range_m.map(F);
    input.odometry.clear();
    input
        .odometry
        .extend(sensors.odometry.iter().map(OdometryMsg::of));
    input.fixes.clear();
    input.fixes.extend(sensors.fixes.iter().map(FixMsg::of));
}

/// `/alight/output` of one period.
pub(crate) fn output_msg(tick: u64, t_ns: i64, out: &PilotOutput) -> OutputMsg {
    OutputMsg {
        tick,
        t_ns,
        command: CommandMsg::of(&out.command),
        motors_on: out.motors_on,
        phase: out.phase.map(Phase::name),
        reference: ReferenceMsg::of(&out.reference),
        car_estimate: out.car_estimate.as_ref().map(CarStateMsg::of),
        accepted: out.accepted,
    }
}

/// A trial's recorder.
pub struct TrialRecorder {
    out: Sink,
    options: RecordOptions,
    scene: SceneGeometry,
    input: InputMsg,
    prediction: PredictionMsg,
    horizon: HorizonMsg,
    last_prediction: Vec<PredictedPoint>,
    last_slow: Option<Time>,
    last_phase: Option<Phase>,
    tap: Option<ImageTap>,
    png: Vec<u8>,
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// A line in the world frame, `thickness` metres wide.
fn world_line(kind: u8, points: Vec<Vector3>, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        kind,
        pose: FoxPose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        thickness,
        scale_invariant: false,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn vec3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn quaternion(q: &alight_msgs::Quat) -> Quaternion {
    let c = q.as_ref().coords;
    Quaternion {
        x: c.x,
        y: c.y,
        z: c.z,
        w: c.w,
    }
}

/// The metadata record of a trial of `scenario` with `seed`.
pub fn trial_metadata(
    scenario: &Scenario,
    seed: u64,
    options: &RecordOptions,
) -> BTreeMap<String, String> {
    let world = scenario.world();
    let entries = [
        ("format", "alight flight log".to_string()),
        (
            "log_format_version",
            alight_log::LOG_FORMAT_VERSION.to_string(),
        ),
        ("alight_version", alight_log::VERSION.to_string()),
        ("commit", alight_log::COMMIT.to_string()),
        ("source", "simulation".to_string()),
        ("scenario_name", scenario.name.clone()),
        ("task", scenario.task.name().to_string()),
        ("camera", world.camera_source.name().to_string()),
        ("seed", seed.to_string()),
        ("control_period_ns", CONTROL_PERIOD.as_nanos().to_string()),
        ("every_tick", options.every_tick.to_string()),
        ("images", options.images.to_string()),
        ("scenario", scenario.to_toml()),
        ("stack", scenario.stack().to_toml()),
    ];
    entries
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
}

impl TrialRecorder {
    /// Start recording a trial of `scenario` with `seed` into `path`.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        seed: u64,
        options: RecordOptions,
        image_size: Option<[u32; 2]>,
    ) -> Result<Self, LogError> {
        let log = LogWriter::create(path, &trial_metadata(scenario, seed, &options))?;
        let world = scenario.world();
        let track = world.track();
        let length = track.length();
        let step = (length / 2000.0).max(0.5);
        let n = (length / step).ceil() as usize;
        let road = (0..=n)
            .map(|i| {
                let p = track.point((i as f64 * step).min(length));
                vec3(p.x, p.y, 0.02)
            })
            .collect();
        Ok(TrialRecorder {
            out: Sink { log, error: None },
            options,
            scene: SceneGeometry {
                road,
                closed_road: track.is_closed(),
                car_length_m: world.contact.car_length_m,
                car_width_m: world.contact.car_width_m,
                pad_size_m: world.contact.pad_size_m,
                pad_height_m: world.car.pad_height_m,
            },
            input: empty_input(),
            prediction: PredictionMsg {
                tick: 0,
                t_ns: 0,
                points: Vec::with_capacity(256),
            },
            horizon: HorizonMsg {
                tick: 0,
                t_ns: 0,
                points: Vec::with_capacity(HORIZON_LEN),
            },
            last_prediction: Vec::with_capacity(256),
            last_slow: None,
            last_phase: None,
            tap: options
                .images
                .then(|| image_size.map(ImageTap::new))
                .flatten(),
            png: Vec::new(),
        })
    }

    /// Where the rendered camera's frames go this tick (with `images`).
    pub fn image_tap(&mut self) -> Option<&mut ImageTap> {
        self.tap.as_mut()
    }

    /// One control period: `state`, `detections` and `range_m` went into the pilot, `out` came
    /// out; the world is at `t` (before it advances).
    #[allow(clippy::too_many_arguments)]
    pub fn tick(
        &mut self,
        tick: u64,
        t: Time,
        state: &UavState,
        detections: &[PadDetection],
        sensors: &UavSensors,
        out: &PilotOutput,
        pilot: &dyn Pilot,
        world: &World,
    ) {
        if tick == 0 {
            self.static_scene(t);
        }
        self.images();
        let t_ns = t.as_nanos();
        fill_input(&mut self.input, tick, t_ns, state, detections, sensors);
        self.out.put(Topic::Input, t, &self.input);
        self.out.put(Topic::Output, t, &output_msg(tick, t_ns, out));

        let truth_uav = *world.uav_state();
        let car = world.car_state(t);
        let truth = TruthMsg {
            tick,
            t_ns,
            uav: UavStateMsg::of(&truth_uav),
            car: CarStateMsg::of(&car),
            pad_height_m: F(self.scene.pad_height_m),
            wind_w: v3(&world.wind()),
        };
        self.out.put(Topic::Truth, t, &truth);
        let stamp = Timestamp::from_nanos(t_ns);
        let p = truth_uav.p_w;
        let mut transforms = vec![
            FrameTransform {
                timestamp: stamp,
                parent_frame_id: "world",
                child_frame_id: "uav",
                translation: vec3(p.x, p.y, p.z),
                rotation: quaternion(&truth_uav.q_wb),
            },
            FrameTransform {
                timestamp: stamp,
                parent_frame_id: "world",
                child_frame_id: "car",
                translation: vec3(car.p_w.x, car.p_w.y, car.p_w.z),
                rotation: Quaternion::yaw(car.heading),
            },
        ];
        if let Some(e) = &out.car_estimate {
            transforms.push(FrameTransform {
                timestamp: stamp,
                parent_frame_id: "world",
                child_frame_id: "car_estimate",
                translation: vec3(e.p_w.x, e.p_w.y, e.p_w.z),
                rotation: Quaternion::yaw(e.heading),
            });
        }
        self.out.put(Topic::Tf, t, &FrameTransforms { transforms });

        if out.phase != self.last_phase {
            if let Some(phase) = out.phase {
                let text = match self.last_phase {
                    Some(from) => format!("phase {} → {}", from.name(), phase.name()),
                    None => format!("phase {}", phase.name()),
                };
                self.out.line(t, LOG_INFO, "mission", text);
            }
            self.last_phase = out.phase;
        }

        let slow_due = self.options.every_tick
            || self
                .last_slow
                .is_none_or(|last| (t - last).as_nanos() >= 100_000_000);
        if slow_due {
            self.last_slow = Some(t);
            self.slow(tick, t, out, pilot);
        }
    }

    /// The 10 Hz channels: poses for the viewer, the prediction (when it changed), the horizon.
    fn slow(&mut self, tick: u64, t: Time, out: &PilotOutput, pilot: &dyn Pilot) {
        let stamp = Timestamp::from_nanos(t.as_nanos());
        if let Some(e) = &out.car_estimate {
            let pose = PoseInFrame {
                timestamp: stamp,
                frame_id: "world",
                pose: FoxPose::at(e.p_w.x, e.p_w.y, e.p_w.z, Quaternion::yaw(e.heading)),
            };
            self.out.put(Topic::CarEstimate, t, &pose);
        }
        let mut entities = Vec::new();
        if let Some(tracker) = pilot.car_tracker() {
            let points = tracker.prediction().points();
            if points != &self.last_prediction[..] {
                self.last_prediction.clear();
                self.last_prediction.extend_from_slice(points);
                self.prediction.tick = tick;
                self.prediction.t_ns = t.as_nanos();
                self.prediction.points.clear();
                self.prediction
                    .points
                    .extend(points.iter().map(|q| PredictedPointMsg {
                        t_ns: q.t.as_nanos(),
                        p_w: v3(&q.p_w),
                        v_w: v3(&q.v_w),
                        a_w: v3(&q.a_w),
                        heading: F(q.heading),
                        curvature: F(q.curvature),
                        lateral_sigma_m: F(q.lateral_sigma_m),
                    }));
                self.out.put(Topic::Prediction, t, &self.prediction);
                let msg = &self.prediction;
                let mut line = world_line(
                    LINE_STRIP,
                    msg.points
                        .iter()
                        .map(|q| vec3(q.p_w[0].0, q.p_w[1].0, q.p_w[2].0))
                        .collect(),
                    0.15,
                    color(0.1, 0.8, 0.2, 0.9),
                );
                if line.points.is_empty() {
                    line.points.push(vec3(0.0, 0.0, -100.0));
                }
                let mut entity = SceneEntity::new(stamp, "world", "prediction");
                entity.lines.push(line);
                entities.push(entity);
            }
        }
        if let Some(mpc) = pilot.mpc() {
            let solution = mpc.last_solution();
            let offsets = alight_control::mpc::MpcTracker::horizon_offsets();
            self.horizon.tick = tick;
            self.horizon.t_ns = t.as_nanos();
            self.horizon.points.clear();
            for (k, dt) in offsets.iter().enumerate() {
                let s: [alight_control::mpc::AxisState; 3] =
                    std::array::from_fn(|axis| solution.predicted_state(axis, k));
                self.horizon.points.push(HorizonPointMsg {
                    t_ns: (t + Time::from_secs_f64(*dt)).as_nanos(),
                    p_w: [F(s[0][0]), F(s[1][0]), F(s[2][0])],
                    v_w: [F(s[0][1]), F(s[1][1]), F(s[2][1])],
                    a_w: [F(s[0][2]), F(s[1][2]), F(s[2][2])],
                });
            }
            self.out.put(Topic::Horizon, t, &self.horizon);
            let msg = &self.horizon;
            let mut entity = SceneEntity::new(stamp, "world", "horizon");
            entity.lines.push(world_line(
                LINE_STRIP,
                msg.points
                    .iter()
                    .map(|q| vec3(q.p_w[0].0, q.p_w[1].0, q.p_w[2].0))
                    .collect(),
                0.08,
                color(0.2, 0.4, 1.0, 0.9),
            ));
            entities.push(entity);
        }
        if !entities.is_empty() {
            self.out.put(
                Topic::Scene,
                t,
                &SceneUpdate {
                    deletions: [],
                    entities,
                },
            );
        }
    }

    /// The arena, the road, the car and the UAV (once: the car and the UAV follow their frames).
    fn static_scene(&mut self, t: Time) {
        let stamp = Timestamp::from_nanos(t.as_nanos());
        let g = &self.scene;
        let flat = |x: f64, y: f64| vec3(x, y, 0.0);
        let mut arena = SceneEntity::new(stamp, "world", "arena");
        arena.lines.push(world_line(
            LINE_LOOP,
            vec![
                flat(-45.0, -30.0),
                flat(45.0, -30.0),
                flat(45.0, 30.0),
                flat(-45.0, 30.0),
            ],
            0.3,
            color(0.6, 0.6, 0.6, 1.0),
        ));
        arena.lines.push(world_line(
            if g.closed_road { LINE_LOOP } else { LINE_STRIP },
            g.road.clone(),
            0.2,
            color(0.3, 0.3, 0.3, 1.0),
        ));
        let h = g.pad_height_m;
        let mut car = SceneEntity::new(stamp, "car", "car");
        car.cubes.push(CubePrimitive {
            pose: FoxPose::at(0.0, 0.0, -0.5 * h, Quaternion::IDENTITY),
            size: vec3(g.car_length_m, g.car_width_m, h),
            color: color(0.8, 0.15, 0.1, 0.8),
        });
        car.cubes.push(CubePrimitive {
            pose: FoxPose::at(0.0, 0.0, 0.01, Quaternion::IDENTITY),
            size: vec3(g.pad_size_m, g.pad_size_m, 0.02),
            color: color(0.95, 0.95, 0.95, 1.0),
        });
        let mut uav = SceneEntity::new(stamp, "uav", "uav");
        for yaw in [0.25 * std::f64::consts::PI, -0.25 * std::f64::consts::PI] {
            uav.cubes.push(CubePrimitive {
                pose: FoxPose::at(0.0, 0.0, 0.0, Quaternion::yaw(yaw)),
                size: vec3(0.55, 0.05, 0.03),
                color: color(0.1, 0.1, 0.1, 1.0),
            });
        }
        uav.cylinders.push(CylinderPrimitive {
            pose: FoxPose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
            size: vec3(0.2, 0.2, 0.1),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: color(0.1, 0.3, 0.9, 1.0),
        });
        let update = SceneUpdate {
            deletions: [],
            entities: vec![arena, car, uav],
        };
        self.out.put(Topic::Scene, t, &update);
    }

    fn images(&mut self) {
        let (Some(tap), png, out) = (&mut self.tap, &mut self.png, &mut self.out) else {
            return;
        };
        let n = std::mem::take(&mut tap.len);
        for (at, pixels) in &tap.frames[..n] {
            png.clear();
            let encoder =
                PngEncoder::new_with_quality(&mut *png, CompressionType::Fast, FilterType::Sub);
            let [w, h] = tap.size;
            if let Err(e) = encoder.write_image(pixels, w, h, ExtendedColorType::L8) {
                out.error.get_or_insert(LogError::Write(format!(
                    "camera frame at {} s: {e}",
                    at.as_secs_f64()
                )));
                return;
            }
            let m = CompressedImage {
                timestamp: Timestamp::from_nanos(at.as_nanos()),
                frame_id: "camera",
                data: BASE64.encode(&*png),
                format: "png",
            };
            out.put(Topic::Image, *at, &m);
        }
    }

    /// The contact that ended the flight.
    pub fn contact(&mut self, event: &ContactEvent) {
        let (outcome, error_m, speed, cause) = match event.contact {
            Contact::Landed {
                error_m,
                relative_speed_mps,
            } => (
                "landed",
                Some(F(error_m)),
                Some(F(relative_speed_mps)),
                None,
            ),
            Contact::FellOff(c) => (
                "fell_off",
                Some(F(c.error_m)),
                Some(F(c.horizontal_speed_mps)),
                Some(format!("{c:?}")),
            ),
            Contact::Crashed => ("crashed", None, None, None),
        };
        let m = ContactMsg {
            t_ns: event.at.as_nanos(),
            outcome: outcome.to_string(),
            error_m,
            relative_speed_mps: speed,
            cause: cause.clone(),
        };
        self.out.put(Topic::Contact, event.at, &m);
        let level = if outcome == "landed" {
            LOG_INFO
        } else {
            LOG_WARNING
        };
        let text = match (outcome, error_m) {
            ("landed", Some(e)) => format!("landed {:.3} m from the pad's centre", e.0),
            _ => format!(
                "{outcome}{}",
                cause.map(|c| format!(": {c}")).unwrap_or_default()
            ),
        };
        self.out.line(event.at, level, "world", text);
    }

    /// Close the log: a last log line with the outcome, the summary and the footer.
    pub fn finish(mut self, t: Time, summary: String) -> Result<(), LogError> {
        self.out.line(t, LOG_INFO, "trial", summary);
        if let Some(e) = self.out.error.take() {
            return Err(e);
        }
        let mut w = self.out.log.finish()?;
        w.flush().map_err(|e| LogError::Write(e.to_string()))
    }
}
