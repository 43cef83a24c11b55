//! The progress line of `hover watch` and `hover run --local`: one bar per phase that fills with
//! whichever of its ends comes first (iterations, or its time limit), the phase's clock, the run's
//! clock and an estimate of when the phase ends.

use hover_proto::{ParticipantStats, PhaseState, Role, RunStatus, StatusReply};
use indicatif::{ProgressBar, ProgressStyle};

/// Resolution of the bar: it shows a fraction, not a count.
const BAR_STEPS: u64 = 1000;

/// How far a phase is and how long it has left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseProgress {
    /// Of whichever end is nearer: iterations reached of the target, or seconds run of the limit.
    pub fraction: f64,
    /// Seconds to the nearer end: the time limit's remainder, or the iterations left at the pace so far.
    pub eta_seconds: Option<f64>,
}

pub fn phase_progress(phase: &PhaseState) -> PhaseProgress {
    let running = phase.running_seconds.max(0.0);
    let by_iterations = (phase.target_iterations > 0).then(|| {
        let fraction = phase.iteration as f64 / phase.target_iterations as f64;
        let left = phase.target_iterations.saturating_sub(phase.iteration) as f64;
        let eta = (phase.iteration > 0).then(|| running / phase.iteration as f64 * left);
        (fraction, eta)
    });
    let by_time = (phase.time_limit_seconds > 0.0).then(|| {
        let limit = phase.time_limit_seconds;
        (running / limit, Some((limit - running).max(0.0)))
    });
    let fraction = [by_iterations, by_time]
        .iter()
        .flatten()
        .map(|(fraction, _)| *fraction)
        .fold(0.0, f64::max)
        .clamp(0.0, 1.0);
    let eta_seconds = [by_iterations, by_time]
        .iter()
        .flatten()
        .filter_map(|(_, eta)| *eta)
        .reduce(f64::min);
    PhaseProgress { fraction, eta_seconds }
}

/// `m:ss`, or `h:mm:ss` from an hour.
pub fn clock(seconds: f64) -> String {
    let total = seconds.max(0.0).round() as u64;
    let (hours, minutes, seconds) = (total / 3600, total / 60 % 60, total % 60);
    if hours > 0 {
        format!("{hours}:{minutes:02}:{seconds:02}")
    } else {
        format!("{minutes}:{seconds:02}")
    }
}

/// The phase's part of the line: iterations, its clock against its limit, the run's clock, the ETA.
pub fn describe_phase(phase: &PhaseState, run_seconds: f64) -> String {
    let progress = phase_progress(phase);
    let iterations = if phase.target_iterations > 0 {
        format!("it {}/{}", phase.iteration, phase.target_iterations)
    } else {
        format!("it {}", phase.iteration)
    };
    let time = if phase.time_limit_seconds > 0.0 {
        format!(
            "{} of {}",
            clock(phase.running_seconds),
            clock(phase.time_limit_seconds)
        )
    } else {
        clock(phase.running_seconds)
    };
    let eta = progress
        .eta_seconds
        .map_or("eta –".to_string(), |s| format!("eta {}", clock(s)));
    format!("{iterations} | {time} | run {} | {eta}", clock(run_seconds))
}

/// The live learner's last reported statistics (empty when none is alive).
pub fn learner_stats(reply: &StatusReply) -> ParticipantStats {
    reply
        .participants
        .iter()
        .find(|p| p.role() == Role::Learner && p.alive)
        .and_then(|p| p.stats.clone())
        .unwrap_or_default()
}

/// Progress bars for a run, one per phase, fed from status replies.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    epoch: u64,
}

impl RunProgress {
    pub fn new() -> RunProgress {
        RunProgress { bar: None, epoch: 0 }
    }

