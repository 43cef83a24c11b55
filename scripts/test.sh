#!/usr/bin/env bash
# The test command: sets up libtorch and the interop tests' Python packages (once each, cached outside
# the clone) and runs every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup-libtorch.sh)"
eval "$(scripts/setup-interop.sh)"
cargo test --workspace --locked "$@"
