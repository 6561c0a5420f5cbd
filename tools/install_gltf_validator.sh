#!/usr/bin/env bash
# Installs the Khronos glTF-Validator (npm package gltf-validator, pinned) into DIR/node_modules, unless it is
# already there. Run by CTest as the setup fixture of the baked-glTF tests (tests/CMakeLists.txt), so a fresh
# build tree gets it on its first test run. Fails loudly (non-zero exit) if node/npm are missing or the npm
# registry cannot be reached: the validation tests then fail instead of being skipped.
set -euo pipefail
VERSION="2.0.0-dev.3.10"
DIR="${1:?usage: install_gltf_validator.sh DIR}"
PKG="$DIR/node_modules/gltf-validator/package.json"
if [ -f "$PKG" ] && grep -q "\"version\": \"$VERSION\"" "$PKG"; then
  exit 0
fi
for tool in node npm; do
  command -v "$tool" >/dev/null || { echo "install_gltf_validator.sh: '$tool' is not installed (apt-get install nodejs npm)" >&2; exit 1; }
done
mkdir -p "$DIR"
# A lock directory: parallel test runs must not install into the same folder at once.
for _ in $(seq 1 120); do mkdir "$DIR/.lock" 2>/dev/null && break; sleep 1; done
trap 'rmdir "$DIR/.lock" 2>/dev/null || true' EXIT
if [ -f "$PKG" ] && grep -q "\"version\": \"$VERSION\"" "$PKG"; then
  exit 0
fi
echo "== installing gltf-validator@$VERSION into $DIR"
if ! npm install --prefix "$DIR" --no-audit --no-fund --no-save --loglevel=error "gltf-validator@$VERSION" >&2; then
  echo "install_gltf_validator.sh: npm install gltf-validator@$VERSION failed (is the npm registry reachable?)" >&2
  exit 1
fi
[ -f "$PKG" ] || { echo "install_gltf_validator.sh: $PKG missing after npm install" >&2; exit 1; }
