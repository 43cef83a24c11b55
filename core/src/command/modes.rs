//! The named command modes of prior work, as data over the command layout.
//!
//! Table I of the HOVER paper ("Command space for prior works on whole-body humanoid control") gives
//! each controller's command space:
//!
//! | mode       | upper kinematic | upper joint | lower kinematic | lower joint | root |
//! |------------|-----------------|-------------|-----------------|-------------|------|
//! | ExBody     |                 | ✓           |                 |             | ✓    |
//! | H2O        | ✓               |             | ✓               |             |      |
//! | OmniH2O    | ✓               |             |                 |             |      |
//! | HumanPlus  |                 | ✓           |                 | ✓           | ✓    |
//!
//! The sparse keypoint sets are those of the official HOVER code: H2O tracks the shoulders, elbows and
//! hands (upper) and the ankles (lower); OmniH2O tracks the head and the hands (the VR three points). The
//! paper's evaluation modes add one hand, two hands and the head alone. Keypoints are selected by name
//! fragment, so another robot with the same naming gets the same modes, and one without gets an error.

use serde::{Deserialize, Serialize};

use crate::validation::ValidationError;

use super::layout::{CommandLayout, ElementKind, Half};
use super::mask::CommandMask;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedMode {
    /// Upper-body joint angles and the root (Cheng et al., ExBody).
    #[serde(rename = "exbody")]
    ExBody,
    /// All joint angles and the root (Fu et al., HumanPlus).
    #[serde(rename = "humanplus")]
    HumanPlus,
    /// Shoulder, elbow, hand and ankle keypoints (He et al., H2O).
    H2o,
    /// Head and hand keypoints (He et al., OmniH2O).
    #[serde(rename = "omnih2o")]
    OmniH2o,
    LeftHand,
    RightHand,
    TwoHands,
    Head,
    /// Every element: the oracle's command.
    Full,
}

/// Which elements a mode turns on.
struct ModeDefinition {
    /// Keypoints whose name contains any of these fragments.
    keypoint_fragments: &'static [&'static str],
    /// Joints of these halves.
    joint_halves: &'static [Half],
    root: bool,
}

impl NamedMode {
    pub const ALL: [NamedMode; 9] = [
        NamedMode::ExBody,
        NamedMode::HumanPlus,
        NamedMode::H2o,
        NamedMode::OmniH2o,
        NamedMode::LeftHand,
        NamedMode::RightHand,
        NamedMode::TwoHands,
        NamedMode::Head,
        NamedMode::Full,
    ];

    /// The mode named `name` as [`NamedMode::name`] writes it, ignoring ASCII case (`HumanPlus` and
    /// `humanplus` are the same mode).
    pub fn from_name(name: &str) -> Option<NamedMode> {
        NamedMode::ALL.into_iter().find(|m| m.name().eq_ignore_ascii_case(name))
    }

    /// Every mode's name, in the order of [`NamedMode::ALL`].
    pub fn names() -> Vec<&'static str> {
        NamedMode::ALL.iter().map(|m| m.name()).collect()
    }

    pub fn name(self) -> &'static str {
        match self {
            NamedMode::ExBody => "exbody",
            NamedMode::HumanPlus => "humanplus",
            NamedMode::H2o => "h2o",
            NamedMode::OmniH2o => "omnih2o",
            NamedMode::LeftHand => "left_hand",
            NamedMode::RightHand => "right_hand",
            NamedMode::TwoHands => "two_hands",
            NamedMode::Head => "head",
            NamedMode::Full => "full",
        }
    }

    fn definition(self) -> ModeDefinition {
        const NONE: &[&str] = &[];
        let def = |keypoint_fragments, joint_halves, root| ModeDefinition {
            keypoint_fragments,
            joint_halves,
            root,
        };
        match self {
            NamedMode::ExBody => def(NONE, &[Half::Upper], true),
            NamedMode::HumanPlus => def(NONE, &[Half::Upper, Half::Lower], true),
            NamedMode::H2o => def(&["shoulder", "elbow", "hand", "ankle"], &[], false),
            NamedMode::OmniH2o => def(&["hand", "head"], &[], false),
            NamedMode::LeftHand => def(&["left_hand"], &[], false),
            NamedMode::RightHand => def(&["right_hand"], &[], false),
            NamedMode::TwoHands => def(&["hand"], &[], false),
            NamedMode::Head => def(&["head"], &[], false),
            // The empty fragment is contained in every name.
            NamedMode::Full => def(&[""], &[Half::Upper, Half::Lower], true),
        }
    }

    /// The mode's mask over `layout`. Errors when one of its keypoint name fragments matches no keypoint.
    pub fn mask(self, layout: &CommandLayout) -> Result<CommandMask, ValidationError> {
        let def = self.definition();
        let mut mask = CommandMask::none(layout.num_elements());
        for fragment in def.keypoint_fragments {
            let mut matched = false;
            for i in layout.keypoint_elements() {
                if layout.elements[i].name.contains(fragment) {
                    mask.set(i, true);
                    matched = true;
                }
            }
            if !matched {
                return Err(ValidationError::invalid(
                    format!("mode {}", self.name()),
                    format!("no keypoint name contains '{fragment}'"),
                ));
            }
        }
        for (i, e) in layout.elements.iter().enumerate() {
            let joint = e.kind == ElementKind::Joint && def.joint_halves.contains(&e.half);
            if joint || (def.root && e.kind == ElementKind::Root) {
                mask.set(i, true);
            }
        }
        Ok(mask)
    }
}

/// A name that is no [`NamedMode`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown mode '{name}' (known: {})", NamedMode::names().join(", "))]
pub struct UnknownMode {
    pub name: String,
}

impl std::str::FromStr for NamedMode {
    type Err = UnknownMode;

    fn from_str(name: &str) -> Result<NamedMode, UnknownMode> {
        NamedMode::from_name(name.trim()).ok_or_else(|| UnknownMode {
            name: name.trim().to_string(),
        })
    }
}
