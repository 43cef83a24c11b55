use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::validation::Interval;

#[test]
fn samples_respect_their_ranges() {
    let model = RobotModel::h1();
    let config = RandomizationConfig::default();
    let randomizer = EpisodeRandomizer::new(&config, &model).unwrap();
    let randomized: Vec<usize> = config
        .mass_bodies
        .iter()
        .map(|n| model.body_index(n).unwrap())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut delays_seen = [false; 4];
    for _ in 0..1000 {
        let e = randomizer.sample(&mut rng);
        assert!((0.7..=1.3).contains(&e.friction_scale));
        for (b, s) in e.mass_scales.iter().enumerate() {
            if randomized.contains(&b) {
                assert!((0.7..=1.3).contains(s));
            } else {
                assert_eq!(*s, 1.0, "body {b} is not randomised");
            }
        }
        assert_eq!(e.torso_body, model.body_index("torso_link").unwrap());
        assert!(e.torso_com_offset.abs().max_element() <= 0.1);
        assert!(e
            .kp_scales
            .iter()
            .chain(&e.kd_scales)
            .all(|s| (0.75..=1.25).contains(s)));
        assert!(e.control_delay_steps <= 3);
        delays_seen[e.control_delay_steps as usize] = true;
        assert!((0.05..=0.15).contains(&e.torque_noise_scale));
        assert_eq!(e.push_interval_s, Some(5.0));
        let push = e.sample_push(&mut rng);
        assert!(push.x.abs() <= 1.0 && push.y.abs() <= 1.0 && push.z == 0.0);
        let mut noise = [0.0; 2 * 19];
        e.sample_torque_noise(&efforts(&model), &mut rng, &mut noise);
        for (n, j) in noise.iter().zip(model.joints.iter().cycle()) {
            assert!(n.abs() <= e.torque_noise_scale * j.effort);
        }
        assert_eq!(e.observation_noise.get("projected_gravity"), Some(&0.05));
    }
    assert_eq!(delays_seen, [true; 4], "every delay of 0..=3 occurs");
}

#[test]
fn disabled_randomisation_is_the_identity() {
    let model = RobotModel::h1();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let e = sample_episode(&RandomizationConfig::off(), &model, &mut rng).unwrap();
    let identity = EpisodeRandomization {
        torso_body: model.body_index("torso_link").unwrap(),
        ..EpisodeRandomization::identity(&model)
    };
    assert_eq!(e, identity);
    assert_eq!(e.sample_push(&mut rng), DVec3::ZERO);
    let mut noise = [1.0; 19];
    e.sample_torque_noise(&efforts(&model), &mut rng, &mut noise);
    assert_eq!(noise, [0.0; 19]);
}

fn efforts(model: &RobotModel) -> Vec<f64> {
    model.joints.iter().map(|j| j.effort).collect()
}

/// The environment draws a policy step's torque noise for all its physics steps at once: the values are
/// those of one draw per physics step, so the batch changes no run.
#[test]
fn torque_noise_for_several_steps_at_once_is_one_step_after_another() {
    let model = RobotModel::h1();
    let e = sample_episode(
        &RandomizationConfig::default(),
        &model,
        &mut ChaCha8Rng::seed_from_u64(4),
    )
    .unwrap();
    let efforts = efforts(&model);
    let (mut batched, mut stepwise) = (ChaCha8Rng::seed_from_u64(9), ChaCha8Rng::seed_from_u64(9));
    for _ in 0..5 {
        let mut all = vec![0.0; 4 * 19];
        e.sample_torque_noise(&efforts, &mut batched, &mut all);
        for step in all.chunks_exact(19) {
            let mut one = [0.0; 19];
            e.sample_torque_noise(&efforts, &mut stepwise, &mut one);
            assert_eq!(step, one);
        }
    }
}

