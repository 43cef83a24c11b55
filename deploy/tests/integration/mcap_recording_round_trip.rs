//! An MCAP recording of synthetic H1 states read back: summary, statistics and message counts per topic,
//! CRCs (a corrupted byte anywhere makes reading fail), and message contents held against forward
//! kinematics and the robot model's collision shapes.

use std::collections::HashMap;
use std::io::Cursor;

use hover_core::command::NamedMode;
use hover_core::kinematics;
use hover_core::math::{quat_from_rpy, DQuat, DVec3, Pose};
use hover_core::robot::{RobotModel, Shape};
use hover_core::state::RobotState;
use hover_deploy::mcap_recorder::{
    McapRecorder, RecorderError, RecorderOptions, TOPIC_COMMAND_MASK, TOPIC_JOINT_STATES, TOPIC_REFERENCE_SCENE,
    TOPIC_ROBOT_SCENE, TOPIC_TRANSFORMS,
};
use hover_deploy::recording_check::verify_recording;
use serde_json::Value;

const TICKS: usize = 20;
const DT: f64 = 0.02;

fn poses(model: &RobotModel) -> Vec<RobotState> {
    let mut standing = RobotState::default_standing(model);
    standing.qd = (0..19).map(|i| 0.1 * i as f64).collect();
    let mut arms_up = standing.clone();
    for name in ["left_shoulder_pitch", "right_shoulder_pitch"] {
        arms_up.q[model.joint_index(name).unwrap()] = -1.2;
    }
    let mut turned = standing.clone();
    turned.root = Pose::new(DVec3::new(0.3, -0.2, 0.95), quat_from_rpy(0.1, -0.05, 1.1));
    turned.q[model.joint_index("torso").unwrap()] = 0.4;
    turned.q[model.joint_index("left_knee").unwrap()] = 1.3;
    vec![standing, arms_up, turned]
}

fn mask_names() -> Vec<String> {
    (0..49).map(|i| format!("element_{i}")).collect()
}

fn mask_bits(k: usize) -> Vec<bool> {
    (0..49).map(|i| (i + k).is_multiple_of(3)).collect()
}

fn recording(model: &RobotModel) -> Vec<u8> {
    recording_with(model, true)
}

fn recording_with(model: &RobotModel, compress: bool) -> Vec<u8> {
    let options = RecorderOptions {
        scene_interval: 0.099,
        compress,
        chunk_size: 4096,
    };
    let mut recorder = McapRecorder::new(Cursor::new(Vec::new()), model, mask_names(), options).unwrap();
    let states = poses(model);
    for k in 0..TICKS {
        let t = k as f64 * DT;
        let state = &states[k % states.len()];
        let efforts: Vec<f64> = (0..19).map(|i| i as f64 - 9.0).collect();
        recorder.record_state(t, state, Some(&efforts)).unwrap();
        let frame = kinematics::body_poses(model, &state.root, &state.q);
        let keypoints = kinematics::keypoint_positions(model, &frame);
        let constrained: Vec<bool> = (0..keypoints.len()).map(|i| i % 2 == 0).collect();
        recorder.record_reference(t, &keypoints, Some(&constrained)).unwrap();
        if k % 5 == 0 {
            recorder
                .record_mask(t, Some(NamedMode::TwoHands), &mask_bits(k))
                .unwrap();
        }
    }
    recorder.finish().unwrap().into_inner()
}

fn messages(bytes: &[u8], topic: &str) -> Vec<(u64, Value)> {
    mcap::MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, serde_json::from_slice(&m.data).unwrap()))
        .collect()
}

