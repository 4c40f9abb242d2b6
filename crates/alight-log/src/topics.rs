//! The channels of a flight log: topic, schema name, schema.

use crate::schemas;
use serde_json::Value;

/// A channel of the flight log (`docs/log.md` documents each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/alight/input`: the stack's inputs every control period.
    Input,
    /// `/alight/output`: the stack's outputs every control period.
    Output,
    /// `/alight/prediction`: the car predictor's trajectory when it changed (≤ 10 Hz by default).
    Prediction,
    /// `/alight/horizon`: the MPC's planned horizon (≤ 10 Hz by default).
    Horizon,
    /// `/alight/car_estimate`: the estimated pad pose, for the viewer.
    CarEstimate,
    /// `/world/truth`: the simulated world every control period.
    Truth,
    /// `/world/contact`: the contact that ended the flight.
    Contact,
    /// `/tf`: the frames `uav`, `car` and `camera` in `world`.
    Tf,
    /// `/scene`: the arena, the road, the car, the UAV, the prediction and the horizon in 3-D.
    Scene,
    /// `/camera/image`: the rendered camera's frames (`--log-images`).
    Image,
    /// `/log`: phase transitions and events as log lines.
    Log,
    /// `/mavlink/clock`: the autopilot's clock against the stack's (TIMESYNC), in a flight
    /// through MAVLink (`alight fly --log`): to align the log with the autopilot's own.
    Clock,
}

impl Topic {
    /// Every topic.
    pub const ALL: [Topic; 12] = [
        Topic::Input,
        Topic::Output,
        Topic::Prediction,
        Topic::Horizon,
        Topic::CarEstimate,
        Topic::Truth,
        Topic::Contact,
        Topic::Tf,
        Topic::Scene,
        Topic::Image,
        Topic::Log,
        Topic::Clock,
    ];

    /// Index into [`Topic::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The topic's name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Input => "/alight/input",
            Topic::Output => "/alight/output",
            Topic::Prediction => "/alight/prediction",
            Topic::Horizon => "/alight/horizon",
            Topic::CarEstimate => "/alight/car_estimate",
            Topic::Truth => "/world/truth",
            Topic::Contact => "/world/contact",
            Topic::Tf => "/tf",
            Topic::Scene => "/scene",
            Topic::Image => "/camera/image",
            Topic::Log => "/log",
            Topic::Clock => "/mavlink/clock",
        }
    }

    /// The topic of `name`.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The schema's name.
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Input => "alight.PilotInput",
            Topic::Output => "alight.PilotOutput",
            Topic::Prediction => "alight.CarPrediction",
            Topic::Horizon => "alight.MpcHorizon",
            Topic::Truth => "alight.WorldTruth",
            Topic::Contact => "alight.Contact",
            Topic::CarEstimate => "foxglove.PoseInFrame",
            Topic::Tf => "foxglove.FrameTransforms",
            Topic::Scene => "foxglove.SceneUpdate",
            Topic::Image => "foxglove.CompressedImage",
            Topic::Log => "foxglove.Log",
            Topic::Clock => "alight.AutopilotClock",
        }
    }

    /// The JSON Schema of the topic's messages.
    pub fn schema(self) -> Value {
        match self {
            Topic::Input => schemas::pilot_input(),
            Topic::Output => schemas::pilot_output(),
            Topic::Prediction => schemas::car_prediction(),
            Topic::Horizon => schemas::mpc_horizon(),
            Topic::Truth => schemas::world_truth(),
            Topic::Contact => schemas::contact(),
            Topic::CarEstimate => schemas::pose_in_frame(),
            Topic::Tf => schemas::frame_transforms(),
            Topic::Scene => schemas::scene_update(),
            Topic::Image => schemas::compressed_image(),
            Topic::Log => schemas::log(),
            Topic::Clock => schemas::autopilot_clock(),
        }
    }
}
