#!/usr/bin/env bash
# Installs the reference simulator of the benchmarks (PyPI mujoco) into a virtual environment in the
# cache, once. Prints the Python interpreter to use (the sim_bench example finds it on its own).
set -euo pipefail

MUJOCO_VERSION=3.3.7
CACHE_ROOT="${HOVER_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/hover}"
VENV="$CACHE_ROOT/bench-venv"
PYTHON="${PYTHON:-python3}"

if [ ! -f "$VENV/.complete-mujoco-$MUJOCO_VERSION" ]; then
  echo "installing mujoco==$MUJOCO_VERSION into $VENV (one time)" >&2
  mkdir -p "$CACHE_ROOT"
  rm -rf "$VENV"
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --no-cache-dir --disable-pip-version-check \
    "mujoco==$MUJOCO_VERSION" >&2
  touch "$VENV/.complete-mujoco-$MUJOCO_VERSION"
fi

echo "$VENV/bin/python"
