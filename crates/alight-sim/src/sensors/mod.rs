//! What the world shows the stack: the rangefinder's reading and the camera's output (images from
//! the renderer, or the stand-in's detections), and the faults that can be injected into any
//! detection stream.
//!
//! - [`camera`]: the simulated camera's configuration (the `[camera]` table), the
//!   [`DetectionSource`] trait every camera pipeline implements, and the frame it yields;
//! - [`standin`]: the geometric camera stand-in (detections without images);
//! - [`rendered`]: the rendered camera (images at the frame times, for the stack's perception);
//! - [`faults`]: latency with jitter, dropouts (single and in bursts) and false positives, wrapped
//!   around any [`DetectionSource`];
//! - [`rangefinder`]: the down-facing laser;
//! - [`fc_odometry`]: the flight controller's estimate (drifting, its own frame), [`rtk`]: the
//!   RTK receiver's fixes, the raw inputs of §7's UAV state estimation;
//! - [`queue`]: a sensor's latency (messages waiting for their arrival time).

pub mod camera;
pub mod faults;
pub mod fc_odometry;
pub mod queue;
pub mod rangefinder;
pub mod rendered;
pub mod rtk;
pub mod standin;

pub use camera::{CameraSensorConfig, CameraSource, DetectionSource, FrameOutput};
pub use faults::{Arrival, DetectionFaults, FaultConfig, FaultStats};
pub use fc_odometry::{FcOdometryConfig, FcOdometrySim, FcReset};
pub use rangefinder::{RangefinderConfig, RangefinderSim};
pub use rendered::RenderedCamera;
pub use rtk::{RtkConfig, RtkSim};
pub use standin::CameraStandIn;
