//! BVH motion capture files: any skeleton, each joint's channel order read from its own CHANNELS line,
//! rotations in degrees with the first listed channel outermost (R = R_c1 · R_c2 · R_c3). End sites
//! become joints named `<parent>_end`.

use std::path::Path;

use super::error::read_text;
use super::{HumanMotion, MotionError};
use crate::math::{DQuat, DVec3};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

#[derive(Clone, Debug)]
struct BvhJoint {
    name: String,
    parent: Option<usize>,
    offset: DVec3,
    channels: Vec<Channel>,
}

/// Reads a BVH file.
pub fn read_bvh(path: &Path) -> Result<HumanMotion, MotionError> {
    let text = read_text(path)?;
    parse_bvh(&text, &path.display().to_string())
}

struct Tokens<'a> {
    file: &'a str,
    items: Vec<(usize, &'a str)>,
    next: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, file: &'a str) -> Tokens<'a> {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(i, line)| line.split_whitespace().map(move |t| (i + 1, t)))
            .collect();
        Tokens { file, items, next: 0 }
    }

    fn line(&self) -> usize {
        self.items.get(self.next).or(self.items.last()).map_or(1, |(l, _)| *l)
    }

    fn error(&self, message: impl Into<String>) -> MotionError {
        MotionError::parse(self.file, self.line(), message)
    }

    fn peek(&self) -> Option<&'a str> {
        self.items.get(self.next).map(|(_, t)| *t)
    }

    fn take(&mut self, what: &str) -> Result<&'a str, MotionError> {
        let t = self
            .peek()
            .ok_or_else(|| self.error(format!("unexpected end of file, expected {what}")))?;
        self.next += 1;
        Ok(t)
    }

    fn expect(&mut self, keyword: &str) -> Result<(), MotionError> {
        let at = self.next;
        let t = self.take(&format!("'{keyword}'"))?;
        if t.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            self.next = at;
            Err(self.error(format!("expected '{keyword}', found '{t}'")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, MotionError> {
        let at = self.next;
        let t = self.take(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => {
                self.next = at;
                Err(self.error(format!("{what}: '{t}' is not a finite number")))
            }
        }
    }
}

/// Parses BVH text; `file` names the source in errors.
pub fn parse_bvh(text: &str, file: &str) -> Result<HumanMotion, MotionError> {
    let mut tokens = Tokens::new(text, file);
    if tokens.peek().is_none() {
        return Err(MotionError::parse(file, 1, "the file is empty"));
    }
    tokens.expect("HIERARCHY")?;
    tokens.expect("ROOT")?;
    let mut joints = Vec::new();
    parse_joint(&mut tokens, &mut joints, None)?;
    tokens.expect("MOTION")?;
    tokens.expect("Frames:")?;
    let declared = tokens.number("frame count")?;
    if declared < 1.0 || declared.fract() != 0.0 {
        return Err(tokens.error(format!("frame count {declared} is not a positive integer")));
    }
    tokens.expect("Frame")?;
    tokens.expect("Time:")?;
    let frame_time = tokens.number("frame time")?;
    if frame_time <= 0.0 {
        return Err(tokens.error(format!("frame time {frame_time} must be positive")));
    }
    let channels: usize = joints.iter().map(|j| j.channels.len()).sum();

    // Frames are one per line; a line with the wrong number of values is an error of that line.
    let first_frame_line = tokens.line();
    let lines: Vec<&str> = text.lines().collect();
    let declared = declared as usize;
    // The declared count is untrusted: reserve no more than the file's lines can hold.
    let mut positions = Vec::with_capacity(declared.min(lines.len()));
    let mut values = Vec::with_capacity(channels);
    let mut line_no = first_frame_line;
    while positions.len() < declared {
        let Some(line) = lines.get(line_no - 1) else {
            return Err(MotionError::parse(
                file,
                lines.len().max(1),
                format!(
                    "the file is truncated: {declared} frames declared, {} found",
                    positions.len()
                ),
            ));
        };
        if line.trim().is_empty() {
            line_no += 1;
            continue;
        }
        values.clear();
        for (c, t) in line.split_whitespace().enumerate() {
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return Err(MotionError::parse(
                        file,
                        line_no,
                        format!("value {}: '{t}' is not a finite number", c + 1),
                    ))
                }
            }
        }
        if values.len() != channels {
            return Err(MotionError::parse(
                file,
                line_no,
                format!("{} values, the hierarchy has {channels} channels", values.len()),
            ));
        }
        positions.push(pose_frame(&joints, &values));
        line_no += 1;
    }
    Ok(HumanMotion {
        source: file.to_string(),
        joint_names: joints.iter().map(|j| j.name.clone()).collect(),
        parents: joints.iter().map(|j| j.parent).collect(),
        times: (0..positions.len()).map(|i| i as f64 * frame_time).collect(),
        positions,
        looping: false,
    })
}

