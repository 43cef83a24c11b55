//! `hover coordinator serve`: opens (or recovers) the run in its run directory and serves the
//! coordinator service until the process is stopped.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use hover_actor::role::{env_spec, RolloutConfig};
use hover_core::robot::RobotModel;
use hover_proto::auth::RequireBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transport;
use tokio_stream::wrappers::TcpListenerStream;

use super::service::{CoordinatorService, Run};
use super::{PersistedRun, RunPlan, RuntimeError};
use crate::checkpoints::{CheckpointStore, Retention};

/// The run config as the run directory keeps it.
pub const RUN_CONFIG_FILE: &str = "config.toml";
/// The checkpoint store inside the run directory.
pub const CHECKPOINTS_DIR: &str = "checkpoints";

#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The run config (TOML); a run directory that already holds one keeps its own.
    pub config: Option<PathBuf>,
    pub run_dir: PathBuf,
    pub listen: SocketAddr,
    pub token: String,
    pub heartbeat_interval: Duration,
    pub keep_last: usize,
    pub limits: MessageLimits,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RuntimeError + '_ {
    move |source| RuntimeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The run config text: the run directory's own when it has one (a restarted coordinator), else the
/// given file, which is then saved into the run directory.
fn run_config_text(options: &ServeOptions) -> Result<(String, String), RuntimeError> {
    let saved = options.run_dir.join(RUN_CONFIG_FILE);
    if saved.exists() {
        let text = std::fs::read_to_string(&saved).map_err(io(&saved))?;
        return Ok((text, saved.display().to_string()));
    }
    let text = match &options.config {
        Some(path) => std::fs::read_to_string(path).map_err(io(path))?,
        None => String::new(),
    };
    crate::checkpoints::durable::replace_file(&options.run_dir, RUN_CONFIG_FILE, text.as_bytes())?;
    let name = options
        .config
        .as_ref()
        .map_or("<defaults>".into(), |p| p.display().to_string());
    Ok((text, name))
}

/// Opens the run and serves until the process ends. Prints `coordinator: listening on ADDR` once bound.
pub async fn serve(options: ServeOptions) -> Result<(), RuntimeError> {
    std::fs::create_dir_all(&options.run_dir).map_err(io(&options.run_dir))?;
    let (text, file) = run_config_text(&options)?;
    let plan = RunPlan::from_toml(&text, &file)?;
    let rollout = RolloutConfig::from_toml(&text)?;
    let spec = env_spec(&RobotModel::h1(), &rollout.env)?;
    let (store, recovery) = CheckpointStore::open(
        options.run_dir.join(CHECKPOINTS_DIR),
        Retention {
            keep_last: options.keep_last,
        },
    )?;
    let state = match PersistedRun::load(&options.run_dir)? {
        Some(state) => {
            println!(
                "coordinator: recovered run {} (epoch {}, phase {}, {}); latest checkpoint {:?}",
                state.run_id, state.epoch, state.phase_index, state.status, recovery.latest
            );
            state
        }
        None => {
            let started = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
            let state = PersistedRun::new(&format!("{}-{started}", plan.name));
            state.save(&options.run_dir)?;
            println!("coordinator: new run {}", state.run_id);
            state
        }
    };
    let run = Arc::new(Run::new(
        plan,
        options.run_dir.clone(),
        store,
        spec,
        state,
        options.limits,
        options.heartbeat_interval,
    ));
    let listener = tokio::net::TcpListener::bind(options.listen)
        .await
        .map_err(|source| RuntimeError::Io {
            path: PathBuf::from(options.listen.to_string()),
            source,
        })?;
    let bound = listener.local_addr().map_err(io(Path::new("listener")))?;
    let auth = RequireBearer::new(&options.token).map_err(|e| RuntimeError::Serve(e.to_string()))?;
    let service = transport::coordinator_service(CoordinatorService { run: run.clone() }, auth, options.limits);
    let server = transport::server_builder(None)?
        .add_service(service)
        .serve_with_incoming(TcpListenerStream::new(listener));
    println!("coordinator: listening on {bound}");
    let ticker = tokio::spawn(pipeline(run));
    let result = server.await.map_err(|e| RuntimeError::Serve(e.to_string()));
    ticker.abort();
    result
}

/// Drives the phase pipeline: time limits, the learner's progress, the start of the evaluation phase
/// (its units are then leased to actors through the service).
async fn pipeline(run: Arc<Run>) {
    loop {
        tokio::time::sleep(Duration::from_millis(200)).await;
        match run.tick() {
            Ok(true) => {
                let run = run.clone();
                tokio::task::spawn_blocking(move || {
                    let epoch = run.run_state().epoch;
                    match super::eval_phase::prepare(&run, epoch) {
                        Ok(pool) => run.install_pool(pool),
                        Err(error) => {
                            let _ = run.fail(format!("evaluation: {error}"));
                        }
                    }
                });
            }
            Ok(false) => {}
            Err(error) => println!("coordinator: {error}"),
        }
    }
}
