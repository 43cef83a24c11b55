//! A non-finite action resets its environment, is counted, and never reaches an output.

use crate::env_support::small_env;

#[test]
fn nan_action_resets_only_its_environment() {
    let mut env = small_env(3, 1);
    let n = env.num_actions();
    let mut actions = vec![0.0f32; 3 * n];
    actions[n + 4] = f32::NAN;
    let b = env.step(&actions).unwrap();
    assert!(b.terminated[1] && !b.truncated[1]);
    assert_eq!(b.rewards[1], 0.0);
    assert!(b
        .teacher
        .iter()
        .chain(&b.critic)
        .chain(&b.student)
        .chain(&b.final_critic)
        .all(|v| v.is_finite()));
    let (env_index, stats) = &b.finished[0];
    assert_eq!((*env_index, stats.non_finite), (1, true));
    assert_eq!(stats.reason, hover_actor::env::EndReason::NonFinite);
    assert_eq!(env.non_finite_resets(), 1);
    actions[n + 4] = f32::INFINITY;
    env.step(&actions).unwrap();
    assert_eq!(env.non_finite_resets(), 2);
}

#[test]
fn wrong_action_length_is_an_error_naming_the_shape() {
    let mut env = small_env(2, 1);
    let e = env.step(&[0.0; 5]).unwrap_err().to_string();
    assert!(e.contains("expected 38") && e.contains("got 5"), "{e}");
}
