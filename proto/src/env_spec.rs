//! The environment handshake: every participant presents its [`EnvSpec`]; any difference from the
//! coordinator's is refused with `FAILED_PRECONDITION` naming each differing field.

use std::collections::BTreeMap;

use tonic::Status;

use crate::v1::{EnvSpec, Layout, LayoutSlice};

/// A spec that is inconsistent in itself.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SpecError {
    #[error("env_spec.{layout}: layout has an empty name")]
    UnnamedLayout { layout: String },
    #[error("env_spec.observations: layout {name:?} appears twice")]
    DuplicateLayout { name: String },
    #[error("env_spec.{layout}.slices[{name:?}]: [{offset}, {end}) lies outside the layout size {size}")]
    SliceOutOfBounds {
        layout: String,
        name: String,
        offset: u32,
        end: u64,
        size: u32,
    },
    #[error("env_spec.{layout}.slices: slice {name:?} appears twice")]
    DuplicateSlice { layout: String, name: String },
    #[error("env_spec.action_size: is 0")]
    NoActions,
    #[error("env_spec.joint_names: is empty")]
    NoJoints,
}

impl EnvSpec {
    /// One line per field that differs between `self` (ours) and `other` (theirs), e.g.
    /// `robot_name: "h1" != "g1"` or `observations["student"].size: 1782 != 1781`. Empty when equal.
    pub fn diff(&self, other: &EnvSpec) -> Vec<String> {
        let mut differences = Vec::new();
        let mut field = |name: &str, ours: String, theirs: String| {
            if ours != theirs {
                differences.push(format!("{name}: {ours} != {theirs}"));
            }
        };
        field(
            "protocol_version",
            self.protocol_version.to_string(),
            other.protocol_version.to_string(),
        );
        field(
            "robot_name",
            format!("{:?}", self.robot_name),
            format!("{:?}", other.robot_name),
        );
        field(
            "action_size",
            self.action_size.to_string(),
            other.action_size.to_string(),
        );
        field(
            "config_hash",
            format!("{:?}", self.config_hash),
            format!("{:?}", other.config_hash),
        );
        diff_joint_names(&self.joint_names, &other.joint_names, &mut differences);
        diff_observations(&self.observations, &other.observations, &mut differences);
        match (&self.command, &other.command) {
            (Some(ours), Some(theirs)) => diff_layout("command", ours, theirs, &mut differences),
            (None, None) => {}
            (Some(_), None) => differences.push("command: present != missing".to_string()),
            (None, Some(_)) => differences.push("command: missing != present".to_string()),
        }
        differences
    }

    /// Checks that every layout is named (observations uniquely), every slice lies inside its layout and
    /// is named uniquely, and that there are joints and actions.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.joint_names.is_empty() {
            return Err(SpecError::NoJoints);
        }
        if self.action_size == 0 {
            return Err(SpecError::NoActions);
        }
        let mut seen = std::collections::HashSet::new();
        for (index, layout) in self.observations.iter().enumerate() {
            if layout.name.is_empty() {
                return Err(SpecError::UnnamedLayout {
                    layout: format!("observations[{index}]"),
                });
            }
            if !seen.insert(layout.name.as_str()) {
                return Err(SpecError::DuplicateLayout {
                    name: layout.name.clone(),
                });
            }
            validate_layout(&format!("observations[{:?}]", layout.name), layout)?;
        }
        if let Some(command) = &self.command {
            validate_layout("command", command)?;
        }
        Ok(())
    }

    /// The observation layout called `name`.
    pub fn observation(&self, name: &str) -> Option<&Layout> {
        self.observations.iter().find(|layout| layout.name == name)
    }
}

fn validate_layout(label: &str, layout: &Layout) -> Result<(), SpecError> {
    let mut seen = std::collections::HashSet::new();
    for slice in &layout.slices {
        let end = slice.offset as u64 + slice.len as u64;
        if end > layout.size as u64 {
            return Err(SpecError::SliceOutOfBounds {
                layout: label.to_string(),
                name: slice.name.clone(),
                offset: slice.offset,
                end,
                size: layout.size,
            });
        }
        if !seen.insert(slice.name.as_str()) {
            return Err(SpecError::DuplicateSlice {
                layout: label.to_string(),
                name: slice.name.clone(),
            });
        }
    }
    Ok(())
}

fn diff_joint_names(ours: &[String], theirs: &[String], differences: &mut Vec<String>) {
    if ours.len() != theirs.len() {
        differences.push(format!("joint_names.len: {} != {}", ours.len(), theirs.len()));
    }
    for (index, (a, b)) in ours.iter().zip(theirs).enumerate() {
        if a != b {
            differences.push(format!("joint_names[{index}]: {a:?} != {b:?}"));
        }
    }
}

fn diff_observations(ours: &[Layout], theirs: &[Layout], differences: &mut Vec<String>) {
    let by_name = |layouts: &[Layout]| -> BTreeMap<String, Layout> {
        layouts
            .iter()
            .map(|layout| (layout.name.clone(), layout.clone()))
            .collect()
    };
    let (ours, theirs) = (by_name(ours), by_name(theirs));
    for (name, layout) in &ours {
        match theirs.get(name) {
            Some(other) => diff_layout(&format!("observations[{name:?}]"), layout, other, differences),
            None => differences.push(format!("observations[{name:?}]: present != missing")),
        }
    }
    for name in theirs.keys().filter(|name| !ours.contains_key(*name)) {
        differences.push(format!("observations[{name:?}]: missing != present"));
    }
}

