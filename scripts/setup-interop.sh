#!/usr/bin/env bash
# Installs the interop tests' tools into a cache outside the clone, once per version of this script and
# of scripts/interop-requirements.txt: the pinned Python packages (PyPI), and Foxglove's published JSON
# schemas (the npm package @foxglove/schemas, checked against its SHA-256), one file per schema in
# foxglove-schemas/.
# Prints the environment the tests read (eval "$(scripts/setup-interop.sh)").
set -euo pipefail

HERE="$(cd "$(dirname "$0")" && pwd)"
REQUIREMENTS="$HERE/interop-requirements.txt"
FOXGLOVE_SCHEMAS_URL="https://registry.npmjs.org/@foxglove/schemas/-/schemas-2.1.0.tgz"
FOXGLOVE_SCHEMAS_SHA256="c6d2746e10bbb451a680307b6e5ec3b186de3263df2a41869a7757b3042fcbf0"
CACHE_ROOT="${HOVER_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/hover}"
PYTHON="${PYTHON:-python3}"
VERSION="$(cat "$REQUIREMENTS" "$HERE/setup-interop.sh" | sha256sum | cut -c1-12)"
TARGET="$CACHE_ROOT/interop-$VERSION"

if [ ! -f "$TARGET/.complete" ]; then
  echo "installing the interop test tools into $TARGET (one time)" >&2
  mkdir -p "$CACHE_ROOT"
  tmp="$TARGET.partial.$$"
  rm -rf "$tmp"
  "$PYTHON" -m pip install --quiet --no-cache-dir --disable-pip-version-check --root-user-action=ignore \
    --target "$tmp" -r "$REQUIREMENTS" >&2
  "$PYTHON" - "$FOXGLOVE_SCHEMAS_URL" "$FOXGLOVE_SCHEMAS_SHA256" "$tmp/foxglove-schemas" <<'PY'
import hashlib, io, json, os, re, sys, tarfile, urllib.request

url, sha256, out = sys.argv[1:4]
data = urllib.request.urlopen(url, timeout=120).read()
if hashlib.sha256(data).hexdigest() != sha256:
    sys.exit(f"{url}: SHA-256 {hashlib.sha256(data).hexdigest()} is not the pinned {sha256}")
with tarfile.open(fileobj=io.BytesIO(data)) as archive:
    source = archive.extractfile("package/dist/jsonschema/index.js").read().decode()
os.makedirs(out)
# The module is one `exports.Name = {JSON};` per schema.
for name, body in re.findall(r"^exports\.(\w+) = (\{.*?^\});$", source, re.M | re.S):
    schema = json.loads(body)
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        json.dump(schema, f, indent=1)
if not os.path.exists(os.path.join(out, "FrameTransforms.json")):
    sys.exit(f"{url}: no FrameTransforms schema found")
PY
  rm -rf "$TARGET"
  mv "$tmp" "$TARGET"
  touch "$TARGET/.complete"
fi

echo "export HOVER_INTEROP_PYTHONPATH=\"$TARGET\""
echo "export HOVER_INTEROP_PYTHON=\"$(command -v "$PYTHON")\""
