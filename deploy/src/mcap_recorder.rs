//! MCAP recordings of a run, in JSON with Foxglove's well-known schema names so that Foxglove opens them
//! without plugins: the robot's link frames, its collision shapes, the reference keypoints, joint states
//! and the active command mask.
//!
//! Topics (message encoding `json`, schema encoding `jsonschema`, the schema text stored in the file):
//! - [`TOPIC_TRANSFORMS`] `foxglove.FrameTransforms`: world → pelvis, then every body from its parent;
//! - [`TOPIC_ROBOT_SCENE`] `foxglove.SceneUpdate`: one frame-locked entity per body with its collision
//!   primitives (boxes as cubes, spheres, cylinders, capsules as a cylinder and two spheres), published
//!   at the first state and then every `scene_interval` seconds so that a viewer seeking into the middle
//!   of the file still shows the robot;
//! - [`TOPIC_REFERENCE_SCENE`] `foxglove.SceneUpdate`: a sphere at each reference keypoint, in the world
//!   frame, coloured by whether the command mask constrains it;
//! - [`TOPIC_JOINT_STATES`] `hover.JointState`: names, positions, velocities, efforts;
//! - [`TOPIC_COMMAND_MASK`] `hover.CommandMask`: the active mode, element names and mask bits.
//!
//! Non-finite numbers are written as JSON `null`.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use hover_core::kinematics;
use hover_core::math::{DVec3, Pose};
use hover_core::robot::{RobotModel, Shape};
use hover_core::state::RobotState;
use serde::Serialize;
use serde_json::Value;

use crate::foxglove::{
    schemas, Color, CommandMaskMessage, Cube, Cylinder, FrameTransform, FrameTransforms, JointState, Primitives,
    SceneEntity, SceneUpdate, Sphere, Stamp,
};
use hover_core::command::NamedMode;

pub const TOPIC_TRANSFORMS: &str = "/tf";
pub const TOPIC_ROBOT_SCENE: &str = "/robot/scene";
pub const TOPIC_REFERENCE_SCENE: &str = "/reference/keypoints";
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
pub const TOPIC_COMMAND_MASK: &str = "/command/mask";

/// The fixed frame every transform tree hangs from.
pub const WORLD_FRAME: &str = "world";

#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("cannot encode a {topic} message: {source}")]
    Encode {
        topic: &'static str,
        source: serde_json::Error,
    },
    #[error("{what}: expected {expected} values, got {got}")]
    WrongSize {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the time {0} s is not a finite time ≥ 0 since the start of the recording")]
    BadTime(f64),
}

/// How the recording is written.
#[derive(Clone, Debug, PartialEq)]
pub struct RecorderOptions {
    /// Seconds between repeats of the robot's scene.
    pub scene_interval: f64,
    /// Compress chunks with zstd.
    pub compress: bool,
    /// Target uncompressed chunk size (bytes).
    pub chunk_size: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            scene_interval: 1.0,
            compress: true,
            chunk_size: 1 << 20,
        }
    }
}

/// Writes a run's recording to `W`.
pub struct McapRecorder<W: Write + Seek> {
    sink: Sink<W>,
    model: RobotModel,
    mask_names: Vec<String>,
    options: RecorderOptions,
    channels: Channels,
    last_scene: Option<f64>,
}

/// The MCAP writer and the per-channel message sequence numbers.
struct Sink<W: Write + Seek> {
    writer: mcap::Writer<W>,
    sequences: BTreeMap<u16, u32>,
}

impl<W: Write + Seek> Sink<W> {
    fn write(
        &mut self,
        channel: u16,
        topic: &'static str,
        stamp: Stamp,
        message: &impl Serialize,
    ) -> Result<(), RecorderError> {
        let data = serde_json::to_vec(message).map_err(|source| RecorderError::Encode { topic, source })?;
        let sequence = self.sequences.entry(channel).or_insert(0);
        *sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: stamp.nanos,
            publish_time: stamp.nanos,
        };
        self.writer.write_to_known_channel(&header, &data)?;
        Ok(())
    }
}

#[derive(Clone, Copy)]
struct Channels {
    transforms: u16,
    robot_scene: u16,
    reference_scene: u16,
    joint_states: u16,
    command_mask: u16,
}