#[test]
fn the_summary_and_statistics_count_every_message() {
    let model = RobotModel::h1();
    let bytes = recording(&model);
    let check = verify_recording(&bytes).unwrap();
    let expected = [
        (TOPIC_TRANSFORMS, "foxglove.FrameTransforms", TICKS as u64),
        (TOPIC_JOINT_STATES, "hover.JointState", TICKS as u64),
        (TOPIC_ROBOT_SCENE, "foxglove.SceneUpdate", 4),
        (TOPIC_REFERENCE_SCENE, "foxglove.SceneUpdate", TICKS as u64),
        (TOPIC_COMMAND_MASK, "hover.CommandMask", 4),
    ];
    assert_eq!(check.topics.len(), expected.len());
    for (topic, schema, count) in expected {
        let summary = &check.topics[topic];
        assert_eq!(summary.schema_name, schema, "{topic}");
        assert_eq!(summary.schema_encoding, "jsonschema");
        assert_eq!(summary.message_encoding, "json");
        assert_eq!(summary.messages, count, "{topic}");
        assert_eq!(messages(&bytes, topic).len() as u64, count, "{topic} read back");
    }
    assert_eq!(check.channel_count, 5);
    assert_eq!(check.schema_count, 4, "both scene topics share one schema");
    assert_eq!(check.message_count, 2 * 20 + 4 + 20 + 4);
    assert!(check.chunk_count > 1, "a 4 kB chunk size splits the file");
    assert_eq!(check.end_time, ((TICKS - 1) as f64 * DT * 1e9).round() as u64);

    // The library's own summary reader agrees.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, check.message_count);
    assert_eq!(stats.channel_count, 5);
    assert_eq!(stats.schema_count, 4);
    assert_eq!(stats.chunk_count as u64, check.chunk_count);
    assert_eq!(summary.chunk_indexes.len() as u64, check.chunk_count);
    let schema_text = &summary
        .schemas
        .values()
        .find(|s| s.name == "foxglove.FrameTransforms")
        .unwrap()
        .data;
    let schema: Value = serde_json::from_slice(schema_text).unwrap();
    assert_eq!(schema["title"], "foxglove.FrameTransforms");
}

#[test]
fn a_corrupted_byte_anywhere_fails_the_read() {
    let model = RobotModel::h1();
    let bytes = recording(&model);
    let positions = 97;
    for i in 0..positions {
        let at = i * (bytes.len() - 1) / (positions - 1);
        let mut corrupted = bytes.clone();
        corrupted[at] ^= 0x5a;
        assert!(
            verify_recording(&corrupted).is_err(),
            "a flipped byte at {at} of {} went unnoticed",
            bytes.len()
        );
    }
    let mut truncated = bytes.clone();
    truncated.truncate(bytes.len() - 100);
    assert!(verify_recording(&truncated).is_err());
}

/// Found by `hover-fuzz`: in an uncompressed chunk, a record that claims more bytes than the chunk
/// holds made the `mcap` reader subtract past zero and panic.
#[test]
fn regression_a_record_longer_than_its_chunk_is_an_error_not_a_panic() {
    let model = RobotModel::h1();
    let mut bytes = recording_with(&model, false);
    let u64_at = |bytes: &[u8], at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    // Records after the 8-byte magic: opcode (1 byte), length (8), body. 0x06 is a chunk.
    let mut at = 8;
    while bytes[at] != 0x06 {
        at += 9 + u64_at(&bytes, at + 1);
    }
    // The chunk's body: start and end times, uncompressed size (8 each), CRC (4), the compression's
    // name (a 4-byte length and the name), the records' length (8), then the records.
    let body = at + 9;
    let name_len = u32::from_le_bytes(bytes[body + 28..body + 32].try_into().unwrap()) as usize;
    let records_len = u64_at(&bytes, body + 32 + name_len);
    let first_record = body + 32 + name_len + 8;
    bytes[body + 24..body + 28].copy_from_slice(&0u32.to_le_bytes()); // no CRC to stop at first
    bytes[first_record + 1..first_record + 9].copy_from_slice(&(records_len as u64 + 16).to_le_bytes());
    let error = verify_recording(&bytes).unwrap_err();
    assert!(error.to_string().starts_with("MCAP"), "{error}");
}

