#!/usr/bin/env bash
# The test command: sets up libtorch, MuJoCo and the interop tests' Python packages (once each, cached
# outside the clone) and runs every test of the workspace with the MuJoCo engine built in (the simulator
# contracts run on both engines), then lists the tests that skipped and why.
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup-libtorch.sh)"
eval "$(scripts/setup-mujoco.sh)"
eval "$(scripts/setup-interop.sh)"
skipped="$(mktemp)"
trap 'rm -f "$skipped"' EXIT
status=0
HOVER_SKIPPED_TESTS="$skipped" cargo test --workspace --locked --features hover-actor/mujoco "$@" || status=$?
if [ -s "$skipped" ]; then
  echo "$(wc -l <"$skipped") test(s) skipped (see README, \"Checks that need more than CI has\"):"
  sed 's/^/  /' "$skipped"
else
  echo "no test skipped"
fi
exit "$status"
