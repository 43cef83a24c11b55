//! The safety filter's contract, over random inputs: every position target is finite, inside the joint
//! limits less the margin, and within the rate limit of the previous target (or, right after damping,
//! of the measured position); every gain is finite and non-negative.

use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use hover_deploy::robot_interface::{JointCommand, StateSample};
use hover_deploy::safety::{InvalidOutputResponse, SafetyConfig, SafetyFilter, SafetyInput};
use proptest::prelude::*;

const N: usize = 19;
/// Rounding slack of the rate check: the step is computed as `base + clamp(target − base)`.
const ROUNDING: f64 = 1e-12;

fn wild_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -4.0..4.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(f64::MIN), Just(-0.0)],
        1 => any::<f64>(),
    ]
}

fn policy_output() -> impl Strategy<Value = Vec<f64>> {
    prop_oneof![
        8 => prop::collection::vec(-3.0..3.0f64, N),
        3 => prop::collection::vec(wild_value(), N),
        1 => prop::collection::vec(wild_value(), 0..2 * N),
    ]
}

/// An offset of a timestamp from `now`: mostly fresh, sometimes stale, in the future or not finite.
fn age() -> impl Strategy<Value = f64> {
    prop_oneof![
        10 => 0.0..0.03f64,
        2 => 0.03..2.0f64,
        1 => -1.0..0.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

#[derive(Clone, Debug)]
struct Tick {
    policy: Vec<f64>,
    state_age: f64,
    command_age: Option<f64>,
    measured: Vec<f64>,
    now_jump: f64,
}

fn tick() -> impl Strategy<Value = Tick> {
    let measured = prop_oneof![
        8 => prop::collection::vec(-3.0..3.0f64, N),
        1 => prop::collection::vec(wild_value(), N),
        1 => prop::collection::vec(-3.0..3.0f64, 0..2 * N),
    ];
    let command_age = prop_oneof![9 => age().prop_map(Some), 1 => Just(None)];
    let now_jump = prop_oneof![9 => Just(0.02), 1 => -1.0..1.0f64, 1 => Just(f64::NAN)];
    (policy_output(), age(), command_age, measured, now_jump).prop_map(
        |(policy, state_age, command_age, measured, now_jump)| Tick {
            policy,
            state_age,
            command_age,
            measured,
            now_jump,
        },
    )
}

fn config() -> impl Strategy<Value = SafetyConfig> {
    (
        0.0..0.1f64,
        0.05..1.0f64,
        1u32..5,
        prop_oneof![
            Just(InvalidOutputResponse::HoldLastSafe),
            Just(InvalidOutputResponse::Damp)
        ],
        0u32..4,
    )
        .prop_map(|(margin, factor, recovery, response, hold)| SafetyConfig {
            joint_limit_margin: margin,
            rate_limit_factor: factor,
            recovery_ticks: recovery,
            invalid_output: response,
            max_hold_ticks: hold,
            ..SafetyConfig::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn no_target_is_ever_non_finite_out_of_limits_or_over_the_rate_limit(
        config in config(),
        ticks in prop::collection::vec(tick(), 1..80),
    ) {
        let model = RobotModel::h1();
        let margin = config.joint_limit_margin;
        let factor = config.rate_limit_factor;
        let period = config.period;
        let mut filter = SafetyFilter::new(&model, config).unwrap();
        let mut previous: Option<Vec<f64>> = None;
        let mut now = 10.0;
        for tick in ticks {
            now += tick.now_jump;
            let mut state = RobotState::default_standing(&model);
            state.q = tick.measured.clone();
            state.qd = vec![0.0; state.q.len()];
            let sample = StateSample { state, timestamp: now - tick.state_age };
            let input = SafetyInput {
                now,
                state: &sample,
                command_timestamp: tick.command_age.map(|a| now - a),
                policy_targets: &tick.policy,
            };
            match filter.filter(&input) {
                JointCommand::Position { targets, stiffness, damping } => {
                    prop_assert_eq!(targets.len(), N);
                    prop_assert!(stiffness.iter().chain(&damping).all(|g| g.is_finite() && *g >= 0.0));
                    for (i, (&t, joint)) in targets.iter().zip(&model.joints).enumerate() {
                        prop_assert!(t.is_finite(), "joint {} target {}", i, t);
                        prop_assert!(t >= joint.lower + margin && t <= joint.upper - margin,
                            "joint {} target {} outside [{}, {}]", i, t, joint.lower + margin, joint.upper - margin);
                        let max_step = joint.velocity * period * factor;
                        let base = match &previous {
                            Some(p) => p[i],
                            // Right after damping the target starts from the measured position.
                            None => tick.measured[i].clamp(joint.lower + margin, joint.upper - margin),
                        };
                        prop_assert!((t - base).abs() <= max_step + ROUNDING,
                            "joint {} moved {} > {}", i, (t - base).abs(), max_step);
                    }
                    previous = Some(targets);
                }
                JointCommand::Damping { damping } => {
                    prop_assert_eq!(damping.len(), N);
                    prop_assert!(damping.iter().all(|g| g.is_finite() && *g >= 0.0));
                    previous = None;
                }
            }
        }
    }
}
