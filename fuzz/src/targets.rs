//! One target per parser that reads bytes from outside the process, each with valid seed inputs.
//!
//! A target returns whether its parser accepted the input; refusing with an error is the expected
//! outcome for most mutants, and only a panic counts as a crash.

use bytes::Bytes;
use hover_core::motion::deepmimic::{parse_deepmimic, DeepMimicCharacter};
use hover_core::motion::npy::{NpyArray, NpyData};
use hover_core::motion::{bvh, csv, read_library_bytes, write_library, MotionLibrary, SkeletonMapping};
use hover_core::policy::{DenseWeights, MlpPolicy, PolicyWeights};
use hover_core::robot::{parse_urdf, RobotConfig, RobotModel};
use hover_proto::trajectory::{validate_trajectory_chunk, TrajectoryRequirements};
use hover_proto::transfer::{
    checkpoint_dir_name, describe_files, sha256_hex, split, unpack_checkpoint_files, Reassembled, Reassembler,
};
use hover_proto::v1::{
    CheckpointChunk, CheckpointHeader, CheckpointMeta, EnvSpec, Layout, PolicyChunk, PolicyHeader, TrajectoryChunk,
};
use hover_proto::Tensor;
use prost::Message;

/// A parser under test.
pub struct Target {
    pub name: &'static str,
    /// Valid inputs the mutants start from.
    pub seeds: fn() -> Vec<Vec<u8>>,
    /// Parses the input; `true` when it was accepted.
    pub exercise: fn(&[u8]) -> bool,
}

/// Every target, in a fixed order.
pub fn all() -> Vec<Target> {
    vec![
        Target {
            name: "urdf",
            seeds: urdf_seeds,
            exercise: urdf,
        },
        Target {
            name: "robot_config",
            seeds: robot_config_seeds,
            exercise: robot_config,
        },
        Target {
            name: "bvh",
            seeds: bvh_seeds,
            exercise: bvh,
        },
        Target {
            name: "deepmimic_character",
            seeds: deepmimic_character_seeds,
            exercise: deepmimic_character,
        },
        Target {
            name: "deepmimic_motion",
            seeds: deepmimic_motion_seeds,
            exercise: deepmimic_motion,
        },
        Target {
            name: "skeleton_mapping",
            seeds: skeleton_mapping_seeds,
            exercise: skeleton_mapping,
        },
        Target {
            name: "h1_csv",
            seeds: h1_csv_seeds,
            exercise: h1_csv,
        },
        Target {
            name: "npy",
            seeds: npy_seeds,
            exercise: npy,
        },
        Target {
            name: "npz_library",
            seeds: npz_library_seeds,
            exercise: npz_library,
        },
        Target {
            name: "policy_safetensors",
            seeds: policy_seeds,
            exercise: policy_safetensors,
        },
        Target {
            name: "run_config",
            seeds: run_config_seeds,
            exercise: run_config,
        },
        Target {
            name: "run_config_override",
            seeds: override_seeds,
            exercise: run_config_override,
        },
        Target {
            name: "rollout_config",
            seeds: run_config_seeds,
            exercise: rollout_config,
        },
        Target {
            name: "timeline",
            seeds: timeline_seeds,
            exercise: timeline,
        },
        Target {
            name: "env_spec",
            seeds: env_spec_seeds,
            exercise: env_spec,
        },
        Target {
            name: "trajectory_chunk",
            seeds: trajectory_chunk_seeds,
            exercise: trajectory_chunk,
        },
        Target {
            name: "checkpoint_frames",
            seeds: checkpoint_frames_seeds,
            exercise: checkpoint_frames,
        },
        Target {
            name: "checkpoint_stream",
            seeds: checkpoint_frames_seeds,
            exercise: checkpoint_stream,
        },
        Target {
            name: "policy_frames",
            seeds: policy_frames_seeds,
            exercise: policy_frames,
        },
        Target {
            name: "mcap_recording",
            seeds: mcap_seeds,
            exercise: mcap_recording,
        },
    ]
}

