//! DeepMimic motions: a character file (the skeleton: joints with parent, type and attach offset) and a
//! motion file (`{"Loop", "Frames"}`; a frame is its duration, root position, root quaternion w,x,y,z,
//! then each joint in character order: spherical 4 values (local quaternion w,x,y,z), revolute 1 (angle
//! about local z), fixed none).
//!
//! Besides the joints, two kinds of derived points are produced from the character's body shapes:
//! `<body>_centre` at each body's shape centre, and `<body>_toe` at the front bottom edge of each box
//! body that ends a chain (the feet), so that foot orientation can be matched.

use std::path::Path;

use serde_json::Value;

use super::error::read_text;
use super::{HumanMotion, MotionError};
use crate::math::{DQuat, DVec3};

#[derive(Clone, Copy, Debug, PartialEq)]
enum JointType {
    Root,
    Spherical,
    Revolute,
    Fixed,
}

impl JointType {
    fn values(self) -> usize {
        match self {
            JointType::Root => 7,
            JointType::Spherical => 4,
            JointType::Revolute => 1,
            JointType::Fixed => 0,
        }
    }
}

#[derive(Clone, Debug)]
struct CharacterJoint {
    name: String,
    kind: JointType,
    parent: Option<usize>,
    attach: DVec3,
}

/// A point fixed to a joint's frame.
#[derive(Clone, Debug)]
struct DerivedPoint {
    name: String,
    joint: usize,
    offset: DVec3,
}

/// The DeepMimic skeleton.
#[derive(Clone, Debug)]
pub struct DeepMimicCharacter {
    joints: Vec<CharacterJoint>,
    points: Vec<DerivedPoint>,
}

fn field<'a>(v: &'a Value, key: &str, file: &str, at: &str) -> Result<&'a Value, MotionError> {
    v.get(key)
        .ok_or_else(|| MotionError::format(file, format!("{at}: missing field '{key}'")))
}

fn number(v: &Value, key: &str, file: &str, at: &str) -> Result<f64, MotionError> {
    field(v, key, file, at)?
        .as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| MotionError::format(file, format!("{at}: '{key}' is not a finite number")))
}

fn parse_json(text: &str, file: &str) -> Result<Value, MotionError> {
    if text.trim().is_empty() {
        return Err(MotionError::parse(file, 1, "the file is empty"));
    }
    serde_json::from_str(text).map_err(|e| MotionError::parse(file, e.line(), e.to_string()))
}

impl DeepMimicCharacter {
    pub fn read(path: &Path) -> Result<DeepMimicCharacter, MotionError> {
        Self::parse(&read_text(path)?, &path.display().to_string())
    }

    pub fn parse(text: &str, file: &str) -> Result<DeepMimicCharacter, MotionError> {
        let root = parse_json(text, file)?;
        let list = field(field(&root, "Skeleton", file, "character")?, "Joints", file, "Skeleton")?
            .as_array()
            .ok_or_else(|| MotionError::format(file, "Skeleton.Joints is not a list"))?;
        let mut joints: Vec<CharacterJoint> = Vec::with_capacity(list.len());
        for (i, j) in list.iter().enumerate() {
            let at = format!("Skeleton.Joints[{i}]");
            let name = field(j, "Name", file, &at)?
                .as_str()
                .ok_or_else(|| MotionError::format(file, format!("{at}: Name is not a string")))?
                .to_string();
            let kind = match field(j, "Type", file, &at)?.as_str() {
                Some("none") => JointType::Root,
                Some("spherical") => JointType::Spherical,
                Some("revolute") => JointType::Revolute,
                Some("fixed") => JointType::Fixed,
                other => {
                    return Err(MotionError::format(
                        file,
                        format!("{at} ('{name}'): unknown joint type {other:?}"),
                    ))
                }
            };
            let parent = number(j, "Parent", file, &at)?;
            let parent = if parent < 0.0 {
                None
            } else if (parent as usize) < i {
                Some(parent as usize)
            } else {
                return Err(MotionError::format(
                    file,
                    format!("{at} ('{name}'): parent {parent} does not come before it"),
                ));
            };
            if (parent.is_none()) != (kind == JointType::Root) {
                return Err(MotionError::format(
                    file,
                    format!("{at} ('{name}'): only the first joint is the root"),
                ));
            }
            let attach = DVec3::new(
                number(j, "AttachX", file, &at)?,
                number(j, "AttachY", file, &at)?,
                number(j, "AttachZ", file, &at)?,
            );
            joints.push(CharacterJoint {
                name,
                kind,
                parent,
                attach,
            });
        }
        if joints.first().is_none_or(|j| j.kind != JointType::Root) {
            return Err(MotionError::format(file, "Skeleton.Joints must start with the root"));
        }
        let mut points = Vec::new();
        if let Some(bodies) = root.get("BodyDefs").and_then(Value::as_array) {
            for (i, b) in bodies.iter().enumerate() {
                let at = format!("BodyDefs[{i}]");
                let Some(joint) = b
                    .get("Name")
                    .and_then(Value::as_str)
                    .and_then(|n| joints.iter().position(|j| j.name == n))
                else {
                    continue;
                };
                let centre = DVec3::new(
                    number(b, "AttachX", file, &at)?,
                    number(b, "AttachY", file, &at)?,
                    number(b, "AttachZ", file, &at)?,
                );
                let name = joints[joint].name.clone();
                points.push(DerivedPoint {
                    name: format!("{name}_centre"),
                    joint,
                    offset: centre,
                });
                let ends_chain = !joints.iter().any(|j| j.parent == Some(joint));
                if ends_chain && b.get("Shape").and_then(Value::as_str) == Some("box") {
                    let size = DVec3::new(number(b, "Param0", file, &at)?, number(b, "Param1", file, &at)?, 0.0);
                    points.push(DerivedPoint {
                        name: format!("{name}_toe"),
                        joint,
                        offset: centre + DVec3::new(size.x / 2.0, -size.y / 2.0, 0.0),
                    });
                }
            }
        }
        Ok(DeepMimicCharacter { joints, points })
    }

