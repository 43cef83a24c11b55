//! Writes a short MCAP recording of the H1 waving its arms, to open in Foxglove: link frames, collision
//! shapes, reference keypoints, joint states and a command mask switching modes. Then verifies it.
//!
//! `cargo run -p hover-deploy --example record_demo -- h1_demo.mcap`

use std::fs::File;
use std::io::BufWriter;

use hover_core::command::NamedMode;
use hover_core::kinematics;
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use hover_deploy::mcap_recorder::{McapRecorder, RecorderOptions};
use hover_deploy::recording_check::verify_recording;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "h1_demo.mcap".into());
    let model = RobotModel::h1();
    let names: Vec<String> = model.keypoints.iter().map(|k| format!("keypoint.{}", k.name)).collect();
    let file = BufWriter::new(File::create(&path)?);
    let mut recorder = McapRecorder::new(file, &model, names, RecorderOptions::default())?;
    let shoulders = ["left_shoulder_roll", "right_shoulder_roll"].map(|n| model.joint_index(n).expect("H1 joint"));
    let hands = ["left_hand_keypoint", "right_hand_keypoint"].map(|n| model.keypoint_index(n).expect("H1 keypoint"));
    let started = std::time::Instant::now();
    for k in 0..500 {
        let t = k as f64 * 0.02;
        let mut state = RobotState::default_standing(&model);
        let wave = (t * 2.0).sin();
        state.q[shoulders[0]] = 0.6 + 0.5 * wave;
        state.q[shoulders[1]] = -0.6 - 0.5 * wave;
        state.qd[shoulders[0]] = wave;
        recorder.record_state(t, &state, None)?;
        // The reference leads the robot by a little.
        let mut reference = state.clone();
        reference.q[shoulders[0]] = 0.6 + 0.5 * ((t + 0.1) * 2.0).sin();
        let poses = kinematics::body_poses(&model, &reference.root, &reference.q);
        let keypoints = kinematics::keypoint_positions(&model, &poses);
        let mode = if t < 5.0 { NamedMode::TwoHands } else { NamedMode::Full };
        let bits: Vec<bool> = (0..keypoints.len())
            .map(|i| mode == NamedMode::Full || hands.contains(&i))
            .collect();
        recorder.record_reference(t, &keypoints, Some(&bits))?;
        recorder.record_mask(t, Some(mode), &bits)?;
    }
    recorder.finish()?;
    let per_tick = started.elapsed().as_secs_f64() / 500.0;
    let summary = verify_recording(&std::fs::read(&path)?)?;
    println!(
        "{path}: {} messages in {} chunks, {:.1} µs of recording per 50 Hz tick (state, reference, mask)",
        summary.message_count,
        summary.chunk_count,
        per_tick * 1e6
    );
    for (topic, t) in &summary.topics {
        println!("  {topic:24} {:26} {:>5} messages", t.schema_name, t.messages);
    }
    Ok(())
}