/// The target named `name`.
pub fn by_name(name: &str) -> Option<Target> {
    all().into_iter().find(|target| target.name == name)
}

const H1_URDF: &str = include_str!("../../assets/robots/h1/h1.urdf");
const H1_CONFIG: &str = include_str!("../../assets/robots/h1/h1.toml");
const H1_ENV_SPEC: &[u8] = include_bytes!("../../assets/policies/quickstart/student/env_spec.pb");

fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}

fn texts(seeds: &[&str]) -> Vec<Vec<u8>> {
    seeds.iter().map(|s| s.as_bytes().to_vec()).collect()
}

fn urdf_seeds() -> Vec<Vec<u8>> {
    texts(&[H1_URDF])
}

/// The URDF parsed and, when it parses, built into a model with the H1's configuration.
fn urdf(bytes: &[u8]) -> bool {
    let Some(text) = text(bytes) else { return false };
    let Ok(urdf) = parse_urdf(text, "fuzz.urdf") else {
        return false;
    };
    let config = RobotConfig::parse(H1_CONFIG, "h1.toml").expect("embedded config");
    RobotModel::build(&urdf, &config, "h1.toml").is_ok()
}

fn robot_config_seeds() -> Vec<Vec<u8>> {
    texts(&[H1_CONFIG])
}

fn robot_config(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| RobotModel::from_texts(text, "fuzz.toml", H1_URDF, "h1.urdf").is_ok())
}

const BVH: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Foot
    {
      OFFSET 0 -8 2
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 -5 0
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
1 2 3 0 0 0 0 0 0 0 0 0
0 0 0 90 0 0 0 0 90 10 -20 30
0.5 90 -3 -45 12.5 7 1 2 3 4 5 6
";

fn bvh_seeds() -> Vec<Vec<u8>> {
    texts(&[BVH])
}

fn bvh(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| bvh::parse_bvh(text, "fuzz.bvh").is_ok())
}

const CHARACTER: &str = r#"{"Skeleton": {"Joints": [
 {"Name": "root", "Type": "none", "Parent": -1, "AttachX": 0, "AttachY": 0, "AttachZ": 0},
 {"Name": "hip", "Type": "spherical", "Parent": 0, "AttachX": 0, "AttachY": -0.1, "AttachZ": 0.1},
 {"Name": "knee", "Type": "revolute", "Parent": 1, "AttachX": 0, "AttachY": -0.4, "AttachZ": 0},
 {"Name": "foot", "Type": "fixed", "Parent": 2, "AttachX": 0, "AttachY": -0.4, "AttachZ": 0}
]},
"BodyDefs": [{"Name": "foot", "Shape": "box", "AttachX": 0.05, "AttachY": -0.02, "AttachZ": 0,
  "Param0": 0.2, "Param1": 0.04, "Param2": 0.1}]}"#;

const DEEPMIMIC_MOTION: &str = r#"{"Loop": "wrap", "Frames": [
[0.5, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0],
[0.5, 1, 0.9, 0.1, 0.7071, 0, 0.7071, 0, 1, 0, 0, 0, 0.5],
[0.0, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1.5707963267948966]
]}"#;

fn deepmimic_character_seeds() -> Vec<Vec<u8>> {
    texts(&[CHARACTER])
}

/// The character parsed and, when it parses, used to read the seed motion.
fn deepmimic_character(bytes: &[u8]) -> bool {
    let Some(text) = text(bytes) else { return false };
    let Ok(character) = DeepMimicCharacter::parse(text, "fuzz_character.txt") else {
        return false;
    };
    let _ = parse_deepmimic(DEEPMIMIC_MOTION, "motion.txt", &character);
    true
}

fn deepmimic_motion_seeds() -> Vec<Vec<u8>> {
    texts(&[DEEPMIMIC_MOTION])
}

