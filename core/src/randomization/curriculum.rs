//! The randomisation curriculum: domain randomisation that starts weak and grows once the policy
//! survives.
//!
//! A torso centre of mass 0.1 m off asks ≈ 17.5 N·m of ankle torque that a fresh policy cannot observe,
//! so randomising fully from the first step mostly teaches falling. Each time some episodes end, the
//! survival rate (the fraction that ended without failing) is averaged as an exponential moving
//! average, `avg ← avg · (1 − n/N) + rate · n/N`, with `n` the ended episodes and `N` the window. While
//! `avg` is at least `level_up_survival`, the strength grows by `step`, up to 1; it never shrinks, so the
//! robot the policy must handle only widens. Evaluation does not randomise at all.

use serde::{Deserialize, Serialize};

use crate::validation::{check_positive, ValidationError};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizationCurriculumConfig {
    /// Off: every episode is randomised at full strength (the official code).
    pub enabled: bool,
    /// Strength of the first episodes, in [0, 1].
    pub initial_strength: f64,
    /// Average survival at or above which the strength grows.
    pub level_up_survival: f64,
    /// Growth per update that finds the average survival high enough.
    pub step: f64,
    /// `N`, in episodes.
    pub averaging_window: f64,
}

impl Default for RandomizationCurriculumConfig {
    fn default() -> Self {
        RandomizationCurriculumConfig {
            enabled: false,
            initial_strength: 0.0,
            level_up_survival: 0.8,
            step: 5e-4,
            averaging_window: 500.0,
        }
    }
}

impl RandomizationCurriculumConfig {
    pub fn validate(&self) -> Result<(), ValidationError> {
        let f = "randomization_curriculum";
        for (name, v) in [
            ("initial_strength", self.initial_strength),
            ("level_up_survival", self.level_up_survival),
            ("step", self.step),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ValidationError::invalid(
                    format!("{f}.{name}"),
                    format!("{v} is outside [0, 1]"),
                ));
            }
        }
        check_positive(&format!("{f}.averaging_window"), self.averaging_window)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct RandomizationCurriculum {
    config: RandomizationCurriculumConfig,
    strength: f64,
    average_survival: f64,
}

impl RandomizationCurriculum {
    pub fn new(config: &RandomizationCurriculumConfig) -> Result<RandomizationCurriculum, ValidationError> {
        config.validate()?;
        Ok(RandomizationCurriculum {
            config: config.clone(),
            strength: if config.enabled { config.initial_strength } else { 1.0 },
            average_survival: 0.0,
        })
    }

    /// The fraction of the configured randomisation ranges episodes are drawn with now.
    pub fn strength(&self) -> f64 {
        self.strength
    }

    pub fn average_survival(&self) -> f64 {
        self.average_survival
    }

    /// Records the episodes that just ended (`failed` of each) and updates the strength.
    pub fn on_episodes_ended(&mut self, ended: usize, failed: usize) {
        if !self.config.enabled || ended == 0 {
            return;
        }
        let n = ended as f64;
        let rate = (ended - failed.min(ended)) as f64 / n;
        let w = (n / self.config.averaging_window).min(1.0);
        self.average_survival = self.average_survival * (1.0 - w) + rate * w;
        if self.average_survival >= self.config.level_up_survival {
            self.strength = (self.strength + self.config.step).min(1.0);
        }
    }

    /// Restores a saved state (a resumed run, a reconnecting actor).
    pub fn restore(&mut self, strength: f64, average_survival: f64) {
        if self.config.enabled {
            self.strength = strength.clamp(0.0, 1.0);
            self.average_survival = average_survival;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curriculum() -> RandomizationCurriculum {
        RandomizationCurriculum::new(&RandomizationCurriculumConfig {
            enabled: true,
            initial_strength: 0.0,
            level_up_survival: 0.5,
            step: 0.25,
            averaging_window: 4.0,
        })
        .unwrap()
    }

    #[test]
    fn strength_grows_only_while_average_survival_is_high_enough() {
        let mut c = curriculum();
        // 2 of 2 survive: w = 2/4, avg = 0 · 0.5 + 1 · 0.5 = 0.5 ≥ 0.5 → strength 0.25.
        c.on_episodes_ended(2, 0);
        assert_eq!(c.average_survival(), 0.5);
        assert_eq!(c.strength(), 0.25);
        // 0 of 2 survive: avg = 0.5 · 0.5 + 0 = 0.25 < 0.5 → unchanged, never lowered.
        c.on_episodes_ended(2, 2);
        assert_eq!(c.average_survival(), 0.25);
        assert_eq!(c.strength(), 0.25);
        // 4 of 4: w = 1, avg = 1 → 0.5, 0.75, 1.0, then capped at 1.
        for expected in [0.5, 0.75, 1.0, 1.0] {
            c.on_episodes_ended(4, 0);
            assert_eq!(c.strength(), expected);
        }
    }

    #[test]
    fn disabled_means_full_strength_and_restore_is_kept() {
        let mut off = RandomizationCurriculum::new(&RandomizationCurriculumConfig::default()).unwrap();
        off.on_episodes_ended(10, 0);
        assert_eq!(off.strength(), 1.0);
        let mut c = curriculum();
        c.restore(0.6, 0.9);
        assert_eq!((c.strength(), c.average_survival()), (0.6, 0.9));
        let bad = RandomizationCurriculumConfig {
            step: 2.0,
            ..RandomizationCurriculumConfig::default()
        };
        assert!(RandomizationCurriculum::new(&bad)
            .unwrap_err()
            .to_string()
            .contains("randomization_curriculum.step"));
    }
}
