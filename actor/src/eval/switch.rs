//! Scripted mode switches: survival and tracking error in the windows before and after the switch.

use hover_core::metrics::{tracking_metrics, EpisodeRecord, MetricSelection};

use super::play::{Play, Played};
use super::results::{SwitchEvaluation, SwitchSeed};
use super::summary::mean_and_spread_of;
use super::SwitchScript;

/// Metrics of one script over seeds; `runs[s][c]` is clip `c` played in seed `s`, `window` in frames.
pub(crate) fn switch_evaluation(
    script: &SwitchScript,
    seeds: &[u64],
    runs: &[Vec<Played>],
    plays: &[Play],
    window: usize,
    window_s: f64,
    selection: &MetricSelection,
) -> SwitchEvaluation {
    let per_seed: Vec<SwitchSeed> = seeds
        .iter()
        .zip(runs)
        .map(|(&seed, played)| {
            let (before, after) = windows(played, plays, window);
            SwitchSeed {
                seed,
                before: tracking_metrics(&before.iter().collect::<Vec<_>>(), selection),
                after: tracking_metrics(&after.iter().collect::<Vec<_>>(), selection),
            }
        })
        .collect();
    let (before_mean, before_spread) = mean_and_spread_of(&per_seed.iter().map(|s| &s.before).collect::<Vec<_>>());
    let (after_mean, after_spread) = mean_and_spread_of(&per_seed.iter().map(|s| &s.after).collect::<Vec<_>>());
    SwitchEvaluation {
        from: script.from.name().into(),
        to: script.to.name().into(),
        at_fraction: script.at_fraction,
        window_s,
        before_mean,
        before_spread,
        after_mean,
        after_spread,
        seeds: per_seed,
    }
}

/// The window before each switch (every clip; survived = reached the switch) and after it (clips that
/// reached it; survived = did not fail within the window).
pub(crate) fn windows(played: &[Played], plays: &[Play], window: usize) -> (Vec<EpisodeRecord>, Vec<EpisodeRecord>) {
    let mut before = Vec::new();
    let mut after = Vec::new();
    for (p, play) in played.iter().zip(plays) {
        let frames = &p.record.frames;
        let planned = play.switch.as_ref().map_or(frames.len(), |(at, _)| *at as usize);
        let end = planned.min(frames.len());
        let start = planned.saturating_sub(window).min(end);
        before.push(EpisodeRecord {
            frames: frames[start..end].to_vec(),
            survived: p.switch_frame.is_some(),
        });
        if let Some(s) = p.switch_frame {
            let end = (s + window).min(frames.len());
            after.push(EpisodeRecord {
                frames: frames[s..end].to_vec(),
                survived: p.record.survived || frames.len() >= s + window,
            });
        }
    }
    (before, after)
}