fn deepmimic_motion(bytes: &[u8]) -> bool {
    let character = DeepMimicCharacter::parse(CHARACTER, "character.txt").expect("seed character");
    text(bytes).is_some_and(|text| parse_deepmimic(text, "fuzz_motion.txt", &character).is_ok())
}

fn skeleton_mapping_seeds() -> Vec<Vec<u8>> {
    texts(&[
        include_str!("../../core/src/motion/mappings/cmu.toml"),
        include_str!("../../core/src/motion/mappings/deepmimic.toml"),
    ])
}

fn skeleton_mapping(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| SkeletonMapping::parse(text, "fuzz_mapping.toml").is_ok())
}

/// Frames of the first built-in clip in the H1 CSV convention.
fn h1_csv_text(frames: usize) -> String {
    let library = hover_core::motion::builtin::library();
    let clip = &library.clips()[0];
    let f = clip.frames();
    let mut text = String::new();
    for i in 0..frames.min(clip.num_frames()) {
        let mut row: Vec<String> = f.root_positions[i].to_array().iter().map(f64::to_string).collect();
        row.extend(f.root_rotations[i].to_array().iter().map(f64::to_string));
        row.extend(f.joint_positions[i].iter().map(f64::to_string));
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

fn h1_csv_seeds() -> Vec<Vec<u8>> {
    vec![h1_csv_text(12).into_bytes()]
}

fn h1_csv(bytes: &[u8]) -> bool {
    text(bytes)
        .is_some_and(|text| csv::parse_csv(text, "fuzz.csv", "fuzz", RobotModel::h1_cached(), csv::CSV_FPS).is_ok())
}

fn npy_seeds() -> Vec<Vec<u8>> {
    vec![
        NpyArray::new(vec![2, 3], NpyData::Float(vec![0.5, -1.0, 2.0, 1e-3, 7.0, 8.0])).to_bytes(),
        NpyArray::new(vec![3], NpyData::Int(vec![1, -2, 3])).to_bytes(),
        NpyArray::new(vec![2], NpyData::Str(vec!["left_knee".into(), "torso".into()])).to_bytes(),
    ]
}

fn npy(bytes: &[u8]) -> bool {
    NpyArray::from_bytes(bytes).is_ok()
}

fn npz_library_seeds() -> Vec<Vec<u8>> {
    let model = RobotModel::h1_cached();
    let clip = csv::parse_csv(&h1_csv_text(12), "seed.csv", "seed", model, csv::CSV_FPS).expect("seed clip");
    let mut library = MotionLibrary::new();
    library.push(clip).expect("one clip");
    let path = std::env::temp_dir().join(format!("hover-fuzz-seed-{}.npz", std::process::id()));
    write_library(&path, model, &library).expect("seed library written");
    let bytes = std::fs::read(&path).expect("seed library read");
    let _ = std::fs::remove_file(&path);
    vec![bytes]
}

fn npz_library(bytes: &[u8]) -> bool {
    read_library_bytes(bytes, RobotModel::h1_cached(), "fuzz.npz").is_ok()
}

/// A small Gaussian policy (4 inputs, 3 hidden, 2 outputs) in the wire format.
fn small_policy() -> Vec<u8> {
    let weights = PolicyWeights {
        layers: vec![
            DenseWeights {
                inputs: 4,
                outputs: 3,
                weight: (0..12).map(|i| i as f32 * 0.1 - 0.5).collect(),
                bias: vec![0.1, -0.2, 0.3],
            },
            DenseWeights {
                inputs: 3,
                outputs: 2,
                weight: vec![0.5, -0.25, 1.0, 0.0, 2.0, -1.0],
                bias: vec![0.0, 0.5],
            },
        ],
        normalizer_mean: vec![0.0, 1.0, -1.0, 0.5],
        normalizer_var: vec![1.0, 2.0, 0.5, 1e-4],
        obs_clip: 5.0,
        obs_epsilon: 1e-5,
        log_std: Some(vec![-0.7, 0.0]),
    };
    weights.to_safetensors().expect("seed policy encodes")
}

fn policy_seeds() -> Vec<Vec<u8>> {
    vec![small_policy()]
}

/// The policy decoded and, when it decodes, run on one row of zeros: an accepted policy must act.
fn policy_safetensors(bytes: &[u8]) -> bool {
    act(bytes)
}

fn act(bytes: &[u8]) -> bool {
    match MlpPolicy::from_safetensors(bytes) {
        Ok(policy) => policy.forward(&vec![0.0; policy.input_size()], 1).is_ok(),
        Err(_) => false,
    }
}

fn run_config_seeds() -> Vec<Vec<u8>> {
    texts(&[
        include_str!("../../configs/quickstart.toml"),
        include_str!("../../configs/hover_official.toml"),
    ])
}

fn run_config(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| hover_config::RunConfig::parse(text, "fuzz.toml", &[]).is_ok())
}

fn override_seeds() -> Vec<Vec<u8>> {
    texts(&[
        "env.num_envs=16",
        "ppo.learning_rate=1e-3",
        "env.randomization.friction.enabled=false",
        "env.masks.sampler.named_probability=0.25",
        "motions.include=[\"stand_\", \"wave_\"]",
        "schedule.oracle_minutes=0.5",
    ])
}

/// One `--set` override over the quickstart, as given on a command line.
fn run_config_override(bytes: &[u8]) -> bool {
    let Some(text) = text(bytes) else { return false };
    let quickstart = include_str!("../../configs/quickstart.toml");
    hover_config::RunConfig::parse(quickstart, "quickstart.toml", &[text.to_string()]).is_ok()
}

/// The run config as an actor reads it from the coordinator.
fn rollout_config(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| hover_actor::role::RolloutConfig::from_toml(text).is_ok())
}

