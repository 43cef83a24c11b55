//! Helpers for the multi-process tests: the role binaries next to the test executable, free loopback
//! ports, child processes that are killed when dropped, a self-signed certificate for runs with TLS, and a
//! client for the coordinator's status, the roles' JSON log events; and ([`interop`]) the outside tools other tests open the
//! project's files with.
//!
//! The binaries are `target/<profile>/{hover, hover-learner, hover-actor, hover-deploy}`; `cargo test --workspace`
//! builds them, and a test that cannot find one fails saying how to build it.

pub mod chaos;
pub mod interop;
pub mod logs;

use std::net::TcpListener;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hover_proto::auth::AttachBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::transfer::{describe_files, reassemble, split, Reassembled};
use hover_proto::transport::{self, ClientTls};
use hover_proto::{
    CheckpointChunk, CheckpointHeader, CheckpointMeta, ListCheckpointsRequest, PullCheckpointRequest, RunStatus,
    StatusReply, StatusRequest,
};

pub const TOKEN: &str = "test-token";

/// A run config small enough for a test: two environments, a few iterations, tiny networks, clips cut
/// short in the evaluation phase.
pub const TINY_CONFIG: &str = r#"
name = "tiny"

[motions]
source = "builtin"

[schedule]
steps_per_env = 4
oracle_iterations = 3
oracle_minutes = 10.0
distill_iterations = 2
distill_minutes = 10.0
checkpoint_interval = 1

[env]
num_envs = 2
seed = 3

[env.rewards]
scale_by_dt = true

[ppo]
seed = 1
actor_hidden = [32]
critic_hidden = [32]

[dagger]
seed = 1
hidden = [32]

[evaluation]
max_clip_seconds = 0.4
"#;

/// A run long enough to kill a role in the middle of the oracle phase: checkpoints every 2 iterations.
pub fn longer_config(oracle_iterations: u64) -> String {
    TINY_CONFIG
        .replace(
            "oracle_iterations = 3",
            &format!("oracle_iterations = {oracle_iterations}"),
        )
        .replace("checkpoint_interval = 1", "checkpoint_interval = 2")
}

/// The iteration of the current phase.
pub fn iteration(reply: &StatusReply) -> u64 {
    reply
        .run
        .as_ref()
        .and_then(|r| r.phase.as_ref())
        .map_or(0, |p| p.iteration)
}

