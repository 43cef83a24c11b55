//! rsl_rl's adaptive learning-rate rule.

use hover_learner::ppo::adapt_learning_rate;
use hover_learner::PpoConfig;

#[test]
fn learning_rate_follows_the_kl_target_within_bounds() {
    let config = PpoConfig::default(); // target 0.01, bounds 1e-5 .. 1e-2
                                       // KL above 2 × target: divide by 1.5.
    assert_eq!(adapt_learning_rate(1e-3, 0.03, &config), 1e-3 / 1.5);
    // KL below target / 2 (and positive): multiply by 1.5.
    assert_eq!(adapt_learning_rate(1e-3, 0.001, &config), 1e-3 * 1.5);
    // In between, and exactly zero KL: unchanged.
    assert_eq!(adapt_learning_rate(1e-3, 0.01, &config), 1e-3);
    assert_eq!(adapt_learning_rate(1e-3, 0.0, &config), 1e-3);
    // Bounds.
    assert_eq!(adapt_learning_rate(1.2e-5, 1.0, &config), 1e-5);
    assert_eq!(adapt_learning_rate(9e-3, 1e-6, &config), 1e-2);
}