fn timeline_seeds() -> Vec<Vec<u8>> {
    texts(&[
        "end = 12.0\n\n[[segment]]\nstart = 0.0\nmode = \"humanplus\"\n\n[[segment]]\nstart = 4.0\nmode = \"left_hand\"\n",
        "[[segment]]\nstart = 0\nmode = \"OmniH2O\"\n[[segment]]\nstart = 2.5\nmode = \"head\"\n",
    ])
}

fn timeline(bytes: &[u8]) -> bool {
    text(bytes).is_some_and(|text| hover_deploy::timeline::Timeline::from_toml_str(text, "fuzz_timeline.toml").is_ok())
}

fn env_spec_seeds() -> Vec<Vec<u8>> {
    vec![H1_ENV_SPEC.to_vec()]
}

/// The spec decoded, validated and compared with the H1's, as at registration.
fn env_spec(bytes: &[u8]) -> bool {
    let Ok(spec) = EnvSpec::decode(bytes) else { return false };
    let h1 = EnvSpec::decode(H1_ENV_SPEC).expect("embedded spec");
    let _ = h1.diff(&spec);
    spec.validate().is_ok()
}

fn small_spec() -> EnvSpec {
    let layout = |name: &str, size| Layout {
        name: name.to_string(),
        size,
        slices: vec![],
    };
    EnvSpec {
        observations: vec![layout("student", 3), layout("critic", 2)],
        action_size: 2,
        ..Default::default()
    }
}

/// A tensor of distinct positive values (standard deviations must be positive).
fn tensor(name: &str, shape: &[u32]) -> Tensor {
    let count = shape.iter().product::<u32>() as usize;
    Tensor::from_f32(
        name,
        shape,
        &(0..count).map(|i| i as f32 * 0.25 + 0.5).collect::<Vec<_>>(),
    )
    .expect("seed tensor")
}

