//! A phase's observation set changes which observations are written, never their values nor the episodes:
//! the teacher's written alone equals the teacher's read from the front of the critic's, and writing the
//! student's (whose noise draws random numbers) changes nothing else.

use std::sync::Arc;

use hover_actor::env::{EnvConfig, ObservationSet, VecEnv};
use hover_core::motion::builtin;
use hover_core::robot::RobotModel;

use crate::env_support::random_actions;

fn env_with(observations: ObservationSet) -> VecEnv {
    let config = EnvConfig {
        num_envs: 3,
        seed: 11,
        observations,
        ..EnvConfig::default()
    };
    VecEnv::new(&RobotModel::h1(), &config, Arc::new(builtin::library())).expect("environment builds")
}

#[test]
fn the_teacher_observation_is_the_same_alone_and_beside_the_critic() {
    let set = |critic, student| ObservationSet {
        teacher: true,
        critic,
        student,
        reference_action: false,
    };
    let (mut alone, mut with_critic, mut everything) = (
        env_with(set(false, false)),
        env_with(set(true, false)),
        env_with(set(true, true)),
    );
    let teacher_len = alone.teacher_layout().teacher.len();
    let critic_len = alone.teacher_layout().critic.len();
    assert!(critic_len > teacher_len);
    for (step, actions) in random_actions(60, 3 * 19, 5).into_iter().enumerate() {
        let a = alone.step(&actions).unwrap().clone();
        let b = with_critic.step(&actions).unwrap().clone();
        let c = everything.step(&actions).unwrap().clone();
        assert_eq!(a.teacher.len(), 3 * teacher_len, "step {step}");
        assert!(
            a.teacher == b.teacher && a.teacher == c.teacher,
            "step {step}: the teachers differ"
        );
        assert!(b.critic == c.critic, "step {step}: the critics differ");
        for (env, critic) in b.critic.chunks(critic_len).enumerate() {
            let teacher = &a.teacher[env * teacher_len..(env + 1) * teacher_len];
            assert!(
                &critic[..teacher_len] == teacher,
                "step {step}: env {env}'s critic begins otherwise"
            );
        }
        assert!(a.critic.is_empty() && a.student.is_empty() && b.student.is_empty());
        assert!(
            a.rewards == b.rewards && a.rewards == c.rewards,
            "step {step}: the rewards differ"
        );
    }
}
