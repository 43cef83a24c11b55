//! What a source sends for a reference frame, taken back into a frame by the runtime, gives the very
//! command `hover_core::command::write_command` gives for the original frame: the deployed observation's
//! command is the training one.

use crate::common;
use hover_core::command::{write_command, CommandInput, CommandLayout};
use hover_core::math::{quat_from_rpy, DVec3};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;
use hover_deploy::command_source::CommandBuffer;
use hover_deploy::reference_command::{reference_frame, reference_samples};

#[test]
fn sent_reference_values_give_the_training_command() {
    let model = RobotModel::h1();
    let layout = CommandLayout::new(&model);
    let library = builtin::library();
    let mut checked = 0;
    for clip in library.clips().iter().take(12) {
        for t in [0.0, 0.37 * clip.duration(), 0.81 * clip.duration()] {
            let frame = clip.sample(t);
            // A robot somewhere else, turned, in another pose.
            let mut robot = frame.robot_state();
            robot.root.translation += DVec3::new(0.3, -0.2, -0.05);
            robot.root.rotation = quat_from_rpy(0.05, -0.03, 1.2) * robot.root.rotation;
            for q in robot.q.iter_mut() {
                *q *= 0.9;
            }
            let mut samples = Vec::new();
            reference_samples(&layout, &frame, t, &mut samples);
            let mut buffer = CommandBuffer::new(common::hover_layout(&model), 0.1).unwrap();
            for s in &samples {
                buffer.apply(s).unwrap();
            }
            let everything = vec![true; layout.num_elements()];
            let values = buffer.masked_command(t, &everything).values;
            let rebuilt = reference_frame(&layout, &values, &robot);

            let mut expected = vec![0.0f32; layout.value_len()];
            let mut got = vec![0.0f32; layout.value_len()];
            write_command(&layout, &CommandInput::new(&robot, &frame), &mut expected).unwrap();
            write_command(&layout, &CommandInput::new(&robot, &rebuilt), &mut got).unwrap();
            for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
                assert!((a - b).abs() <= 1e-5, "{} at t = {t}: value {i}: {a} != {b}", clip.name);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 36);
}
