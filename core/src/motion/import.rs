//! One entry point from a motion file on disk to a robot clip: H1 CSV files are read as they are, BVH
//! and DeepMimic files are retargeted.

use std::path::{Path, PathBuf};

use super::bvh::read_bvh;
use super::csv::{read_csv, CSV_FPS};
use super::deepmimic::{read_deepmimic, DeepMimicCharacter};
use super::{retarget, MotionClip, MotionError, RetargetConfig, SkeletonMapping};
use crate::robot::RobotModel;

/// The kinds of motion file, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceFormat {
    /// `.csv`: the H1 motion CSV convention.
    H1Csv,
    /// `.bvh`
    Bvh,
    /// `.txt` or `.json`: a DeepMimic motion.
    DeepMimic,
}

impl SourceFormat {
    pub fn of(path: &Path) -> Option<SourceFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(SourceFormat::H1Csv),
            "bvh" => Some(SourceFormat::Bvh),
            "txt" | "json" => Some(SourceFormat::DeepMimic),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// The skeleton mapping; `None` picks the built-in mapping whose joints the skeleton has.
    pub mapping: Option<SkeletonMapping>,
    /// The DeepMimic character file; `None` looks for `character_humanoid3d.txt` or `humanoid3d.txt`
    /// beside the motion (and in `../characters/`, DeepMimic's own layout).
    pub character: Option<PathBuf>,
    pub retarget: RetargetConfig,
}

/// Reads `path` and returns the robot clip, named after the file stem.
pub fn import_file(model: &RobotModel, path: &Path, options: &ImportOptions) -> Result<MotionClip, MotionError> {
    let file = path.display().to_string();
    let name = path
        .file_stem()
        .map_or("clip".into(), |s| s.to_string_lossy().into_owned());
    let format = SourceFormat::of(path).ok_or_else(|| {
        MotionError::format(
            &file,
            "unknown motion format (expected .csv, .bvh, or a DeepMimic .txt/.json)",
        )
    })?;
    let motion = match format {
        SourceFormat::H1Csv => return read_csv(path, model, CSV_FPS),
        SourceFormat::Bvh => read_bvh(path)?,
        SourceFormat::DeepMimic => {
            let character_path = match &options.character {
                Some(p) => p.clone(),
                None => find_character(path).ok_or_else(|| {
                    MotionError::format(&file, "no DeepMimic character file beside it; pass one (--character)")
                })?,
            };
            read_deepmimic(path, &DeepMimicCharacter::read(&character_path)?)?
        }
    };
    let mapping = match &options.mapping {
        Some(m) => m.clone(),
        None => SkeletonMapping::detect(&motion.joint_names).ok_or_else(|| MotionError::Retarget {
            file: file.clone(),
            message: format!(
                "no built-in mapping ({}) fits this skeleton; pass a mapping file. Its joints: {}",
                SkeletonMapping::builtin_names().join(", "),
                motion.joint_names.join(", ")
            ),
        })?,
    };
    retarget(model, &motion, &mapping, &options.retarget, &name)
}

fn find_character(motion: &Path) -> Option<PathBuf> {
    let dir = motion.parent().unwrap_or(Path::new("."));
    [
        "character_humanoid3d.txt",
        "humanoid3d.txt",
        "../characters/humanoid3d.txt",
    ]
    .iter()
    .map(|n| dir.join(n))
    .find(|p| p.is_file())
}
