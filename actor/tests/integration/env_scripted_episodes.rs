//! Evaluation's hooks: an environment started at a given clip, time and mask, and a mask switched
//! mid-episode, both visible at once in the gathered observations.

use crate::env_support::small_env;
use hover_core::command::NamedMode;

fn student_mask_row(env: &hover_actor::env::VecEnv, index: usize) -> Vec<f32> {
    let width = env.student_layout().student.len();
    let mask = env.student_layout().student.range("mask").unwrap();
    env.buffers().student[index * width..(index + 1) * width][mask].to_vec()
}

fn mask_as_f32(mask: &hover_core::command::CommandMask) -> Vec<f32> {
    mask.bits().map(|on| if on { 1.0 } else { 0.0 }).collect()
}

#[test]
fn begin_episode_starts_the_given_clip_at_the_given_time_under_the_given_mask() {
    let mut env = small_env(3, 5);
    let layout = env.command_layout().clone();
    let h2o = NamedMode::H2o.mask(&layout).unwrap();
    let untouched_row = student_mask_row(&env, 0);
    env.begin_episode(1, 2, 0.0, h2o.clone()).unwrap();

    assert_eq!(env.masks()[1], h2o);
    assert_eq!(student_mask_row(&env, 1), mask_as_f32(&h2o));
    assert_eq!(
        student_mask_row(&env, 0),
        untouched_row,
        "other environments keep their rows"
    );
    let expected = hover_core::motion::builtin::library().clips()[2].sample(0.0);
    let root = env.robot_state(1).root.translation;
    assert!(
        (root - expected.root.translation).length() < 1e-6,
        "{root:?} vs {:?}",
        expected.root.translation
    );
    assert_eq!(env.reference(1).q, expected.q);

    // The episode then runs from there and ends with the clip it was given.
    let zeros = vec![0.0; 3 * env.num_actions()];
    for _ in 0..2000 {
        let b = env.step(&zeros).unwrap();
        if let Some((_, stats)) = b.finished.iter().find(|(i, _)| *i == 1) {
            assert_eq!(stats.clip, 2);
            return;
        }
    }
    panic!("the scripted episode never ended");
}

#[test]
fn switch_mask_takes_effect_in_the_current_observation() {
    let mut env = small_env(2, 6);
    let layout = env.command_layout().clone();
    let exbody = NamedMode::ExBody.mask(&layout).unwrap();
    let h2o = NamedMode::H2o.mask(&layout).unwrap();
    env.begin_episode(0, 0, 0.0, exbody.clone()).unwrap();
    let zeros = vec![0.0; 2 * env.num_actions()];
    env.step(&zeros).unwrap();
    assert_eq!(student_mask_row(&env, 0), mask_as_f32(&exbody));
    env.switch_mask(0, h2o.clone()).unwrap();
    assert_eq!(student_mask_row(&env, 0), mask_as_f32(&h2o));
    assert_eq!(env.masks()[0], h2o);
}

#[test]
fn scripted_starts_reject_bad_indices_times_and_masks() {
    let mut env = small_env(2, 7);
    let layout = env.command_layout().clone();
    let mask = NamedMode::Head.mask(&layout).unwrap();
    let clips = hover_core::motion::builtin::library().len();
    let message = |e: hover_actor::env::EnvError| e.to_string();
    assert!(message(env.begin_episode(2, 0, 0.0, mask.clone()).unwrap_err()).contains("environment 2"));
    assert!(message(env.begin_episode(0, clips, 0.0, mask.clone()).unwrap_err()).contains("out of range"));
    assert!(message(env.begin_episode(0, 0, -1.0, mask.clone()).unwrap_err()).contains("start_time"));
    assert!(message(env.begin_episode(0, 0, f64::NAN, mask.clone()).unwrap_err()).contains("start_time"));
    let short = hover_core::command::CommandMask::all(3);
    assert!(message(env.switch_mask(0, short).unwrap_err()).contains("mask"));
}

#[test]
fn step_active_leaves_inactive_environments_untouched() {
    let mut env = small_env(2, 8);
    let actions = vec![0.1; 2 * env.num_actions()];
    let frozen = env.robot_state(1).clone();
    let start = env.robot_state(0).clone();
    let frozen_student = env.buffers().student[env.student_layout().student.len()..].to_vec();
    for _ in 0..5 {
        let b = env.step_active(&actions, &[true, false]).unwrap();
        assert!(
            b.finished.iter().all(|(i, _)| *i == 0),
            "an inactive environment reported an end"
        );
    }
    assert_eq!(env.robot_state(1), &frozen);
    assert_eq!(
        &env.buffers().student[env.student_layout().student.len()..],
        &frozen_student[..]
    );
    assert_ne!(env.robot_state(0), &start, "the active one moved on");
    assert!(env
        .step_active(&actions, &[true])
        .unwrap_err()
        .to_string()
        .contains("active"));
}
