//! A tiny run goes oracle → distill → evaluation end to end, with each role in its own process on
//! loopback, and leaves verified checkpoints.

use std::time::Duration;

use hover_coordinator::checkpoints::{CheckpointStore, Retention};
use hover_coordinator::evaluation::read_eval_file;
use hover_core::policy::MlpPolicy;
use hover_tests::{LocalRun, TINY_CONFIG};

#[test]
fn tiny_run_goes_through_every_phase_and_leaves_verified_checkpoints() {
    let run = LocalRun::new(TINY_CONFIG);
    let mut coordinator = run.coordinator();
    let mut learner = run.learner();
    let mut actor = run.actor(0);
    let logs = run.wait_until_completed(Duration::from_secs(150));

    for process in [&mut learner, &mut actor] {
        let status = process.wait_exit(Duration::from_secs(15));
        assert!(
            status.is_some_and(|s| s.success()),
            "{} did not exit cleanly: {status:?}{logs}",
            process.name
        );
    }
    coordinator.kill9();

    // Regression: when distillation began, the learner still served the oracle's policy; the actor acted
    // with it and built the oracle's environment (targets around the reference) for the whole phase, so
    // the student learned from states it would never see and ended up ignoring its command.
    let acting: Vec<(u64, String)> = actor
        .events()
        .iter()
        .filter(|e| e.message() == "acting")
        .map(|e| (e.u64("epoch").unwrap(), e.str("network").unwrap().to_string()))
        .collect();
    for network in ["oracle", "student"] {
        assert!(
            acting.iter().any(|(_, n)| n == network),
            "no {network} phase acted: {acting:?}"
        );
    }
    let distill_epoch = acting.iter().find(|(_, n)| n == "student").unwrap().0;
    for (epoch, network) in &acting {
        let expected = if *epoch == distill_epoch { "student" } else { "oracle" };
        assert_eq!(network, expected, "epoch {epoch} acted with the {network}: {acting:?}");
    }

    let (store, _) = CheckpointStore::open(run.run_dir().join("checkpoints"), Retention::default()).unwrap();
    let listing = store.list().unwrap();
    assert!(listing.damaged.is_empty(), "{:?}", listing.damaged);
    for (phase, input) in [("oracle", 913), ("distill", 1782)] {
        let end = listing
            .checkpoints
            .iter()
            .find(|m| m.phase == phase && m.phase_end)
            .unwrap_or_else(|| panic!("no phase-end {phase} checkpoint in {:?}", listing.checkpoints));
        let checkpoint = store.read(&end.id).expect("the checkpoint verifies");
        let policy = MlpPolicy::from_safetensors(checkpoint.file("policy.safetensors").unwrap()).unwrap();
        assert_eq!(policy.input_size(), input, "{phase}");
        assert!(checkpoint.file("state.safetensors").is_some());
        let target = if phase == "oracle" { 3 } else { 2 };
        assert_eq!(end.iteration, target, "{phase}");
    }
    // The evaluation phase's merged results, in the form `hover report` reads.
    let evaluation = read_eval_file(&run.run_dir().join("evaluation.json")).unwrap();
    assert_eq!(evaluation.results.modes.len(), 8, "{:?}", evaluation.results.modes);
    for mode in &evaluation.results.modes {
        let all = &mode.summary.mean.all;
        assert!((0.0..=1.0).contains(&all.survival), "{}: {all:?}", mode.mode);
        assert!(all.mpjpe_mm > 0.0, "{}: {all:?}", mode.mode);
    }
    assert_eq!(evaluation.results.switches.len(), 2);
    let csv = std::fs::read_to_string(run.dir.path().join("learner/oracle_progress.csv")).unwrap();
    assert!(csv.starts_with("iteration,Train/mean_reward"), "{csv}");
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    // The same curves as TensorBoard events beside the CSV (the format itself is tested in hover-train;
    // here: a file per phase holding the phase's tags).
    for (phase, tags) in [
        (
            "oracle",
            [
                "Train/mean_reward",
                "Loss/kl",
                "Policy/mean_noise_std",
                "Perf/policy_lag",
            ],
        ),
        (
            "distill",
            [
                "Train/mean_reward",
                "Loss/distillation",
                "Loss/learning_rate",
                "Perf/total_fps",
            ],
        ),
    ] {
        let dir = run.dir.path().join("learner/tb").join(phase);
        let files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|entry| entry.unwrap().path())
            .collect();
        assert_eq!(files.len(), 1, "{files:?}");
        let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with("events.out.tfevents."), "{name}");
        let bytes = std::fs::read(&files[0]).unwrap();
        for tag in tags {
            let found = bytes.windows(tag.len()).any(|w| w == tag.as_bytes());
            assert!(found, "{phase}: no {tag} in {name}");
        }
    }
}