impl<W: Write + Seek> McapRecorder<W> {
    /// Starts a recording of `model`; `mask_names` names the command elements of the mask messages.
    pub fn new(
        writer: W,
        model: &RobotModel,
        mask_names: Vec<String>,
        options: RecorderOptions,
    ) -> Result<McapRecorder<W>, RecorderError> {
        let compression = if options.compress {
            Some(mcap::Compression::Zstd)
        } else {
            None
        };
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .compression(compression)
            .chunk_size(Some(options.chunk_size))
            // Compress on the calling thread: worker threads would compete with the control loop.
            .compression_threads(0)
            .create(writer)?;
        let no_metadata = BTreeMap::new();
        let mut channel = |topic: &str, schema_name: &str, schema: Value| -> Result<u16, RecorderError> {
            let text = serde_json::to_vec_pretty(&schema).expect("a JSON value always encodes");
            let schema_id = writer.add_schema(schema_name, "jsonschema", &text)?;
            Ok(writer.add_channel(schema_id, topic, "json", &no_metadata)?)
        };
        let channels = Channels {
            transforms: channel(
                TOPIC_TRANSFORMS,
                "foxglove.FrameTransforms",
                schemas::frame_transforms(),
            )?,
            robot_scene: channel(TOPIC_ROBOT_SCENE, "foxglove.SceneUpdate", schemas::scene_update())?,
            reference_scene: channel(TOPIC_REFERENCE_SCENE, "foxglove.SceneUpdate", schemas::scene_update())?,
            joint_states: channel(TOPIC_JOINT_STATES, "hover.JointState", schemas::joint_state())?,
            command_mask: channel(TOPIC_COMMAND_MASK, "hover.CommandMask", schemas::command_mask())?,
        };
        Ok(McapRecorder {
            sink: Sink {
                writer,
                sequences: BTreeMap::new(),
            },
            model: model.clone(),
            mask_names,
            options,
            channels,
            last_scene: None,
        })
    }

