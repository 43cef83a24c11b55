//! `dagger.replay_batches`: an update draws its minibatches from the newest batches, and the oldest
//! leaves the window once it is full.

use hover_learner::{DaggerConfig, DaggerDims, DaggerLearner, DeviceChoice, DistillationBatch};

const DIMS: DaggerDims = DaggerDims {
    observations: 3,
    actions: 1,
};
const SAMPLES: usize = 32;

/// One observation repeated, so that the student gives one output `f` for every sample, labelled
/// `label` everywhere: a minibatch's loss is (f − label)² for the labels it draws.
fn batch(label: f32) -> DistillationBatch {
    DistillationBatch {
        samples: SAMPLES,
        observations: [0.2, -0.4, 0.7].repeat(SAMPLES),
        oracle_actions: vec![label; SAMPLES],
    }
}

/// The mean loss of updates on batches labelled +3, −1, −1, at a rate too small to move the student.
fn losses(replay_batches: usize) -> Vec<f64> {
    let config = DaggerConfig {
        seed: 5,
        device: DeviceChoice::Cpu,
        hidden: vec![8],
        learning_rate: 1e-12,
        replay_batches,
        ..DaggerConfig::default()
    };
    let mut learner = DaggerLearner::new(config, DIMS).unwrap();
    [3.0, -1.0, -1.0]
        .into_iter()
        .map(|label| learner.update(&batch(label)).unwrap().mean_loss)
        .collect()
}

#[test]
fn the_window_holds_the_newest_batches_and_drops_the_oldest() {
    let newest_only = losses(1);
    let two = losses(2);
    // First update: both windows hold the +3 batch alone.
    assert!(
        (two[0] - newest_only[0]).abs() < 1e-6 * newest_only[0],
        "{two:?} {newest_only:?}"
    );
    // Second: the newest batch alone gives (f + 1)²; a window of two also draws the +3 labels, whose
    // (f − 3)² is far larger while the student's output stays near 0.
    assert!(two[1] > 2.0 * newest_only[1], "{two:?} {newest_only:?}");
    // Third: the +3 batch has left the window of two, which holds only −1 labels again.
    assert!(
        (two[2] - newest_only[2]).abs() < 1e-6 * newest_only[2],
        "{two:?} {newest_only:?}"
    );
}

#[test]
fn zero_batches_are_refused() {
    let config = DaggerConfig {
        replay_batches: 0,
        ..DaggerConfig::default()
    };
    let error = DaggerLearner::new(config, DIMS).unwrap_err().to_string();
    assert!(error.contains("replay_batches"), "{error}");
}
