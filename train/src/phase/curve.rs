//! A phase's curve: one row per update, with rsl_rl's column names, the same columns however the phase
//! runs.

use hover_core::reward::{RewardGroup, RewardTerm};
use hover_proto::TrajectoryChunk;

use super::{Gathered, PhaseLearner, Update};

/// Columns every curve starts with: the iteration and the means over the batch's finished episodes.
const LEADING: [&str; 5] = [
    "iteration",
    "Train/mean_reward",
    "Train/mean_episode_length",
    "Train/survival",
    "Train/mean_tracking_reward",
];

/// Columns after the learner's own: throughput and the rollouts' age.
const THROUGHPUT: [&str; 3] = ["Perf/total_fps", "Perf/policy_lag", "Perf/stale_chunks"];

/// The environment's gauges every chunk carries, mean over the batch's chunks.
const ENV_GAUGES: [&str; 3] = [
    "Env/non_finite_resets",
    "Curriculum/penalty_scale",
    "Curriculum/randomization_strength",
];

/// The curve's columns for learner `L`: the iteration and the means over the batch's finished episodes
/// (reward, length, survival, tracking reward), the learner's, throughput and the rollouts' age, then per
/// reward term `Episode_Reward/<term>` (the term's weighted value per step of the batch's finished
/// episodes) and the environment's gauges.
pub fn curve_columns<L: PhaseLearner>() -> Vec<String> {
    LEADING
        .iter()
        .chain(L::COLUMNS)
        .chain(&THROUGHPUT)
        .map(|c| c.to_string())
        .chain(RewardTerm::ALL.iter().map(|t| format!("Episode_Reward/{}", t.name())))
        .chain(ENV_GAUGES.iter().map(|c| c.to_string()))
        .collect()
}

/// One update's row of the curve.
#[derive(Clone, Debug)]
pub struct IterationRecord {
    /// The phase's iteration after the update (1 for the first).
    pub iteration: u64,
    pub columns: Vec<String>,
    /// In the order of `columns`.
    pub values: Vec<f64>,
    /// The learner's part of the console line.
    pub summary: String,
    /// Seconds since the phase's loop started.
    pub elapsed_s: f64,
}

impl IterationRecord {
    pub(super) fn of<L: PhaseLearner>(
        iteration: u64,
        gathered: &Gathered,
        update: Update,
        update_seconds: f64,
        elapsed_s: f64,
    ) -> IterationRecord {
        debug_assert_eq!(update.values.len(), L::COLUMNS.len());
        let episodes = EpisodeMeans::of(&gathered.chunks);
        let fps = update.samples as f64 / update_seconds.max(1e-9);
        let values = [
            iteration as f64,
            episodes.mean_return,
            episodes.mean_length,
            episodes.survival,
            episodes.tracking_per_step,
        ]
        .into_iter()
        .chain(update.values)
        .chain([fps, gathered.policy_lag, gathered.stale_chunks as f64])
        .chain(episodes.terms_per_step)
        .chain(ENV_GAUGES.iter().map(|name| gauge_mean(&gathered.chunks, name)))
        .collect();
        IterationRecord {
            iteration,
            columns: curve_columns::<L>(),
            values,
            summary: update.summary,
            elapsed_s,
        }
    }

    /// The row's value in `column`.
    pub fn value(&self, column: &str) -> Option<f64> {
        self.columns.iter().position(|c| c == column).map(|i| self.values[i])
    }

    /// The row as one console line, headed by the phase's name.
    pub fn line(&self, phase: &str) -> String {
        let value = |column: &str| self.value(column).unwrap_or(f64::NAN);
        format!(
            "{phase} {:>5} | {:>6.0} s | return {:>8.2} | length {:>6.1} | survival {:>4.2} | tracking/step {:>6.3} | {} | \
             {:>5.0} steps/s",
            self.iteration,
            self.elapsed_s,
            value("Train/mean_reward"),
            value("Train/mean_episode_length"),
            value("Train/survival"),
            value("Train/mean_tracking_reward"),
            self.summary,
            value("Perf/total_fps"),
        )
    }
}

/// Means over the finished episodes of a batch.
struct EpisodeMeans {
    mean_return: f64,
    mean_length: f64,
    survival: f64,
    /// Task terms summed, per step.
    tracking_per_step: f64,
    /// By [`RewardTerm::index`], per step.
    terms_per_step: Vec<f64>,
}

impl EpisodeMeans {
    fn of(chunks: &[TrajectoryChunk]) -> EpisodeMeans {
        let episodes: Vec<_> = chunks.iter().flat_map(|c| c.episodes.iter()).collect();
        let count = episodes.len().max(1) as f64;
        let steps = episodes.iter().map(|e| f64::from(e.length)).sum::<f64>().max(1.0);
        let term_per_step = |term: &RewardTerm| {
            episodes
                .iter()
                .filter_map(|e| e.reward_terms.get(term.name()))
                .map(|v| f64::from(*v))
                .sum::<f64>()
                / steps
        };
        let terms_per_step: Vec<f64> = RewardTerm::ALL.iter().map(term_per_step).collect();
        EpisodeMeans {
            mean_return: episodes.iter().map(|e| f64::from(e.total_reward)).sum::<f64>() / count,
            mean_length: episodes.iter().map(|e| f64::from(e.length)).sum::<f64>() / count,
            survival: episodes.iter().filter(|e| e.survived).count() as f64 / count,
            tracking_per_step: RewardTerm::ALL
                .iter()
                .filter(|t| t.group() == RewardGroup::Task)
                .map(|t| terms_per_step[t.index()])
                .sum(),
            terms_per_step,
        }
    }
}

fn gauge_mean(chunks: &[TrajectoryChunk], name: &str) -> f64 {
    let values: Vec<f64> = chunks.iter().filter_map(|c| c.env_gauges.get(name).copied()).collect();
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use hover_proto::EpisodeStats;

    use super::*;

    #[test]
    fn episode_columns_are_means_over_finished_episodes_and_terms_per_step() {
        let term = RewardTerm::ALL[0];
        let episode = |length, total_reward, survived, term_sum: f32| EpisodeStats {
            length,
            total_reward,
            survived,
            reward_terms: [(term.name().to_string(), term_sum)].into(),
            ..Default::default()
        };
        let chunks = vec![
            TrajectoryChunk {
                episodes: vec![episode(10, 2.0, true, 1.0), episode(30, 4.0, false, 3.0)],
                env_gauges: [("Curriculum/penalty_scale".to_string(), 0.2)].into(),
                ..Default::default()
            },
            TrajectoryChunk {
                env_gauges: [("Curriculum/penalty_scale".to_string(), 0.4)].into(),
                ..Default::default()
            },
        ];
        let means = EpisodeMeans::of(&chunks);
        assert_eq!(means.mean_return, 3.0);
        assert_eq!(means.mean_length, 20.0);
        assert_eq!(means.survival, 0.5);
        // (1 + 3) over 40 steps.
        assert!((means.terms_per_step[term.index()] - 0.1).abs() < 1e-12);
        assert!((gauge_mean(&chunks, "Curriculum/penalty_scale") - 0.3).abs() < 1e-12);
        assert_eq!(gauge_mean(&chunks, "Env/non_finite_resets"), 0.0);
    }
}
