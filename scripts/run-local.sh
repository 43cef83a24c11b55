#!/usr/bin/env bash
# The main job on the embedded default: `hover run --local` on configs/quickstart.toml — coordinator,
# learner and actor processes on loopback, oracle PPO on the built-in standing motions, DAgger
# distillation of the student, then evaluation. Extra arguments go to `hover run`
# (e.g. --actors 2 --run-dir runs/mine).
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup-libtorch.sh)"
eval "$(scripts/setup-mujoco.sh)"
# With the MuJoCo engine, so that `hover eval --engine mujoco` (sim2sim) works on what this trains.
cargo build --release --locked -p hover-cli -p hover-train -p hover-actor --features hover-actor/mujoco --bins
# runs/quickstart unless the arguments name another run directory (clap refuses a repeated flag).
run_dir=(--run-dir runs/quickstart)
for argument in "$@"; do
  case "$argument" in --run-dir|--run-dir=*) run_dir=() ;; esac
done
exec target/release/hover run --local --config configs/quickstart.toml ${run_dir[@]+"${run_dir[@]}"} "$@"
