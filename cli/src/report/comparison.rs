//! The evaluations being compared, sorted into the paper's roles.

use hover_actor::eval::{table_modes, ModeEvaluation};
use hover_core::metrics::TrackingMetrics;

use super::ReportError;
use hover_coordinator::evaluation::{EvalFile, Role};

/// Which episodes the tables average over (the keypoint set is the table's: all keypoints in Table
/// III, the mode's tracked keypoints in Table IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    All,
    Surviving,
}

/// One policy's evaluation of one mode, as a row.
#[derive(Clone, Debug)]
pub struct Row<'a> {
    pub method: String,
    pub label: &'a str,
    pub evaluation: &'a ModeEvaluation,
}

impl<'a> Row<'a> {
    /// Mean and spread over seeds, all keypoints.
    pub fn all_keypoints(&self, view: View) -> (&'a TrackingMetrics, &'a TrackingMetrics) {
        let s = &self.evaluation.summary;
        match view {
            View::All => (&s.mean.all, &s.spread.all),
            View::Surviving => (&s.mean.surviving, &s.spread.surviving),
        }
    }

    /// Mean and spread over seeds, the mode's tracked keypoints (none for modes without keypoints).
    pub fn tracked_keypoints(&self, view: View) -> Option<(&'a TrackingMetrics, &'a TrackingMetrics)> {
        let s = &self.evaluation.summary;
        match view {
            View::All => s.mean.tracked_all.as_ref().zip(s.spread.tracked_all.as_ref()),
            View::Surviving => s
                .mean
                .tracked_surviving
                .as_ref()
                .zip(s.spread.tracked_surviving.as_ref()),
        }
    }
}

/// The generalist, the specialists by mode, the multi-mode RL baselines and the oracle.
pub struct Comparison {
    pub generalist: EvalFile,
    pub specialists: Vec<EvalFile>,
    pub multimode: Vec<EvalFile>,
    pub oracle: Option<EvalFile>,
    pub view: View,
}

impl Comparison {
    /// Sorts `files` by role. The first generalist is the one compared; further generalists are shown
    /// beside the multi-mode RL baselines. Specialists must hold exactly one mode.
    pub fn new(files: Vec<EvalFile>, view: View) -> Result<Comparison, ReportError> {
        let mut generalist = None;
        let (mut specialists, mut multimode, mut oracle) = (Vec::new(), Vec::new(), None);
        for file in files {
            match file.role {
                Role::Generalist if generalist.is_none() => generalist = Some(file),
                Role::Generalist | Role::MultimodeRl => multimode.push(file),
                Role::Specialist => {
                    if file.results.modes.len() != 1 {
                        return Err(ReportError::SpecialistModes {
                            label: file.results.label.clone(),
                            modes: file.results.modes.iter().map(|m| m.mode.clone()).collect(),
                        });
                    }
                    specialists.push(file);
                }
                Role::Oracle => oracle = Some(file),
            }
        }
        Ok(Comparison {
            generalist: generalist.ok_or(ReportError::NoGeneralist)?,
            specialists,
            multimode,
            oracle,
            view,
        })
    }

    /// The table modes, in the paper's order.
    pub fn modes(&self) -> Vec<&'static str> {
        table_modes().iter().map(|m| m.name()).collect()
    }

    pub fn specialist_row(&self, mode: &str) -> Option<Row<'_>> {
        self.specialists
            .iter()
            .find(|f| f.results.modes[0].mode == mode)
            .map(|f| Row {
                method: format!("{} (Specialist)", display_mode(mode)),
                label: &f.results.label,
                evaluation: &f.results.modes[0],
            })
    }

    pub fn generalist_row(&self, mode: &str) -> Option<Row<'_>> {
        self.generalist.results.mode(mode).map(|e| Row {
            method: "HOVER (Ours)".into(),
            label: &self.generalist.results.label,
            evaluation: e,
        })
    }

    pub fn multimode_rows(&self, mode: &str) -> Vec<Row<'_>> {
        self.multimode
            .iter()
            .filter_map(|f| {
                f.results.mode(mode).map(|e| Row {
                    method: format!("{} (Multi-mode RL)", f.results.label),
                    label: &f.results.label,
                    evaluation: e,
                })
            })
            .collect()
    }

    pub fn oracle_row(&self) -> Option<Row<'_>> {
        self.oracle.as_ref().and_then(|f| {
            f.results.modes.first().map(|e| Row {
                method: "Oracle policy".into(),
                label: &f.results.label,
                evaluation: e,
            })
        })
    }

    /// Rows of one mode's group: specialist, multi-mode RL, generalist (absent ones left out).
    pub fn group(&self, mode: &str) -> Vec<Row<'_>> {
        let mut rows: Vec<Row<'_>> = self.specialist_row(mode).into_iter().collect();
        rows.extend(self.multimode_rows(mode));
        rows.extend(self.generalist_row(mode));
        rows
    }
}

/// The paper's name of a mode.
pub fn display_mode(mode: &str) -> &str {
    match mode {
        "exbody" => "ExBody",
        "humanplus" => "HumanPlus",
        "h2o" => "H2O",
        "omnih2o" => "OmniH2O",
        "left_hand" => "Left Hand",
        "right_hand" => "Right Hand",
        "two_hands" => "Two Hands",
        "head" => "Head",
        other => other,
    }
}
