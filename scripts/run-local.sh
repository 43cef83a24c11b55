#!/usr/bin/env bash
# The main job on the embedded default: trains the oracle on the built-in motion library with PPO, then
# distils the student with DAgger, in one process. Extra arguments go to hover-train
# (e.g. --set env.num_envs=64 --out runs/mine).
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup-libtorch.sh)"
cargo build --release --locked -p hover-train
exec target/release/hover-train --config configs/quickstart.toml --out runs/quickstart "$@"