/// World pose of `frame` from one FrameTransforms message, chaining parent transforms up to the world.
fn world_pose(message: &Value, frame: &str) -> Pose {
    let mut by_child: HashMap<String, (String, Pose)> = HashMap::new();
    for t in message["transforms"].as_array().unwrap() {
        let v = |x: &Value| x.as_f64().unwrap();
        let tr = &t["translation"];
        let r = &t["rotation"];
        let pose = Pose::new(
            DVec3::new(v(&tr["x"]), v(&tr["y"]), v(&tr["z"])),
            DQuat::from_xyzw(v(&r["x"]), v(&r["y"]), v(&r["z"]), v(&r["w"])),
        );
        by_child.insert(
            t["child_frame_id"].as_str().unwrap().to_string(),
            (t["parent_frame_id"].as_str().unwrap().to_string(), pose),
        );
    }
    let mut pose = Pose::IDENTITY;
    let mut current = frame.to_string();
    while current != "world" {
        let (parent, local) = &by_child[&current];
        pose = local.compose(&pose);
        current = parent.clone();
    }
    pose
}

#[test]
fn the_transforms_reproduce_forward_kinematics() {
    let model = RobotModel::h1();
    let bytes = recording(&model);
    let transforms = messages(&bytes, TOPIC_TRANSFORMS);
    let states = poses(&model);
    for (k, (log_time, message)) in transforms.iter().enumerate() {
        assert_eq!(*log_time, (k as f64 * DT * 1e9).round() as u64);
        let state = &states[k % states.len()];
        let expected = kinematics::body_poses(&model, &state.root, &state.q);
        assert_eq!(message["transforms"].as_array().unwrap().len(), model.bodies.len());
        for (body, want) in model.bodies.iter().zip(&expected) {
            let got = world_pose(message, &body.name);
            assert!(
                (got.translation - want.translation).length() < 1e-9,
                "tick {k} {}: {} vs {}",
                body.name,
                got.translation,
                want.translation
            );
            // |q1 · q2| = cos(θ/2): compared directly, as acos near 1 would amplify rounding.
            assert!(
                1.0 - got.rotation.dot(want.rotation).abs() < 1e-12,
                "tick {k} {}: {} vs {}",
                body.name,
                got.rotation,
                want.rotation
            );
        }
    }
}

#[test]
fn the_robot_scene_has_one_primitive_set_per_body_from_its_collision_shapes() {
    let model = RobotModel::h1();
    let bytes = recording(&model);
    let (_, scene) = &messages(&bytes, TOPIC_ROBOT_SCENE)[0];
    let entities = scene["entities"].as_array().unwrap();
    assert_eq!(entities.len(), model.bodies.len());
    for (entity, body) in entities.iter().zip(&model.bodies) {
        assert_eq!(entity["frame_id"], body.name.as_str());
        assert_eq!(entity["frame_locked"], true);
        let (mut cubes, mut spheres, mut cylinders) = (0, 0, 0);
        for c in &body.collisions {
            match c.shape {
                Shape::Box { .. } => cubes += 1,
                Shape::Sphere { .. } => spheres += 1,
                Shape::Cylinder { .. } => cylinders += 1,
                Shape::Capsule { .. } => {
                    cylinders += 1;
                    spheres += 2;
                }
            }
        }
        let count = |key: &str| entity[key].as_array().unwrap().len();
        assert_eq!(
            (count("cubes"), count("spheres"), count("cylinders")),
            (cubes, spheres, cylinders),
            "{}",
            body.name
        );
    }
    let total: usize = model.bodies.iter().map(|b| b.collisions.len()).sum();
    assert!(total > 20, "the H1 has collision shapes on every body");
}