/// Runs `hover-train` on `configs/quickstart.toml` with `overrides` (each a `--set`) and then `args`,
/// writing into `out`; panics with its stderr where it fails.
pub fn hover_train(out: &Path, overrides: &[&str], args: &[&str]) {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/quickstart.toml");
    let output = Command::new(binary("hover-train"))
        .arg("--config")
        .arg(config)
        .args(overrides.iter().flat_map(|o| ["--set", o]))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("hover-train starts");
    assert!(
        output.status.success(),
        "hover-train failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// `target/<profile>/<name>`, next to this test's executable (`target/<profile>/deps/…`).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("the test executable lies in target/<profile>/deps");
    let path = profile_dir.join(name);
    assert!(
        path.exists(),
        "{} is not built; build the role binaries first: cargo build -p hover-cli -p hover-train -p hover-actor -p hover-deploy --bins",
        path.display()
    );
    path
}

/// A child process with its output in a log file, its logs as JSON lines; killed (SIGKILL) when dropped.
pub struct Process {
    pub name: String,
    pub child: Child,
    pub log: PathBuf,
}

impl Process {
    pub fn spawn(name: &str, program: &Path, args: &[String], log_dir: &Path) -> Process {
        Process::spawn_with(name, program, args, log_dir, None)
    }

    /// As [`Process::spawn`], the child inheriting `listener` when given (the caller passes it
    /// `--listen-fd`, see [`hover_proto::listen::hand_over`]).
    pub fn spawn_with(
        name: &str,
        program: &Path,
        args: &[String],
        log_dir: &Path,
        listener: Option<&TcpListener>,
    ) -> Process {
        let log = log_dir.join(format!("{name}.log"));
        let file = std::fs::File::options()
            .create(true)
            .append(true)
            .open(&log)
            .expect("log file");
        let mut command = Command::new(program);
        if let Some(listener) = listener {
            hover_proto::listen::hand_over(&mut command, listener);
        }
        let child = command
            .args(args)
            .env(logs::FORMAT_VARIABLE, "json")
            .stdin(Stdio::null())
            .stdout(file.try_clone().expect("log file"))
            .stderr(file)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", program.display()));
        Process {
            name: name.to_string(),
            child,
            log,
        }
    }

    /// SIGKILL, as a crash would.
    pub fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Waits for the process to exit by itself within `timeout`; its exit status.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        None
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The log events written so far.
    pub fn events(&self) -> Vec<logs::Event> {
        logs::events(&self.log_text())
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A certificate for 127.0.0.1, self-signed (so it is also the CA clients trust), and its key, as files.
pub struct TestCertificate {
    pub cert: PathBuf,
    pub key: PathBuf,
}

impl TestCertificate {
    /// Generates one into `dir`.
    pub fn generate(dir: &Path) -> TestCertificate {
        let certified = rcgen::generate_simple_self_signed(vec!["127.0.0.1".to_string()]).expect("a certificate");
        let files = TestCertificate {
            cert: dir.join("cert.pem"),
            key: dir.join("key.pem"),
        };
        std::fs::write(&files.cert, certified.cert.pem()).expect("certificate file");
        std::fs::write(&files.key, certified.signing_key.serialize_pem()).expect("key file");
        files
    }

    /// What a client that trusts this certificate uses.
    pub fn client_tls(&self) -> ClientTls {
        ClientTls::from_options(Some(&self.cert), None).expect("the generated certificate reads back")
    }
}

/// A run on loopback: run directory, config, ports, and the role processes started so far.
pub struct LocalRun {
    pub dir: tempfile::TempDir,
    pub coordinator_port: u16,
    pub learner_port: u16,
    /// The servers' sockets, bound for the whole test and inherited by every incarnation of the role: a
    /// restarted server keeps its port, and no other test can take it in between.
    coordinator_listener: TcpListener,
    learner_listener: TcpListener,
    pub processes: Vec<Process>,
    /// Every role serves or trusts this certificate when set (see [`LocalRun::with_tls`]).
    pub tls: Option<TestCertificate>,
}

impl LocalRun {
    pub fn new(config: &str) -> LocalRun {
        let dir = tempfile::tempdir().expect("temporary directory");
        std::fs::write(dir.path().join("run.toml"), config).expect("config");
        std::fs::create_dir_all(dir.path().join("logs")).expect("logs");
        let listener = || TcpListener::bind("127.0.0.1:0").expect("a loopback listener");
        let (coordinator_listener, learner_listener) = (listener(), listener());
        let port = |l: &TcpListener| l.local_addr().expect("the listener's address").port();
        LocalRun {
            dir,
            coordinator_port: port(&coordinator_listener),
            learner_port: port(&learner_listener),
            coordinator_listener,
            learner_listener,
            processes: Vec::new(),
            tls: None,
        }
    }

    /// A run whose every connection is TLS, with a certificate generated into the run's directory.
    pub fn with_tls(config: &str) -> LocalRun {
        let mut run = LocalRun::new(config);
        run.tls = Some(TestCertificate::generate(run.dir.path()));
        run
    }

    /// What the run's clients trust: the run's certificate, or nothing (plain text).
    pub fn client_tls(&self) -> ClientTls {
        self.tls.as_ref().map(TestCertificate::client_tls).unwrap_or_default()
    }

    /// `--tls-cert C --tls-key K` for a server of this run, when it uses TLS.
    fn serve_tls_args(&self) -> Vec<String> {
        self.tls.as_ref().map_or(vec![], |t| {
            vec![
                "--tls-cert".into(),
                t.cert.display().to_string(),
                "--tls-key".into(),
                t.key.display().to_string(),
            ]
        })
    }

    /// `--tls-ca C` for a client of this run, when it uses TLS.
    pub fn trust_tls_args(&self) -> Vec<String> {
        self.tls
            .as_ref()
            .map_or(vec![], |t| vec!["--tls-ca".into(), t.cert.display().to_string()])
    }

    pub fn run_dir(&self) -> PathBuf {
        self.dir.path().join("run")
    }

    pub fn address(&self) -> String {
        let scheme = if self.tls.is_some() { "https" } else { "http" };
        format!("{scheme}://127.0.0.1:{}", self.coordinator_port)
    }

    fn logs(&self) -> PathBuf {
        self.dir.path().join("logs")
    }

    pub fn coordinator(&self) -> Process {
        let args: Vec<String> = [
            "coordinator",
            "serve",
            "--config",
            &self.dir.path().join("run.toml").display().to_string(),
            "--run-dir",
            &self.run_dir().display().to_string(),
            "--listen-fd",
            &self.coordinator_listener.as_raw_fd().to_string(),
            "--token",
            TOKEN,
            "--heartbeat-ms",
            "200",
        ]
        .map(String::from)
        .into_iter()
        .chain(self.serve_tls_args())
        .collect();
        let listener = Some(&self.coordinator_listener);
        Process::spawn_with("coordinator", &binary("hover"), &args, &self.logs(), listener)
    }

    pub fn learner(&self) -> Process {
        let args: Vec<String> = [
            "--coordinator",
            &self.address(),
            "--token",
            TOKEN,
            "--listen-fd",
            &self.learner_listener.as_raw_fd().to_string(),
            "--out",
            &self.dir.path().join("learner").display().to_string(),
            "--instance-id",
            "learner",
        ]
        .map(String::from)
        .into_iter()
        .chain(self.serve_tls_args())
        .chain(self.trust_tls_args())
        .collect();
        let listener = Some(&self.learner_listener);
        Process::spawn_with("learner", &binary("hover-learner"), &args, &self.logs(), listener)
    }

    pub fn actor(&self, index: usize) -> Process {
        self.actor_with_envs(index, None)
    }

    /// An actor with `num_envs` environments (`--num-envs`), or the config's count.
    pub fn actor_with_envs(&self, index: usize, num_envs: Option<usize>) -> Process {
        let args: Vec<String> = [
            "--coordinator",
            &self.address(),
            "--token",
            TOKEN,
            "--instance-id",
            &format!("test-actor-{index}"),
        ]
        .map(String::from)
        .into_iter()
        .chain(self.trust_tls_args())
        .chain(
            num_envs
                .into_iter()
                .flat_map(|n| ["--num-envs".to_string(), n.to_string()]),
        )
        .collect();
        Process::spawn(&format!("actor-{index}"), &binary("hover-actor"), &args, &self.logs())
    }

    /// Every log, for a failing assertion's message.
    pub fn logs_text(&self) -> String {
        logs_text(&self.logs())
    }

    /// Waits up to `timeout` for the run to end and fails the test unless it completed; returns the
    /// logs, for the test's own messages.
    pub fn wait_until_completed(&self, timeout: Duration) -> String {
        let done = wait_for_with(&self.address(), &self.client_tls(), timeout, |s| {
            matches!(run_status(s), RunStatus::Completed | RunStatus::Failed)
        });
        let logs = self.logs_text();
        let done = done.unwrap_or_else(|| panic!("the run did not finish in time{logs}"));
        assert_eq!(run_status(&done), RunStatus::Completed, "{logs}");
        logs
    }
}

/// Every log file in `dir`, each under its path, for a failing assertion's message.
pub fn logs_text(dir: &Path) -> String {
    let mut text = String::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.flatten() {
            text += &format!(
                "\n===== {} =====\n{}",
                entry.path().display(),
                std::fs::read_to_string(entry.path()).unwrap_or_default()
            );
        }
    }
    text
}

/// The coordinator's status, or `None` while it cannot be reached.
pub fn status(address: &str) -> Option<StatusReply> {
    status_with(address, &ClientTls::default())
}

/// The coordinator's status over a connection checked with `tls` (`https://` addresses).
pub fn status_with(address: &str, tls: &ClientTls) -> Option<StatusReply> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .ok()?;
    runtime.block_on(async {
        let channel = transport::connect(address, Some(tls), Duration::from_secs(2))
            .await
            .ok()?;
        let mut client =
            transport::coordinator_client(channel, AttachBearer::new(TOKEN).ok()?, MessageLimits::default());
        client.status(StatusRequest {}).await.ok().map(|r| r.into_inner())
    })
}

/// The checkpoints the coordinator lists. Tests ask the running coordinator rather than open its store:
/// opening a store runs its crash recovery, which must never race a live coordinator's writes.
pub fn list_checkpoints(address: &str) -> Vec<CheckpointMeta> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    runtime.block_on(async {
        coordinator_client(address)
            .await
            .list_checkpoints(ListCheckpointsRequest::default())
            .await
            .expect("ListCheckpoints")
            .into_inner()
            .checkpoints
    })
}

