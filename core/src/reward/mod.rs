//! Rewards of the oracle policy: every term of the paper's table, each reported on its own, their
//! weighted sum, and the penalty curriculum.

mod compute;
mod config;
mod curriculum;
mod feet;
mod terms;

pub use compute::{RewardBreakdown, RewardFunction, RewardInput};
pub use config::{RewardConfig, RewardLimits, RewardSigmas, RewardWeights};
pub use curriculum::{PenaltyCurriculum, PenaltyCurriculumConfig};
pub use feet::{FeetTracker, FootEvent, FootState};
pub use terms::{RewardGroup, RewardTerm, NUM_REWARD_TERMS};

#[cfg(test)]
mod tests;
