#!/usr/bin/env bash
# Installs every Debian 12 package that cad2sg's build, tests and benchmarks need.
# Idempotent and non-interactive: packages already present are not reinstalled, and
# `apt-get update` runs only when something is missing. Run as root (or with sudo).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  # OpenCASCADE 7.6 (+ TBB: its CMake config names libtbb.so, see DEPENDENCIES.md trap 1)
  libocct-data-exchange-dev libocct-modeling-data-dev libocct-modeling-algorithms-dev
  libocct-ocaf-dev libocct-visualization-dev libocct-foundation-dev libtbb-dev
  # mesh processing, glTF, Draco
  libopenmesh-dev libdraco-dev libeigen3-dev libtinygltf-dev libstb-dev
  libtinyobjloader-dev libfast-float-dev
  # rendering: GL loader, EGL + Mesa llvmpipe for headless, GLFW for windows
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libgl1-mesa-dri libgl-dev
  # the Dear ImGui panel of `cad2sg view` (optional at build time)
  libimgui-dev
  xvfb xauth
  # CLI and utilities
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3
  # packaging (CPack DEB: dpkg-shlibdeps derives Depends) and the Python module
  dpkg-dev pybind11-dev python3-dev
  # `cad2sg study`: the plots (scripts/study_plots.py) and the report's headless-browser test
  python3-matplotlib chromium
  clang libclang-rt-14-dev clang-format
  # stock baselines for the benchmarks
  occt-draw libocct-draw-dev assimp-utils libassimp-dev
  # the batch's Slurm test: a single-node cluster started by the test (tests/scripts/slurm_check.py)
  slurm-wlm munge
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

# Node.js and npm (for the glTF validator) come from Debian unless the machine already
# has them from elsewhere: Debian's npm conflicts with other Node.js builds.
if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(nodejs npm); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${#missing[@]} missing package(s): ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all Debian packages present"
fi

# The Khronos glTF validator (npm) used by the end-to-end tests, installed into the
# project's tools/ folder (ignored by git) so that no global npm state is touched.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -x "$here/tools/node_modules/.bin/gltf-validator" ] && [ ! -f "$here/tools/node_modules/gltf-validator/package.json" ]; then
  echo "setup: installing gltf-validator from npm into tools/"
  mkdir -p "$here/tools"
  (cd "$here/tools" && { [ -f package.json ] || echo '{"name":"cad2sg-tools","private":true}' > package.json; } \
     && npm install --silent --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 >/dev/null) \
    || echo "setup: warning: gltf-validator could not be installed; validator tests will fail"
fi
echo "setup: done"
