#!/usr/bin/env bash
# tools/viewer/install.sh: installs the viewer's npm packages (three, puppeteer-core) into tools/viewer/node_modules
# from package-lock.json (npm ci), unless the installed ones already match the lock. No browser is downloaded:
# puppeteer-core drives Debian's chromium. Used by tools/view.sh and by CTest (the viewer tests' fixture).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
STAMP="$HERE/node_modules/.prtbake-lock"
if [ -f "$STAMP" ] && cmp -s "$STAMP" "$HERE/package-lock.json"; then exit 0; fi
for tool in node npm; do
  command -v "$tool" >/dev/null || { echo "tools/viewer/install.sh: '$tool' is not installed (apt-get install nodejs npm)" >&2; exit 1; }
done
# One installer at a time (parallel CTest runs).
for _ in $(seq 1 120); do mkdir "$HERE/.install-lock" 2>/dev/null && break; sleep 1; done
trap 'rmdir "$HERE/.install-lock" 2>/dev/null || true' EXIT
if [ -f "$STAMP" ] && cmp -s "$STAMP" "$HERE/package-lock.json"; then exit 0; fi
echo "== installing the viewer's npm packages (tools/viewer/package-lock.json)"
(cd "$HERE" && PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error) >&2 ||
  { echo "tools/viewer/install.sh: npm ci failed (is the npm registry reachable?)" >&2; exit 1; }
cp "$HERE/package-lock.json" "$STAMP"
