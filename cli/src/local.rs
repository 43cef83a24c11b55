//! `hover run --local`: coordinator, learner and actors as child processes on loopback, a progress bar
//! over the run, restarts of children that crash, and a clean stop of all of them on Ctrl-C (SIGINT) or
//! SIGTERM.

use std::fs::File;
use std::net::TcpListener;
use std::os::fd::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use hover_core::logging::LogFormat;
use hover_proto::tls::ClientTlsArgs;
use hover_proto::StatusRequest;

use crate::cli::{RemoteArgs, RunArgs};
use crate::progress::RunProgress;
use crate::remote::{client, runtime};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Routes SIGINT and SIGTERM to the stop flag.
fn install_signal_handlers() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// A binary of the workspace next to the running `hover`.
fn sibling(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the hover executable")?;
    let path = exe.with_file_name(name);
    if !path.exists() {
        bail!(
            "{name} not found next to {} (build it: cargo build -p {})",
            exe.display(),
            if name == "hover-learner" {
                "hover-train"
            } else {
                "hover-actor"
            }
        );
    }
    Ok(path)
}

/// How long the supervisor waits for the coordinator's status before it goes on supervising.
const STATUS_TIMEOUT: Duration = Duration::from_secs(2);

/// The kernel's CSPRNG, the run token's only source: a token that cannot be drawn stops the run.
const RANDOM_SOURCE: &str = "/dev/urandom";

/// A fresh 128-bit run token, hex-encoded, read from `source`.
fn new_token(source: &Path) -> Result<String> {
    let mut bytes = [0u8; 16];
    File::open(source)
        .and_then(|mut random| std::io::Read::read_exact(&mut random, &mut bytes))
        .with_context(|| format!("drawing the run token from {}", source.display()))?;
    Ok(hover_core::hex::encode(&bytes))
}

/// Writes a secret to a file that is readable by its owner alone from the moment it exists (a file left
/// by an earlier run is replaced, not reused with its permissions).
fn write_secret(path: &Path, secret: &str) -> Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(e).with_context(|| format!("removing the old {}", path.display()))
        }
        _ => {}
    }
    File::options()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
        .and_then(|mut file| file.write_all(secret.as_bytes()).and_then(|()| file.sync_all()))
        .with_context(|| format!("writing {}", path.display()))
}

/// One supervised child process.
struct Role {
    name: String,
    program: PathBuf,
    args: Vec<String>,
    /// Passed as `HOVER_TOKEN`, never as an argument: a process's arguments are readable by every user.
    token: String,
    log: PathBuf,
    child: Option<Child>,
    restarts: u32,
    finished: bool,
    /// The listening socket every incarnation inherits (`--listen-fd`); open here for the whole run.
    listener: Option<Arc<TcpListener>>,
}

impl Role {
    fn start(&mut self) -> Result<()> {
        let log = File::options()
            .create(true)
            .append(true)
            .open(&self.log)
            .with_context(|| format!("opening {}", self.log.display()))?;
        let mut command = Command::new(&self.program);
        // TLS is this run's choice, passed as flags; settings inherited from the shell would contradict it.
        for variable in ["HOVER_TLS_CERT", "HOVER_TLS_KEY", "HOVER_TLS_CA", "HOVER_TLS_DOMAIN"] {
            command.env_remove(variable);
        }
        if let Some(listener) = &self.listener {
            hover_proto::listen::hand_over(&mut command, listener);
        }
        let child = command
            .args(&self.args)
            .env("HOVER_TOKEN", &self.token)
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            // A process group of its own: a Ctrl-C in the terminal reaches only `hover`, which stops the
            // children in order.
            .process_group(0)
            .spawn()
            .with_context(|| format!("starting {}", self.program.display()))?;
        self.child = Some(child);
        Ok(())
    }

