//! With `restart_after_fall`, the simulated robot is put back on the reference after each fall and every
//! segment of the timeline is measured, with its falls counted; without it, nothing is measured after the
//! first fall.

use crate::common;
use hover_actor::sim::SimConfig;
use hover_core::motion::builtin;
use hover_core::obs::StudentLayout;
use hover_core::robot::RobotModel;
use hover_deploy::clip_player::ClipPlayer;
use hover_deploy::runtime::{LoopClock, RunReport, Runtime, RuntimeConfig};
use hover_deploy::sim_robot::{SimRobot, StampClock};
use hover_deploy::timeline::Timeline;

const TIMELINE: &str = r#"
[[segment]]
start = 0.0
mode = "full"

[[segment]]
start = 3.0
mode = "h2o"
"#;

fn run(restart_after_fall: bool) -> RunReport {
    let model = RobotModel::h1();
    let inputs = StudentLayout::new(&model).student.len();
    // Targets near the default pose: such a fixed-target stand falls after about 1.8 s here
    // (docs/simulation.md), so a 6 s run falls more than once.
    let policy = common::policies::random_policy(7, inputs, &[32], model.num_joints(), 0.05);
    let config = RuntimeConfig {
        duration: 6.0,
        realtime: false,
        restart_after_fall,
        ..RuntimeConfig::default()
    };
    let runtime = Runtime::new(&model, policy, config).unwrap();
    let layout = runtime.command_layout().clone();
    let clip = builtin::library().by_name("stand_0").cloned().unwrap();
    let mut source = ClipPlayer::new(clip.clone(), layout.clone());
    let mut evaluation = ClipPlayer::new(clip, layout);
    let initial = evaluation.frame_at(0.0).robot_state();
    let mut robot = SimRobot::new(&model, &SimConfig::default(), &initial, StampClock::Simulated).unwrap();
    let timeline = Timeline::from_toml_str(TIMELINE, "test timeline").unwrap();
    runtime
        .run(
            &mut robot,
            &mut source,
            &timeline,
            None::<&mut hover_deploy::mcap_recorder::McapRecorder<std::io::Cursor<Vec<u8>>>>,
            Some(&mut evaluation),
            LoopClock::Simulated,
        )
        .unwrap()
}

#[test]
fn without_restarts_nothing_is_measured_after_the_first_fall() {
    let report = run(false);
    assert_eq!(report.falls_at_s.len(), 1, "{:?}", report.falls_at_s);
    let first = report.fell_at_s.expect("the stand falls");
    assert!(first < 3.0, "the first fall comes in the first segment: {first}");
    assert_eq!(report.segments[1].frames, 0);
    assert_eq!(report.segments[0].falls, 1);
}

#[test]
fn with_restarts_every_segment_is_measured_and_falls_are_counted() {
    let report = run(true);
    assert!(
        report.falls_at_s.len() >= 2,
        "restarted stands fall again: {:?}",
        report.falls_at_s
    );
    assert_eq!(report.fell_at_s, report.falls_at_s.first().copied());
    let counted: usize = report.segments.iter().map(|s| s.falls).sum();
    assert_eq!(counted, report.falls_at_s.len());
    for s in &report.segments {
        assert!(s.frames > 0, "every segment is measured: {s:?}");
        assert!(s.mpjpe_mm.is_finite(), "{s:?}");
    }
    assert_eq!(
        report.segments.iter().map(|s| s.frames + s.falls).sum::<usize>() as u64,
        report.ticks,
        "each tick is a measured frame or a fall"
    );
}
