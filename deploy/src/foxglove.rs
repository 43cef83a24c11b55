//! The Foxglove messages a recording holds, in their JSON encoding, and the JSON Schemas written into
//! the file beside them. Field names follow Foxglove's `foxglove.*` schemas so that Foxglove's 3D and
//! plot panels read the messages as their own; `hover.*` messages are this project's.

use hover_core::math::{DQuat, DVec3, Pose};
use serde::Serialize;

use crate::mcap_recorder::RecorderError;

/// Foxglove's `time`: seconds and nanoseconds.
#[derive(Clone, Copy, Debug, Serialize)]
pub(crate) struct Stamp {
    pub(crate) sec: u64,
    pub(crate) nsec: u32,
    #[serde(skip)]
    pub(crate) nanos: u64,
}

impl Stamp {
    pub(crate) fn from_seconds(time: f64) -> Result<Stamp, RecorderError> {
        if !(time.is_finite() && time >= 0.0 && time < u64::MAX as f64 / 1e9) {
            return Err(RecorderError::BadTime(time));
        }
        let nanos = (time * 1e9).round() as u64;
        Ok(Stamp {
            sec: nanos / 1_000_000_000,
            nsec: (nanos % 1_000_000_000) as u32,
            nanos,
        })
    }
}

#[derive(Serialize)]
pub(crate) struct Vector3 {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) z: f64,
}

impl From<DVec3> for Vector3 {
    fn from(v: DVec3) -> Self {
        Vector3 { x: v.x, y: v.y, z: v.z }
    }
}

#[derive(Serialize)]
pub(crate) struct Quaternion {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) z: f64,
    pub(crate) w: f64,
}

impl From<DQuat> for Quaternion {
    fn from(q: DQuat) -> Self {
        Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }
    }
}

#[derive(Serialize)]
pub(crate) struct FoxglovePose {
    pub(crate) position: Vector3,
    pub(crate) orientation: Quaternion,
}

impl From<&Pose> for FoxglovePose {
    fn from(p: &Pose) -> Self {
        FoxglovePose {
            position: p.translation.into(),
            orientation: p.rotation.into(),
        }
    }
}

#[derive(Clone, Copy, Serialize)]
pub(crate) struct Color {
    pub(crate) r: f64,
    pub(crate) g: f64,
    pub(crate) b: f64,
    pub(crate) a: f64,
}

#[derive(Serialize)]
pub(crate) struct FrameTransform {
    pub(crate) timestamp: Stamp,
    pub(crate) parent_frame_id: String,
    pub(crate) child_frame_id: String,
    pub(crate) translation: Vector3,
    pub(crate) rotation: Quaternion,
}

#[derive(Serialize)]
pub(crate) struct FrameTransforms {
    pub(crate) transforms: Vec<FrameTransform>,
}

#[derive(Serialize)]
pub(crate) struct Cube {
    pub(crate) pose: FoxglovePose,
    pub(crate) size: Vector3,
    pub(crate) color: Color,
}

#[derive(Serialize)]
pub(crate) struct Sphere {
    pub(crate) pose: FoxglovePose,
    pub(crate) size: Vector3,
    pub(crate) color: Color,
}

#[derive(Serialize)]
pub(crate) struct Cylinder {
    pub(crate) pose: FoxglovePose,
    pub(crate) size: Vector3,
    pub(crate) bottom_scale: f64,
    pub(crate) top_scale: f64,
    pub(crate) color: Color,
}

/// The primitive lists of a scene entity this recorder fills; the others stay empty.
#[derive(Default, Serialize)]
pub(crate) struct Primitives {
    pub(crate) cubes: Vec<Cube>,
    pub(crate) spheres: Vec<Sphere>,
    pub(crate) cylinders: Vec<Cylinder>,
    pub(crate) arrows: [(); 0],
    pub(crate) lines: [(); 0],
    pub(crate) triangles: [(); 0],
    pub(crate) texts: [(); 0],
    pub(crate) models: [(); 0],
}

#[derive(Serialize)]
pub(crate) struct Duration {
    pub(crate) sec: i64,
    pub(crate) nsec: u32,
}

#[derive(Serialize)]
pub(crate) struct SceneEntity {
    pub(crate) timestamp: Stamp,
    pub(crate) frame_id: String,
    pub(crate) id: String,
    /// Zero: shown until replaced.
    pub(crate) lifetime: Duration,
    pub(crate) frame_locked: bool,
    pub(crate) metadata: [(); 0],
    #[serde(flatten)]
    pub(crate) primitives: Primitives,
}

impl SceneEntity {
    pub(crate) fn new(
        stamp: Stamp,
        frame_id: &str,
        id: &str,
        frame_locked: bool,
        primitives: Primitives,
    ) -> SceneEntity {
        SceneEntity {
            timestamp: stamp,
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked,
            metadata: [],
            primitives,
        }
    }
}

#[derive(Serialize)]
pub(crate) struct SceneUpdate {
    pub(crate) deletions: Vec<()>,
    pub(crate) entities: Vec<SceneEntity>,
}

