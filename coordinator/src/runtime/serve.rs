//! `hover coordinator serve`: opens (or recovers) the run in its run directory and serves the
//! coordinator service until the process is stopped.

use hover_core::file_names::RUN_CONFIG_FILE;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use hover_actor::role::{env_spec, RolloutConfig};
use hover_config::RunConfig;
use hover_core::overrides::{apply_override, apply_overrides};
use hover_core::robot::RobotModel;
use hover_proto::auth::RequireBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::listen::ListenOn;
use hover_proto::transport::{self, ServerTls};

use super::service::{CoordinatorService, Run};
use super::{PersistedRun, RunPlan, RuntimeError};
use crate::checkpoints::{CheckpointStore, Retention};

/// The checkpoint store inside the run directory.
pub const CHECKPOINTS_DIR: &str = "checkpoints";

#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The run config (TOML); a run directory that already holds one keeps its own.
    pub config: Option<PathBuf>,
    /// Dotted `key.path=value` overrides of the run config (see [`resolve_run_config`]).
    pub overrides: Vec<String>,
    pub run_dir: PathBuf,
    pub listen: ListenOn,
    pub token: String,
    pub heartbeat_interval: Duration,
    pub keep_last: usize,
    pub limits: MessageLimits,
    /// Serve TLS with this certificate and key; plain text when `None`.
    pub tls: Option<ServerTls>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RuntimeError + '_ {
    move |source| RuntimeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The run config a coordinator starts with, and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedConfig {
    pub text: String,
    /// The file it was read from, for messages.
    pub file: String,
    /// Whether the run directory has no config yet (the text is then saved into it).
    pub new: bool,
}

/// The run config: the run directory's own when it has one (a restarted coordinator), else the file
/// `config` (or the defaults) with the overrides applied. Reads only; [`serve`] saves a new one.
///
/// A run directory's config is the run's: overrides that would change it are refused (a resumed run
/// trains on what it started with), and overrides it already holds are accepted, so the same command
/// line restarts the same run.
pub fn resolve_run_config(
    config: Option<&Path>,
    run_dir: &Path,
    overrides: &[String],
) -> Result<ResolvedConfig, RuntimeError> {
    let saved = run_dir.join(RUN_CONFIG_FILE);
    if saved.exists() {
        let text = std::fs::read_to_string(&saved).map_err(io(&saved))?;
        let file = saved.display().to_string();
        refuse_changes(&text, &file, overrides)?;
        validate(&text, &file, &[])?;
        return Ok(ResolvedConfig { text, file, new: false });
    }
    let text = match config {
        Some(path) => std::fs::read_to_string(path).map_err(io(path))?,
        None => String::new(),
    };
    let file = config.map_or("<defaults>".into(), |p| p.display().to_string());
    validate(&text, &file, overrides)?;
    let text = with_overrides(&text, &file, overrides)?;
    Ok(ResolvedConfig { text, file, new: true })
}

/// Checks the whole run config as every role will read it (the learner's `[ppo]` and `[dagger]`
/// included), so that a config is refused here, naming its field, before it is saved with the run.
fn validate(text: &str, file: &str, overrides: &[String]) -> Result<(), RuntimeError> {
    RunConfig::parse(text, file, overrides)
        .map(|_| ())
        .map_err(|error| super::plan::refused(file, error))
}

/// `text` with `overrides` applied, checked as the coordinator reads a run config; `text` itself when
/// there are none (the file is kept as written).
fn with_overrides(text: &str, file: &str, overrides: &[String]) -> Result<String, RuntimeError> {
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut table = parse_table(text, file)?;
    apply_overrides(&mut table, &defaults_table(), overrides, check_run_config)?;
    toml::to_string(&table).map_err(|e| RuntimeError::Config {
        file: file.to_string(),
        message: e.to_string(),
    })
}

