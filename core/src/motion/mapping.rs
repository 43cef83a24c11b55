//! Which human joint drives which robot point, per source skeleton: a TOML file (see the built-in
//! `mappings/*.toml`). Keys:
//!
//! - `name`, `unit_scale` (metres per source unit), `up` and `forward` (source axes, `"+y"`, `"-x"`, ...)
//! - `left_hip`, `right_hip`, `left_shoulder`, `right_shoulder`: human joints that define the pelvis and
//!   torso frames (the robot's are `robot_left_hip` etc., by default the H1's hip pitch and shoulder roll
//!   links)
//! - `[robot_points.<name>]` with `body` and `offset`: robot points that are not keypoints (toes)
//! - `[[points]]` with `robot` (a keypoint or robot point), `human` (a joint of the source skeleton),
//!   `weight` (default 1) and `offset` (`"none"`, `"lateral"`, `"torso"` or `"limb"`, see
//!   [`OffsetFrame`]).
//!
//! Only anatomically corresponding points are listed; the robot's proportions differ from a human's, and
//! [`OffsetFrame`] corrects the two differences that matter most (leg spacing, torso proportions).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::error::read_text;
use super::MotionError;
use crate::math::{DMat3, DVec3};

/// The frame in which a constant "rest pose offset" moves a human point towards the robot's shape.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OffsetFrame {
    /// The point is matched where the scaled human has it.
    #[default]
    None,
    /// The sideways distance from the pelvis centre is the robot's (in the pelvis frame): the H1 stands
    /// with its legs wider apart than a person.
    Lateral,
    /// The point keeps the robot's position relative to its torso frame (hips to shoulders): for the
    /// shoulders and head, which are rigid with the torso but where the robot's torso is longer.
    Torso,
    /// The point keeps the human's direction from the previous mapped point of its chain (the nearest
    /// one up the robot's kinematic chain) at the robot's segment length: for elbows and hands, as the
    /// H1's arms are proportionally longer than a person's.
    Limb,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointPair {
    pub robot: String,
    pub human: String,
    #[serde(default = "one")]
    pub weight: f64,
    #[serde(default)]
    pub offset: OffsetFrame,
}

