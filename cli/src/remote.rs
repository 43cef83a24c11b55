//! The operator commands that talk to a running coordinator: status, watch, phase control, checkpoints.

use std::path::Path;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use hover_core::durable::StagingDir;
use hover_proto::auth::AttachBearer;
use hover_proto::coordinator_client::CoordinatorClient;
use hover_proto::limits::MessageLimits;
use hover_proto::receive_files::receive_checkpoint_files;
use hover_proto::transfer::checkpoint_dir_name;
use hover_proto::transport::{self, AuthChannel};
use hover_proto::{
    ControlPhaseRequest, ListCheckpointsRequest, PhaseControl, PullCheckpointRequest, Role, StatusReply, StatusRequest,
};

use crate::cli::RemoteArgs;
use crate::progress::{learner_stats, RunProgress};

const MAX_CHECKPOINT_BYTES: u64 = 4 * 1024 * 1024 * 1024;

pub fn runtime() -> Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread().enable_all().build()?)
}

pub async fn client(args: &RemoteArgs) -> Result<CoordinatorClient<AuthChannel>> {
    let tls = args.tls.load()?;
    let channel = transport::connect(&args.coordinator, Some(&tls), Duration::from_secs(5)).await?;
    Ok(transport::coordinator_client(
        channel,
        AttachBearer::new(&args.token)?,
        MessageLimits::default(),
    ))
}

fn rpc_error(args: &RemoteArgs, call: &str, status: tonic::Status) -> anyhow::Error {
    anyhow::anyhow!(
        "{call} at {}: {} ({:?}){}",
        args.coordinator,
        status.message(),
        status.code(),
        transport::plaintext_hint(&args.coordinator, &status)
    )
}

/// One line per fact of the run.
pub fn describe(reply: &StatusReply) -> String {
    let run = reply.run.clone().unwrap_or_default();
    let phase = run.phase.clone().unwrap_or_default();
    let learner = learner_stats(reply);
    let gauge = |name: &str| learner.gauges.get(name).copied().unwrap_or(0.0);
    let actors: Vec<_> = reply.participants.iter().filter(|p| p.role() == Role::Actor).collect();
    let alive = actors.iter().filter(|p| p.alive).count();
    let mut text = format!(
        "run {} {}\nphase {} ({}) iteration {}/{} epoch {}{}\nlearner: fps {:.0} | mean reward {:.3} | policy lag {:.2} | stale chunks {} | refused: {} malformed, {} wrong epoch, {} repeated\nactors: {alive} alive of {}\n",
        run.run_id,
        run.status().as_str_name(),
        phase.name,
        phase.index,
        phase.iteration,
        phase.target_iterations,
        run.epoch,
        if phase.end_requested { " (ending)" } else { "" },
        gauge("fps"),
        gauge("mean_reward"),
        gauge("policy_lag"),
        gauge("stale_chunks"),
        gauge("refused_malformed_chunks"),
        gauge("refused_wrong_epoch_chunks"),
        gauge("refused_repeated_chunks"),
        actors.len(),
    );
    for actor in actors {
        let stats = actor.stats.clone().unwrap_or_default();
        text += &format!(
            "  {} ({}) {} | {:.0} steps/s | {} steps | policy v{} | chunks sent {} dropped {}\n",
            actor.assigned_id,
            actor.instance_id,
            if actor.alive { "alive" } else { "silent" },
            stats.steps_per_second,
            stats.env_steps,
            stats.policy_version,
            stats.chunks_sent,
            stats.chunks_dropped
        );
    }
    text + &format!("latest checkpoint: {}\n", reply.latest_checkpoint_id)
}

pub fn status(args: &RemoteArgs) -> Result<()> {
    runtime()?.block_on(async {
        let reply = client(args)
            .await?
            .status(StatusRequest {})
            .await
            .map_err(|s| rpc_error(args, "Status", s))?;
        print!("{}", describe(reply.get_ref()));
        Ok(())
    })
}

