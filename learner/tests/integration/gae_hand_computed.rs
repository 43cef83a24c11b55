//! GAE on a hand-computed rollout with one termination and one timeout.

use hover_learner::gae::{generalized_advantages, GaeInput};

#[test]
fn gae_bootstraps_truncation_and_stops_at_termination() {
    // T = 3 steps × N = 2 envs, γ = 0.5, λ = 0.5 (γλ = 0.25); fields are [t][env].
    // Env 0: r = (1, 2, 3), V = (0.5, 1, 1.5), step 0 is a timeout with V(final) = 2, V(s_3) = 4.
    //   t=2: δ = 3 + 0.5·4 − 1.5 = 3.5,              Â = 3.5,                 R = 5
    //   t=1: δ = 2 + 0.5·1.5 − 1 = 1.75,             Â = 1.75 + 0.25·3.5 = 2.625, R = 3.625
    //   t=0: timeout, r' = 1 + 0.5·2 = 2, δ = 2 − 0.5 = 1.5, recursion stops: Â = 1.5, R = 2
    // Env 1: r = (1, 1, 1), V = (2, 2, 2), step 1 terminates (also flagged truncated with V(final) = 100,
    //   which must be ignored: termination wins), V(s_3) = 8.
    //   t=2: δ = 1 + 0.5·8 − 2 = 3,                  Â = 3,                   R = 5
    //   t=1: terminal, δ = 1 − 2 = −1,               Â = −1,                  R = 1
    //   t=0: δ = 1 + 0.5·2 − 2 = 0,                  Â = 0 + 0.25·(−1) = −0.25, R = 1.75
    let output = generalized_advantages(&GaeInput {
        steps: 3,
        envs: 2,
        rewards: &[1.0, 1.0, 2.0, 1.0, 3.0, 1.0],
        values: &[0.5, 2.0, 1.0, 2.0, 1.5, 2.0],
        terminated: &[false, false, false, true, false, false],
        truncated: &[true, false, false, true, false, false],
        final_values: &[2.0, 0.0, 0.0, 100.0, 0.0, 0.0],
        last_values: &[4.0, 8.0],
        gamma: 0.5,
        lambda: 0.5,
    });
    assert_eq!(output.advantages, vec![1.5, -0.25, 2.625, -1.0, 3.5, 3.0]);
    assert_eq!(output.returns, vec![2.0, 1.75, 3.625, 1.0, 5.0, 5.0]);
}

#[test]
fn gae_with_lambda_one_is_the_discounted_return_minus_value() {
    // No episode end, γ = 0.5, λ = 1: Â_0 = r_0 + γ r_1 + γ² V(s_2) − V_0 = 1 + 0.5·2 + 0.25·4 − 1 = 2.
    let output = generalized_advantages(&GaeInput {
        steps: 2,
        envs: 1,
        rewards: &[1.0, 2.0],
        values: &[1.0, 3.0],
        terminated: &[false, false],
        truncated: &[false, false],
        final_values: &[0.0, 0.0],
        last_values: &[4.0],
        gamma: 0.5,
        lambda: 1.0,
    });
    // Â_1 = 2 + 0.5·4 − 3 = 1.
    assert_eq!(output.advantages, vec![2.0, 1.0]);
    assert_eq!(output.returns, vec![3.0, 4.0]);
}
