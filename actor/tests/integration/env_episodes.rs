//! Episodes end, report their statistics, and the environment resets itself.

use crate::env_support::small_env;
use hover_core::reward::NUM_REWARD_TERMS;

#[test]
fn outputs_have_the_documented_shapes() {
    let mut env = small_env(4, 2);
    let zeros = vec![0.0; 4 * env.num_actions()];
    let critic_len = env.teacher_layout().critic.len();
    let b = env.step(&zeros).unwrap();
    assert_eq!(b.teacher.len(), 4 * 913);
    assert_eq!(b.critic.len(), 4 * critic_len);
    assert_eq!(b.student.len(), 4 * 1782);
    assert_eq!(b.reward_terms.len(), 4 * NUM_REWARD_TERMS);
    for (i, r) in b.rewards.iter().enumerate() {
        let sum: f32 = b.reward_terms[i * NUM_REWARD_TERMS..(i + 1) * NUM_REWARD_TERMS]
            .iter()
            .sum();
        assert!(
            (sum - r).abs() < 1e-3 * r.abs().max(1.0),
            "env {i}: terms sum {sum}, reward {r}"
        );
    }
}

#[test]
fn episodes_end_and_restart_with_statistics() {
    let mut env = small_env(4, 3);
    let zeros = vec![0.0; 4 * env.num_actions()];
    let mut finished = Vec::new();
    // 25 s of policy steps: every episode ends by failure, motion end or the 20 s limit.
    for _ in 0..1250 {
        let b = env.step(&zeros).unwrap();
        for (i, stats) in &b.finished {
            assert!(b.terminated[*i] || b.truncated[*i]);
            finished.push(stats.clone());
        }
        if finished.len() >= 8 {
            break;
        }
    }
    assert!(finished.len() >= 4, "only {} episodes ended", finished.len());
    for s in &finished {
        assert!(s.length > 0 && s.duration_s <= 20.0 + 1e-9);
        let sum: f64 = s.term_sums.iter().sum();
        assert!((sum - s.episode_return).abs() < 1e-6 * s.episode_return.abs().max(1.0));
        assert!(!s.non_finite);
    }
    assert_eq!(env.non_finite_resets(), 0);
}

/// Plays `wave_left_0` from 0.2 s before its end with zero actions and returns the step that ended it:
/// (terminated, truncated, final critic observation).
fn clip_end(motion_end: hover_core::termination::MotionEnd) -> (bool, bool, Vec<f32>) {
    use std::sync::Arc;

    use hover_actor::env::{ActionTargets, EnvConfig, VecEnv};
    use hover_core::motion::builtin;

    let mut config = EnvConfig {
        num_envs: 1,
        action: ActionTargets::Reference,
        randomization: hover_core::randomization::RandomizationConfig::off(),
        ..EnvConfig::default()
    };
    config.termination.motion_end = motion_end;
    let library = Arc::new(builtin::library());
    let clip = library.index_of("wave_left_0").unwrap();
    let duration = library.clips()[clip].duration();
    let mut env = VecEnv::new(&hover_core::robot::RobotModel::h1(), &config, library).unwrap();
    env.begin_episode(0, clip, duration - 0.2, hover_core::command::CommandMask::all(49))
        .unwrap();
    let zeros = vec![0.0; env.num_actions()];
    for _ in 0..20 {
        let b = env.step(&zeros).unwrap();
        if let Some((_, stats)) = b.finished.first() {
            assert_eq!(stats.reason, hover_actor::env::EndReason::MotionEnd);
            return (b.terminated[0], b.truncated[0], b.final_critic.clone());
        }
    }
    panic!("the clip's end did not end the episode");
}

#[test]
fn the_end_of_a_clip_terminates_or_truncates_as_configured() {
    use hover_core::termination::MotionEnd;

    let (terminated, truncated, _) = clip_end(MotionEnd::Terminal);
    assert!(terminated && !truncated);
    // As a truncation, the learner bootstraps from the final critic observation, which is there.
    let (terminated, truncated, final_critic) = clip_end(MotionEnd::Truncation);
    assert!(!terminated && truncated);
    assert!(final_critic.iter().any(|v| *v != 0.0));
}