fn parse_joint(tokens: &mut Tokens, joints: &mut Vec<BvhJoint>, parent: Option<usize>) -> Result<(), MotionError> {
    let name = tokens.take("a joint name")?.to_string();
    if joints.iter().any(|j| j.name == name) {
        return Err(tokens.error(format!("joint '{name}' is defined twice")));
    }
    tokens.expect("{")?;
    tokens.expect("OFFSET")?;
    let offset = DVec3::new(
        tokens.number("OFFSET x")?,
        tokens.number("OFFSET y")?,
        tokens.number("OFFSET z")?,
    );
    let index = joints.len();
    joints.push(BvhJoint {
        name: name.clone(),
        parent,
        offset,
        channels: Vec::new(),
    });
    if tokens.peek().is_some_and(|t| t.eq_ignore_ascii_case("CHANNELS")) {
        tokens.next += 1;
        let count = tokens.number("channel count")?;
        if !(0.0..=6.0).contains(&count) || count.fract() != 0.0 {
            return Err(tokens.error(format!("joint '{name}': channel count {count} is not 0 to 6")));
        }
        for _ in 0..count as usize {
            let at = tokens.next;
            let t = tokens.take("a channel name")?;
            let channel = match t.to_ascii_lowercase().as_str() {
                "xposition" => Channel::Position(0),
                "yposition" => Channel::Position(1),
                "zposition" => Channel::Position(2),
                "xrotation" => Channel::Rotation(0),
                "yrotation" => Channel::Rotation(1),
                "zrotation" => Channel::Rotation(2),
                _ => {
                    tokens.next = at;
                    return Err(tokens.error(format!(
                        "joint '{name}': '{t}' is not a channel (the CHANNELS count may be wrong)"
                    )));
                }
            };
            joints[index].channels.push(channel);
        }
    }
    loop {
        let at = tokens.next;
        let t = tokens.take("'JOINT', 'End Site' or '}'")?;
        match t.to_ascii_uppercase().as_str() {
            "JOINT" => parse_joint(tokens, joints, Some(index))?,
            "END" => {
                tokens.expect("Site")?;
                tokens.expect("{")?;
                tokens.expect("OFFSET")?;
                let offset = DVec3::new(
                    tokens.number("OFFSET x")?,
                    tokens.number("OFFSET y")?,
                    tokens.number("OFFSET z")?,
                );
                tokens.expect("}")?;
                joints.push(BvhJoint {
                    name: format!("{name}_end"),
                    parent: Some(index),
                    offset,
                    channels: Vec::new(),
                });
            }
            "}" => return Ok(()),
            _ => {
                tokens.next = at;
                return Err(tokens.error(format!("joint '{name}': unexpected '{t}'")));
            }
        }
    }
}

