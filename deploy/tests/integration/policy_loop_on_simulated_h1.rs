//! The policy loop end to end on the simulated H1, on simulated time: a student-shaped policy driven by a
//! played-back clip under a timeline of mode switches, recorded to MCAP; the report, the recording and
//! the segments agree with the run.

use crate::common;
use std::io::Cursor;

use hover_actor::sim::SimConfig;
use hover_core::command::NamedMode;
use hover_core::motion::builtin;
use hover_core::obs::StudentLayout;
use hover_core::robot::RobotModel;
use hover_deploy::clip_player::ClipPlayer;
use hover_deploy::mcap_recorder::{self, McapRecorder, RecorderOptions};
use hover_deploy::recording_check::verify_recording;
use hover_deploy::runtime::{LoopClock, Runtime, RuntimeConfig, RuntimeError};
use hover_deploy::sim_robot::{SimRobot, StampClock};
use hover_deploy::timeline::Timeline;

const TIMELINE: &str = r#"
[[segment]]
start = 0.0
mode = "full"

[[segment]]
start = 0.4
mode = "two_hands"

[[segment]]
start = 0.8
mode = "humanplus"
"#;

#[test]
fn a_simulated_run_reports_every_segment_and_records_every_tick() {
    let model = RobotModel::h1();
    let inputs = StudentLayout::new(&model).student.len();
    // Small weights: the targets stay near the default pose. With the training gains such a fixed-target
    // stand lasts about 1.8 s in this simulator (docs/simulation.md), longer than the test's 1.2 s.
    let policy = common::policies::random_policy(7, inputs, &[32], model.num_joints(), 0.05);
    let config = RuntimeConfig {
        duration: 1.2,
        realtime: false,
        ..RuntimeConfig::default()
    };
    let runtime = Runtime::new(&model, policy, config).unwrap();
    let layout = runtime.command_layout().clone();
    let clip = builtin::library()
        .by_name("stand_0")
        .cloned()
        .expect("the built-in library has stand_0");
    let mut source = ClipPlayer::new(clip.clone(), layout.clone());
    let mut evaluation = ClipPlayer::new(clip, layout.clone());
    let initial = evaluation.frame_at(0.0).robot_state();
    let mut robot = SimRobot::new(&model, &SimConfig::default(), &initial, StampClock::Simulated).unwrap();
    let timeline = Timeline::from_toml_str(TIMELINE, "test timeline").unwrap();
    let names = layout.elements.iter().map(|e| e.name.clone()).collect();
    let mut recorder = McapRecorder::new(Cursor::new(Vec::new()), &model, names, RecorderOptions::default()).unwrap();

    let report = runtime
        .run(
            &mut robot,
            &mut source,
            &timeline,
            Some(&mut recorder),
            Some(&mut evaluation),
            LoopClock::Simulated,
        )
        .unwrap();

    assert_eq!(report.ticks, 60);
    assert_eq!(
        report.fell_at_s, None,
        "a near-default-pose policy keeps the robot up for 1.2 s"
    );
    let modes: Vec<NamedMode> = report.segments.iter().map(|s| s.mode).collect();
    assert_eq!(modes, [NamedMode::Full, NamedMode::TwoHands, NamedMode::HumanPlus]);
    let frames: Vec<usize> = report.segments.iter().map(|s| s.frames).collect();
    assert_eq!(frames, [20, 20, 20]);
    assert_eq!(report.segments[0].tracked_keypoints, 23);
    assert_eq!(report.segments[1].tracked_keypoints, 2);
    assert_eq!(report.segments[2].tracked_keypoints, 0);
    for s in &report.segments {
        assert!(s.mpjpe_mm.is_finite() && s.mpjpe_mm > 0.0, "{s:?}");
        assert!(
            s.mpjpe_mm < 500.0,
            "a standing robot is within half a metre of a standing reference: {s:?}"
        );
    }
    assert!((report.timing.mean_period - 0.02).abs() < 1e-9);
    assert!(report.timing.inference_mean > 0.0);
    assert_eq!(report.safety.ticks, 60);
    assert_eq!(
        report.safety.active_ticks, 60,
        "fresh state and commands are never damped"
    );
    assert_eq!(report.command_samples_rejected, 0);
    assert_eq!(report.observation_errors, 0);

    let bytes = recorder.finish().unwrap().into_inner();
    let summary = verify_recording(&bytes).unwrap();
    let count = |topic: &str| summary.topics[topic].messages;
    assert_eq!(count(mcap_recorder::TOPIC_TRANSFORMS), 60);
    assert_eq!(count(mcap_recorder::TOPIC_JOINT_STATES), 60);
    assert_eq!(count(mcap_recorder::TOPIC_REFERENCE_SCENE), 60);
    assert_eq!(count(mcap_recorder::TOPIC_COMMAND_MASK), 60);
    // The robot's scene at 0 s and 1 s.
    assert_eq!(count(mcap_recorder::TOPIC_ROBOT_SCENE), 2);
}

#[test]
fn a_policy_of_the_wrong_shape_is_refused_naming_the_sizes() {
    let model = RobotModel::h1();
    let policy = common::policies::random_policy(1, 913, &[8], model.num_joints(), 1.0);
    let error = Runtime::new(&model, policy, RuntimeConfig::default())
        .err()
        .expect("refused");
    assert!(
        matches!(
            error,
            RuntimeError::PolicyInput {
                expected: 1782,
                found: 913
            }
        ),
        "{error}"
    );
}

/// The trained student shipped in the repository (`assets/policies/quickstart`, from the learning
/// benchmark) loads with its run's settings and keeps the H1 up through a wave in OmniH2O mode (head and
/// hands), as its evaluation table says, with every target through the safety filter.
#[test]
fn the_shipped_student_tracks_a_wave_in_omnih2o_mode() {
    use hover_deploy::policy_files::load_policy;

    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/policies/quickstart/student");
    let loaded = load_policy(&dir).unwrap();
    assert!(
        loaded.run_config.is_some(),
        "the run's config.toml sits above the policy"
    );
    let model = RobotModel::h1();
    let env = &loaded.env;
    let clip = builtin::library().by_name("wave_left_0").cloned().unwrap();
    let config = RuntimeConfig {
        duration: clip.duration(),
        period: env.sim.control_dt(),
        realtime: false,
        action_scale: env.action_scale,
        action_clip: env.action_clip,
        ..RuntimeConfig::default()
    };
    let runtime = Runtime::new(&model, loaded.policy, config).unwrap();
    let layout = runtime.command_layout().clone();
    let mut source = ClipPlayer::new(clip.clone(), layout.clone());
    let mut evaluation = ClipPlayer::new(clip, layout);
    let initial = evaluation.frame_at(0.0).robot_state();
    let mut robot = SimRobot::new(&model, &env.sim, &initial, StampClock::Simulated).unwrap();
    let timeline = Timeline::from_toml_str("[[segment]]\nstart = 0.0\nmode = \"omnih2o\"\n", "test timeline").unwrap();
    let report = runtime
        .run(
            &mut robot,
            &mut source,
            &timeline,
            None::<&mut McapRecorder<Cursor<Vec<u8>>>>,
            Some(&mut evaluation),
            LoopClock::Simulated,
        )
        .unwrap();
    assert_eq!(report.fell_at_s, None, "{report:?}");
    // Over the three commanded keypoints (head and hands) the shipped student measured 39.4 mm here.
    let tracked = &report.segments[0];
    assert_eq!(tracked.tracked_keypoints, 3);
    assert!(tracked.mpjpe_mm < 80.0, "{tracked:?}");
}
