//! `hover-deploy`: run a student policy against a robot, export it for robot stacks, pull checkpoints.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use hover_core::motion::{builtin, read_library, MotionLibrary};
use hover_core::policy::PolicyWeights;
use hover_core::robot::RobotModel;
use std::sync::Arc;

use hover_deploy::clip_player::ClipPlayer;
use hover_deploy::command_mode::runtime_layout;
use hover_deploy::export::export_policy;
use hover_deploy::mcap_recorder::{McapRecorder, RecorderOptions};
use hover_deploy::mixed_source::{owned_elements, MixedSource};
use hover_deploy::policy_files::load_policy;
use hover_deploy::pull::{deployment_env_spec, pull_checkpoint, CheckpointChoice, PullRequest};
use hover_deploy::recording_check::verify_recording;
use hover_deploy::runtime::{LoopClock, RunReport, Runtime, RuntimeConfig};
use hover_deploy::safety::SafetyConfig;
use hover_deploy::sim_robot::{SimRobot, StampClock};
use hover_deploy::teleop::{Clock, TeleopService, INBOX_CAPACITY};
use hover_deploy::timeline::Timeline;
use hover_proto::tls::{ClientTlsArgs, ServerTlsArgs};
use hover_proto::transport::{connect, server_builder, DEFAULT_CONNECT_TIMEOUT};

#[derive(Parser)]
#[command(name = "hover-deploy", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a student policy at 50 Hz on the simulated H1, commanded by a motion clip under a timeline of
    /// mode switches; report survival, tracking per mode segment and loop timing.
    Run(RunArgs),
    /// Export a policy as model.onnx, policy.safetensors and layout.json.
    Export(ExportArgs),
    /// Pull a checkpoint from the coordinator, verifying its checksums and environment spec.
    Pull(PullArgs),
}

#[derive(clap::Args)]
struct PullArgs {
    /// The coordinator's address, e.g. `http://10.0.0.2:50051`, or `https://…` when it serves TLS.
    #[arg(long)]
    coordinator: String,
    /// The run whose checkpoint to pull.
    #[arg(long)]
    run: String,
    /// `latest` or a checkpoint id.
    #[arg(long, default_value = "latest")]
    checkpoint: String,
    /// The directory to create with the checkpoint's files.
    #[arg(long)]
    out: PathBuf,
    /// The run's bearer token.
    #[arg(long, env = "HOVER_TOKEN", hide_env_values = true)]
    token: String,
    /// The largest checkpoint accepted, in MiB.
    #[arg(long, default_value_t = 1024)]
    max_mib: u64,
    #[command(flatten)]
    tls: ClientTlsArgs,
}

