//! Evaluation as in the paper's Tables III and IV: every clip of a motion library played once from its
//! start, under each command mode's fixed mask (or, for an oracle, the full reference), with the
//! policy's deterministic mean action and no domain randomisation unless asked; the paper's metrics
//! over all and surviving episodes, over all and the mode's tracked keypoints, as mean and spread over
//! seeds. Scripted mode switches mid-motion are measured in windows around the switch.
//!
//! All plays of one seed run at once, one environment each, in one [`VecEnv`](crate::env::VecEnv), so
//! evaluation is as parallel as training. Results are plain serde data, written as JSON by the CLI and
//! read back by the report. An evaluation splits into units (one per mode, one per switch) that separate
//! processes evaluate and whose results merge into those of the whole (`units`): the runtime's
//! evaluation phase shares its units among the run's actors.

mod config;
mod error;
mod evaluate;
mod phase_config;
mod play;
mod results;
mod summary;
mod switch;
mod units;

pub use config::{EvalConfig, PolicyInput, SwitchScript};
pub use error::EvalError;
pub use evaluate::{evaluate, evaluate_policy_bytes, policy_input, table_modes};
pub use phase_config::EvalPhaseConfig;
pub use results::{EpisodeOutcome, EvalResults, MetricSet, ModeEvaluation, SeedEvaluation, Spread};
pub use results::{SwitchEvaluation, SwitchSeed};
pub use summary::{MetricColumn, METRIC_COLUMNS};
pub use units::{merge_units, split_units, EvalUnit};

#[cfg(test)]
mod tests;