#[derive(Serialize)]
pub(crate) struct JointState<'a> {
    pub(crate) timestamp: Stamp,
    pub(crate) name: Vec<&'a str>,
    pub(crate) position: &'a [f64],
    pub(crate) velocity: &'a [f64],
    pub(crate) effort: &'a [f64],
}

#[derive(Serialize)]
pub(crate) struct CommandMaskMessage<'a> {
    pub(crate) timestamp: Stamp,
    pub(crate) mode: Option<&'static str>,
    pub(crate) names: &'a [String],
    pub(crate) bits: &'a [bool],
    pub(crate) active: usize,
}

/// JSON Schemas of the messages above, written into the file so that a reader knows each field's type.
pub(crate) mod schemas {
    use serde_json::{json, Value};

    fn number() -> Value {
        json!({ "type": "number" })
    }

    fn time() -> Value {
        json!({
            "type": "object", "title": "time",
            "properties": { "sec": { "type": "integer", "minimum": 0 },
                            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 } }
        })
    }

    fn duration() -> Value {
        json!({
            "type": "object", "title": "duration",
            "properties": { "sec": { "type": "integer" },
                            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 } }
        })
    }

    fn vector3() -> Value {
        json!({ "type": "object", "title": "foxglove.Vector3",
                "properties": { "x": number(), "y": number(), "z": number() } })
    }

    fn quaternion() -> Value {
        json!({ "type": "object", "title": "foxglove.Quaternion",
                "properties": { "x": number(), "y": number(), "z": number(), "w": number() } })
    }

    fn color() -> Value {
        json!({ "type": "object", "title": "foxglove.Color",
                "properties": { "r": number(), "g": number(), "b": number(), "a": number() } })
    }

    fn pose() -> Value {
        json!({ "type": "object", "title": "foxglove.Pose",
                "properties": { "position": vector3(), "orientation": quaternion() } })
    }

    fn array_of(items: Value) -> Value {
        json!({ "type": "array", "items": items })
    }

    fn primitive(title: &str, extra: &[(&str, Value)]) -> Value {
        let mut properties = serde_json::Map::new();
        properties.insert("pose".into(), pose());
        properties.insert("size".into(), vector3());
        properties.insert("color".into(), color());
        for (name, schema) in extra {
            properties.insert((*name).into(), schema.clone());
        }
        json!({ "type": "object", "title": title, "properties": properties })
    }

    pub(crate) fn frame_transforms() -> Value {
        json!({
            "title": "foxglove.FrameTransforms",
            "type": "object",
            "properties": { "transforms": array_of(json!({
                "title": "foxglove.FrameTransform",
                "type": "object",
                "properties": {
                    "timestamp": time(),
                    "parent_frame_id": { "type": "string" },
                    "child_frame_id": { "type": "string" },
                    "translation": vector3(),
                    "rotation": quaternion()
                }
            })) }
        })
    }

    pub(crate) fn scene_update() -> Value {
        let unused = || array_of(json!({ "type": "object" }));
        json!({
            "title": "foxglove.SceneUpdate",
            "type": "object",
            "properties": {
                "deletions": array_of(json!({
                    "title": "foxglove.SceneEntityDeletion", "type": "object",
                    "properties": { "timestamp": time(), "type": { "type": "integer" }, "id": { "type": "string" } }
                })),
                "entities": array_of(json!({
                    "title": "foxglove.SceneEntity",
                    "type": "object",
                    "properties": {
                        "timestamp": time(),
                        "frame_id": { "type": "string" },
                        "id": { "type": "string" },
                        "lifetime": duration(),
                        "frame_locked": { "type": "boolean" },
                        "metadata": array_of(json!({ "type": "object", "title": "foxglove.KeyValuePair",
                            "properties": { "key": { "type": "string" }, "value": { "type": "string" } } })),
                        "cubes": array_of(primitive("foxglove.CubePrimitive", &[])),
                        "spheres": array_of(primitive("foxglove.SpherePrimitive", &[])),
                        "cylinders": array_of(primitive("foxglove.CylinderPrimitive", &[
                            ("bottom_scale", number()), ("top_scale", number())
                        ])),
                        "arrows": unused(), "lines": unused(), "triangles": unused(),
                        "texts": unused(), "models": unused()
                    }
                }))
            }
        })
    }

    pub(crate) fn joint_state() -> Value {
        json!({
            "title": "hover.JointState",
            "description": "Joint positions (rad), velocities (rad/s) and efforts (N·m), in the robot's joint order",
            "type": "object",
            "properties": {
                "timestamp": time(),
                "name": array_of(json!({ "type": "string" })),
                "position": array_of(number()),
                "velocity": array_of(number()),
                "effort": array_of(number())
            }
        })
    }

    pub(crate) fn command_mask() -> Value {
        json!({
            "title": "hover.CommandMask",
            "description": "The command elements the policy is held to: one bit per element",
            "type": "object",
            "properties": {
                "timestamp": time(),
                "mode": { "type": ["string", "null"] },
                "names": array_of(json!({ "type": "string" })),
                "bits": array_of(json!({ "type": "boolean" })),
                "active": { "type": "integer", "minimum": 0 }
            }
        })
    }
}
