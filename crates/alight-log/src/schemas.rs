//! The JSON Schemas (draft 2020-12) of every channel, written into the log's schema records:
//! alight's own (`alight.*`, after [`crate::messages`]) and Foxglove's well-known ones
//! (`foxglove.*`, after [`crate::foxglove`], in the JSON encoding Foxglove publishes them for).

use serde_json::{json, Value};

const DRAFT: &str = "https://json-schema.org/draft/2020-12/schema";

/// The definitions alight's schemas share.
fn alight_defs() -> Value {
    json!({
        "num": {
            "description": "an f64: a number, or the string NaN, Infinity or -Infinity",
            "anyOf": [{"type": "number"}, {"enum": ["NaN", "Infinity", "-Infinity"]}]
        },
        "v3": {"type": "array", "items": {"$ref": "#/$defs/num"}, "minItems": 3, "maxItems": 3},
        "ns": {"type": "integer", "description": "nanoseconds of the stack's clock"},
        "tick": {"type": "integer", "minimum": 0, "description": "control period index from 0"},
        "quat": {
            "type": "object",
            "required": ["x", "y", "z", "w"],
            "additionalProperties": false,
            "properties": {
                "x": {"$ref": "#/$defs/num"}, "y": {"$ref": "#/$defs/num"},
                "z": {"$ref": "#/$defs/num"}, "w": {"$ref": "#/$defs/num"}
            }
        },
        "uav_state": {
            "type": "object",
            "required": ["p_w", "v_w", "q_wb", "omega_b"],
            "additionalProperties": false,
            "properties": {
                "p_w": {"$ref": "#/$defs/v3"}, "v_w": {"$ref": "#/$defs/v3"},
                "q_wb": {"$ref": "#/$defs/quat"}, "omega_b": {"$ref": "#/$defs/v3"}
            }
        },
        "detection": {
            "type": "object",
            "required": ["t_capture_ns", "p_w", "pixel", "ring_diameter_px", "sigma_m"],
            "additionalProperties": false,
            "properties": {
                "t_capture_ns": {"$ref": "#/$defs/ns"},
                "p_w": {"$ref": "#/$defs/v3"},
                "pixel": {"type": "array", "items": {"$ref": "#/$defs/num"}, "minItems": 2, "maxItems": 2},
                "ring_diameter_px": {"$ref": "#/$defs/num"},
                "sigma_m": {"$ref": "#/$defs/num"},
                "height_above_pad_m": {"$ref": "#/$defs/num"}
            }
        },
        "command": {
            "type": "object",
            "required": ["q_wb", "omega_b", "thrust_n"],
            "additionalProperties": false,
            "properties": {
                "q_wb": {"$ref": "#/$defs/quat"}, "omega_b": {"$ref": "#/$defs/v3"},
                "thrust_n": {"$ref": "#/$defs/num"}
            }
        },
        "reference": {
            "type": "object",
            "required": ["p_w", "v_w", "a_w", "j_w", "heading", "heading_rate"],
            "additionalProperties": false,
            "properties": {
                "p_w": {"$ref": "#/$defs/v3"}, "v_w": {"$ref": "#/$defs/v3"},
                "a_w": {"$ref": "#/$defs/v3"}, "j_w": {"$ref": "#/$defs/v3"},
                "heading": {"$ref": "#/$defs/num"}, "heading_rate": {"$ref": "#/$defs/num"}
            }
        },
        "car_state": {
            "type": "object",
            "required": ["p_w", "heading", "curvature", "speed", "accel"],
            "additionalProperties": false,
            "properties": {
                "p_w": {"$ref": "#/$defs/v3"}, "heading": {"$ref": "#/$defs/num"},
                "curvature": {"$ref": "#/$defs/num"}, "speed": {"$ref": "#/$defs/num"},
                "accel": {"$ref": "#/$defs/num"}
            }
        }
    })
}

fn alight_schema(title: &str, description: &str, required: &[&str], properties: Value) -> Value {
    json!({
        "$schema": DRAFT,
        "title": title,
        "description": description,
        "type": "object",
        "required": required,
        "additionalProperties": false,
        "properties": properties,
        "$defs": alight_defs()
    })
}

