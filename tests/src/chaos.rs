//! The chaos soak: a `hover run --local` with two actors, in which a seeded schedule kills a random role
//! (coordinator, learner or an actor) with SIGKILL every few seconds, some of the coordinator's kills
//! timed while it writes a checkpoint; `hover` restarts what was killed. Afterwards the run must have
//! completed its phases and lost nothing: every stored checkpoint verifies, every phase's curve holds
//! every iteration up to its last, no rollout went into two iterations of the trained history, and the
//! run token was on no process's command line at any time.
//!
//! `cargo run --release -p hover-tests --example chaos_soak` runs it for ten minutes; a test runs a short
//! one.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hover_coordinator::checkpoints::{CheckpointStore, Retention};
use hover_coordinator::runtime::serve::CHECKPOINTS_DIR as STORE_DIR;
use hover_core::durable::TEMPORARY_PREFIX;

use crate::{binary, logs, Process};

/// What to soak, and for how long.
#[derive(Clone, Debug)]
pub struct SoakOptions {
    /// The run configuration (TOML); its phases should outlast the kill window.
    pub config: String,
    /// Kills happen during this long.
    pub kill_window: Duration,
    /// Mean pause between two kills (drawn uniformly from half to one and a half of it).
    pub mean_interval: Duration,
    pub seed: u64,
    /// How long the run may take to complete after the kill window.
    pub completion_timeout: Duration,
    /// The directory the run lives in (its config, run directory and `hover`'s log).
    pub dir: PathBuf,
}

/// What the soak did and found.
#[derive(Debug, Default)]
pub struct SoakReport {
    /// Kills per role.
    pub kills: BTreeMap<String, u32>,
    /// Coordinator kills made while a checkpoint was being written (a staging entry in the store).
    pub kills_mid_write: u32,
    /// Coordinator kills meant for a checkpoint write that saw none within 5 s (not made).
    pub mid_write_missed: u32,
    pub completed: bool,
    /// The run's final status, as its run state file says.
    pub final_status: String,
    pub checkpoints_verified: usize,
    /// Checkpoints that failed verification, or that the store lists as damaged, with the reason.
    pub checkpoints_failing: Vec<String>,
    /// (phase, iteration) missing from a phase's curve below its last iteration.
    pub curve_gaps: Vec<(String, u64)>,
    /// Iterations of the trained history (the last run of each iteration), and rollouts in them.
    pub iterations: usize,
    pub chunks_used: usize,
    /// Rollouts that went into two iterations of the trained history.
    pub chunks_used_twice: usize,
    /// Iterations run more than once: the work a learner kill threw away since its last checkpoint.
    pub iterations_redone: usize,
    /// Times the run token was seen on a command line.
    pub token_on_argv: usize,
    pub elapsed: Duration,
}

impl SoakReport {
    pub fn kills_total(&self) -> u32 {
        self.kills.values().sum()
    }

    /// Everything the soak counts as lost: failing checkpoints, curve gaps, rollouts used twice.
    pub fn data_lost(&self) -> usize {
        self.checkpoints_failing.len() + self.curve_gaps.len() + self.chunks_used_twice
    }

    pub fn summary(&self) -> String {
        let kills: Vec<String> = self.kills.iter().map(|(role, n)| format!("{role} {n}")).collect();
        format!(
            "kills survived: {} ({}; {} of the coordinator's mid checkpoint write, {} such waits saw none)\n\
             run: {} ({}) after {:.0} s\n\
             checkpoints: {} verified, {} failing {:?}\n\
             curve: {} iterations in the trained history, gaps {:?}, {} iterations redone after learner kills\n\
             rollouts: {} used, {} used twice\n\
             run token on a command line: {} times\n\
             data lost: {}",
            self.kills_total(),
            kills.join(", "),
            self.kills_mid_write,
            self.mid_write_missed,
            if self.completed { "completed" } else { "NOT completed" },
            self.final_status,
            self.elapsed.as_secs_f64(),
            self.checkpoints_verified,
            self.checkpoints_failing.len(),
            self.checkpoints_failing,
            self.iterations,
            self.curve_gaps,
            self.iterations_redone,
            self.chunks_used,
            self.chunks_used_twice,
            self.token_on_argv,
            self.data_lost(),
        )
    }
}

