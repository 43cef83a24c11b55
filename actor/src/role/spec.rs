//! The environment spec every participant offers at registration, built from the robot model and the
//! environment config: any difference (robot, joints, layouts, rules) refuses the participant.

use hover_core::command::CommandLayout;
use hover_core::obs::{reference_action_layout, ObsLayout, StudentLayout, TeacherLayout};
use hover_core::robot::RobotModel;
use hover_proto::transfer::sha256_hex;
use hover_proto::{EnvSpec, Layout, LayoutSlice, PROTOCOL_VERSION};

use super::ActorError;
use crate::env::{EnvConfig, ObservationSet};

/// The spec of `model` under `config`.
pub fn env_spec(model: &RobotModel, config: &EnvConfig) -> Result<EnvSpec, ActorError> {
    let teacher = TeacherLayout::new(model).map_err(|e| ActorError::Protocol(format!("teacher layout: {e}")))?;
    let student = StudentLayout::new(model);
    let command = CommandLayout::new(model);
    Ok(EnvSpec {
        protocol_version: PROTOCOL_VERSION,
        robot_name: model.name.clone(),
        joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
        observations: vec![
            layout("teacher", &teacher.teacher),
            layout("critic", &teacher.critic),
            layout("student", &student.student),
            layout("reference_action", &reference_action_layout(model)),
        ],
        command: Some(layout("command", &command.value_layout())),
        action_size: model.num_joints() as u32,
        config_hash: env_spec_hash(config),
    })
}

/// sha256 of the environment rules: the config without what may differ between actors of one run (the
/// number of environments, the seed, and which observations a phase asks for).
pub fn env_spec_hash(config: &EnvConfig) -> String {
    let mut rules = config.clone();
    rules.num_envs = 0;
    rules.seed = 0;
    rules.observations = ObservationSet::default();
    let text = toml::to_string(&rules).unwrap_or_else(|e| format!("unserialisable config: {e}"));
    sha256_hex(text.as_bytes())
}

fn layout(name: &str, layout: &ObsLayout) -> Layout {
    Layout {
        name: name.into(),
        size: layout.len() as u32,
        slices: layout
            .slices
            .iter()
            .map(|s| LayoutSlice {
                name: s.name.clone(),
                offset: s.start as u32,
                len: s.len as u32,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_is_valid_and_ignores_per_actor_settings() {
        let model = RobotModel::h1();
        let config = EnvConfig::default();
        let spec = env_spec(&model, &config).unwrap();
        spec.validate().unwrap();
        assert_eq!(spec.action_size, 19);
        let mut other = config.clone();
        other.num_envs = 3;
        other.seed = 9;
        assert_eq!(env_spec(&model, &other).unwrap(), spec);
        other.action_scale = 0.5;
        assert!(!spec.diff(&env_spec(&model, &other).unwrap()).is_empty());
    }
}
