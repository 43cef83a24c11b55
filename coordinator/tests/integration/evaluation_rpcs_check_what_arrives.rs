//! The evaluation RPCs of the coordinator's service, called in process on a run in its evaluation
//! phase: units go only to registered actors; malformed results, unknown units and units of another
//! epoch are refused with their status codes; a second submission of a unit is not taken; the last
//! unit ends the run with the merged `evaluation.json`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use hover_actor::env::EnvConfig;
use hover_actor::eval::{EvalConfig, EvalResults, ModeEvaluation, PolicyInput, Spread, SwitchEvaluation};
use hover_actor::role::env_spec;
use hover_coordinator::checkpoints::{CheckpointStore, Retention};
use hover_coordinator::evaluation::read_eval_file;
use hover_coordinator::runtime::eval_pool::EvalPool;
use hover_coordinator::runtime::service::{CoordinatorService, Run};
use hover_coordinator::runtime::{PersistedRun, RunPlan};
use hover_core::metrics::TrackingMetrics;
use hover_core::robot::RobotModel;
use hover_proto::coordinator_server::Coordinator;
use hover_proto::limits::MessageLimits;
use hover_proto::{ClaimEvaluationRequest, RegisterRequest, Role, RunStatus, SubmitEvaluationRequest};
use tonic::{Code, Request};

const EPOCH: u64 = 3;

fn evaluating_run(dir: &std::path::Path) -> Arc<Run> {
    let plan = RunPlan::from_toml("name = \"t\"\n", "t.toml").unwrap();
    let (store, _) = CheckpointStore::open(dir.join("checkpoints"), Retention::default()).unwrap();
    let mut state = PersistedRun::new("t-1");
    state.phase_index = 2;
    state.epoch = EPOCH;
    let spec = env_spec(&RobotModel::h1(), &EnvConfig::default()).unwrap();
    Arc::new(Run::new(
        plan,
        dir.to_path_buf(),
        store,
        spec,
        state,
        MessageLimits::default(),
        Duration::from_secs(5),
    ))
}

async fn register(service: &CoordinatorService, instance: &str) -> String {
    let request = RegisterRequest {
        role: Role::Actor as i32,
        instance_id: instance.into(),
        env_spec: Some(env_spec(&RobotModel::h1(), &EnvConfig::default()).unwrap()),
        advertise_address: String::new(),
    };
    service
        .register(Request::new(request))
        .await
        .unwrap()
        .into_inner()
        .assigned_id
}

/// Results shaped as the unit's, as an actor would send them.
fn results_json(config_json: &str) -> String {
    let config: EvalConfig = serde_json::from_str(config_json).unwrap();
    let results = EvalResults {
        label: "actor".into(),
        policy_input: PolicyInput::Student,
        clips: vec!["stand_0".into()],
        seeds: config.seeds.clone(),
        randomized: false,
        max_clip_seconds: None,
        modes: config
            .modes
            .iter()
            .map(|m| ModeEvaluation {
                mode: m.name().into(),
                tracked_keypoints: Vec::new(),
                summary: Spread::default(),
                seeds: Vec::new(),
            })
            .collect(),
        switches: config
            .switches
            .iter()
            .map(|s| SwitchEvaluation {
                from: s.from.name().into(),
                to: s.to.name().into(),
                at_fraction: s.at_fraction,
                window_s: 1.0,
                before_mean: TrackingMetrics::default(),
                before_spread: TrackingMetrics::default(),
                after_mean: TrackingMetrics::default(),
                after_spread: TrackingMetrics::default(),
                seeds: Vec::new(),
            })
            .collect(),
    };
    serde_json::to_string(&results).unwrap()
}

fn submission(actor: &str, epoch: u64, unit: &str, json: &str) -> Request<SubmitEvaluationRequest> {
    Request::new(SubmitEvaluationRequest {
        assigned_id: actor.into(),
        epoch,
        unit_id: unit.into(),
        results_json: json.into(),
    })
}

