//! The deploy crate's integration tests: one module per behaviour, in one test binary (one link,
//! one set of monomorphised dependencies).

mod common;

mod command_buffer_masks_stale_elements;
mod deploy_does_not_link_libtorch;
mod fixed_rate_loop_keeps_absolute_deadlines;
mod interop_mcap_foxglove;
mod loop_timing_statistics;
mod mcap_recording_round_trip;
mod onnx_export_matches_forward;
mod policy_loop_on_simulated_h1;
mod pull_checkpoint_over_loopback;
mod reference_values_round_trip_to_the_training_command;
mod restart_after_fall_measures_every_segment;
mod robot_loop_with_safety_filter;
mod safety_config_parsing;
mod safety_filter_modes;
mod safety_filter_never_emits_unsafe_targets;
mod teleop_inbox_is_bounded;
mod teleop_mixed_with_clip;
mod teleop_stream_masks_stopped_elements;
mod teleop_stream_requires_the_token;
mod timeline_parsing;
