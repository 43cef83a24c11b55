//! `hover run --local`: coordinator, learner and actors as child processes on loopback, a progress bar
//! over the run, restarts of children that crash, and a clean stop of all of them on Ctrl-C (SIGINT) or
//! SIGTERM.

use std::fs::File;
use std::net::TcpListener;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use hover_proto::tls::ClientTlsArgs;
use hover_proto::StatusRequest;

use crate::cli::{RemoteArgs, RunArgs};
use crate::remote::{client, runtime, RunProgress};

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

fn free_port() -> Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

fn token() -> String {
    let mut bytes = [0u8; 16];
    if let Ok(mut urandom) = File::open("/dev/urandom") {
        let _ = std::io::Read::read_exact(&mut urandom, &mut bytes);
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// One supervised child process.
struct Role {
    name: String,
    program: PathBuf,
    args: Vec<String>,
    log: PathBuf,
    child: Option<Child>,
    restarts: u32,
    finished: bool,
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
        let child = command
            .args(&self.args)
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
                println!(
                    "{} exited ({status}); restarting (restart {}), log: {}",
                    self.name,
                    self.restarts,
                    self.log.display()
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

fn role(name: &str, program: &Path, args: Vec<String>, logs: &Path) -> Role {
    Role {
        name: name.to_string(),
        program: program.to_path_buf(),
        args,
        log: logs.join(format!("{name}.log")),
        child: None,
        restarts: 0,
        finished: false,
    }
}

pub fn run_local(args: &RunArgs) -> Result<()> {
    // The coordinator would refuse a bad config or override at every restart; say so once, before any
    // child starts.
    hover_coordinator::runtime::serve::resolve_run_config(Some(&args.config), &args.run_dir, &args.overrides)?;
    let hover = std::env::current_exe()?;
    let learner_bin = sibling("hover-learner")?;
    let actor_bin = sibling("hover-actor")?;
    let logs = args.run_dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    install_signal_handlers();
    let token = token();
    let token_file = args.run_dir.join("token");
    std::fs::write(&token_file, &token).with_context(|| format!("writing {}", token_file.display()))?;
    std::fs::set_permissions(&token_file, std::os::unix::fs::PermissionsExt::from_mode(0o600))?;
    let coordinator_port = free_port()?;
    let learner_port = free_port()?;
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
            s("--listen"),
            format!("127.0.0.1:{coordinator_port}"),
            s("--token"),
            token.clone(),
        ]
        .into_iter()
        .chain(serve_tls.iter().cloned())
        .chain(args.overrides.iter().flat_map(|o| [s("--set"), o.clone()]))
        .collect(),
        &logs,
    );
    let learner = role(
        "learner",
        &learner_bin,
        vec![
            s("--coordinator"),
            address.clone(),
            s("--token"),
            token.clone(),
            s("--listen"),
            format!("127.0.0.1:{learner_port}"),
            s("--out"),
            args.run_dir.join("learner").display().to_string(),
            s("--instance-id"),
            s("learner"),
        ]
        .into_iter()
        .chain(serve_tls.iter().cloned())
        .chain(trust_tls.iter().cloned())
        .collect(),
        &logs,
    );
    let mut workers = vec![learner];
    for index in 0..args.actors {
        let mut actor_args = vec![
            s("--coordinator"),
            address.clone(),
            s("--token"),
            token.clone(),
            s("--instance-id"),
            format!("local-actor-{index}"),
        ];
        actor_args.extend(trust_tls.iter().cloned());
        if let Some(n) = args.num_envs {
            actor_args.extend([s("--num-envs"), n.to_string()]);
        }
        workers.push(role(&format!("actor-{index}"), &actor_bin, actor_args, &logs));
    }
    coordinator.start()?;
    for worker in &mut workers {
        worker.start()?;
    }
    println!(
        "hover: coordinator on {address}, learner on {scheme}://127.0.0.1:{learner_port}, {} actor(s); logs in {}; token in {}",
        args.actors,
        logs.display(),
        token_file.display()
    );
    if let Some(files) = &certificate {
        println!(
            "hover: TLS on every connection; clients trust {} (--tls-ca)",
            files.cert.display()
        );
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
        println!("hover: stopped; the run can continue from {}", args.run_dir.display());
    }
    result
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
        let status = runtime.block_on(async {
            let mut client = client(remote).await.ok()?;
            client.status(StatusRequest {}).await.ok().map(|r| r.into_inner())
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
