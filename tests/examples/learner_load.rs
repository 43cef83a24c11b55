//! Load on one learner: synthetic actor clients on loopback stream well-formed oracle chunks at it as fast
//! as it lets them, without waiting for acks or credit, for a bounded time. Prints what was sent,
//! accepted and refused (by reason), the learner's updates, and its resident memory at the start, at
//! its peak and at the end, so that backpressure and a memory bound can be read off one run.
//!
//! ```sh
//! cargo build --release -p hover-cli -p hover-train --bins
//! cargo run --release -p hover-tests --example learner_load -- --clients 32 --seconds 60
//! ```

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hover_proto::auth::AttachBearer;
use hover_proto::limits::MessageLimits;
use hover_proto::{transport, Role};
use hover_tests::{
    longer_config, oracle_chunk, peak_resident_bytes, resident_bytes, tiny_env_spec, wait_for, LocalRun, TOKEN,
};

/// What every client saw, summed.
#[derive(Default)]
struct Tally {
    sent: AtomicU64,
    accepted: AtomicU64,
    stale: AtomicU64,
    refused: Mutex<BTreeMap<String, u64>>,
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut clients, mut seconds) = (32usize, 60u64);
    while let Some(flag) = args.next() {
        let value = args.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--clients" => clients = value.parse().expect("--clients: a count"),
            "--seconds" => seconds = value.parse().expect("--seconds: a number of seconds"),
            other => panic!("unknown flag {other} (expected --clients N, --seconds S)"),
        }
    }
    let run = LocalRun::new(&longer_config(1_000_000));
    let _coordinator = run.coordinator();
    let learner = run.learner();
    let address = run.address();
    let joined = wait_for(&address, Duration::from_secs(120), |s| {
        hover_tests::phase_name(s) == "oracle" && s.participants.iter().any(|p| p.role() == Role::Learner && p.alive)
    })
    .unwrap_or_else(|| panic!("the learner did not join{}", run.logs_text()));
    let epoch = joined.run.expect("a run").epoch;
    let learner_pid = learner.child.id();
    let start_rss = resident_bytes(learner_pid);

    let tally = Arc::new(Tally::default());
    let stop = Arc::new(AtomicBool::new(false));
    let runtime = tokio::runtime::Runtime::new().expect("a runtime");
    let learner_address = format!("http://127.0.0.1:{}", run.learner_port);
    let tasks: Vec<_> = (0..clients)
        .map(|index| {
            runtime.spawn(client(
                learner_address.clone(),
                format!("load-{index}"),
                epoch,
                tally.clone(),
                stop.clone(),
            ))
        })
        .collect();
    let started = Instant::now();
    let mut max_rss = start_rss;
    while started.elapsed() < Duration::from_secs(seconds) {
        std::thread::sleep(Duration::from_millis(250));
        max_rss = max_rss.max(resident_bytes(learner_pid));
    }
    stop.store(true, Ordering::Relaxed);
    for task in tasks {
        let _ = runtime.block_on(task);
    }
    let end_rss = resident_bytes(learner_pid);
    let peak = peak_resident_bytes(learner_pid);
    let iterations = hover_tests::status(&address).map_or(0, |s| hover_tests::iteration(&s));

    let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
    let sent = tally.sent.load(Ordering::Relaxed);
    let accepted = tally.accepted.load(Ordering::Relaxed);
    let stale = tally.stale.load(Ordering::Relaxed);
    println!("| clients | seconds | chunks sent | accepted | stale | refused otherwise | learner iterations |");
    println!("|---|---|---|---|---|---|---|");
    let refused = tally.refused.lock().expect("the tally");
    println!(
        "| {clients} | {seconds} | {sent} | {accepted} | {stale} | {} | {iterations} |",
        refused.values().sum::<u64>()
    );
    for (reason, count) in refused.iter() {
        println!("refused {count}×: {reason}");
    }
    println!(
        "learner resident memory: {:.0} MiB at the start, {:.0} MiB at most while sampled, {:.0} MiB peak \
         (VmHWM), {:.0} MiB at the end",
        mib(start_rss),
        mib(max_rss),
        mib(peak),
        mib(end_rss)
    );
}

/// One synthetic actor: sends chunks as fast as the stream takes them, each with the newest policy
/// version an ack reported, and tallies the acks.
async fn client(address: String, actor_id: String, epoch: u64, tally: Arc<Tally>, stop: Arc<AtomicBool>) {
    let channel = transport::connect(&address, None, Duration::from_secs(5))
        .await
        .expect("the learner is reachable");
    let limits = MessageLimits::default();
    let mut learner = transport::learner_client(channel, AttachBearer::new(TOKEN).expect("a token"), limits);
    let spec = tiny_env_spec();
    let version = Arc::new(AtomicU64::new(0));
    let (sender, receiver) = tokio::sync::mpsc::channel(1);
    let mut acks = learner
        .push_trajectories(tokio_stream::wrappers::ReceiverStream::new(receiver))
        .await
        .expect("PushTrajectories")
        .into_inner();
    let producer = {
        let (tally, stop, version) = (tally.clone(), stop.clone(), version.clone());
        tokio::spawn(async move {
            for sequence in 0u64.. {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let mut chunk = oracle_chunk(&spec, &actor_id, version.load(Ordering::Relaxed), epoch);
                chunk.sequence = sequence;
                if sender.send(chunk).await.is_err() {
                    break;
                }
                tally.sent.fetch_add(1, Ordering::Relaxed);
            }
        })
    };
    while let Ok(Some(ack)) = acks.message().await {
        version.store(ack.latest_policy_version, Ordering::Relaxed);
        if ack.accepted {
            tally.accepted.fetch_add(1, Ordering::Relaxed);
        } else if ack.stale {
            tally.stale.fetch_add(1, Ordering::Relaxed);
        } else {
            // Versions and sequence numbers vary; the reason's kind is its text before the first digit.
            let kind: String = ack.reason.chars().take_while(|c| !c.is_ascii_digit()).collect();
            *tally.refused.lock().expect("the tally").entry(kind).or_default() += 1;
        }
        if stop.load(Ordering::Relaxed) && producer.is_finished() {
            break;
        }
    }
    producer.abort();
}
