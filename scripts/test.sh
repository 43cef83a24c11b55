#!/usr/bin/env bash
# The test command: sets up libtorch (once, cached outside the clone) and runs every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup-libtorch.sh)"
cargo test --workspace --locked "$@"
