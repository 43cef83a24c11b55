#!/usr/bin/env bash
# Installs libtorch from the PyPI wheel torch==2.15.0 into a cache outside the clone, once.
# Prints the environment the build needs (eval "$(scripts/setup-libtorch.sh)").
set -euo pipefail

TORCH_VERSION=2.15.0
CACHE_ROOT="${HOVER_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/hover}"
TARGET="$CACHE_ROOT/torch-$TORCH_VERSION"
PYTHON="${PYTHON:-python3}"

if [ ! -f "$TARGET/.complete" ]; then
  echo "installing torch==$TORCH_VERSION into $TARGET (one time)" >&2
  mkdir -p "$CACHE_ROOT"
  tmp="$TARGET.partial.$$"
  rm -rf "$tmp"
  "$PYTHON" -m pip install --quiet --no-cache-dir --disable-pip-version-check \
    --target "$tmp" "torch==$TORCH_VERSION" >&2
  rm -rf "$TARGET"
  mv "$tmp" "$TARGET"
  touch "$TARGET/.complete"
fi

echo "export LIBTORCH_USE_PYTORCH=1"
echo "export PYTHONPATH=\"$TARGET\${PYTHONPATH:+:\$PYTHONPATH}\""
echo "export HOVER_TORCH_LIB=\"$TARGET/torch/lib\""
