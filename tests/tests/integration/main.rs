//! The tests crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod actor_kill_rejoins;
mod chaos_soak_short;
mod checkpoint_pull_streams_to_disk;
mod coordinator_kill_recovers;
mod coordinator_streams_checkpoints;
mod corrupt_checkpoint_refused_on_pull;
mod deploy_runs_a_checkpoint_pulled_from_a_local_run;
mod end_to_end_run;
mod evaluation_units_split_across_actors;
mod guards_refuse_bad_requests;
mod hover_train_distils_an_earlier_oracle;
mod interop_numpy;
mod interop_tensorboard;
mod learner_kill_resumes;
mod local_run_ends_with_its_evaluation;
mod local_run_keeps_the_token_off_argv;
mod one_phase_loop_both_ways;
mod roles_in_network_namespaces;
mod synchronous_ppo_drops_no_rollout;
mod tls_end_to_end_run;
mod tls_is_required_when_on;