/// Refuses overrides that would change the saved config of a run.
fn refuse_changes(text: &str, file: &str, overrides: &[String]) -> Result<(), RuntimeError> {
    if overrides.is_empty() {
        return Ok(());
    }
    let saved = parse_table(text, file)?;
    let defaults = defaults_table();
    let changing: Vec<String> = overrides
        .iter()
        .filter(|assignment| {
            let mut changed = saved.clone();
            apply_override(&mut changed, &defaults, assignment).is_err() || changed != saved
        })
        .cloned()
        .collect();
    if changing.is_empty() {
        return Ok(());
    }
    Err(RuntimeError::ResumedRunConfig {
        file: file.to_string(),
        overrides: changing
            .iter()
            .map(|o| format!("--set {o}"))
            .collect::<Vec<_>>()
            .join(" "),
    })
}

fn parse_table(text: &str, file: &str) -> Result<toml::Table, RuntimeError> {
    toml::from_str(text).map_err(|e: toml::de::Error| RuntimeError::Config {
        file: file.to_string(),
        message: e.to_string(),
    })
}

/// The defaults of every table of the run config, which a dotted override of one field merges into.
fn defaults_table() -> toml::Table {
    toml::Table::try_from(RunConfig::default()).unwrap_or_default()
}

/// A run config with overrides applied, checked as every role reads it, with the phase pipeline and
/// the environment spec the coordinator derives from it.
fn check_run_config(table: &toml::Table) -> Result<(), String> {
    let rollout: RolloutConfig = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| e.to_string())?;
    let text = toml::to_string(table).map_err(|e| e.to_string())?;
    RunPlan::from_toml(&text, "run config").map_err(|e| match e {
        RuntimeError::Config { message, .. } => message,
        other => other.to_string(),
    })?;
    env_spec(&RobotModel::h1(), &rollout.env).map_err(|e| e.to_string())?;
    Ok(())
}

/// Opens the run and serves until the process ends. Prints `coordinator: listening on ADDR` once bound.
pub async fn serve(options: ServeOptions) -> Result<(), RuntimeError> {
    std::fs::create_dir_all(&options.run_dir).map_err(io(&options.run_dir))?;
    let ResolvedConfig { text, file, new } =
        resolve_run_config(options.config.as_deref(), &options.run_dir, &options.overrides)?;
    if new {
        crate::checkpoints::durable::replace_file(&options.run_dir, RUN_CONFIG_FILE, text.as_bytes())?;
    }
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
            tracing::info!(
                run = %state.run_id,
                epoch = state.epoch,
                phase = state.phase_index,
                status = %state.status,
                latest_checkpoint = ?recovery.latest,
                "recovered run"
            );
            state
        }
        None => {
            let started = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
            let state = PersistedRun::new(&format!("{}-{started}", plan.name));
            state.save(&options.run_dir)?;
            tracing::info!(run = %state.run_id, "new run");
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
    let listener = options.listen.open().await.map_err(|source| RuntimeError::Io {
        path: PathBuf::from(options.listen.to_string()),
        source,
    })?;
    let bound = listener.local_addr().map_err(io(Path::new("listener")))?;
    let auth = RequireBearer::new(&options.token).map_err(|e| RuntimeError::Serve(e.to_string()))?;
    let service = transport::coordinator_service(CoordinatorService { run: run.clone() }, auth, options.limits);
    let server = transport::server_builder(options.tls.as_ref())?
        .add_service(service)
        .serve_with_incoming(transport::incoming(listener));
    let scheme = if options.tls.is_some() { "https" } else { "http" };
    tracing::info!(address = %bound, scheme, "listening");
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
        // A tick may write and sync the run state: off the async workers.
        let ticked = run.clone();
        let tick = tokio::task::spawn_blocking(move || ticked.tick())
            .await
            .unwrap_or_else(|e| {
                Err(RuntimeError::Io {
                    path: "pipeline tick".into(),
                    source: std::io::Error::other(e.to_string()),
                })
            });
        match tick {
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
            Err(error) => tracing::error!(%error, "pipeline"),
        }
    }
}