    /// Records the robot at `time` seconds: link transforms, joint states and (when due) its scene.
    /// `efforts` are the joint torques, if the backend measures them.
    pub fn record_state(
        &mut self,
        time: f64,
        state: &RobotState,
        efforts: Option<&[f64]>,
    ) -> Result<(), RecorderError> {
        let n = self.model.num_joints();
        for (what, len) in [("state.q", state.q.len()), ("state.qd", state.qd.len())]
            .into_iter()
            .chain(efforts.map(|e| ("efforts", e.len())))
        {
            if len != n {
                return Err(RecorderError::WrongSize {
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        let stamp = Stamp::from_seconds(time)?;
        let poses = kinematics::body_poses(&self.model, &state.root, &state.q);
        let transforms = FrameTransforms {
            transforms: self.body_transforms(stamp, &poses),
        };
        self.sink
            .write(self.channels.transforms, TOPIC_TRANSFORMS, stamp, &transforms)?;
        let joint_state = JointState {
            timestamp: stamp,
            name: self.model.joints.iter().map(|j| j.name.as_str()).collect(),
            position: &state.q,
            velocity: &state.qd,
            effort: efforts.unwrap_or(&[]),
        };
        self.sink
            .write(self.channels.joint_states, TOPIC_JOINT_STATES, stamp, &joint_state)?;
        let scene_due = self
            .last_scene
            .is_none_or(|last| time - last >= self.options.scene_interval || time < last);
        if scene_due {
            let scene = self.robot_scene(stamp);
            self.sink
                .write(self.channels.robot_scene, TOPIC_ROBOT_SCENE, stamp, &scene)?;
            self.last_scene = Some(time);
        }
        Ok(())
    }

    /// Records reference keypoints (world frame) at `time`; `constrained` tells, per keypoint, whether
    /// the command mask holds the robot to it.
    pub fn record_reference(
        &mut self,
        time: f64,
        keypoints: &[DVec3],
        constrained: Option<&[bool]>,
    ) -> Result<(), RecorderError> {
        if let Some(bits) = constrained {
            if bits.len() != keypoints.len() {
                return Err(RecorderError::WrongSize {
                    what: "reference keypoint mask",
                    expected: keypoints.len(),
                    got: bits.len(),
                });
            }
        }
        let stamp = Stamp::from_seconds(time)?;
        let spheres = keypoints
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let on = constrained.is_none_or(|bits| bits[i]);
                let color = if on { REFERENCE_ON } else { REFERENCE_OFF };
                sphere(Pose::from_translation(p), 0.06, color)
            })
            .collect();
        let scene = SceneUpdate {
            deletions: vec![],
            entities: vec![SceneEntity::new(
                stamp,
                WORLD_FRAME,
                "reference",
                false,
                primitives(spheres),
            )],
        };
        self.sink
            .write(self.channels.reference_scene, TOPIC_REFERENCE_SCENE, stamp, &scene)
    }

    /// Records the active command mask at `time`.
    pub fn record_mask(&mut self, time: f64, mode: Option<NamedMode>, bits: &[bool]) -> Result<(), RecorderError> {
        if bits.len() != self.mask_names.len() {
            return Err(RecorderError::WrongSize {
                what: "command mask",
                expected: self.mask_names.len(),
                got: bits.len(),
            });
        }
        let stamp = Stamp::from_seconds(time)?;
        let message = CommandMaskMessage {
            timestamp: stamp,
            mode: mode.map(NamedMode::name),
            names: &self.mask_names,
            bits,
            active: bits.iter().filter(|&&b| b).count(),
        };
        self.sink
            .write(self.channels.command_mask, TOPIC_COMMAND_MASK, stamp, &message)
    }

    /// Writes the summary (indexes, statistics, CRCs) and gives the sink back.
    pub fn finish(mut self) -> Result<W, RecorderError> {
        self.sink.writer.finish()?;
        Ok(self.sink.writer.into_inner())
    }

    fn body_transforms(&self, stamp: Stamp, poses: &[Pose]) -> Vec<FrameTransform> {
        self.model
            .bodies
            .iter()
            .zip(poses)
            .map(|(body, pose)| {
                let (parent, local) = match body.parent {
                    None => (WORLD_FRAME, *pose),
                    Some(p) => (self.model.bodies[p].name.as_str(), poses[p].inverse().compose(pose)),
                };
                FrameTransform {
                    timestamp: stamp,
                    parent_frame_id: parent.to_string(),
                    child_frame_id: body.name.clone(),
                    translation: local.translation.into(),
                    rotation: local.rotation.into(),
                }
            })
            .collect()
    }

    fn robot_scene(&self, stamp: Stamp) -> SceneUpdate {
        let entities = self
            .model
            .bodies
            .iter()
            .map(|body| {
                let mut shapes = Primitives::default();
                for collision in &body.collisions {
                    add_shape(&mut shapes, &collision.origin, &collision.shape);
                }
                SceneEntity::new(stamp, &body.name, &body.name, true, shapes)
            })
            .collect();
        SceneUpdate {
            deletions: vec![],
            entities,
        }
    }
}

const ROBOT_COLOR: Color = Color {
    r: 0.55,
    g: 0.62,
    b: 0.72,
    a: 0.9,
};
const REFERENCE_ON: Color = Color {
    r: 1.0,
    g: 0.45,
    b: 0.1,
    a: 0.95,
};
const REFERENCE_OFF: Color = Color {
    r: 0.6,
    g: 0.6,
    b: 0.6,
    a: 0.35,
};

fn add_shape(out: &mut Primitives, origin: &Pose, shape: &Shape) {
    match *shape {
        Shape::Box { half_extents } => out.cubes.push(Cube {
            pose: origin.into(),
            size: (half_extents * 2.0).into(),
            color: ROBOT_COLOR,
        }),
        Shape::Sphere { radius } => out.spheres.push(sphere(*origin, radius, ROBOT_COLOR)),
        Shape::Cylinder { radius, half_length } => out.cylinders.push(cylinder(origin, radius, half_length)),
        Shape::Capsule { radius, half_length } => {
            out.cylinders.push(cylinder(origin, radius, half_length));
            for end in [-half_length, half_length] {
                let cap = origin.compose(&Pose::from_translation(DVec3::new(0.0, 0.0, end)));
                out.spheres.push(sphere(cap, radius, ROBOT_COLOR));
            }
        }
    }
}

fn sphere(pose: Pose, radius: f64, color: Color) -> Sphere {
    Sphere {
        pose: (&pose).into(),
        size: DVec3::splat(2.0 * radius).into(),
        color,
    }
}

/// Foxglove's cylinders, like the model's, run along their local z axis.
fn cylinder(origin: &Pose, radius: f64, half_length: f64) -> Cylinder {
    Cylinder {
        pose: origin.into(),
        size: DVec3::new(2.0 * radius, 2.0 * radius, 2.0 * half_length).into(),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: ROBOT_COLOR,
    }
}

fn primitives(spheres: Vec<Sphere>) -> Primitives {
    Primitives {
        spheres,
        ..Primitives::default()
    }
}