    /// Restarts a child that crashed; remembers one that finished cleanly.
    fn supervise(&mut self) -> Result<()> {
        let Some(child) = self.child.as_mut() else {
            return Ok(());
        };
        if let Some(status) = child.try_wait()? {
            self.child = None;
            if status.success() {
                self.finished = true;
            } else {
                self.restarts += 1;
                tracing::warn!(
                    role = %self.name,
                    %status,
                    restart = self.restarts,
                    log = %self.log.display(),
                    "role exited; restarting"
                );
                self.start()?;
            }
        }
        Ok(())
    }

    /// SIGTERM, then SIGKILL after `grace`.
    fn stop(&mut self, grace: Duration) {
        let Some(mut child) = self.child.take() else { return };
        // SAFETY: signalling our own child by its pid.
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
        }
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// A child of the run, logging in this run's format to `logs/<name>.log`.
fn role(name: &str, program: &Path, mut args: Vec<String>, token: &str, logs: &Path, format: LogFormat) -> Role {
    args.extend(["--log-format".to_string(), format.to_string()]);
    Role {
        name: name.to_string(),
        program: program.to_path_buf(),
        args,
        token: token.to_string(),
        log: logs.join(format!("{name}.log")),
        child: None,
        restarts: 0,
        finished: false,
        listener: None,
    }
}

/// A loopback listening socket on a free port, for a server role to inherit.
fn loopback_listener() -> Result<Arc<TcpListener>> {
    Ok(Arc::new(
        TcpListener::bind("127.0.0.1:0").context("binding a loopback port")?,
    ))
}

fn port_of(listener: &TcpListener) -> Result<u16> {
    Ok(listener.local_addr().context("the listener's address")?.port())
}

pub fn run_local(args: &RunArgs, log_format: LogFormat) -> Result<()> {
    // The coordinator would refuse a bad config or override at every restart; say so once, before any
    // child starts.
    let resolved =
        hover_coordinator::runtime::serve::resolve_run_config(Some(&args.config), &args.run_dir, &args.overrides)?;
    let split = environments_per_actor(&resolved.text, args.actors, args.num_envs)?;
    let hover = std::env::current_exe()?;
    let learner_bin = sibling("hover-learner")?;
    let actor_bin = sibling("hover-actor")?;
    let logs = args.run_dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    install_signal_handlers();
    let token = new_token(Path::new(RANDOM_SOURCE))?;
    let token_file = args.run_dir.join("token");
    write_secret(&token_file, &token)?;
    // The servers' sockets are bound here and inherited by every incarnation of their role: a restarted
    // server keeps its port, and no other process can take it in between.
    let coordinator_listener = loopback_listener()?;
    let learner_listener = loopback_listener()?;
    let coordinator_port = port_of(&coordinator_listener)?;
    let learner_port = port_of(&learner_listener)?;
    let s = |v: &str| v.to_string();
    let certificate = if args.tls {
        Some(crate::self_signed::write_self_signed(&args.run_dir.join("tls"))?)
    } else {
        None
    };
    let scheme = if certificate.is_some() { "https" } else { "http" };
    let address = format!("{scheme}://127.0.0.1:{coordinator_port}");
    // Servers get the certificate and key; every client trusts the certificate as its CA.
    let (serve_tls, trust_tls) = match &certificate {
        None => (vec![], vec![]),
        Some(files) => (
            vec![
                s("--tls-cert"),
                files.cert.display().to_string(),
                s("--tls-key"),
                files.key.display().to_string(),
            ],
            vec![s("--tls-ca"), files.cert.display().to_string()],
        ),
    };
    let mut coordinator = role(
        "coordinator",
        &hover,
        vec![
            s("coordinator"),
            s("serve"),
            s("--config"),
            args.config.display().to_string(),
            s("--run-dir"),
            args.run_dir.display().to_string(),
            s("--listen-fd"),
            coordinator_listener.as_raw_fd().to_string(),
        ]
        .into_iter()
        .chain(serve_tls.iter().cloned())
        .chain(args.overrides.iter().flat_map(|o| [s("--set"), o.clone()]))
        .collect(),
        &token,
        &logs,
        log_format,
    );
    coordinator.listener = Some(coordinator_listener);
    let mut learner = role(
        "learner",
        &learner_bin,
        vec![
            s("--coordinator"),
            address.clone(),
            s("--listen-fd"),
            learner_listener.as_raw_fd().to_string(),
            s("--out"),
            args.run_dir.join("learner").display().to_string(),
            s("--instance-id"),
            s("learner"),
        ]
        .into_iter()
        .chain(serve_tls.iter().cloned())
        .chain(trust_tls.iter().cloned())
        .collect(),
        &token,
        &logs,
        log_format,
    );
    learner.listener = Some(learner_listener);
    let mut workers = vec![learner];
    for index in 0..args.actors {
        let mut actor_args = vec![
            s("--coordinator"),
            address.clone(),
            s("--instance-id"),
            format!("local-actor-{index}"),
        ];
        actor_args.extend(trust_tls.iter().cloned());
        if let Some(n) = split.get(index) {
            actor_args.extend([s("--num-envs"), n.to_string()]);
        }
        workers.push(role(
            &format!("actor-{index}"),
            &actor_bin,
            actor_args,
            &token,
            &logs,
            log_format,
        ));
    }
    coordinator.start()?;
    for worker in &mut workers {
        worker.start()?;
    }
    tracing::info!(
        coordinator = %address,
        learner = %format!("{scheme}://127.0.0.1:{learner_port}"),
        actors = args.actors,
        logs = %logs.display(),
        token_file = %token_file.display(),
        "run started"
    );
    if let Some(files) = &certificate {
        tracing::info!(ca = %files.cert.display(), "TLS on every connection; clients trust this certificate (--tls-ca)");
    }
    let remote = RemoteArgs {
        coordinator: address.clone(),
        token: token.clone(),
        tls: ClientTlsArgs {
            tls_ca: certificate.as_ref().map(|files| files.cert.clone()),
            tls_domain: None,
        },
    };
    let result = supervise(&remote, &mut coordinator, &mut workers);
    for worker in &mut workers {
        worker.stop(Duration::from_secs(5));
    }
    coordinator.stop(Duration::from_secs(5));
    if STOP.load(Ordering::SeqCst) {
        tracing::info!(run_dir = %args.run_dir.display(), "stopped; the run can continue from its directory");
    } else if result.is_ok() {
        print!("{}", outcome(&args.run_dir));
    }
    result
}

/// `--num-envs` of each actor: the given count for every actor, or else the run config's `env.num_envs`
/// shared among them (the learner updates on that many environments' steps, so with synchronous PPO
/// every actor's rollout of a version goes into that version's update). Empty: each actor takes the
/// config's count.
fn environments_per_actor(config_text: &str, actors: usize, num_envs: Option<usize>) -> Result<Vec<usize>> {
    if let Some(n) = num_envs {
        return Ok(vec![n; actors]);
    }
    if actors <= 1 {
        return Ok(Vec::new());
    }
    let config = hover_actor::role::RolloutConfig::from_toml(config_text).context("the run config")?;
    let total = config.env.num_envs;
    if total < actors {
        bail!("{actors} actors cannot share the config's {total} environments: give each --num-envs");
    }
    Ok((0..actors)
        .map(|i| total / actors + usize::from(i < total % actors))
        .collect())
}

/// What a completed run was for: its evaluation per mode, and the commands that open the report, the
/// curves and the deployable student.
fn outcome(run_dir: &Path) -> String {
    let evaluation = run_dir.join("evaluation.json");
    let mut text = String::new();
    match hover_coordinator::evaluation::read_eval_file(&evaluation) {
        Ok(file) => {
            text += &format!(
                "\nevaluation of {} on {} clips:\n",
                file.policy,
                file.results.clips.len()
            );
            text += "  mode         survival   E_mpjpe   E_g-mpjpe\n";
            for mode in &file.results.modes {
                let all = &mode.summary.mean.all;
                text += &format!(
                    "  {:<12} {:>6.1} %  {:>6.1} mm  {:>6.1} mm\n",
                    mode.mode,
                    100.0 * all.survival,
                    all.mpjpe_mm,
                    all.g_mpjpe_mm
                );
            }
        }
        Err(error) => text += &format!("\nno evaluation to show: {error}\n"),
    }
    let dir = run_dir.display();
    text += &format!(
        "\nthe report:   hover report {dir}/evaluation.json --out {dir}/report\nthe curves:   tensorboard --logdir {dir}/learner/tb\n"
    );
    if let Some(student) = newest_checkpoint_of(&run_dir.join("checkpoints"), "distill") {
        text += &format!("the student:  hover-deploy run --policy {}\n", student.display());
    }
    text
}

/// The store's checkpoint directory of `phase` with the highest sequence number.
fn newest_checkpoint_of(store: &Path, phase: &str) -> Option<PathBuf> {
    let marker = format!("-{phase}-");
    std::fs::read_dir(store)
        .ok()?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.file_name().is_some_and(|n| n.to_string_lossy().contains(&marker)))
        .max()
}

