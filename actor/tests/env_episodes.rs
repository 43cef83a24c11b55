//! Episodes end, report their statistics, and the environment resets itself.

mod env_support;
use env_support::small_env;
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