/// World joint positions for one frame of channel values.
fn pose_frame(joints: &[BvhJoint], values: &[f64]) -> Vec<DVec3> {
    let mut rotations: Vec<DQuat> = Vec::with_capacity(joints.len());
    let mut positions: Vec<DVec3> = Vec::with_capacity(joints.len());
    let mut cursor = 0;
    for joint in joints {
        let mut translation = joint.offset;
        let mut rotation = DQuat::IDENTITY;
        let mut has_position = false;
        for &channel in &joint.channels {
            let v = values[cursor];
            cursor += 1;
            match channel {
                Channel::Position(axis) => {
                    if !has_position {
                        // Position channels replace the offset (the convention of every major exporter).
                        translation = DVec3::ZERO;
                        has_position = true;
                    }
                    translation[axis] = v;
                }
                Channel::Rotation(axis) => {
                    let angle = v.to_radians();
                    let r = match axis {
                        0 => DQuat::from_rotation_x(angle),
                        1 => DQuat::from_rotation_y(angle),
                        _ => DQuat::from_rotation_z(angle),
                    };
                    rotation *= r;
                }
            }
        }
        let (position, world) = match joint.parent {
            None => (translation, rotation),
            Some(p) => (positions[p] + rotations[p] * translation, rotations[p] * rotation),
        };
        positions.push(position);
        rotations.push(world.normalize());
    }
    positions
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 0 0 0 0 0 0
0 0 0 90 0 0 0 0 90
";

    #[test]
    fn positions_follow_channels_in_their_listed_order() {
        let m = parse_bvh(SMALL, "small.bvh").unwrap();
        assert_eq!(m.joint_names, ["Hips", "Leg", "Leg_end"]);
        assert_eq!(m.times, [0.0, 0.5]);
        assert!((m.positions[0][2] - DVec3::new(1.0, -13.0, 3.0)).length() < 1e-12);
        // Frame 2: root turned 90° about z takes the leg's -y to +x; the leg's own 90° about y does not
        // move its end site along its axis.
        assert!((m.positions[1][1] - DVec3::new(10.0, 0.0, 0.0)).length() < 1e-9);
        assert!((m.positions[1][2] - DVec3::new(15.0, 0.0, 0.0)).length() < 1e-9);
    }

    #[test]
    fn mixed_orders_are_read_per_joint() {
        // Zrotation Xrotation Yrotation on the leg: R = Rz(90)·Rx(90); end site (0,-5,0) → Rx: (0,0,-5)
        // → Rz: (0,0,-5).
        let text = SMALL.replace("0 0 0 90 0 0 0 0 90", "0 0 0 0 0 0 90 90 0");
        let m = parse_bvh(&text, "mixed.bvh").unwrap();
        let leg_to_end = m.positions[1][2] - m.positions[1][1];
        assert!(
            (leg_to_end - DVec3::new(0.0, 0.0, -5.0)).length() < 1e-9,
            "{leg_to_end}"
        );
    }

    #[test]
    fn malformed_files_name_file_and_line() {
        let cases = [
            (String::new(), "e.bvh:1: the file is empty"),
            (
                SMALL.replace("0 0 0 90 0 0 0 0 90\n", ""),
                "e.bvh:19: the file is truncated",
            ),
            (
                SMALL.replace("0 0 0 90 0 0 0 0 90", "0 0 0 90 0 0 0 0"),
                "e.bvh:20: 8 values",
            ),
            (SMALL.replace("1 2 3 0", "1 nan 3 0"), "e.bvh:19: value 2: 'nan'"),
            (
                SMALL.replace("CHANNELS 3", "CHANNELS 4"),
                "e.bvh:10: joint 'Leg': 'End' is not a channel",
            ),
            (
                SMALL.replace("OFFSET 0 -10 0", "OFFSET 0 -10"),
                "e.bvh:9: OFFSET z: 'CHANNELS'",
            ),
            (
                SMALL.replace("JOINT Leg", "JOIN Leg"),
                "e.bvh:6: joint 'Hips': unexpected 'JOIN'",
            ),
            (SMALL[..120].to_string(), "e.bvh:"),
            (
                SMALL.replace("Frames: 2", "Frames: 1000000000000"),
                "e.bvh:20: the file is truncated",
            ),
        ];
        for (text, expected) in cases {
            let err = parse_bvh(&text, "e.bvh").unwrap_err().to_string();
            assert!(err.starts_with(expected), "{err:?} (expected '{expected}')");
        }
    }
}