async fn coordinator_client(
    address: &str,
) -> hover_proto::coordinator_client::CoordinatorClient<hover_proto::transport::AuthChannel> {
    let channel = transport::connect(address, None, Duration::from_secs(5))
        .await
        .expect("the coordinator is reachable");
    transport::coordinator_client(channel, AttachBearer::new(TOKEN).unwrap(), MessageLimits::default())
}

/// Uploads `files` as an oracle checkpoint of the tiny run at `iteration`; the stored metadata.
pub async fn upload_checkpoint(address: &str, iteration: u64, files: &[(&str, Vec<u8>)]) -> CheckpointMeta {
    let meta = CheckpointMeta {
        run: "tiny".into(),
        phase: "oracle".into(),
        iteration,
        files: describe_files(files.iter().map(|(name, data)| (*name, data.as_slice()))),
        ..Default::default()
    };
    let payload = bytes::Bytes::from(files.iter().flat_map(|(_, d)| d.clone()).collect::<Vec<u8>>());
    let header = CheckpointHeader {
        meta: Some(meta),
        total_size: payload.len() as u64,
    };
    let frames: Vec<CheckpointChunk> = split(header, payload, MessageLimits::default().chunk_payload_bytes()).collect();
    coordinator_client(address)
        .await
        .upload_checkpoint(tokio_stream::iter(frames))
        .await
        .expect("UploadCheckpoint")
        .into_inner()
        .stored
        .expect("the stored checkpoint")
}

