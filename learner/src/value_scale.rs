//! Running statistics of the value targets, so the critic learns normalised returns.
//!
//! HOVER's returns are in the hundreds while a fresh critic outputs about zero; a critic that must grow
//! its output by that much at an adaptive learning rate of 1e-4 needs thousands of updates to give
//! useful advantages. With value normalisation the critic predicts `(return − mean) / std` of the
//! returns seen so far (MAPPO's ValueNorm without PopArt's weight correction); values are converted
//! back before GAE, so nothing outside the learner sees the normalised scale.

/// Mean and variance of the returns seen, merged batch by batch (Chan et al.'s parallel update) with the
/// past's weight capped at a window of samples, so that the statistics follow returns that change.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueScale {
    mean: f64,
    var: f64,
    count: f64,
}

impl Default for ValueScale {
    fn default() -> Self {
        Self {
            mean: 0.0,
            var: 1.0,
            count: 0.0,
        }
    }
}

const EPSILON: f64 = 1e-8;

impl ValueScale {
    /// Restores saved statistics.
    pub fn from_state(mean: f64, var: f64, count: f64) -> Self {
        Self { mean, var, count }
    }

    pub fn mean(&self) -> f64 {
        self.mean
    }

    pub fn var(&self) -> f64 {
        self.var
    }

    pub fn count(&self) -> f64 {
        self.count
    }

    fn std(&self) -> f64 {
        (self.var + EPSILON).sqrt()
    }

    /// Absorbs a batch of returns; what came before counts as at most `window` samples.
    pub fn update(&mut self, returns: &[f32], window: f64) {
        if returns.is_empty() {
            return;
        }
        self.count = self.count.min(window);
        let n = returns.len() as f64;
        let batch_mean = returns.iter().map(|&r| f64::from(r)).sum::<f64>() / n;
        let batch_var = returns
            .iter()
            .map(|&r| (f64::from(r) - batch_mean).powi(2))
            .sum::<f64>()
            / n;
        let total = self.count + n;
        let delta = batch_mean - self.mean;
        let mean = self.mean + delta * n / total;
        let m2 = self.var * self.count + batch_var * n + delta * delta * self.count * n / total;
        self.mean = mean;
        self.var = m2 / total;
        self.count = total;
    }

    /// Return scale → the critic's scale.
    pub fn normalize(&self, values: &[f32]) -> Vec<f32> {
        let std = self.std();
        values
            .iter()
            .map(|&v| ((f64::from(v) - self.mean) / std) as f32)
            .collect()
    }

    /// The critic's scale → return scale, in place.
    pub fn denormalize_in_place(&self, values: &mut [f32]) {
        let std = self.std();
        for v in values {
            *v = (f64::from(*v) * std + self.mean) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_batches_give_the_statistics_of_all_returns() {
        let mut scale = ValueScale::default();
        scale.update(&[1.0, 2.0, 3.0], 1e9);
        scale.update(&[10.0], 1e9);
        // All four returns: mean 4, population variance ((9 + 4 + 1 + 36) / 4) = 12.5.
        assert!((scale.mean() - 4.0).abs() < 1e-12);
        assert!((scale.var() - 12.5).abs() < 1e-12);
        assert_eq!(scale.count(), 4.0);
    }

    #[test]
    fn the_window_caps_the_weight_of_the_past() {
        let mut scale = ValueScale::default();
        scale.update(&[0.0; 1000], 10.0);
        // The 1000 zeros count as 10 samples against one 11: mean 11 / 11 = 1.
        scale.update(&[11.0], 10.0);
        assert!((scale.mean() - 1.0).abs() < 1e-12);
        assert_eq!(scale.count(), 11.0);
    }

    #[test]
    fn normalize_and_denormalize_are_inverse() {
        let mut scale = ValueScale::default();
        scale.update(&[100.0, 140.0, 60.0], 1e9);
        let returns = [90.0f32, 130.0, -5.0];
        let mut back = scale.normalize(&returns);
        assert!(back.iter().all(|v| v.abs() < 5.0));
        scale.denormalize_in_place(&mut back);
        for (a, b) in back.iter().zip(returns) {
            assert!((a - b).abs() < 1e-3, "{a} vs {b}");
        }
    }
}
