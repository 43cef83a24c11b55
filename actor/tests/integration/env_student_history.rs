//! The history in the student's observation is the episode's earlier frames, newest first: each frame
//! the proprioception and last action the observation held at an earlier step of the same episode, and
//! the episode's first frame again for the steps before its start. It holds through the observation's
//! moves within its buffer (every few dozen steps) and through resets.

use std::sync::Arc;

use hover_actor::env::{EnvConfig, ObservationSet, VecEnv};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;

use crate::env_support::random_actions;

#[test]
fn the_students_history_is_the_episodes_earlier_frames_newest_first() {
    let mut config = EnvConfig {
        num_envs: 3,
        seed: 5,
        observations: ObservationSet {
            teacher: false,
            critic: false,
            student: true,
            reference_action: false,
        },
        random_start: false,
        ..EnvConfig::default()
    };
    // Without noise the observation's own proprioception is the frame its history keeps.
    config.randomization.observation_noise.enabled = false;
    // Episodes that run to their clips' ends (200 steps and more), outlasting the history (so that its
    // oldest frames are steps' own) and the window's moves.
    let t = &mut config.termination;
    (t.gravity_x_threshold, t.gravity_y_threshold) = (2.0, 2.0);
    (t.contact_force_threshold, t.max_keypoint_distance) = (1e9, 1e3);
    let mut env = VecEnv::new(&RobotModel::h1(), &config, Arc::new(builtin::library())).expect("environment builds");
    let layout = env.student_layout().clone();
    let (len, head_len) = (layout.student.len(), layout.head_len());
    let proprio = layout.proprioception.len();
    let last_action = layout.student.range("last_action").expect("a last-action slice");
    let frame_len = proprio + last_action.len();
    let history_frames = (len - head_len) / frame_len;
    let frame_of = |obs: &[f32]| [&obs[..proprio], &obs[last_action.clone()]].concat();

    // Per environment, the frames of its episode so far, oldest first.
    let mut episodes: Vec<Vec<Vec<f32>>> = env
        .buffers()
        .student
        .chunks(len)
        .map(|obs| vec![frame_of(obs)])
        .collect();
    let mut ended = 0;
    let mut longest = vec![0usize; 3];
    for (step, actions) in random_actions(420, 3 * 19, 17).into_iter().enumerate() {
        let buffers = env.step(&actions).expect("step");
        for (e, obs) in buffers.student.chunks(len).enumerate() {
            if buffers.finished.iter().any(|(i, _)| *i == e) {
                episodes[e].clear();
                ended += 1;
            }
            episodes[e].push(frame_of(obs));
            longest[e] = longest[e].max(episodes[e].len());
            let frames = &episodes[e];
            for age in 0..history_frames {
                let expected = &frames[frames.len().saturating_sub(age + 1)];
                let at = head_len + age * frame_len;
                assert_eq!(
                    &obs[at..at + frame_len],
                    &expected[..],
                    "step {step}, environment {e}, frame of age {age}"
                );
            }
        }
    }
    assert!(ended > 0, "no episode ended: resets went untested");
    assert!(
        longest.iter().all(|&l| l > 100),
        "episodes of {longest:?} steps: the history's moves went untested"
    );
}
