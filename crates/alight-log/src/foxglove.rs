//! Foxglove's well-known message schemas (`foxglove.*`), in their JSON encoding, for the
//! channels a 3-D viewer (Foxglove, Lichtblick) shows without configuration: the frames
//! ([`FrameTransforms`]), poses ([`PoseInFrame`]), the scene ([`SceneUpdate`]), camera images
//! ([`CompressedImage`]) and log lines ([`Log`]).
//!
//! Field names, enums and the JSON conventions (a time is `{sec, nsec}`, bytes are base64, enums
//! are integers) follow the published schemas. Numbers are plain `f64`: serde_json writes a
//! non-finite one as `null` (the viewer channels only carry display data; alight's own channels
//! keep every value exactly).

use serde::Serialize;

/// A time: seconds and nanoseconds since the clock's epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0..1e9.
    pub nsec: u32,
}

impl Timestamp {
    /// From nanoseconds (negative times clamp to 0).
    pub fn from_nanos(ns: i64) -> Self {
        let ns = ns.max(0) as u64;
        Timestamp {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A signed duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0..1e9.
    pub nsec: u32,
}

/// A 3-vector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A rotation by `yaw` about z.
    pub fn yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

/// A position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// At `(x, y, z)` with orientation `q`.
    pub fn at(x: f64, y: f64, z: f64, q: Quaternion) -> Self {
        Pose {
            position: Vector3 { x, y, z },
            orientation: q,
        }
    }
}

/// An RGBA colour, components 0..1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha.
    pub a: f64,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    /// Time of the transform.
    pub timestamp: Timestamp,
    /// Parent frame.
    pub parent_frame_id: &'static str,
    /// Child frame.
    pub child_frame_id: &'static str,
    /// Child origin in the parent.
    pub translation: Vector3,
    /// Child orientation in the parent.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransforms {
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseInFrame {
    /// Time of the pose.
    pub timestamp: Timestamp,
    /// Frame of reference.
    pub frame_id: &'static str,
    /// The pose.
    pub pose: Pose,
}

/// `foxglove.CubePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Edge lengths.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    /// Centre and orientation (axis along z).
    pub pose: Pose,
    /// Bounding box size.
    pub size: Vector3,
    /// Bottom radius scale (0..1).
    pub bottom_scale: f64,
    /// Top radius scale (0..1).
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LineType`: a connected strip.
pub const LINE_STRIP: u8 = 0;
/// `foxglove.LineType`: a closed loop.
pub const LINE_LOOP: u8 = 1;

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    /// `LINE_STRIP`, `LINE_LOOP` or `LINE_LIST`.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Width.
    pub thickness: f64,
    /// Width in pixels (true) or metres (false).
    pub scale_invariant: bool,
    /// The points.
    pub points: Vec<Vector3>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: in order).
    pub indices: Vec<u32>,
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextPrimitive {
    /// Position.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Size.
    pub font_size: f64,
    /// Size in pixels (true) or metres (false).
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.SceneEntity` (the primitive kinds alight draws; the others are written empty).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Timestamp,
    /// Frame of reference.
    pub frame_id: &'static str,
    /// Identifier: replaces an earlier entity of the same id on the topic.
    pub id: &'static str,
    /// Zero: until replaced.
    pub lifetime: Duration,
    /// Follow `frame_id` as it moves.
    pub frame_locked: bool,
    /// Key-value pairs (none).
    pub metadata: [(); 0],
    /// Arrows (none).
    pub arrows: [(); 0],
    /// Cubes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres (none).
    pub spheres: [(); 0],
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangles (none).
    pub triangles: [(); 0],
    /// Texts.
    pub texts: Vec<TextPrimitive>,
    /// Models (none).
    pub models: [(); 0],
}

impl SceneEntity {
    /// An entity without primitives.
    pub fn new(timestamp: Timestamp, frame_id: &'static str, id: &'static str) -> Self {
        SceneEntity {
            timestamp,
            frame_id,
            id,
            lifetime: Duration::default(),
            frame_locked: frame_id != "world",
            metadata: [],
            arrows: [],
            cubes: Vec::new(),
            spheres: [],
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: [],
            texts: Vec::new(),
            models: [],
        }
    }
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneUpdate {
    /// Deletions (alight replaces entities by id instead).
    pub deletions: [(); 0],
    /// Entities added or replaced.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.CompressedImage`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompressedImage {
    /// Exposure time.
    pub timestamp: Timestamp,
    /// The camera's frame.
    pub frame_id: &'static str,
    /// The encoded image, base64 in JSON.
    pub data: String,
    /// `png` or `jpeg`.
    pub format: &'static str,
}

/// `foxglove.LogLevel` INFO.
pub const LOG_INFO: u8 = 2;
/// `foxglove.LogLevel` WARNING.
pub const LOG_WARNING: u8 = 3;
/// `foxglove.LogLevel` ERROR.
pub const LOG_ERROR: u8 = 4;

/// `foxglove.Log`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    /// Time of the line.
    pub timestamp: Timestamp,
    /// `LOG_*`.
    pub level: u8,
    /// The text.
    pub message: String,
    /// The source (`mission`, `world`).
    pub name: &'static str,
    /// Source file (empty).
    pub file: &'static str,
    /// Source line (0).
    pub line: u32,
}