    fn values_per_frame(&self) -> usize {
        1 + self.joints.iter().map(|j| j.kind.values()).sum::<usize>()
    }
}

/// Reads a DeepMimic motion file for `character`.
pub fn read_deepmimic(path: &Path, character: &DeepMimicCharacter) -> Result<HumanMotion, MotionError> {
    parse_deepmimic(&read_text(path)?, &path.display().to_string(), character)
}

/// Line numbers of the frames (the inner lists of "Frames"), for messages.
fn frame_lines(text: &str) -> Vec<usize> {
    let Some(start) = text.find("\"Frames\"") else {
        return Vec::new();
    };
    let mut lines = Vec::new();
    let mut line = 1 + text[..start].matches('\n').count();
    let mut depth = 0;
    for c in text[start..].chars() {
        match c {
            '\n' => line += 1,
            '[' => {
                depth += 1;
                if depth == 2 {
                    lines.push(line);
                }
            }
            ']' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            _ => {}
        }
    }
    lines
}

pub fn parse_deepmimic(text: &str, file: &str, character: &DeepMimicCharacter) -> Result<HumanMotion, MotionError> {
    let root = parse_json(text, file)?;
    let frames = field(&root, "Frames", file, "motion")?
        .as_array()
        .ok_or_else(|| MotionError::format(file, "'Frames' is not a list"))?;
    if frames.is_empty() {
        return Err(MotionError::format(file, "'Frames' is empty"));
    }
    let looping = root.get("Loop").and_then(Value::as_str) == Some("wrap");
    let lines = frame_lines(text);
    let line_of = |i: usize| lines.get(i).copied().unwrap_or(1);
    let width = character.values_per_frame();
    let mut times = Vec::with_capacity(frames.len());
    let mut positions = Vec::with_capacity(frames.len());
    let mut time = 0.0;
    for (i, frame) in frames.iter().enumerate() {
        let err = |m: String| MotionError::parse(file, line_of(i), format!("frame {i}: {m}"));
        let values = frame
            .as_array()
            .ok_or_else(|| err("is not a list".into()))?
            .iter()
            .enumerate()
            .map(|(k, v)| {
                v.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(format!("value {k} is not a finite number")))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if values.len() != width {
            return Err(err(format!("{} values, the character needs {width}", values.len())));
        }
        if values[0] < 0.0 {
            return Err(err(format!("negative frame duration {}", values[0])));
        }
        times.push(time);
        time += values[0];
        positions.push(pose_frame(character, &values[1..]).map_err(err)?);
    }
    if times.windows(2).any(|w| w[1] <= w[0]) {
        return Err(MotionError::format(
            file,
            "frame durations must be positive (except the last)",
        ));
    }
    let mut joint_names: Vec<String> = character.joints.iter().map(|j| j.name.clone()).collect();
    let mut parents: Vec<Option<usize>> = character.joints.iter().map(|j| j.parent).collect();
    for p in &character.points {
        joint_names.push(p.name.clone());
        parents.push(Some(p.joint));
    }
    Ok(HumanMotion {
        source: file.to_string(),
        joint_names,
        parents,
        times,
        positions,
        looping,
    })
}

fn quaternion(v: &[f64]) -> Result<DQuat, String> {
    let q = DQuat::from_xyzw(v[1], v[2], v[3], v[0]);
    // DeepMimic's own clips hold quaternions with norms from 0.85 to 1.06 (it normalises on load); only
    // values far from a rotation are errors.
    if !(0.5..=1.5).contains(&q.length()) {
        return Err(format!("quaternion {v:?} has norm {:.4}, expected 1", q.length()));
    }
    Ok(q.normalize())
}

fn pose_frame(character: &DeepMimicCharacter, values: &[f64]) -> Result<Vec<DVec3>, String> {
    let n = character.joints.len();
    let mut positions: Vec<DVec3> = Vec::with_capacity(n + character.points.len());
    let mut rotations: Vec<DQuat> = Vec::with_capacity(n);
    let mut cursor = 0;
    for joint in &character.joints {
        let v = &values[cursor..cursor + joint.kind.values()];
        cursor += joint.kind.values();
        let (position, rotation) = match (joint.kind, joint.parent) {
            (JointType::Root, _) | (_, None) => (DVec3::new(v[0], v[1], v[2]), quaternion(&v[3..7])?),
            (kind, Some(p)) => {
                let local = match kind {
                    JointType::Spherical => quaternion(v)?,
                    JointType::Revolute => DQuat::from_rotation_z(v[0]),
                    _ => DQuat::IDENTITY,
                };
                (positions[p] + rotations[p] * joint.attach, rotations[p] * local)
            }
        };
        positions.push(position);
        rotations.push(rotation);
    }
    for point in &character.points {
        positions.push(positions[point.joint] + rotations[point.joint] * point.offset);
    }
    Ok(positions)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHARACTER: &str = r#"{"Skeleton": {"Joints": [
 {"Name": "root", "Type": "none", "Parent": -1, "AttachX": 0, "AttachY": 0, "AttachZ": 0},
 {"Name": "hip", "Type": "spherical", "Parent": 0, "AttachX": 0, "AttachY": 0, "AttachZ": 0.1},
 {"Name": "knee", "Type": "revolute", "Parent": 1, "AttachX": 0, "AttachY": -0.4, "AttachZ": 0},
 {"Name": "foot", "Type": "fixed", "Parent": 2, "AttachX": 0, "AttachY": -0.4, "AttachZ": 0}
]},
"BodyDefs": [{"Name": "foot", "Shape": "box", "AttachX": 0.05, "AttachY": -0.02, "AttachZ": 0,
  "Param0": 0.2, "Param1": 0.04, "Param2": 0.1}]}"#;

    #[test]
    fn joints_and_derived_points_follow_the_frame_values() {
        let character = DeepMimicCharacter::parse(CHARACTER, "c.txt").unwrap();
        let motion = r#"{"Loop": "wrap", "Frames": [
[0.5, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0],
[0.0, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1.5707963267948966]
]}"#;
        let m = parse_deepmimic(motion, "m.txt", &character).unwrap();
        assert!(m.looping);
        assert_eq!(m.times, [0.0, 0.5]);
        assert_eq!(
            m.joint_names,
            ["root", "hip", "knee", "foot", "foot_centre", "foot_toe"]
        );
        assert!((m.positions[0][3] - DVec3::new(1.0, 0.1, 0.1)).length() < 1e-12);
        assert!((m.positions[0][5] - DVec3::new(1.15, 0.06, 0.1)).length() < 1e-12);
        // Knee at +90° about z turns the shank's -y to +x.
        assert!(
            (m.positions[1][3] - DVec3::new(1.4, 0.5, 0.1)).length() < 1e-9,
            "{}",
            m.positions[1][3]
        );
    }

    #[test]
    fn malformed_motions_name_file_and_line() {
        let character = DeepMimicCharacter::parse(CHARACTER, "c.txt").unwrap();
        let cases = [
            ("", "m.txt:1: the file is empty"),
            ("{\"Frames\": [\n[0.5, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0]\n]}", "m.txt:2: frame 0: 12 values"),
            (
                "{\"Frames\": [\n[0.5, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0],\n[0.5, 1, 0.9, 0, 1, 0, 0, 0, 2.5, 0, 0, 0, 0]\n]}",
                "m.txt:3: frame 1: quaternion",
            ),
            ("{\"Frames\": [\n[0.5, 1, 0.9, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0],\n", "m.txt:3: EOF"),
            ("{\"Frames\": [\n[0.5, 1, \"x\", 0, 1, 0, 0, 0, 1, 0, 0, 0, 0]]}", "m.txt:2: frame 0: value 2"),
        ];
        for (text, expected) in cases {
            let err = parse_deepmimic(text, "m.txt", &character).unwrap_err().to_string();
            assert!(err.starts_with(expected), "{err:?} (expected '{expected}')");
        }
    }
}