    /// Shows `reply`; returns true once the run has ended.
    pub fn show(&mut self, reply: &StatusReply) -> bool {
        let run = reply.run.clone().unwrap_or_default();
        let phase = run.phase.clone().unwrap_or_default();
        if self.bar.is_none() || run.epoch != self.epoch {
            if let Some(bar) = self.bar.take() {
                bar.finish();
            }
            let bar = ProgressBar::new(BAR_STEPS).with_style(
                ProgressStyle::with_template("{prefix:>10} {bar:30} {msg}").expect("a valid progress template"),
            );
            bar.set_prefix(phase.name.clone());
            self.bar = Some(bar);
            self.epoch = run.epoch;
        }
        let learner = learner_stats(reply);
        let gauge = |name: &str| learner.gauges.get(name).copied().unwrap_or(0.0);
        let alive = reply
            .participants
            .iter()
            .filter(|p| p.role() == Role::Actor && p.alive)
            .count();
        let bar = self.bar.as_ref().expect("set above");
        bar.set_position((phase_progress(&phase).fraction * BAR_STEPS as f64).round() as u64);
        bar.set_message(format!(
            "{} | {} | fps {:.0} | reward {:.3} | actors {alive} | lag {:.2}",
            describe_phase(&phase, run.running_seconds),
            run.status()
                .as_str_name()
                .trim_start_matches("RUN_STATUS_")
                .to_lowercase(),
            gauge("fps"),
            gauge("mean_reward"),
            gauge("policy_lag"),
        ));
        let ended = matches!(run.status(), RunStatus::Completed | RunStatus::Failed);
        if ended {
            bar.finish();
        }
        ended
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(iteration: u64, target: u64, running: f64, limit: f64) -> PhaseState {
        PhaseState {
            iteration,
            target_iterations: target,
            running_seconds: running,
            time_limit_seconds: limit,
            ..Default::default()
        }
    }

    #[test]
    fn a_phase_that_ends_on_time_fills_its_bar_with_time() {
        // The main job's oracle: 300 of 1,500 iterations after 12 of its 30 minutes. Time is nearer:
        // 0.4 of the bar, 18 minutes left (the iterations' pace would need 48).
        let progress = phase_progress(&phase(300, 1500, 720.0, 1800.0));
        assert!((progress.fraction - 0.4).abs() < 1e-12);
        assert_eq!(progress.eta_seconds, Some(1080.0));
        assert_eq!(
            describe_phase(&phase(300, 1500, 720.0, 1800.0), 800.0),
            "it 300/1500 | 12:00 of 30:00 | run 13:20 | eta 18:00"
        );
    }

    #[test]
    fn a_phase_that_ends_on_iterations_estimates_from_its_pace() {
        // 600 of 1,000 iterations in 10 minutes: 0.6 of the bar, 400 more at 1 s each.
        let progress = phase_progress(&phase(600, 1000, 600.0, 3600.0));
        assert!((progress.fraction - 0.6).abs() < 1e-12);
        assert_eq!(progress.eta_seconds, Some(400.0));
    }

    #[test]
    fn a_phase_without_limits_or_iterations_has_no_eta() {
        let progress = phase_progress(&phase(0, 0, 5.0, 0.0));
        assert_eq!(
            progress,
            PhaseProgress {
                fraction: 0.0,
                eta_seconds: None
            }
        );
        assert_eq!(
            describe_phase(&phase(0, 0, 5.0, 0.0), 5.0),
            "it 0 | 0:05 | run 0:05 | eta –"
        );
    }

    #[test]
    fn an_overrun_phase_shows_a_full_bar_and_no_time_left() {
        let progress = phase_progress(&phase(10, 1500, 1900.0, 1800.0));
        assert_eq!(
            progress,
            PhaseProgress {
                fraction: 1.0,
                eta_seconds: Some(0.0)
            }
        );
    }

    #[test]
    fn clocks_show_hours_only_when_needed() {
        assert_eq!(clock(59.4), "0:59");
        assert_eq!(clock(3599.6), "1:00:00");
        assert_eq!(clock(7384.0), "2:03:04");
        assert_eq!(clock(-3.0), "0:00");
    }
}