#[test]
fn episode_randomisation_is_deterministic_for_a_seed() {
    let model = RobotModel::h1();
    let config = RandomizationConfig::default();
    let draw = |seed| sample_episode(&config, &model, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
    assert_eq!(draw(7), draw(7));
    assert_ne!(draw(7), draw(8));
}

#[test]
fn bad_randomisation_configs_name_the_field() {
    let model = RobotModel::h1();
    let mut c = RandomizationConfig::default();
    c.friction.range = Interval::new(1.3, 0.7);
    let err = EpisodeRandomizer::new(&c, &model).unwrap_err();
    assert!(err.to_string().contains("randomization.friction.range"), "{err}");
    let mut c = RandomizationConfig::default();
    c.mass_bodies[0] = "tail".into();
    let err = EpisodeRandomizer::new(&c, &model).unwrap_err();
    assert!(err.to_string().contains("randomization.mass_bodies[0]"), "{err}");
    let mut c = RandomizationConfig::default();
    c.control_delay.min_steps = 4;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .contains("randomization.control_delay"));
    let mut c = RandomizationConfig::default();
    c.link_mass.range = Interval::new(f64::NAN, 1.0);
    assert!(c.validate().is_err());

    let parsed: RandomizationConfig =
        toml::from_str("[friction]\nenabled = false\nrange = [0.5, 1.5]\n[push]\nenabled = true\ninterval_s = 8.0\nmax_velocity = 0.5\n")
            .unwrap();
    assert_eq!(parsed.friction.range, Interval::new(0.5, 1.5));
    assert_eq!(parsed.push.interval_s, 8.0);
    assert_eq!(parsed.pd_gains, RandomizationConfig::default().pd_gains);
    assert!(
        toml::from_str::<RandomizationConfig>("[friction]\nenabled = true\nrange = [0.5, 1.5]\nmean = 1.0\n").is_err()
    );
    let text = toml::to_string(&RandomizationConfig::default()).unwrap();
    assert_eq!(
        toml::from_str::<RandomizationConfig>(&text).unwrap(),
        RandomizationConfig::default()
    );
}

#[test]
fn delayed_targets_age_counts_policy_steps_back() {
    // Decimation 4. No delay: always this step's targets.
    assert!((0..4).all(|i| delayed_targets_age(0, i, 4) == 0));
    // 2 physics steps: the previous targets for substeps 0 and 1, then the new ones.
    assert_eq!(
        (0..4).map(|i| delayed_targets_age(2, i, 4)).collect::<Vec<_>>(),
        [1, 1, 0, 0]
    );
    // 1 policy step (4 physics steps): the previous step's targets throughout.
    assert!((0..4).all(|i| delayed_targets_age(4, i, 4) == 1));
    // 3 policy steps, the official maximum (60 ms at 50 Hz): three steps back throughout.
    assert!((0..4).all(|i| delayed_targets_age(12, i, 4) == 3));
    // 5 physics steps: two steps back for substep 0 (5 ms before the previous step began), then one.
    assert_eq!(
        (0..4).map(|i| delayed_targets_age(5, i, 4)).collect::<Vec<_>>(),
        [2, 1, 1, 1]
    );
    assert_eq!(DelayUnit::PolicySteps.physics_steps(3, 4), 12);
    assert_eq!(DelayUnit::PhysicsSteps.physics_steps(3, 4), 3);
}

/// An environment draws each episode's randomisation over its last one: the draw is the one a fresh
/// `sample_scaled` makes, whatever was drawn before, at every strength (the noise's slices dropped at
/// strength 0 and back after it).
#[test]
fn a_draw_over_an_earlier_one_is_the_draw_made_afresh() {
    let model = RobotModel::h1();
    let randomizer = EpisodeRandomizer::new(&RandomizationConfig::default(), &model).unwrap();
    let (mut over, mut fresh) = (ChaCha8Rng::seed_from_u64(6), ChaCha8Rng::seed_from_u64(6));
    let mut episode = EpisodeRandomization::identity(&model);
    for strength in [1.0, 0.5, 0.0, 0.25, 1.0, 1.0] {
        randomizer.sample_scaled_into(&mut over, strength, &mut episode);
        assert_eq!(
            episode,
            randomizer.sample_scaled(&mut fresh, strength),
            "strength {strength}"
        );
    }
}