#[derive(clap::Args)]
struct ExportArgs {
    /// A `policy.safetensors` file or a run's phase directory (`RUN/student`).
    #[arg(long)]
    policy: PathBuf,
    /// The directory to write into (created if missing).
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct RunArgs {
    /// A `policy.safetensors` file or a run's phase directory (`RUN/student`).
    #[arg(long)]
    policy: PathBuf,
    /// `builtin` or a motion library file (`hover data ... --out FILE`).
    #[arg(long, default_value = "builtin")]
    motions: String,
    /// The clip to play back (default: the library's first).
    #[arg(long)]
    clip: Option<String>,
    /// A TOML timeline of mode switches (default: `full` throughout).
    #[arg(long)]
    timeline: Option<PathBuf>,
    /// Seconds to run.
    #[arg(long, default_value_t = 60.0)]
    duration: f64,
    /// Write an MCAP recording here (verified after the run).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Wait for real 50 Hz deadlines; without it the loop runs as fast as it can on simulated time.
    #[arg(long)]
    realtime: bool,
    /// A TOML table of safety settings (`SafetyConfig` fields).
    #[arg(long)]
    safety: Option<PathBuf>,
    /// Seconds after which a command element that stops updating is masked out.
    #[arg(long, default_value_t = 0.1)]
    element_timeout: f64,
    /// After a fall, put the simulated robot back on the reference and go on, so that every segment of
    /// the timeline is measured (falls are counted per segment).
    #[arg(long)]
    restart_after_fall: bool,
    /// Also write the report as JSON here.
    #[arg(long)]
    report: Option<PathBuf>,
    /// The physics engine of the simulated robot (`rapier`, `mujoco`); by default the policy's run's.
    #[arg(long)]
    engine: Option<hover_actor::sim::Engine>,
    /// Take commands from a teleoperation stream served at this address (e.g. `0.0.0.0:50070`) instead
    /// of the clip; needs `--realtime`. The clip's first frame is still the starting pose.
    #[arg(long, requires = "teleop_token")]
    teleop_listen: Option<std::net::SocketAddr>,
    /// The bearer token a teleoperation client must present (as every server of the project asks for
    /// one); from the environment rather than the command line, which every user can read.
    #[arg(long, env = "HOVER_TELEOP_TOKEN", hide_env_values = true, requires = "teleop_listen")]
    teleop_token: Option<String>,
    /// Mix the teleoperation stream with the clip: these elements (command element names or modes, e.g.
    /// `omnih2o` for a headset's head and hands) come from the stream only, every other element from the
    /// clip. Without it the stream provides every element.
    #[arg(long, value_delimiter = ',', requires = "teleop_listen")]
    teleop_elements: Vec<String>,
    // TLS of the teleoperation stream (with --teleop-listen).
    #[command(flatten)]
    teleop_tls: ServerTlsArgs,
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Run(args) => run(args),
        Command::Export(args) => export(args),
        Command::Pull(args) => pull(args),
    }
}

fn pull(args: PullArgs) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    let request = PullRequest {
        run: args.run,
        checkpoint: CheckpointChoice::parse(&args.checkpoint),
        out: args.out,
        max_bytes: args.max_mib << 20,
    };
    let expected = deployment_env_spec(&RobotModel::h1())?;
    let tls = args.tls.load()?;
    let pulled = runtime.block_on(async {
        let channel = connect(&args.coordinator, Some(&tls), DEFAULT_CONNECT_TIMEOUT).await?;
        anyhow::Ok(pull_checkpoint(channel, &args.token, &request, &expected).await?)
    })?;
    println!(
        "pulled checkpoint {} (run {}, phase {}, iteration {}): {} bytes, sha256 {}, environment spec verified",
        pulled.id, pulled.run, pulled.phase, pulled.iteration, pulled.size, pulled.sha256
    );
    for f in &pulled.files {
        println!(
            "  {}/{} ({} bytes, sha256 {})",
            pulled.dir.display(),
            f.name,
            f.size,
            f.sha256
        );
    }
    Ok(())
}

fn export(args: ExportArgs) -> Result<()> {
    let model = RobotModel::h1();
    let loaded = load_policy(&args.policy)?;
    let weights =
        PolicyWeights::from_safetensors(&loaded.bytes).with_context(|| format!("reading {}", loaded.file.display()))?;
    let files = export_policy(&weights, &model, &loaded.env, &args.out)?;
    for path in [&files.onnx, &files.safetensors, &files.layout] {
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        println!("wrote {} ({size} bytes)", path.display());
    }
    Ok(())
}

fn load_motions(source: &str, model: &RobotModel) -> Result<MotionLibrary> {
    if source == "builtin" {
        return Ok(builtin::library());
    }
    read_library(Path::new(source), model).with_context(|| format!("reading motions from {source}"))
}