fn supervise(remote: &RemoteArgs, coordinator: &mut Role, workers: &mut [Role]) -> Result<()> {
    let runtime = runtime()?;
    let mut progress = RunProgress::new();
    let mut completed_at: Option<Instant> = None;
    while !STOP.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(300));
        coordinator.supervise()?;
        for worker in workers.iter_mut() {
            worker.supervise()?;
        }
        // Bounded: while the coordinator restarts, this process holds its socket, so a request waits in
        // the backlog instead of failing, and an unbounded wait here would stop the restart itself.
        let status = runtime.block_on(async {
            let ask = async {
                let mut client = client(remote).await.ok()?;
                client.status(StatusRequest {}).await.ok().map(|r| r.into_inner())
            };
            tokio::time::timeout(STATUS_TIMEOUT, ask).await.ok().flatten()
        });
        if let Some(reply) = status {
            if progress.show(&reply) && completed_at.is_none() {
                print!("{}", crate::remote::describe(&reply));
                completed_at = Some(Instant::now());
            }
        }
        if let Some(at) = completed_at {
            // The learner and actors leave by themselves once they see the run end.
            if workers.iter().all(|w| w.finished) || at.elapsed() > Duration::from_secs(20) {
                return Ok(());
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::os::unix::fs::PermissionsExt;

    use super::*;

    #[test]
    fn actors_share_the_configs_environments_unless_each_is_given_a_count() {
        let config = "[env]\nnum_envs = 64\n";
        assert_eq!(environments_per_actor(config, 1, None).unwrap(), Vec::<usize>::new());
        assert_eq!(environments_per_actor(config, 2, None).unwrap(), vec![32, 32]);
        assert_eq!(environments_per_actor(config, 3, None).unwrap(), vec![22, 21, 21]);
        assert_eq!(environments_per_actor(config, 2, Some(8)).unwrap(), vec![8, 8]);
        let error = environments_per_actor("[env]\nnum_envs = 2\n", 3, None).unwrap_err();
        assert!(error.to_string().contains("--num-envs"), "{error}");
    }

    #[test]
    fn regression_a_token_that_cannot_be_drawn_stops_the_run() {
        let error = new_token(Path::new("/nonexistent/random")).unwrap_err();
        assert!(format!("{error:#}").contains("/nonexistent/random"), "{error:#}");
    }

    #[test]
    fn tokens_are_128_random_bits_in_hex() {
        let (a, b) = (
            new_token(Path::new(RANDOM_SOURCE)).unwrap(),
            new_token(Path::new(RANDOM_SOURCE)).unwrap(),
        );
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }

    #[test]
    fn regression_the_token_file_is_owner_only_even_over_an_old_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("token");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        write_secret(&path, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o600);
    }
}