/// Pulls checkpoint `id` whole, verified frame by frame.
pub async fn pull_checkpoint(address: &str, id: &str) -> Reassembled<CheckpointHeader> {
    let frames = coordinator_client(address)
        .await
        .pull_checkpoint(PullCheckpointRequest { id: id.to_string() })
        .await
        .expect("PullCheckpoint")
        .into_inner();
    reassemble::<CheckpointChunk, _>(frames, u64::MAX)
        .await
        .expect("a verified pull")
}

/// The environment spec of [`TINY_CONFIG`], as its actors and learner compute it.
pub fn tiny_env_spec() -> hover_proto::EnvSpec {
    let config = hover_actor::role::RolloutConfig::from_toml(TINY_CONFIG).expect("the tiny config");
    hover_actor::role::env_spec(&hover_core::robot::RobotModel::h1(), &config.env).expect("its spec")
}

/// A well-formed oracle chunk of zeros (T = 4, N = 1) from actor `actor_id`, policy `version`, run
/// `epoch`: what the learner accepts when the version is current.
pub fn oracle_chunk(
    spec: &hover_proto::EnvSpec,
    actor_id: &str,
    version: u64,
    epoch: u64,
) -> hover_proto::TrajectoryChunk {
    use hover_proto::Tensor;
    let (t, n, a) = (4u32, 1u32, spec.action_size);
    let filled = |name: &str, shape: &[u32], value: f32| {
        Tensor::from_f32(name, shape, &vec![value; shape.iter().product::<u32>() as usize]).expect("a tensor")
    };
    let size = |name: &str| spec.observation(name).expect("an oracle layout").size;
    hover_proto::TrajectoryChunk {
        actor_id: actor_id.into(),
        policy_version: version,
        epoch,
        steps: t,
        envs: n,
        observations: vec![
            filled("teacher", &[t, n, size("teacher")], 0.0),
            filled("critic", &[t, n, size("critic")], 0.0),
        ],
        bootstrap_observations: vec![
            filled("teacher", &[n, size("teacher")], 0.0),
            filled("critic", &[n, size("critic")], 0.0),
        ],
        actions: Some(filled("actions", &[t, n, a], 0.0)),
        log_probs: Some(filled("log_probs", &[t, n], 0.0)),
        action_means: Some(filled("action_means", &[t, n, a], 0.0)),
        action_stds: Some(filled("action_stds", &[t, n, a], 1.0)),
        rewards: Some(filled("rewards", &[t, n], 0.0)),
        terminated: vec![0; (t * n) as usize].into(),
        truncated: vec![0; (t * n) as usize].into(),
        final_observations: vec![filled("critic", &[0, size("critic")], 0.0)],
        ..Default::default()
    }
}

