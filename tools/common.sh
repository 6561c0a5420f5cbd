# Sourced by tools/demo.sh and tools/test.sh: installs missing Debian packages and builds build/.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="$(nproc 2>/dev/null || echo 2)"

# Everything prtbake builds, tests and fuzzes with, from Debian 12 packages (chromium: the viewer's tests,
# driven by puppeteer-core from npm; no browser is downloaded).
PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libembree-dev libtbb-dev libtinygltf-dev nlohmann-json3-dev libglm-dev libcli11-dev libgtest-dev
  libopenimageio-dev openimageio-tools libopencv-core-dev
  libdraco-dev libmeshoptimizer-dev libeigen3-dev
  clang libclang-rt-14-dev
  strace universal-ctags clang-format-14
  chromium fonts-dejavu-core python3-venv
)

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "== installing: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# Node.js and npm run the Khronos glTF-Validator in the tests (CTest installs the validator itself from npm).
install_node() {
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    echo "== installing: nodejs npm"
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends nodejs npm
  fi
}

# build DIR [cmake options...]: configure (once) and build with Ninja.
build() {
  local dir="$1"
  shift
  cmake -S "$ROOT" -B "$ROOT/$dir" -G Ninja "$@" > "$ROOT/$dir.configure.log" 2>&1 ||
    { cat "$ROOT/$dir.configure.log"; return 1; }
  cmake --build "$ROOT/$dir" --parallel "$JOBS"
}