/// `alight.PilotInput`.
pub fn pilot_input() -> Value {
    alight_schema(
        "alight.PilotInput",
        "What the stack was given in one control period",
        &[
            "tick",
            "t_ns",
            "uav",
            "detections",
            "range_m",
            "odometry",
            "fixes",
        ],
        json!({
            "tick": {"$ref": "#/$defs/tick"},
            "t_ns": {"$ref": "#/$defs/ns"},
            "uav": {"$ref": "#/$defs/uav_state"},
            "detections": {"type": "array", "items": {"$ref": "#/$defs/detection"}},
            "range_m": {"anyOf": [{"$ref": "#/$defs/num"}, {"type": "null"}]},
            "odometry": {"type": "array", "items": {
                "type": "object",
                "required": ["t_ns", "p_fc", "v_fc", "q_fcb", "omega_b", "reset_counter"],
                "additionalProperties": false,
                "properties": {
                    "t_ns": {"$ref": "#/$defs/ns"},
                    "p_fc": {"$ref": "#/$defs/v3"}, "v_fc": {"$ref": "#/$defs/v3"},
                    "q_fcb": {"$ref": "#/$defs/quat"}, "omega_b": {"$ref": "#/$defs/v3"},
                    "reset_counter": {"type": "integer", "minimum": 0, "maximum": 255}
                }
            }},
            "fixes": {"type": "array", "items": {
                "type": "object",
                "required": ["t_ns", "p_w", "fix", "sigma_m"],
                "additionalProperties": false,
                "properties": {
                    "t_ns": {"$ref": "#/$defs/ns"},
                    "p_w": {"$ref": "#/$defs/v3"},
                    "fix": {"type": "integer", "minimum": 0, "maximum": 255,
                            "description": "MAVLink GPS_FIX_TYPE"},
                    "sigma_m": {"type": "array", "items": {"$ref": "#/$defs/num"}, "minItems": 2, "maxItems": 2}
                }
            }}
        }),
    )
}

/// `alight.PilotOutput`.
pub fn pilot_output() -> Value {
    alight_schema(
        "alight.PilotOutput",
        "What the stack answered in one control period",
        &[
            "tick",
            "t_ns",
            "command",
            "motors_on",
            "phase",
            "reference",
            "car_estimate",
            "accepted",
        ],
        json!({
            "tick": {"$ref": "#/$defs/tick"},
            "t_ns": {"$ref": "#/$defs/ns"},
            "command": {"$ref": "#/$defs/command"},
            "motors_on": {"type": "boolean"},
            "phase": {"type": ["string", "null"]},
            "reference": {"$ref": "#/$defs/reference"},
            "car_estimate": {"anyOf": [{"$ref": "#/$defs/car_state"}, {"type": "null"}]},
            "accepted": {"type": "integer", "minimum": 0, "maximum": 4294967295u64}
        }),
    )
}

/// `alight.CarPrediction`.
pub fn car_prediction() -> Value {
    alight_schema(
        "alight.CarPrediction",
        "The car predictor's trajectory",
        &["tick", "t_ns", "points"],
        json!({
            "tick": {"$ref": "#/$defs/tick"},
            "t_ns": {"$ref": "#/$defs/ns"},
            "points": {"type": "array", "items": {
                "type": "object",
                "required": ["t_ns", "p_w", "v_w", "a_w", "heading", "curvature", "lateral_sigma_m"],
                "additionalProperties": false,
                "properties": {
                    "t_ns": {"$ref": "#/$defs/ns"},
                    "p_w": {"$ref": "#/$defs/v3"}, "v_w": {"$ref": "#/$defs/v3"},
                    "a_w": {"$ref": "#/$defs/v3"}, "heading": {"$ref": "#/$defs/num"},
                    "curvature": {"$ref": "#/$defs/num"},
                    "lateral_sigma_m": {"$ref": "#/$defs/num"}
                }
            }}
        }),
    )
}

/// `alight.MpcHorizon`.
pub fn mpc_horizon() -> Value {
    alight_schema(
        "alight.MpcHorizon",
        "The MPC's planned states over its horizon",
        &["tick", "t_ns", "points"],
        json!({
            "tick": {"$ref": "#/$defs/tick"},
            "t_ns": {"$ref": "#/$defs/ns"},
            "points": {"type": "array", "items": {
                "type": "object",
                "required": ["t_ns", "p_w", "v_w", "a_w"],
                "additionalProperties": false,
                "properties": {
                    "t_ns": {"$ref": "#/$defs/ns"},
                    "p_w": {"$ref": "#/$defs/v3"}, "v_w": {"$ref": "#/$defs/v3"},
                    "a_w": {"$ref": "#/$defs/v3"}
                }
            }}
        }),
    )
}