/// The values of `column` in a learner curve (`<phase>_progress.csv`), one per iteration.
pub fn curve_column(csv: &Path, column: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let index = header
        .iter()
        .position(|c| *c == column)
        .unwrap_or_else(|| panic!("no {column} in {}: {header:?}", csv.display()));
    lines
        .map(|line| {
            line.split(',')
                .nth(index)
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{}: a row without a number for {column}: {line}", csv.display()))
        })
        .collect()
}

/// `len` bytes that do not repeat within a chunk, so that no layer can pass them on shared or compressed.
pub fn unrepeating_bytes(len: usize) -> Vec<u8> {
    (0..len as u64)
        .map(|i| (i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 56) as u8)
        .collect()
}

/// A process's resident memory now (`VmRSS`), in bytes.
pub fn resident_bytes(pid: u32) -> u64 {
    proc_status_bytes(pid, "VmRSS:")
}

/// A process's peak resident memory (`VmHWM` of `/proc/PID/status`), in bytes.
pub fn peak_resident_bytes(pid: u32) -> u64 {
    proc_status_bytes(pid, "VmHWM:")
}

fn proc_status_bytes(pid: u32, field: &str) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("the process's status");
    let kib: u64 = status
        .lines()
        .find_map(|line| line.strip_prefix(field))
        .and_then(|value| value.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("no {field} line for process {pid}"));
    kib * 1024
}

/// Polls the status until `done` holds; `None` after `timeout`.
pub fn wait_for(address: &str, timeout: Duration, done: impl FnMut(&StatusReply) -> bool) -> Option<StatusReply> {
    wait_for_with(address, &ClientTls::default(), timeout, done)
}

/// [`wait_for`] over connections checked with `tls`.
pub fn wait_for_with(
    address: &str,
    tls: &ClientTls,
    timeout: Duration,
    mut done: impl FnMut(&StatusReply) -> bool,
) -> Option<StatusReply> {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if let Some(reply) = status_with(address, tls) {
            if done(&reply) {
                return Some(reply);
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    None
}

pub fn run_status(reply: &StatusReply) -> RunStatus {
    reply.run.as_ref().map_or(RunStatus::Unspecified, |r| r.status())
}

pub fn phase_name(reply: &StatusReply) -> String {
    reply
        .run
        .as_ref()
        .and_then(|r| r.phase.as_ref())
        .map_or(String::new(), |p| p.name.clone())
}