#[tokio::test(flavor = "multi_thread")]
async fn evaluation_rpcs_refuse_bad_requests_and_the_last_unit_ends_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let run = evaluating_run(dir.path());
    let service = CoordinatorService { run: run.clone() };
    let claim = |id: &str| {
        service.claim_evaluation(Request::new(ClaimEvaluationRequest {
            assigned_id: id.to_string(),
        }))
    };

    let error = claim("actor-9").await.unwrap_err();
    assert_eq!(error.code(), Code::NotFound, "{error:?}");
    let a = register(&service, "host-a").await;
    let b = register(&service, "host-b").await;
    // Before the units are prepared: nothing to lease yet, ask again.
    let early = claim(&a).await.unwrap().into_inner();
    assert!(early.unit_id.is_empty() && early.retry_after_ms > 0 && early.epoch == EPOCH);

    run.install_pool(EvalPool::new(EPOCH, "ckpt", "t", PolicyInput::Student, &EvalConfig::default()).unwrap());
    let lease = claim(&a).await.unwrap().into_inner();
    assert_eq!(
        (lease.unit_id.as_str(), lease.checkpoint_id.as_str()),
        ("mode-exbody", "ckpt")
    );
    let json = results_json(&lease.eval_config_json);

    let refused = [
        (
            submission(&a, EPOCH - 1, &lease.unit_id, &json),
            Code::FailedPrecondition,
            "epoch 2",
        ),
        (submission(&a, EPOCH, "mode-run", &json), Code::NotFound, "mode-run"),
        (
            submission(&a, EPOCH, &lease.unit_id, "{\"label\": 1"),
            Code::InvalidArgument,
            "results_json",
        ),
        (
            submission("actor-9", EPOCH, &lease.unit_id, &json),
            Code::NotFound,
            "actor-9",
        ),
    ];
    for (request, code, says) in refused {
        let error = service.submit_evaluation(request).await.unwrap_err();
        assert_eq!(error.code(), code, "{error:?}");
        assert!(error.message().contains(says), "{error:?}");
    }
    let other = claim(&b).await.unwrap().into_inner();
    let error = service
        .submit_evaluation(submission(
            &a,
            EPOCH,
            &lease.unit_id,
            &results_json(&other.eval_config_json),
        ))
        .await
        .unwrap_err();
    assert_eq!(error.code(), Code::InvalidArgument, "{error:?}");

    let first = service
        .submit_evaluation(submission(&a, EPOCH, &lease.unit_id, &json))
        .await
        .unwrap()
        .into_inner();
    assert!(
        first.accepted && first.units_done == 1 && first.units_total == 10,
        "{first:?}"
    );
    let again = service
        .submit_evaluation(submission(&b, EPOCH, &lease.unit_id, &json))
        .await
        .unwrap()
        .into_inner();
    assert!(
        !again.accepted && again.reason.contains(&a) && again.units_done == 1,
        "{again:?}"
    );

    // The rest, by both actors in turn.
    let mut pending = vec![(b.clone(), other), (a.clone(), claim(&a).await.unwrap().into_inner())];
    while let Some((actor, lease)) = pending.pop() {
        let json = results_json(&lease.eval_config_json);
        service
            .submit_evaluation(submission(&actor, EPOCH, &lease.unit_id, &json))
            .await
            .unwrap();
        let next = claim(&actor).await.unwrap().into_inner();
        if !next.unit_id.is_empty() {
            pending.push((actor, next));
        }
    }
    let deadline = Instant::now() + Duration::from_secs(20);
    while run.run_state().status() != RunStatus::Completed {
        assert!(
            Instant::now() < deadline,
            "the run did not complete: {:?}",
            run.run_state()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let file = read_eval_file(&dir.path().join("evaluation.json")).unwrap();
    assert_eq!(file.results.modes.len(), 8);
    assert_eq!(file.results.switches.len(), 2);
    let error = claim(&a).await.unwrap_err();
    assert_eq!(error.code(), Code::FailedPrecondition, "{error:?}");
}
