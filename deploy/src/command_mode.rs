//! The named command modes of HOVER's evaluation, and the element masks they select.

use std::fmt;

use serde::Serialize;

use crate::command_source::CommandError;

/// A named subset of the command's elements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum CommandMode {
    /// Upper-body joints and root terms.
    ExBody,
    /// All joints and root terms.
    HumanPlus,
    /// Shoulder, elbow, hand and ankle keypoints.
    H2O,
    /// Head and hand keypoints.
    OmniH2O,
    LeftHand,
    RightHand,
    TwoHands,
    Head,
    /// Every element.
    Full,
}

impl CommandMode {
    pub const ALL: [CommandMode; 9] = [
        CommandMode::ExBody,
        CommandMode::HumanPlus,
        CommandMode::H2O,
        CommandMode::OmniH2O,
        CommandMode::LeftHand,
        CommandMode::RightHand,
        CommandMode::TwoHands,
        CommandMode::Head,
        CommandMode::Full,
    ];

    /// The name used in files: `exbody`, `humanplus`, `h2o`, `omnih2o`, `left_hand`, `right_hand`,
    /// `two_hands`, `head`, `full`.
    pub fn name(self) -> &'static str {
        match self {
            CommandMode::ExBody => "exbody",
            CommandMode::HumanPlus => "humanplus",
            CommandMode::H2O => "h2o",
            CommandMode::OmniH2O => "omnih2o",
            CommandMode::LeftHand => "left_hand",
            CommandMode::RightHand => "right_hand",
            CommandMode::TwoHands => "two_hands",
            CommandMode::Head => "head",
            CommandMode::Full => "full",
        }
    }

    /// Parses a mode name, ignoring ASCII case (`HumanPlus` and `humanplus` are the same mode).
    pub fn from_name(name: &str) -> Option<CommandMode> {
        CommandMode::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(name))
    }
}

impl fmt::Display for CommandMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The element mask of every mode, for one command layout.
///
/// Which elements a mode selects depends on the layout; `hover_core::command` defines both, and the
/// runtime builds this table from it with [`ModeMasks::from_fn`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModeMasks {
    masks: Vec<Vec<bool>>,
}

impl ModeMasks {
    /// Builds the table by asking `mask_of` for each mode's mask over `num_elements` elements.
    pub fn from_fn(
        num_elements: usize,
        mut mask_of: impl FnMut(CommandMode) -> Vec<bool>,
    ) -> Result<ModeMasks, CommandError> {
        let mut masks = Vec::with_capacity(CommandMode::ALL.len());
        for mode in CommandMode::ALL {
            let mask = mask_of(mode);
            if mask.len() != num_elements {
                return Err(CommandError::Layout(format!(
                    "the mask of mode '{mode}' has {} bits for {num_elements} elements",
                    mask.len()
                )));
            }
            if !mask.iter().any(|&b| b) {
                return Err(CommandError::Layout(format!("mode '{mode}' selects no element")));
            }
            masks.push(mask);
        }
        Ok(ModeMasks { masks })
    }

    pub fn mask(&self, mode: CommandMode) -> &[bool] {
        let index = CommandMode::ALL
            .iter()
            .position(|&m| m == mode)
            .expect("ALL lists every mode");
        &self.masks[index]
    }
}