fn trajectory_chunk_seeds() -> Vec<Vec<u8>> {
    let (steps, envs) = (2, 3);
    let chunk = TrajectoryChunk {
        steps,
        envs,
        observations: vec![
            tensor("student", &[steps, envs, 3]),
            tensor("critic", &[steps, envs, 2]),
        ],
        bootstrap_observations: vec![tensor("student", &[envs, 3]), tensor("critic", &[envs, 2])],
        actions: Some(tensor("actions", &[steps, envs, 2])),
        rewards: Some(tensor("rewards", &[steps, envs])),
        log_probs: Some(tensor("log_probs", &[steps, envs])),
        action_means: Some(tensor("action_means", &[steps, envs, 2])),
        action_stds: Some(tensor("action_stds", &[steps, envs, 2])),
        terminated: vec![0, 0, 1, 0, 0, 0].into(),
        truncated: vec![0, 0, 0, 0, 1, 0].into(),
        // One truncated step: the critic's observation of the state it ended in.
        final_observations: vec![tensor("critic", &[1, 2])],
        ..Default::default()
    };
    vec![chunk.encode_to_vec()]
}

/// The chunk decoded and validated as the learner does for PPO; a valid chunk's tensors are read.
fn trajectory_chunk(bytes: &[u8]) -> bool {
    let Ok(chunk) = TrajectoryChunk::decode(bytes) else {
        return false;
    };
    let requirements = TrajectoryRequirements {
        observations: vec!["student".into(), "critic".into()],
        policy_gradient: true,
    };
    if validate_trajectory_chunk(&chunk, &small_spec(), &requirements).is_err() {
        return false;
    }
    let read = chunk
        .observations
        .iter()
        .chain(chunk.actions.iter())
        .chain(chunk.rewards.iter());
    read.map(|t| t.to_f32_vec().len()).sum::<usize>() > 0
}

/// Length-delimited frames, the way a stream delivers them one message at a time.
fn frames<M: Message>(messages: impl Iterator<Item = M>) -> Vec<u8> {
    let mut bytes = Vec::new();
    for message in messages {
        message.encode_length_delimited(&mut bytes).expect("a Vec grows");
    }
    bytes
}

fn reassemble<M: Message + Default + hover_proto::transfer::ChunkMessage>(
    mut bytes: &[u8],
) -> Option<Reassembled<M::Header>> {
    let mut reassembler = Reassembler::new(1 << 20);
    while !bytes.is_empty() {
        let message = M::decode_length_delimited(&mut bytes).ok()?;
        if let Some(done) = reassembler.push_message(message).ok()? {
            return Some(done);
        }
    }
    None
}

fn checkpoint_frames_seeds() -> Vec<Vec<u8>> {
    let files: [(&str, &[u8]); 2] = [
        ("learner_manifest.json", b"{\"iteration\": 3}"),
        ("tensors.bin", &[7u8; 40]),
    ];
    let payload: Vec<u8> = files.iter().flat_map(|(_, data)| data.iter().copied()).collect();
    let header = CheckpointHeader {
        meta: Some(CheckpointMeta {
            id: "000003-oracle".into(),
            run: "fuzz".into(),
            phase: "oracle".into(),
            iteration: 3,
            size: payload.len() as u64,
            sha256: sha256_hex(&payload),
            files: describe_files(files.iter().map(|(name, data)| (*name, *data))),
            ..Default::default()
        }),
        total_size: payload.len() as u64,
    };
    vec![frames(split::<CheckpointChunk>(header, Bytes::from(payload), 16))]
}

/// Frames reassembled; a whole transfer is unpacked into its files as a puller does.
fn checkpoint_frames(bytes: &[u8]) -> bool {
    let Some(done) = reassemble::<CheckpointChunk>(bytes) else {
        return false;
    };
    checkpoint_dir_name(&done.header).is_ok() && unpack_checkpoint_files(&done.header, &done.payload).is_ok()
}

