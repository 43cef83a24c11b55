//! The robot's TOML file: joint order, keypoints, halves, feet, default pose and PD gains.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::RobotError;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    pub name: String,
    /// Path of the URDF, relative to the TOML file.
    pub urdf: String,
    pub spawn_height: f64,
    pub joints: Vec<String>,
    #[serde(default)]
    pub lower_body_joints: Vec<String>,
    pub keypoints: Vec<String>,
    #[serde(default)]
    pub lower_body_keypoints: Vec<String>,
    pub feet: Vec<String>,
    #[serde(default)]
    pub default_pose: BTreeMap<String, f64>,
    pub pd: PdGains,
}

/// Gains keyed by a part of the joint name (as Isaac Lab's actuator groups): each joint takes the value of
/// the one key its name contains.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    pub stiffness: BTreeMap<String, f64>,
    pub damping: BTreeMap<String, f64>,
}

impl RobotConfig {
    pub fn parse(text: &str, file: &str) -> Result<RobotConfig, RobotError> {
        toml::from_str(text).map_err(|e| RobotError::Config {
            file: file.to_string(),
            message: e.to_string(),
        })
    }
}

impl PdGains {
    pub fn stiffness_for(&self, joint: &str) -> Result<f64, String> {
        lookup(&self.stiffness, joint, "pd.stiffness")
    }

    pub fn damping_for(&self, joint: &str) -> Result<f64, String> {
        lookup(&self.damping, joint, "pd.damping")
    }
}

fn lookup(table: &BTreeMap<String, f64>, joint: &str, field: &str) -> Result<f64, String> {
    let matches: Vec<(&String, &f64)> = table.iter().filter(|(k, _)| joint.contains(k.as_str())).collect();
    match matches[..] {
        [(_, &v)] if v.is_finite() && v >= 0.0 => Ok(v),
        [(k, v)] => Err(format!("{field}.{k} = {v} must be a finite, non-negative number")),
        [] => Err(format!("{field} has no key contained in joint name '{joint}'")),
        _ => Err(format!(
            "{field}: joint '{joint}' matches several keys ({})",
            matches.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>().join(", ")
        )),
    }
}