fn one() -> f64 {
    1.0
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotPoint {
    pub body: String,
    pub offset: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkeletonMapping {
    pub name: String,
    pub unit_scale: f64,
    pub up: String,
    pub forward: String,
    pub left_hip: String,
    pub right_hip: String,
    pub left_shoulder: String,
    pub right_shoulder: String,
    #[serde(default = "robot_left_hip")]
    pub robot_left_hip: String,
    #[serde(default = "robot_right_hip")]
    pub robot_right_hip: String,
    #[serde(default = "robot_left_shoulder")]
    pub robot_left_shoulder: String,
    #[serde(default = "robot_right_shoulder")]
    pub robot_right_shoulder: String,
    #[serde(default)]
    pub robot_points: BTreeMap<String, RobotPoint>,
    pub points: Vec<PointPair>,
}

fn robot_left_hip() -> String {
    "left_hip_pitch_link".into()
}
fn robot_right_hip() -> String {
    "right_hip_pitch_link".into()
}
fn robot_left_shoulder() -> String {
    "left_shoulder_roll_link".into()
}
fn robot_right_shoulder() -> String {
    "right_shoulder_roll_link".into()
}

const BUILTIN: [(&str, &str); 4] = [
    ("cmu", include_str!("mappings/cmu.toml")),
    ("cmu_max", include_str!("mappings/cmu_max.toml")),
    ("cmu_daz", include_str!("mappings/cmu_daz.toml")),
    ("deepmimic", include_str!("mappings/deepmimic.toml")),
];

impl SkeletonMapping {
    pub fn parse(text: &str, file: &str) -> Result<SkeletonMapping, MotionError> {
        let mapping: SkeletonMapping = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map_or(1, |s| 1 + text[..s.start.min(text.len())].matches('\n').count());
            MotionError::parse(file, line, e.message().to_string())
        })?;
        mapping.axes().map_err(|m| MotionError::format(file, m))?;
        if !(mapping.unit_scale.is_finite() && mapping.unit_scale > 0.0) {
            return Err(MotionError::format(file, "unit_scale must be a positive number"));
        }
        if let Some(p) = mapping
            .points
            .iter()
            .find(|p| !(p.weight.is_finite() && p.weight >= 0.0))
        {
            return Err(MotionError::format(
                file,
                format!("point '{}': weight must be >= 0", p.robot),
            ));
        }
        Ok(mapping)
    }

    pub fn read(path: &Path) -> Result<SkeletonMapping, MotionError> {
        Self::parse(&read_text(path)?, &path.display().to_string())
    }

    /// A built-in mapping by name: `cmu` (standard CMU BVH), `cmu_max` (its 3ds Max-friendly release),
    /// `cmu_daz` (Daz-friendly CMU BVH) or `deepmimic`.
    pub fn builtin(name: &str) -> Option<SkeletonMapping> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::parse(text, &format!("mappings/{n}.toml")).expect("built-in mappings are valid"))
    }

    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// Every human joint the mapping needs.
    pub fn human_joints(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.points.iter().map(|p| p.human.as_str()).collect();
        names.extend(
            [
                &self.left_hip,
                &self.right_hip,
                &self.left_shoulder,
                &self.right_shoulder,
            ]
            .map(String::as_str),
        );
        names
    }

    /// The built-in mapping whose joints a skeleton has, if any.
    pub fn detect(joint_names: &[String]) -> Option<SkeletonMapping> {
        Self::builtin_names()
            .into_iter()
            .filter_map(Self::builtin)
            .find(|m| m.human_joints().iter().all(|j| joint_names.iter().any(|n| n == j)))
    }

    /// The rotation taking source axes to the robot's (X forward, Y left, Z up).
    pub fn axes(&self) -> Result<DMat3, String> {
        let forward =
            parse_axis(&self.forward).ok_or(format!("forward = '{}' is not an axis like '+z'", self.forward))?;
        let up = parse_axis(&self.up).ok_or(format!("up = '{}' is not an axis like '+y'", self.up))?;
        if forward.dot(up) != 0.0 {
            return Err(format!(
                "up '{}' and forward '{}' must be different axes",
                self.up, self.forward
            ));
        }
        let left = up.cross(forward);
        // Rows: a source vector's forward, left and up components.
        Ok(DMat3::from_cols(forward, left, up).transpose())
    }
}

fn parse_axis(text: &str) -> Option<DVec3> {
    let (sign, axis) = match text.trim().as_bytes() {
        [b'+', a] => (1.0, *a),
        [b'-', a] => (-1.0, *a),
        [a] => (1.0, *a),
        _ => return None,
    };
    let v = match axis.to_ascii_lowercase() {
        b'x' => DVec3::X,
        b'y' => DVec3::Y,
        b'z' => DVec3::Z,
        _ => return None,
    };
    Some(v * sign)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_mappings_parse_and_convert_axes() {
        let cmu = SkeletonMapping::builtin("cmu").unwrap();
        // CMU: +z forward, +x left, +y up.
        let m = cmu.axes().unwrap();
        assert!((m * DVec3::Z - DVec3::X).length() < 1e-12);
        assert!((m * DVec3::X - DVec3::Y).length() < 1e-12);
        assert!((m * DVec3::Y - DVec3::Z).length() < 1e-12);
        let dm = SkeletonMapping::builtin("deepmimic").unwrap().axes().unwrap();
        // DeepMimic: +x forward, +z right, +y up.
        assert!((dm * DVec3::Z + DVec3::Y).length() < 1e-12);
        assert!((dm.determinant() - 1.0).abs() < 1e-12);
        assert!(SkeletonMapping::builtin("cmu_daz").is_some());
    }

    #[test]
    fn mapping_errors_name_file_and_line() {
        let text = include_str!("mappings/cmu.toml").replace("weight = 0.7", "weight = \"heavy\"");
        let err = SkeletonMapping::parse(&text, "m.toml").unwrap_err().to_string();
        assert!(err.starts_with("m.toml:"), "{err}");
        let line: usize = err.split(':').nth(1).unwrap().parse().unwrap();
        assert!(text.lines().nth(line - 1).unwrap().contains("heavy"), "{err}");
        let text = include_str!("mappings/cmu.toml").replace("up = \"+y\"", "up = \"+z\"");
        let err = SkeletonMapping::parse(&text, "m.toml").unwrap_err().to_string();
        assert!(err.contains("different axes"), "{err}");
    }
}