/// `alight.WorldTruth`.
pub fn world_truth() -> Value {
    alight_schema(
        "alight.WorldTruth",
        "The simulated world at the start of a control period",
        &["tick", "t_ns", "uav", "car", "pad_height_m", "wind_w"],
        json!({
            "tick": {"$ref": "#/$defs/tick"},
            "t_ns": {"$ref": "#/$defs/ns"},
            "uav": {"$ref": "#/$defs/uav_state"},
            "car": {"$ref": "#/$defs/car_state"},
            "pad_height_m": {"$ref": "#/$defs/num"},
            "wind_w": {"$ref": "#/$defs/v3"}
        }),
    )
}

/// `alight.Contact`.
pub fn contact() -> Value {
    alight_schema(
        "alight.Contact",
        "The contact that ended the flight",
        &["t_ns", "outcome", "error_m", "relative_speed_mps", "cause"],
        json!({
            "t_ns": {"$ref": "#/$defs/ns"},
            "outcome": {"enum": ["landed", "fell_off", "crashed"]},
            "error_m": {"anyOf": [{"$ref": "#/$defs/num"}, {"type": "null"}]},
            "relative_speed_mps": {"anyOf": [{"$ref": "#/$defs/num"}, {"type": "null"}]},
            "cause": {"type": ["string", "null"]}
        }),
    )
}

/// `alight.AutopilotClock`.
pub fn autopilot_clock() -> Value {
    let maybe_ns = json!({"anyOf": [{"type": "integer"}, {"type": "null"}]});
    alight_schema(
        "alight.AutopilotClock",
        "The autopilot's clock against the stack's, from TIMESYNC",
        &[
            "t_ns",
            "offset_ns",
            "round_trip_ns",
            "autopilot_boot_ns",
            "reboots",
        ],
        json!({
            "t_ns": {"$ref": "#/$defs/ns"},
            "offset_ns": maybe_ns,
            "round_trip_ns": maybe_ns,
            "autopilot_boot_ns": maybe_ns,
            "reboots": {"type": "integer", "minimum": 0}
        }),
    )
}

fn fox_defs() -> Value {
    let num = json!({"type": "number"});
    json!({
        "time": {
            "type": "object", "title": "time", "required": ["sec", "nsec"],
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
            }
        },
        "duration": {
            "type": "object", "title": "duration", "required": ["sec", "nsec"],
            "properties": {
                "sec": {"type": "integer"},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
            }
        },
        "Vector3": {
            "type": "object", "title": "foxglove.Vector3", "required": ["x", "y", "z"],
            "properties": {"x": num, "y": num, "z": num}
        },
        "Quaternion": {
            "type": "object", "title": "foxglove.Quaternion", "required": ["x", "y", "z", "w"],
            "properties": {"x": num, "y": num, "z": num, "w": num}
        },
        "Pose": {
            "type": "object", "title": "foxglove.Pose", "required": ["position", "orientation"],
            "properties": {
                "position": {"$ref": "#/$defs/Vector3"},
                "orientation": {"$ref": "#/$defs/Quaternion"}
            }
        },
        "Color": {
            "type": "object", "title": "foxglove.Color", "required": ["r", "g", "b", "a"],
            "properties": {"r": num, "g": num, "b": num, "a": num}
        },
        "FrameTransform": {
            "type": "object", "title": "foxglove.FrameTransform",
            "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
            "properties": {
                "timestamp": {"$ref": "#/$defs/time"},
                "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"},
                "translation": {"$ref": "#/$defs/Vector3"},
                "rotation": {"$ref": "#/$defs/Quaternion"}
            }
        },
        "CubePrimitive": {
            "type": "object", "title": "foxglove.CubePrimitive",
            "required": ["pose", "size", "color"],
            "properties": {
                "pose": {"$ref": "#/$defs/Pose"}, "size": {"$ref": "#/$defs/Vector3"},
                "color": {"$ref": "#/$defs/Color"}
            }
        },
        "CylinderPrimitive": {
            "type": "object", "title": "foxglove.CylinderPrimitive",
            "required": ["pose", "size", "bottom_scale", "top_scale", "color"],
            "properties": {
                "pose": {"$ref": "#/$defs/Pose"}, "size": {"$ref": "#/$defs/Vector3"},
                "bottom_scale": num, "top_scale": num, "color": {"$ref": "#/$defs/Color"}
            }
        },
        "LinePrimitive": {
            "type": "object", "title": "foxglove.LinePrimitive",
            "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"],
            "properties": {
                "type": {"type": "integer", "enum": [0, 1, 2],
                         "description": "LINE_STRIP 0, LINE_LOOP 1, LINE_LIST 2"},
                "pose": {"$ref": "#/$defs/Pose"},
                "thickness": {"type": "number", "minimum": 0},
                "scale_invariant": {"type": "boolean"},
                "points": {"type": "array", "items": {"$ref": "#/$defs/Vector3"}},
                "color": {"$ref": "#/$defs/Color"},
                "colors": {"type": "array", "items": {"$ref": "#/$defs/Color"}},
                "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}
            }
        },
        "TextPrimitive": {
            "type": "object", "title": "foxglove.TextPrimitive",
            "required": ["pose", "billboard", "font_size", "scale_invariant", "color", "text"],
            "properties": {
                "pose": {"$ref": "#/$defs/Pose"}, "billboard": {"type": "boolean"},
                "font_size": num, "scale_invariant": {"type": "boolean"},
                "color": {"$ref": "#/$defs/Color"}, "text": {"type": "string"}
            }
        },
        "SceneEntity": {
            "type": "object", "title": "foxglove.SceneEntity",
            "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata",
                         "arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"],
            "properties": {
                "timestamp": {"$ref": "#/$defs/time"},
                "frame_id": {"type": "string"},
                "id": {"type": "string"},
                "lifetime": {"$ref": "#/$defs/duration"},
                "frame_locked": {"type": "boolean"},
                "metadata": {"type": "array", "items": {
                    "type": "object", "required": ["key", "value"],
                    "properties": {"key": {"type": "string"}, "value": {"type": "string"}}
                }},
                "arrows": {"type": "array", "items": {"type": "object"}},
                "cubes": {"type": "array", "items": {"$ref": "#/$defs/CubePrimitive"}},
                "spheres": {"type": "array", "items": {"type": "object"}},
                "cylinders": {"type": "array", "items": {"$ref": "#/$defs/CylinderPrimitive"}},
                "lines": {"type": "array", "items": {"$ref": "#/$defs/LinePrimitive"}},
                "triangles": {"type": "array", "items": {"type": "object"}},
                "texts": {"type": "array", "items": {"$ref": "#/$defs/TextPrimitive"}},
                "models": {"type": "array", "items": {"type": "object"}}
            }
        }
    })
}