/// The soak's run: the tiny test config with four environments (two per actor) and phases bounded by
/// time, not iterations, so that the oracle phase lasts 60 % of the kill window and DAgger the rest of it
/// and a little more. A checkpoint every 2 iterations keeps the coordinator writing.
pub fn soak_config(kill_window: Duration) -> String {
    let minutes = kill_window.as_secs_f64() / 60.0;
    crate::TINY_CONFIG
        .replace("oracle_iterations = 3", "oracle_iterations = 1000000")
        .replace("distill_iterations = 2", "distill_iterations = 1000000")
        .replace(
            "oracle_minutes = 10.0",
            &format!("oracle_minutes = {:.3}", 0.6 * minutes),
        )
        .replace(
            "distill_minutes = 10.0",
            &format!("distill_minutes = {:.3}", 0.5 * minutes),
        )
        .replace("checkpoint_interval = 1", "checkpoint_interval = 2")
        .replace("num_envs = 2", "num_envs = 4")
}

/// SplitMix64: the kill schedule's seeded generator.
struct Schedule(u64);

impl Schedule {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn pick(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The roles of the soak's run, by the names `hover run --local` gives them.
const ROLES: [&str; 4] = ["coordinator", "learner", "actor-0", "actor-1"];

/// Runs the soak; an error says what kept it from running (not what it found).
pub fn soak(options: &SoakOptions) -> Result<SoakReport, String> {
    let started = Instant::now();
    let config = options.dir.join("soak.toml");
    std::fs::write(&config, &options.config).map_err(|e| format!("writing {}: {e}", config.display()))?;
    let run_dir = options.dir.join("run");
    let args: Vec<String> = [
        "run",
        "--local",
        "--actors",
        "2",
        "--config",
        &config.display().to_string(),
        "--run-dir",
        &run_dir.display().to_string(),
    ]
    .map(String::from)
    .to_vec();
    let mut hover = Process::spawn("hover", &binary("hover"), &args, &options.dir);
    let mut report = SoakReport::default();
    let mut schedule = Schedule(options.seed);
    let token = wait_for_token(&run_dir, &mut hover)?;

    let window_end = Instant::now() + options.kill_window;
    while Instant::now() < window_end {
        let pause = options.mean_interval.mul_f64(0.5 + schedule.unit());
        report.token_on_argv += watch_argv(&token, pause.min(window_end.saturating_duration_since(Instant::now())));
        if Instant::now() >= window_end || hover.child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        let role = ROLES[schedule.pick(ROLES.len())];
        let mid_write = role == "coordinator" && schedule.unit() < 0.5;
        if mid_write && !wait_for_checkpoint_write(&run_dir, Duration::from_secs(5)) {
            report.mid_write_missed += 1;
            continue;
        }
        if kill_role(hover.child.id(), role) {
            *report.kills.entry(role.to_string()).or_default() += 1;
            report.kills_mid_write += u32::from(mid_write);
        }
    }

    let deadline = Instant::now() + options.completion_timeout;
    while Instant::now() < deadline {
        if hover.child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        report.token_on_argv += watch_argv(&token, Duration::from_millis(500));
    }
    let exited = hover.child.try_wait().map_err(|e| e.to_string())?;
    if exited.is_none() {
        // SAFETY: signalling the child this soak started. `hover` stops its roles on SIGTERM; a SIGKILL
        // (the `Process` drop) would leave them running in their own process groups.
        unsafe {
            libc::kill(hover.child.id() as libc::pid_t, libc::SIGTERM);
        }
        hover.wait_exit(Duration::from_secs(30));
    }
    report.elapsed = started.elapsed();
    report.final_status = final_status(&run_dir);
    report.completed = exited.is_some_and(|s| s.success()) && report.final_status == "RUN_STATUS_COMPLETED";
    check_checkpoints(&run_dir.join(STORE_DIR), &mut report)?;
    check_history(&run_dir, &mut report);
    check_curves(&run_dir.join("learner"), &mut report);
    Ok(report)
}

fn wait_for_token(run_dir: &Path, hover: &mut Process) -> Result<String, String> {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let token = std::fs::read_to_string(run_dir.join("token")).unwrap_or_default();
        if !token.trim().is_empty() {
            return Ok(token.trim().to_string());
        }
        if Instant::now() > deadline || hover.child.try_wait().ok().flatten().is_some() {
            return Err(format!("the run did not start:\n{}", hover.log_text()));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Watches every command line for `token` during `period`; how many it was seen on.
fn watch_argv(token: &str, period: Duration) -> usize {
    let end = Instant::now() + period;
    let mut seen = 0;
    loop {
        seen += processes().iter().filter(|p| p.command_line.contains(token)).count();
        if Instant::now() >= end {
            return seen;
        }
        std::thread::sleep(Duration::from_millis(100).min(end.saturating_duration_since(Instant::now())));
    }
}

/// One process on the machine, as `/proc` shows it.
pub struct ProcessEntry {
    pub pid: i32,
    pub parent: i32,
    /// Its arguments joined by spaces.
    pub command_line: String,
}

/// Every process on the machine: pid, parent pid and command line (arguments joined by spaces).
pub fn processes() -> Vec<ProcessEntry> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|entry| {
            let pid: i32 = entry.file_name().to_str()?.parse().ok()?;
            let stat = std::fs::read_to_string(entry.path().join("stat")).ok()?;
            // The command name in parentheses may hold spaces: the fields after it start after the last ')'.
            let parent = stat.rsplit_once(')')?.1.split_whitespace().nth(1)?.parse().ok()?;
            let raw = std::fs::read(entry.path().join("cmdline")).ok()?;
            let command_line = String::from_utf8_lossy(&raw).replace('\0', " ");
            Some(ProcessEntry {
                pid,
                parent,
                command_line,
            })
        })
        .collect()
}

/// Which role a child of `hover run --local` plays, from its command line.
fn role_of(command_line: &str) -> Option<&'static str> {
    if command_line.contains(" coordinator serve ") {
        Some("coordinator")
    } else if command_line.contains("--instance-id learner") {
        Some("learner")
    } else if command_line.contains("--instance-id local-actor-0") {
        Some("actor-0")
    } else if command_line.contains("--instance-id local-actor-1") {
        Some("actor-1")
    } else {
        None
    }
}

/// SIGKILLs the child of `supervisor` that plays `role`; false when none is up (being restarted).
fn kill_role(supervisor: u32, role: &str) -> bool {
    let victim = processes()
        .into_iter()
        .find(|p| p.parent == supervisor as i32 && role_of(&p.command_line) == Some(role));
    match victim {
        // SAFETY: signalling a child of the run this soak started.
        Some(p) => unsafe { libc::kill(p.pid, libc::SIGKILL) == 0 },
        None => false,
    }
}

/// Waits until the coordinator writes a checkpoint: a `.tmp-` staging entry in its store (an upload
/// arriving, or the checkpoint being written); false after `timeout`.
fn wait_for_checkpoint_write(run_dir: &Path, timeout: Duration) -> bool {
    let store = run_dir.join(STORE_DIR);
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        let writing = std::fs::read_dir(&store).is_ok_and(|entries| {
            entries
                .flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(TEMPORARY_PREFIX))
        });
        if writing {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

/// Every curve file (`*_progress.csv`) of the learner holds every iteration from 1 to its last, and no
/// damaged row (a row cut short by a kill counts as a gap at iteration 0).
fn check_curves(learner_dir: &Path, report: &mut SoakReport) {
    for curve in ["oracle_progress.csv", "distill_progress.csv"] {
        let Ok(text) = std::fs::read_to_string(learner_dir.join(curve)) else {
            continue;
        };
        let mut lines = text.lines();
        let width = lines.next().unwrap_or_default().split(',').count();
        let mut iterations = std::collections::HashSet::new();
        for line in lines {
            let fields: Vec<&str> = line.split(',').collect();
            let parsed = fields.iter().all(|f| f.parse::<f64>().is_ok());
            match fields[0].parse::<u64>() {
                Ok(iteration) if fields.len() == width && parsed => {
                    iterations.insert(iteration);
                }
                _ => report.curve_gaps.push((format!("{curve} (damaged row)"), 0)),
            }
        }
        let top = iterations.iter().copied().max().unwrap_or(0);
        report.curve_gaps.extend(
            (1..=top)
                .filter(|i| !iterations.contains(i))
                .map(|i| (curve.to_string(), i)),
        );
    }
}

fn final_status(run_dir: &Path) -> String {
    let text = std::fs::read_to_string(run_dir.join("run_state.json")).unwrap_or_default();
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|state| state["status"].as_str().map(String::from))
        .unwrap_or_else(|| "no run state".to_string())
}

/// Verifies every checkpoint in the store, once the coordinator is gone (opening the store recovers it).
fn check_checkpoints(store: &Path, report: &mut SoakReport) -> Result<(), String> {
    let (store, _) = CheckpointStore::open(store, Retention { keep_last: usize::MAX })
        .map_err(|e| format!("opening the checkpoint store: {e}"))?;
    let listing = store.list().map_err(|e| format!("listing the checkpoints: {e}"))?;
    for damaged in &listing.damaged {
        report.checkpoints_failing.push(format!("{damaged:?}"));
    }
    for manifest in &listing.checkpoints {
        match store.verify(&manifest.id) {
            Ok(_) => report.checkpoints_verified += 1,
            Err(e) => report.checkpoints_failing.push(format!("{}: {e}", manifest.id)),
        }
    }
    Ok(())
}

/// Reads the learner's `iteration` events over all its lives: the trained history is the last run of each
/// (phase, iteration); it must hold every iteration from 1 to the phase's last, and no rollout twice.
fn check_history(run_dir: &Path, report: &mut SoakReport) {
    let text = std::fs::read_to_string(run_dir.join("logs").join("learner.log")).unwrap_or_default();
    let mut history: HashMap<(String, u64), Vec<String>> = HashMap::new();
    let mut runs = 0;
    for event in logs::events(&text).iter().filter(|e| e.message() == "iteration") {
        let (Some(phase), Some(iteration)) = (event.str("phase"), event.u64("iteration")) else {
            continue;
        };
        let chunks = event.str("chunks").unwrap_or_default();
        let digests = chunks.split(',').filter(|d| !d.is_empty()).map(String::from).collect();
        history.insert((phase.to_string(), iteration), digests);
        runs += 1;
    }
    report.iterations = history.len();
    report.iterations_redone = runs - history.len();
    let mut last: BTreeMap<&str, u64> = BTreeMap::new();
    for (phase, iteration) in history.keys() {
        let entry = last.entry(phase.as_str()).or_default();
        *entry = (*entry).max(*iteration);
    }
    for (phase, &top) in &last {
        for iteration in 1..=top {
            if !history.contains_key(&(phase.to_string(), iteration)) {
                report.curve_gaps.push((phase.to_string(), iteration));
            }
        }
    }
    let mut uses: HashMap<&str, usize> = HashMap::new();
    for digest in history.values().flatten() {
        *uses.entry(digest.as_str()).or_default() += 1;
    }
    report.chunks_used = uses.len();
    report.chunks_used_twice = uses.values().filter(|&&n| n > 1).count();
}
