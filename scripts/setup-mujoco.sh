#!/usr/bin/env bash
# Installs MuJoCo's C library from the PyPI wheel mujoco==3.17.0 (the version mujoco-rs 7.0.0 binds) into
# a cache outside the clone, once. Prints the environment the `mujoco` cargo feature builds with
# (eval "$(scripts/setup-mujoco.sh)").
#
# The cached library's SONAME is set to its own absolute path (patchelf, from PyPI), so every binary
# linked against it records that path and runs without LD_LIBRARY_PATH or an rpath of its own.
set -euo pipefail

MUJOCO_VERSION=3.17.0
PATCHELF_VERSION=0.17.2.1
CACHE_ROOT="${HOVER_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/hover}"
TARGET="$CACHE_ROOT/mujoco-$MUJOCO_VERSION"
PYTHON="${PYTHON:-python3}"
LIBRARY="libmujoco.so.$MUJOCO_VERSION"

if [ ! -f "$TARGET/.complete" ]; then
  echo "installing mujoco==$MUJOCO_VERSION into $TARGET (one time)" >&2
  mkdir -p "$CACHE_ROOT"
  tmp="$TARGET.partial.$$"
  rm -rf "$tmp"
  "$PYTHON" -m pip install --quiet --no-cache-dir --disable-pip-version-check --no-deps \
    --target "$tmp/wheel" "mujoco==$MUJOCO_VERSION" "patchelf==$PATCHELF_VERSION" >&2
  mkdir -p "$tmp/lib"
  cp "$tmp/wheel/mujoco/$LIBRARY" "$tmp/lib/$LIBRARY"
  rm -rf "$TARGET"
  mv "$tmp" "$TARGET"
  "$TARGET/wheel/bin/patchelf" --set-soname "$TARGET/lib/$LIBRARY" "$TARGET/lib/$LIBRARY"
  ln -sf "$LIBRARY" "$TARGET/lib/libmujoco.so"
  rm -rf "$TARGET/wheel"
  touch "$TARGET/.complete"
fi

echo "export MUJOCO_DYNAMIC_LINK_DIR=\"$TARGET/lib\""