fn fox_schema(title: &str, description: &str, required: &[&str], properties: Value) -> Value {
    json!({
        "$schema": DRAFT,
        "title": title,
        "description": description,
        "type": "object",
        "required": required,
        "properties": properties,
        "$defs": fox_defs()
    })
}

/// `foxglove.FrameTransforms`.
pub fn frame_transforms() -> Value {
    fox_schema(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        &["transforms"],
        json!({"transforms": {"type": "array", "items": {"$ref": "#/$defs/FrameTransform"}}}),
    )
}

/// `foxglove.PoseInFrame`.
pub fn pose_in_frame() -> Value {
    fox_schema(
        "foxglove.PoseInFrame",
        "A timestamped pose for an object or reference frame in 3D space",
        &["timestamp", "frame_id", "pose"],
        json!({
            "timestamp": {"$ref": "#/$defs/time"},
            "frame_id": {"type": "string"},
            "pose": {"$ref": "#/$defs/Pose"}
        }),
    )
}

/// `foxglove.SceneUpdate`.
pub fn scene_update() -> Value {
    fox_schema(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        &["deletions", "entities"],
        json!({
            "deletions": {"type": "array", "items": {
                "type": "object", "required": ["timestamp", "type", "id"],
                "properties": {
                    "timestamp": {"$ref": "#/$defs/time"},
                    "type": {"type": "integer", "enum": [0, 1]},
                    "id": {"type": "string"}
                }
            }},
            "entities": {"type": "array", "items": {"$ref": "#/$defs/SceneEntity"}}
        }),
    )
}

/// `foxglove.CompressedImage`.
pub fn compressed_image() -> Value {
    fox_schema(
        "foxglove.CompressedImage",
        "A compressed image",
        &["timestamp", "frame_id", "data", "format"],
        json!({
            "timestamp": {"$ref": "#/$defs/time"},
            "frame_id": {"type": "string"},
            "data": {"type": "string", "contentEncoding": "base64"},
            "format": {"type": "string"}
        }),
    )
}

/// `foxglove.Log`.
pub fn log() -> Value {
    fox_schema(
        "foxglove.Log",
        "A log message",
        &["timestamp", "level", "message", "name", "file", "line"],
        json!({
            "timestamp": {"$ref": "#/$defs/time"},
            "level": {"type": "integer", "enum": [0, 1, 2, 3, 4, 5],
                      "description": "UNKNOWN 0, DEBUG 1, INFO 2, WARNING 3, ERROR 4, FATAL 5"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0}
        }),
    )
}