fn run(args: RunArgs) -> Result<()> {
    let model = RobotModel::h1();
    let loaded = load_policy(&args.policy)?;
    let library = load_motions(&args.motions, &model)?;
    let clip = match &args.clip {
        Some(name) => library.by_name(name).cloned().with_context(|| {
            let names: Vec<&str> = library.clips().iter().map(|c| c.name.as_str()).collect();
            format!("no clip named '{name}'; the library has: {}", names.join(", "))
        })?,
        None => library.get(0).cloned().context("the motion library is empty")?,
    };
    let timeline = match &args.timeline {
        Some(path) => Timeline::from_file(path)?,
        None => Timeline::from_toml_str("[[segment]]\nstart = 0.0\nmode = \"full\"\n", "(default timeline)")?,
    };
    let mut safety = RuntimeConfig::default().safety;
    if let Some(path) = &args.safety {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        safety = SafetyConfig::from_toml_str(&text, &path.display().to_string())?;
    }
    let mut env = loaded.env.clone();
    if let Some(engine) = args.engine {
        env.sim.engine = engine;
    }
    let env = &env;
    let period = env.sim.control_dt();
    safety.period = period;
    let config = RuntimeConfig {
        duration: args.duration,
        period,
        realtime: args.realtime,
        element_timeout: args.element_timeout,
        action_scale: env.action_scale,
        action_clip: env.action_clip,
        safety,
        restart_after_fall: args.restart_after_fall,
        ..RuntimeConfig::default()
    };
    let runtime = Runtime::new(&model, loaded.policy, config)?;
    println!(
        "policy {} ({}), clip '{}' ({:.2} s{}), {} s at {:.0} Hz, {}",
        loaded.file.display(),
        loaded
            .run_config
            .as_ref()
            .map_or("default environment settings".to_string(), |p| format!(
                "settings of {}",
                p.display()
            )),
        clip.name,
        clip.duration(),
        if clip.looping {
            ", looping"
        } else {
            ", restarted at its end"
        },
        args.duration,
        1.0 / period,
        if args.realtime { "real time" } else { "simulated time" },
    );
    if args.teleop_listen.is_some() && !args.realtime {
        bail!("--teleop-listen needs --realtime: a teleoperator's commands arrive on the wall clock");
    }
    let teleop_tls = args.teleop_tls.load()?;
    if teleop_tls.is_some() && args.teleop_listen.is_none() {
        bail!("--tls-cert and --tls-key secure the teleoperation stream: give --teleop-listen too");
    }
    let layout = runtime.command_layout().clone();
    let mut clip_source = ClipPlayer::new(clip.clone(), layout.clone());
    let mut evaluation = ClipPlayer::new(clip, layout.clone());
    let initial = evaluation.frame_at(0.0).robot_state();

    let mut recorder = match &args.record {
        Some(path) => {
            let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
            let names = runtime
                .command_layout()
                .elements
                .iter()
                .map(|e| e.name.clone())
                .collect();
            Some(McapRecorder::new(
                BufWriter::new(file),
                &model,
                names,
                RecorderOptions::default(),
            )?)
        }
        None => None,
    };
    let mut robot = SimRobot::new(&model, &env.sim, &initial, StampClock::Simulated)?;
    let clock = LoopClock::for_config(runtime.config());
    if let Some(start) = clock.start() {
        robot.set_stamp_clock(StampClock::Wall(start));
    }
    let report = match (args.teleop_listen, clock.start()) {
        (Some(address), Some(start)) => {
            let clock_now: Clock = Arc::new(move || start.elapsed().as_secs_f64());
            let (service, mut teleop) = TeleopService::new(runtime_layout(&layout)?, clock_now);
            let token = args.teleop_token.as_deref().unwrap_or_default();
            let counters = service.clone();
            let server = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(1)
                .enable_all()
                .build()?;
            server.spawn(
                server_builder(teleop_tls.as_ref())?
                    .add_service(service.into_server(token).context("--teleop-token")?)
                    .serve(address),
            );
            let scheme = if teleop_tls.is_some() { "https" } else { "http" };
            println!("teleoperation stream served at {scheme}://{address}");
            let report = if args.teleop_elements.is_empty() {
                runtime.run(&mut robot, &mut teleop, &timeline, recorder.as_mut(), None, clock)?
            } else {
                let owned = owned_elements(&args.teleop_elements, &runtime_layout(&layout)?, runtime.masks())?;
                let streamed: Vec<&str> = layout
                    .elements
                    .iter()
                    .zip(&owned)
                    .filter(|(_, &o)| o)
                    .map(|(e, _)| e.name.as_str())
                    .collect();
                println!(
                    "the stream provides {}; the clip provides the other elements",
                    streamed.join(", ")
                );
                let mut mixed = MixedSource::new(teleop, clip_source, owned);
                runtime.run(
                    &mut robot,
                    &mut mixed,
                    &timeline,
                    recorder.as_mut(),
                    Some(&mut evaluation),
                    clock,
                )?
            };
            println!(
                "teleoperation: {} samples dropped because the loop fell behind (inbox of {INBOX_CAPACITY})",
                counters.dropped()
            );
            report
        }
        _ => runtime.run(
            &mut robot,
            &mut clip_source,
            &timeline,
            recorder.as_mut(),
            Some(&mut evaluation),
            clock,
        )?,
    };
    print_report(&report);
    if let (Some(recorder), Some(path)) = (recorder, &args.record) {
        recorder.finish()?.flush()?;
        let bytes = std::fs::read(path).with_context(|| format!("reading back {}", path.display()))?;
        let summary = verify_recording(&bytes).with_context(|| format!("verifying {}", path.display()))?;
        println!(
            "recording {}: {} bytes, {} messages in {} chunks, CRCs and statistics verified",
            path.display(),
            bytes.len(),
            summary.message_count,
            summary.chunk_count
        );
        for (topic, t) in &summary.topics {
            println!("  {topic:<22} {:<26} {:>7} messages", t.schema_name, t.messages);
        }
    }
    if let Some(path) = &args.report {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if report.ticks == 0 {
        bail!("the loop ran no tick");
    }
    Ok(())
}

fn print_report(report: &RunReport) {
    match (report.falls_at_s.as_slice(), report.fell_at_s) {
        ([], _) => println!("survival: stood for the whole {:.2} s", report.duration_s),
        (_, Some(t)) if report.falls_at_s.len() == 1 => {
            println!("survival: FELL at {t:.2} s of {:.2} s", report.duration_s)
        }
        (falls, _) => println!(
            "survival: {} falls in {:.2} s, restarted on the reference after each (at {} s)",
            falls.len(),
            report.duration_s,
            falls.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", ")
        ),
    }
    println!("tracking per mode segment (frames while standing):");
    println!(
        "  {:<11} {:>7} {:>7} {:>6} {:>5} {:>8} {:>10} {:>12} {:>12} {:>10}",
        "mode", "start", "end", "frames", "falls", "tracked", "mpjpe mm", "g-mpjpe mm", "upper rad", "lower rad"
    );
    for s in &report.segments {
        println!(
            "  {:<11} {:>7.2} {:>7.2} {:>6} {:>5} {:>8} {:>10.1} {:>12.1} {:>12.4} {:>10.4}",
            s.mode.name(),
            s.start_s,
            s.end_s,
            s.frames,
            s.falls,
            if s.tracked_keypoints == 0 {
                "all".to_string()
            } else {
                s.tracked_keypoints.to_string()
            },
            s.mpjpe_mm,
            s.g_mpjpe_mm,
            s.upper_joint_rad,
            s.lower_joint_rad
        );
    }
    println!("loop timing: {}", report.timing);
    println!(
        "robot backend write (physics step): mean {:.1} µs, max {:.1} µs",
        report.robot_write_mean_s * 1e6,
        report.robot_write_max_s * 1e6
    );
    let s = &report.safety;
    println!(
        "safety: {} active, {} holding, {} damping ticks ({} entries), {} invalid outputs, {} clamped and {} \
         rate-limited target elements; {} command samples rejected, {} observation errors",
        s.active_ticks,
        s.holding_ticks,
        s.damping_ticks,
        s.damping_entries,
        s.invalid_outputs,
        s.clamped_elements,
        s.rate_limited_elements,
        report.command_samples_rejected,
        report.observation_errors
    );
}