#[test]
fn joint_states_reference_and_mask_carry_their_values() {
    let model = RobotModel::h1();
    let bytes = recording(&model);
    let states = poses(&model);
    let joint_states = messages(&bytes, TOPIC_JOINT_STATES);
    let (_, second) = &joint_states[1];
    let floats = |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    assert_eq!(second["name"][4], "left_ankle");
    // JSON numbers are written exactly; serde_json parses them to within an ulp or so.
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-14 * y.abs().max(1.0))
    };
    assert!(close(&floats(&second["position"]), &states[1].q));
    assert!(close(&floats(&second["velocity"]), &states[1].qd));
    assert_eq!(floats(&second["effort"])[0], -9.0);

    let reference = messages(&bytes, TOPIC_REFERENCE_SCENE);
    let spheres = reference[2].1["entities"][0]["spheres"].as_array().unwrap().clone();
    assert_eq!(spheres.len(), 23);
    let frame = kinematics::body_poses(&model, &states[2].root, &states[2].q);
    let head = kinematics::keypoint_positions(&model, &frame)[22];
    assert!((spheres[22]["pose"]["position"]["z"].as_f64().unwrap() - head.z).abs() < 1e-12);
    assert_ne!(
        spheres[0]["color"], spheres[1]["color"],
        "constrained keypoints stand out"
    );

    let masks = messages(&bytes, TOPIC_COMMAND_MASK);
    let (_, mask) = &masks[1];
    assert_eq!(mask["mode"], "two_hands");
    assert_eq!(mask["names"].as_array().unwrap().len(), 49);
    let bits: Vec<bool> = mask["bits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_bool().unwrap())
        .collect();
    assert_eq!(bits, mask_bits(5));
    assert_eq!(mask["active"], bits.iter().filter(|&&b| b).count());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let model = RobotModel::h1();
    let mut recorder = McapRecorder::new(
        Cursor::new(Vec::new()),
        &model,
        mask_names(),
        RecorderOptions::default(),
    )
    .unwrap();
    let mut state = RobotState::default_standing(&model);
    assert!(matches!(
        recorder.record_state(f64::NAN, &state, None),
        Err(RecorderError::BadTime(_))
    ));
    assert!(matches!(
        recorder.record_state(-1.0, &state, None),
        Err(RecorderError::BadTime(_))
    ));
    assert!(matches!(
        recorder.record_state(0.0, &state, Some(&[0.0; 3])),
        Err(RecorderError::WrongSize { what: "efforts", .. })
    ));
    assert!(matches!(
        recorder.record_mask(0.0, None, &[true; 3]),
        Err(RecorderError::WrongSize { .. })
    ));
    state.q.pop();
    assert!(matches!(
        recorder.record_state(0.0, &state, None),
        Err(RecorderError::WrongSize { what: "state.q", .. })
    ));
    // Non-finite values are recorded, as JSON null.
    let mut state = RobotState::default_standing(&model);
    state.qd[0] = f64::NAN;
    recorder.record_state(0.0, &state, None).unwrap();
    let bytes = recorder.finish().unwrap().into_inner();
    let (_, joint_state) = &messages(&bytes, TOPIC_JOINT_STATES)[0];
    assert!(joint_state["velocity"][0].is_null());
    verify_recording(&bytes).unwrap();
}

#[test]
fn an_uncompressed_recording_verifies_the_same() {
    let model = RobotModel::h1();
    let options = RecorderOptions {
        compress: false,
        ..RecorderOptions::default()
    };
    let mut recorder = McapRecorder::new(Cursor::new(Vec::new()), &model, mask_names(), options).unwrap();
    for k in 0..5 {
        recorder
            .record_state(k as f64 * DT, &RobotState::default_standing(&model), None)
            .unwrap();
    }
    let bytes = recorder.finish().unwrap().into_inner();
    let check = verify_recording(&bytes).unwrap();
    assert_eq!(check.topics[TOPIC_TRANSFORMS].messages, 5);
    assert_eq!(check.topics[TOPIC_ROBOT_SCENE].messages, 1);
    let mut corrupted = bytes.clone();
    let middle = bytes.len() / 3;
    corrupted[middle] ^= 0x01;
    assert!(verify_recording(&corrupted).is_err());
}

fn schemaless_file(emit_statistics: bool) -> Vec<u8> {
    let mut writer = mcap::WriteOptions::new()
        .emit_statistics(emit_statistics)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let channel = writer.add_channel(0, "/x", "json", &Default::default()).unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 1,
        log_time: 1,
        publish_time: 1,
    };
    writer.write_to_known_channel(&header, b"{}").unwrap();
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

#[test]
fn a_file_without_statistics_is_reported_and_one_without_schemas_reads() {
    assert!(matches!(
        verify_recording(&schemaless_file(false)),
        Err(hover_deploy::recording_check::RecordingCheckError::NoStatistics)
    ));
    let check = verify_recording(&schemaless_file(true)).unwrap();
    assert_eq!(check.topics["/x"].schema_name, "");
    assert_eq!(check.topics["/x"].messages, 1);
}
