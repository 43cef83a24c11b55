//! Command-line parsing for `hover`. Each subcommand is one variant of [`Command`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "hover",
    version,
    about = "HOVER: versatile whole-body control for the Unitree H1"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Motion data: retarget mocap, inspect and build motion libraries.
    #[command(subcommand)]
    Data(DataCommand),
    /// Evaluate a checkpoint per command mode as the paper's Tables III and IV (writes eval.json, eval.md).
    Eval(crate::eval_cli::EvalArgs),
    /// Compare evaluations: tables in the layout of Tables III and IV (Markdown, CSV) and radar charts.
    Report(crate::eval_cli::ReportArgs),
}

#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Retarget mocap files (BVH, DeepMimic, or H1 CSV as is) into one motion library (.npz).
    Retarget(RetargetArgs),
    /// Print the clips of a motion library.
    Inspect {
        /// The library file (.npz).
        library: PathBuf,
    },
    /// Write the built-in generated library.
    Builtin {
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct RetargetArgs {
    /// Motion files: .bvh, DeepMimic .txt/.json, or .csv in the H1 convention.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output library (.npz).
    #[arg(long)]
    pub out: PathBuf,
    /// A built-in mapping name (cmu, cmu_max, cmu_daz, deepmimic) or a mapping TOML file; by default the
    /// built-in mapping that fits each skeleton.
    #[arg(long)]
    pub mapping: Option<String>,
    /// DeepMimic character file (default: one beside each motion).
    #[arg(long)]
    pub character: Option<PathBuf>,
    /// Frame rate of the retargeted clips.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
}
