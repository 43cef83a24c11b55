//! The `hover` command line.

mod cli;
mod eval_cli;
mod local;
mod progress;
mod remote;
mod report;
mod self_signed;

use std::path::Path;

use anyhow::{Context, Result};
use clap::Parser;
use hover_core::motion::{self, import_file, ImportOptions, MotionLibrary, SkeletonMapping};
use hover_core::robot::RobotModel;
use indicatif::{ProgressBar, ProgressStyle};

use cli::{CheckpointsCommand, Cli, Command, CoordinatorCommand, DataCommand, PhaseAction, RetargetArgs, ServeArgs};
use hover_proto::PhaseControl;

fn main() -> Result<()> {
    let cli = Cli::parse();
    hover_core::logging::init(cli.log_format)?;
    match cli.command {
        Command::Data(data) => run_data(data),
        Command::Eval(args) => eval_cli::run_eval(&args),
        Command::Report(args) => eval_cli::run_report(&args),
        Command::Coordinator(CoordinatorCommand::Serve(args)) => serve(&args),
        Command::Run(args) => local::run_local(&args, cli.log_format),
        Command::Status(remote) => remote::status(&remote),
        Command::Watch(remote) => remote::watch(&remote),
        Command::Phase { action } => match action {
            PhaseAction::Next(r) => remote::phase(&r, PhaseControl::Next),
            PhaseAction::Pause(r) => remote::phase(&r, PhaseControl::Pause),
            PhaseAction::Resume(r) => remote::phase(&r, PhaseControl::Resume),
        },
        Command::Checkpoints(CheckpointsCommand::List(r)) => remote::list(&r),
        Command::Checkpoints(CheckpointsCommand::Pull { remote, id, out }) => {
            remote::pull(&remote, id.as_deref(), &out)
        }
    }
}

fn serve(args: &ServeArgs) -> Result<()> {
    let options = hover_coordinator::runtime::ServeOptions {
        config: args.config.clone(),
        overrides: args.overrides.clone(),
        run_dir: args.run_dir.clone(),
        listen: hover_proto::listen::ListenOn::from_args(args.listen, args.listen_fd),
        token: args.token.clone(),
        heartbeat_interval: std::time::Duration::from_millis(args.heartbeat_ms.max(20)),
        keep_last: args.keep_last,
        limits: hover_proto::limits::MessageLimits::default(),
        tls: args.tls.load()?,
    };
    remote::runtime()?.block_on(hover_coordinator::runtime::serve(options))?;
    Ok(())
}

fn run_data(command: DataCommand) -> Result<()> {
    let model = RobotModel::h1();
    match command {
        DataCommand::Retarget(args) => retarget(&model, &args),
        DataCommand::Inspect { library } => {
            let library = motion::read_library(&library, &model)?;
            print!("{}", library.summary_table());
            Ok(())
        }
        DataCommand::Builtin { out } => {
            let library = motion::builtin::library();
            motion::write_library(&out, &model, &library)?;
            println!(
                "wrote {} clips ({:.1} s) to {}",
                library.len(),
                library.total_duration(),
                out.display()
            );
            Ok(())
        }
    }
}

fn mapping(name_or_file: &str) -> Result<SkeletonMapping> {
    if let Some(m) = SkeletonMapping::builtin(name_or_file) {
        return Ok(m);
    }
    SkeletonMapping::read(Path::new(name_or_file)).with_context(|| {
        format!(
            "'{name_or_file}' is neither a built-in mapping ({}) nor a readable mapping file",
            SkeletonMapping::builtin_names().join(", ")
        )
    })
}

fn retarget(model: &RobotModel, args: &RetargetArgs) -> Result<()> {
    let mut options = ImportOptions {
        mapping: args.mapping.as_deref().map(mapping).transpose()?,
        character: args.character.clone(),
        ..Default::default()
    };
    options.retarget.fps = args.fps;
    let progress = ProgressBar::new(args.files.len() as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} {msg}")
            .expect("a valid progress template"),
    );
    let mut library = MotionLibrary::new();
    for file in &args.files {
        progress.set_message(file.display().to_string());
        let mut clip = import_file(model, file, &options)?;
        clip.name = library.unique_name(&clip.name);
        if let Some(fit) = clip.fit {
            progress.println(format!(
                "{}: {:.2} s, fit mean {:.1} mm, max {:.1} mm, {} frames at a limit",
                clip.name,
                clip.duration(),
                fit.mean_error_mm,
                fit.max_error_mm,
                fit.clamped_frames
            ));
        }
        library.push(clip)?;
        progress.inc(1);
    }
    progress.finish_and_clear();
    motion::write_library(&args.out, model, &library)?;
    println!(
        "wrote {} clips ({:.1} s) to {}",
        library.len(),
        library.total_duration(),
        args.out.display()
    );
    Ok(())
}