pub fn watch(args: &RemoteArgs) -> Result<()> {
    runtime()?.block_on(async {
        let mut client = client(args).await?;
        let mut progress = RunProgress::new();
        loop {
            let reply = client
                .status(StatusRequest {})
                .await
                .map_err(|s| rpc_error(args, "Status", s))?
                .into_inner();
            if progress.show(&reply) {
                print!("{}", describe(&reply));
                return Ok(());
            }
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
    })
}

pub fn phase(args: &RemoteArgs, action: PhaseControl) -> Result<()> {
    runtime()?.block_on(async {
        let state = client(args)
            .await?
            .control_phase(ControlPhaseRequest { action: action as i32 })
            .await
            .map_err(|s| rpc_error(args, "ControlPhase", s))?
            .into_inner();
        let phase = state.phase.clone().unwrap_or_default();
        println!(
            "run {} {} | phase {} iteration {}/{}{}",
            state.run_id,
            state.status().as_str_name(),
            phase.name,
            phase.iteration,
            phase.target_iterations,
            if phase.end_requested { " (ending)" } else { "" }
        );
        Ok(())
    })
}

pub fn list(args: &RemoteArgs) -> Result<()> {
    runtime()?.block_on(async {
        let reply = client(args)
            .await?
            .list_checkpoints(ListCheckpointsRequest::default())
            .await
            .map_err(|s| rpc_error(args, "ListCheckpoints", s))?
            .into_inner();
        println!(
            "{:<40} {:<12} {:>9} {:>12} {:>9}  sha256",
            "id", "phase", "iteration", "bytes", "phase end"
        );
        for c in &reply.checkpoints {
            let latest = if c.id == reply.latest_id { " (latest)" } else { "" };
            println!(
                "{:<40} {:<12} {:>9} {:>12} {:>9}  {}{latest}",
                c.id, c.phase, c.iteration, c.size, c.phase_end, &c.sha256
            );
        }
        Ok(())
    })
}

/// Downloads a checkpoint into `out/<id>/`, refusing it unless every file and the whole match the
/// manifest's sha256 and the id and file names are plain names; the directory appears whole (written
/// synced beside its place, then renamed) or not at all, and an existing one is never overwritten.
pub fn pull(args: &RemoteArgs, id: Option<&str>, out: &Path) -> Result<()> {
    runtime()?.block_on(async {
        let stream = client(args)
            .await?
            .pull_checkpoint(PullCheckpointRequest {
                id: id.unwrap_or_default().to_string(),
            })
            .await
            .map_err(|s| rpc_error(args, "PullCheckpoint", s))?
            .into_inner();
        // The files go straight to disk under a temporary name in `out`, and are renamed into place once
        // every one has been checked: memory holds one chunk, and `out` never holds a partial checkpoint.
        let staging = StagingDir::create(out, "pull").with_context(|| format!("writing into {}", out.display()))?;
        let done = receive_checkpoint_files(stream, MAX_CHECKPOINT_BYTES, staging.path())
            .await
            .context("checkpoint refused")?;
        let meta = done.header.meta.clone().unwrap_or_default();
        if !meta.sha256.eq_ignore_ascii_case(&done.sha256) {
            bail!(
                "checkpoint {} refused: its files hash to {}, the manifest says {}",
                meta.id,
                done.sha256,
                meta.sha256
            );
        }
        let dir = out.join(checkpoint_dir_name(&done.header).context("checkpoint refused")?);
        if dir.exists() {
            bail!("{} exists: pull into another --out, or remove it first", dir.display());
        }
        staging
            .publish(&dir)
            .with_context(|| format!("writing {}", dir.display()))?;
        println!(
            "pulled checkpoint {} ({} iteration {}, {} files, {} bytes, sha256 {} verified) into {}",
            meta.id,
            meta.phase,
            meta.iteration,
            meta.files.len(),
            meta.size,
            meta.sha256,
            dir.display()
        );
        Ok(())
    })
}
