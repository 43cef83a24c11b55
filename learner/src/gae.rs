//! Generalised advantage estimation with terminations and truncations kept apart.

/// Inputs of [`generalized_advantages`], all `[steps, envs]` row-major except `last_values` `[envs]`.
#[derive(Debug, Clone, Copy)]
pub struct GaeInput<'a> {
    /// Rollout length T.
    pub steps: usize,
    /// Environments N.
    pub envs: usize,
    /// r_t.
    pub rewards: &'a [f32],
    /// V(s_t) from the behaviour-time critic.
    pub values: &'a [f32],
    /// The episode ended in a terminal state at step t: no bootstrap.
    pub terminated: &'a [bool],
    /// The episode was cut at step t (time limit): bootstrap with γ·V(final observation).
    pub truncated: &'a [bool],
    /// V(final observation of step t), read where `truncated` and not `terminated`.
    pub final_values: &'a [f32],
    /// V(s_T), the value of the observation after the last step.
    pub last_values: &'a [f32],
    /// γ.
    pub gamma: f64,
    /// λ.
    pub lambda: f64,
}

/// Advantages and returns (advantage + value), each `[steps, envs]`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaeOutput {
    /// Â_t.
    pub advantages: Vec<f32>,
    /// Â_t + V(s_t), the critic's regression target.
    pub returns: Vec<f32>,
}

/// GAE as rsl_rl computes it, with truncation handled as rsl_rl does: a truncated step's reward gains
/// γ·V(final observation) and the episode boundary then stops the recursion, so the target of a truncated
/// step is r_t + γ·V(s_final); a terminated step's target is r_t alone. Terminated wins over truncated.
///
/// δ_t = r'_t + γ·(1 − done_t)·V_{t+1} − V_t,  Â_t = δ_t + γλ·(1 − done_t)·Â_{t+1},
/// with done_t = terminated_t ∨ truncated_t, V_T = `last_values`, and r'_t the bootstrapped reward.
/// Accumulation is in f64.
pub fn generalized_advantages(input: &GaeInput<'_>) -> GaeOutput {
    let GaeInput {
        steps,
        envs,
        gamma,
        lambda,
        ..
    } = *input;
    let mut advantages = vec![0.0f32; steps * envs];
    let mut returns = vec![0.0f32; steps * envs];
    for env in 0..envs {
        let mut next_advantage = 0.0f64;
        let mut next_value = f64::from(input.last_values[env]);
        for step in (0..steps).rev() {
            let at = step * envs + env;
            let value = f64::from(input.values[at]);
            let terminated = input.terminated[at];
            let truncated = input.truncated[at] && !terminated;
            let mut reward = f64::from(input.rewards[at]);
            if truncated {
                reward += gamma * f64::from(input.final_values[at]);
            }
            let continues = if terminated || truncated { 0.0 } else { 1.0 };
            let delta = reward + gamma * continues * next_value - value;
            let advantage = delta + gamma * lambda * continues * next_advantage;
            advantages[at] = advantage as f32;
            returns[at] = (advantage + value) as f32;
            next_advantage = advantage;
            next_value = value;
        }
    }
    GaeOutput { advantages, returns }
}