fn diff_layout(label: &str, ours: &Layout, theirs: &Layout, differences: &mut Vec<String>) {
    if ours.size != theirs.size {
        differences.push(format!("{label}.size: {} != {}", ours.size, theirs.size));
    }
    let describe = |slice: &LayoutSlice| format!("{:?}@{}+{}", slice.name, slice.offset, slice.len);
    if ours.slices.len() != theirs.slices.len() {
        differences.push(format!(
            "{label}.slices.len: {} != {}",
            ours.slices.len(),
            theirs.slices.len()
        ));
    }
    for (index, (a, b)) in ours.slices.iter().zip(&theirs.slices).enumerate() {
        if a != b {
            differences.push(format!("{label}.slices[{index}]: {} != {}", describe(a), describe(b)));
        }
    }
}

/// The registration check: `INVALID_ARGUMENT` when `offered` is missing or inconsistent in itself,
/// `FAILED_PRECONDITION` listing every difference (coordinator's value first, participant's second) when
/// it differs from `expected`.
pub fn check_env_spec(expected: &EnvSpec, offered: Option<&EnvSpec>) -> Result<(), Status> {
    let Some(offered) = offered else {
        return Err(Status::invalid_argument("env_spec: missing from the request"));
    };
    offered
        .validate()
        .map_err(|error| Status::invalid_argument(error.to_string()))?;
    let differences = expected.diff(offered);
    if differences.is_empty() {
        return Ok(());
    }
    Err(Status::failed_precondition(format!(
        "environment spec mismatch (coordinator != participant): {}",
        differences.join("; ")
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slice(name: &str, offset: u32, len: u32) -> LayoutSlice {
        LayoutSlice {
            name: name.to_string(),
            offset,
            len,
        }
    }

    fn spec() -> EnvSpec {
        EnvSpec {
            protocol_version: crate::PROTOCOL_VERSION,
            robot_name: "h1".to_string(),
            joint_names: vec!["left_hip_yaw".to_string(), "left_hip_roll".to_string()],
            observations: vec![Layout {
                name: "student".to_string(),
                size: 10,
                slices: vec![slice("proprioception", 0, 6), slice("last_action", 6, 4)],
            }],
            command: Some(Layout {
                name: "command".to_string(),
                size: 3,
                slices: vec![slice("root", 0, 3)],
            }),
            action_size: 2,
            config_hash: "abc".to_string(),
        }
    }

    #[test]
    fn equal_specs_have_no_difference() {
        assert!(spec().diff(&spec()).is_empty());
        assert!(check_env_spec(&spec(), Some(&spec())).is_ok());
    }

    #[test]
    fn every_differing_field_is_listed() {
        let mut other = spec();
        other.robot_name = "g1".to_string();
        other.joint_names[1] = "left_hip_pitch".to_string();
        other.observations[0].slices[1] = slice("last_action", 6, 3);
        other.observations.push(Layout {
            name: "teacher".to_string(),
            size: 1,
            slices: vec![],
        });
        other.action_size = 3;
        let differences = spec().diff(&other);
        assert_eq!(
            differences,
            vec![
                "robot_name: \"h1\" != \"g1\"",
                "action_size: 2 != 3",
                "joint_names[1]: \"left_hip_roll\" != \"left_hip_pitch\"",
                "observations[\"student\"].slices[1]: \"last_action\"@6+4 != \"last_action\"@6+3",
                "observations[\"teacher\"]: missing != present",
            ]
        );
    }

    #[test]
    fn mismatch_is_failed_precondition_naming_the_field() {
        let mut other = spec();
        other.config_hash = "def".to_string();
        let status = check_env_spec(&spec(), Some(&other)).unwrap_err();
        assert_eq!(status.code(), tonic::Code::FailedPrecondition);
        assert!(
            status.message().contains("config_hash: \"abc\" != \"def\""),
            "{}",
            status.message()
        );
    }

    #[test]
    fn inconsistent_offered_spec_is_invalid_argument() {
        let mut broken = spec();
        broken.action_size = 0;
        let status = check_env_spec(&spec(), Some(&broken)).unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument);
        assert_eq!(status.message(), "env_spec.action_size: is 0");
    }

    #[test]
    fn inconsistent_specs_are_refused_by_validate() {
        assert_eq!(spec().validate(), Ok(()));
        let mut out_of_bounds = spec();
        out_of_bounds.observations[0].slices[1] = slice("last_action", 6, 5);
        assert!(matches!(
            out_of_bounds.validate(),
            Err(SpecError::SliceOutOfBounds { end: 11, size: 10, .. })
        ));
        let mut duplicate = spec();
        duplicate.observations.push(duplicate.observations[0].clone());
        assert!(matches!(duplicate.validate(), Err(SpecError::DuplicateLayout { .. })));
    }
}
