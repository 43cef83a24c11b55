//! A value that is finite in the environment's `f64` but beyond `f32`'s range in an observation (a
//! reference 1e39 m away, a simulation blowing up) ends its environment's episode as a non-finite step
//! does, instead of failing every environment's step.

use std::sync::Arc;

use hover_actor::env::{EndReason, EnvConfig, VecEnv};
use hover_core::motion::{builtin, MotionClip, MotionLibrary};
use hover_core::robot::RobotModel;

#[test]
fn regression_an_observation_beyond_f32_ends_the_episode_instead_of_failing_the_step() {
    let model = RobotModel::h1();
    let builtin = builtin::library();
    let source = &builtin.clips()[0];
    let mut frames = source.frames().clone();
    // From frame 20 on, the reference's root is 1e39 m away: finite, but its offsets and velocity in the
    // teacher's observation are beyond f32.
    for p in &mut frames.root_positions[20..] {
        p.x += 1e39;
    }
    let clip = MotionClip::new(&model, "overflowing", source.fps, false, frames).expect("a finite clip");
    let mut library = MotionLibrary::new();
    library.push(clip).expect("one clip");
    let mut config = EnvConfig {
        num_envs: 2,
        seed: 3,
        random_start: false,
        ..EnvConfig::default()
    };
    // The episode goes on past the reference's jump instead of ending as too far from it.
    config.termination.max_keypoint_distance = 1e300;
    let mut env = VecEnv::new(&model, &config, Arc::new(library)).expect("the clip's first frames are ordinary");
    let zeros = vec![0.0f32; 2 * env.num_actions()];
    let mut overflowed = 0;
    for step in 0..40 {
        let b = env
            .step(&zeros)
            .unwrap_or_else(|e| panic!("step {step}: the overflow failed the step: {e}"));
        assert!(
            b.teacher
                .iter()
                .chain(&b.critic)
                .chain(&b.student)
                .chain(&b.final_critic)
                .all(|v| v.is_finite()),
            "step {step}: a non-finite value reached an output"
        );
        for (_, stats) in &b.finished {
            assert_eq!(
                (stats.reason, stats.non_finite),
                (EndReason::NonFinite, true),
                "step {step}"
            );
            overflowed += 1;
        }
    }
    assert!(overflowed >= 2, "{overflowed} episodes ended on the overflow");
    assert_eq!(env.non_finite_resets(), overflowed as u64);
}
