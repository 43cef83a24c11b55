//! The H1 motion CSV convention (LAFAN1 retargets, human2humanoid): one row per frame at 30 fps, columns
//! root x y z, root quaternion x y z w, then the 19 joint angles in the robot's joint order. No header.

use std::path::Path;

use super::error::read_text;
use super::{ClipFrames, MotionClip, MotionError};
use crate::math::{DQuat, DVec3};
use crate::robot::RobotModel;

/// The frame rate of the convention.
pub const CSV_FPS: f64 = 30.0;

/// Reads an H1 CSV file into a (non-looping) clip named after the file stem.
pub fn read_csv(path: &Path, model: &RobotModel, fps: f64) -> Result<MotionClip, MotionError> {
    let text = read_text(path)?;
    let name = path
        .file_stem()
        .map_or("clip".into(), |s| s.to_string_lossy().into_owned());
    parse_csv(&text, &path.display().to_string(), &name, model, fps)
}

/// Parses CSV text; `file` names the source in errors.
pub fn parse_csv(text: &str, file: &str, name: &str, model: &RobotModel, fps: f64) -> Result<MotionClip, MotionError> {
    let columns = 7 + model.num_joints();
    let mut frames = ClipFrames {
        root_positions: Vec::new(),
        root_rotations: Vec::new(),
        joint_positions: Vec::new(),
    };
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let values = line
            .split(',')
            .enumerate()
            .map(|(c, v)| {
                let v = v.trim();
                match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(MotionError::parse(
                        file,
                        line_no,
                        format!("column {}: '{v}' is not a finite number", c + 1),
                    )),
                }
            })
            .collect::<Result<Vec<f64>, _>>()?;
        if values.len() != columns {
            return Err(MotionError::parse(
                file,
                line_no,
                format!(
                    "{} columns, expected {columns} (root xyz, quaternion xyzw, {} joints)",
                    values.len(),
                    model.num_joints()
                ),
            ));
        }
        let q = DQuat::from_slice(&values[3..7]);
        if (q.length() - 1.0).abs() > 1e-2 {
            return Err(MotionError::parse(
                file,
                line_no,
                format!("root quaternion has norm {:.4}, expected 1", q.length()),
            ));
        }
        frames.root_positions.push(DVec3::from_slice(&values[..3]));
        frames.root_rotations.push(q.normalize());
        frames.joint_positions.push(values[7..].to_vec());
    }
    if frames.root_positions.is_empty() {
        return Err(MotionError::parse(file, 1, "the file has no frames"));
    }
    MotionClip::new(model, name, fps, false, frames).map_err(|e| MotionError::format(file, e.to_string()))
}

/// Writes a clip's frames in the CSV convention (at the clip's own rate).
pub fn to_csv(clip: &MotionClip) -> String {
    let f = clip.frames();
    let mut out = String::new();
    for i in 0..clip.num_frames() {
        let p = f.root_positions[i];
        let q = f.root_rotations[i];
        let row: Vec<String> = [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
            .iter()
            .chain(&f.joint_positions[i])
            .map(|v| format!("{v:.9}"))
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip() {
        let model = RobotModel::h1();
        let clip = crate::motion::builtin::library().clips()[3].clone();
        let back = parse_csv(&to_csv(&clip), "x.csv", "x", &model, clip.fps).unwrap();
        assert_eq!(back.num_frames(), clip.num_frames());
        for i in 0..clip.num_frames() {
            assert!((back.frames().root_positions[i] - clip.frames().root_positions[i]).length() < 1e-8);
            for (a, b) in back.frames().joint_positions[i]
                .iter()
                .zip(&clip.frames().joint_positions[i])
            {
                assert!((a - b).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn malformed_rows_name_file_and_line() {
        let model = RobotModel::h1();
        let good = format!("0,0,1,0,0,0,1,{}", vec!["0.1"; 19].join(","));
        let cases = [
            (format!("{good}\n{good}\n0,0,1,0,0,0,1,0.1"), "walk.csv:3: 8 columns"),
            (
                format!("{good}\n{}", good.replacen("0.1", "NaN", 1)),
                "walk.csv:2: column 8",
            ),
            (
                format!("{good}\n{}", good.replacen("0.1", "abc", 1)),
                "walk.csv:2: column 8: 'abc'",
            ),
            (good.replacen("0,0,0,1", "0,0,0,2", 1), "walk.csv:1: root quaternion"),
            (String::new(), "walk.csv:1: the file has no frames"),
        ];
        for (text, expected) in cases {
            let err = parse_csv(&text, "walk.csv", "walk", &model, 30.0)
                .unwrap_err()
                .to_string();
            assert!(err.starts_with(expected), "{err} (expected '{expected}')");
        }
    }
}