/// Frames streamed into a directory as `hover checkpoints pull` and `hover-deploy pull` receive them
/// (`receive_checkpoint_files`, file by file as the frames arrive). Whatever the frames say, nothing is
/// written beside the directory: a name that climbs out of it would be a crash.
fn checkpoint_stream(mut bytes: &[u8]) -> bool {
    let mut messages = Vec::new();
    while !bytes.is_empty() {
        let Ok(message) = CheckpointChunk::decode_length_delimited(&mut bytes) else {
            break;
        };
        messages.push(Ok::<_, tonic::Status>(message));
    }
    let scratch = tempfile::tempdir().expect("a scratch directory");
    let dir = scratch.path().join("pulled");
    std::fs::create_dir(&dir).expect("the pull's directory");
    let received = current_thread_runtime().block_on(hover_proto::receive_files::receive_checkpoint_files(
        tokio_stream::iter(messages),
        1 << 20,
        &dir,
    ));
    let beside: Vec<_> = std::fs::read_dir(scratch.path())
        .expect("the scratch directory lists")
        .filter_map(|entry| entry.ok().map(|e| e.file_name()))
        .filter(|name| name != "pulled")
        .collect();
    assert!(beside.is_empty(), "the stream wrote outside its directory: {beside:?}");
    received.is_ok()
}

fn current_thread_runtime() -> &'static tokio::runtime::Runtime {
    static RUNTIME: std::sync::OnceLock<tokio::runtime::Runtime> = std::sync::OnceLock::new();
    RUNTIME.get_or_init(|| {
        tokio::runtime::Builder::new_current_thread()
            .build()
            .expect("a current-thread runtime")
    })
}

fn policy_frames_seeds() -> Vec<Vec<u8>> {
    let payload = small_policy();
    let header = PolicyHeader {
        version: 4,
        network: "oracle".into(),
        iteration: 9,
        total_size: payload.len() as u64,
    };
    vec![frames(split::<PolicyChunk>(header, Bytes::from(payload), 256))]
}

/// Frames reassembled; a whole transfer is decoded into a policy and run, as an actor does.
fn policy_frames(bytes: &[u8]) -> bool {
    reassemble::<PolicyChunk>(bytes).is_some_and(|done| act(&done.payload))
}

fn mcap_seeds() -> Vec<Vec<u8>> {
    [false, true].into_iter().map(recording).collect()
}

/// A short recording of a standing then waving H1, as `hover-deploy run --record` writes.
fn recording(compress: bool) -> Vec<u8> {
    use hover_core::command::NamedMode;
    use hover_core::state::RobotState;
    use hover_deploy::mcap_recorder::{McapRecorder, RecorderOptions};

    let model = RobotModel::h1_cached();
    let options = RecorderOptions {
        scene_interval: 0.05,
        compress,
        chunk_size: 2048,
    };
    let names: Vec<String> = (0..6).map(|i| format!("element_{i}")).collect();
    let cursor = std::io::Cursor::new(Vec::new());
    let mut recorder = McapRecorder::new(cursor, model, names, options).expect("recorder");
    let mut state = RobotState::default_standing(model);
    for tick in 0..6 {
        let t = tick as f64 * 0.02;
        state.q[0] = 0.1 * tick as f64;
        recorder.record_state(t, &state, None).expect("state recorded");
        let frame = hover_core::kinematics::body_poses(model, &state.root, &state.q);
        let keypoints = hover_core::kinematics::keypoint_positions(model, &frame);
        recorder
            .record_reference(t, &keypoints, None)
            .expect("reference recorded");
        let bits: Vec<bool> = (0..6).map(|i| (i + tick) % 2 == 0).collect();
        recorder
            .record_mask(t, Some(NamedMode::Head), &bits)
            .expect("mask recorded");
    }
    recorder.finish().expect("recording finished").into_inner()
}

fn mcap_recording(bytes: &[u8]) -> bool {
    hover_deploy::recording_check::verify_recording(bytes).is_ok()
}
