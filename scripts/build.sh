#!/usr/bin/env bash
# Configures and builds ngdf. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# Environment: NGDF_BUILD_TYPE (Release), NGDF_JOBS (all cores), NGDF_CCACHE (1: compile through
# ccache, keyed on paths relative to the checkout, so a fresh clone reuses an earlier clone's
# objects; 0: plain).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
shift || true
"$root/scripts/install_deps.sh"
launcher=$("$root/scripts/ccache_launcher.sh" "$root")
cmake -S "$root" -B "$build_dir" -G Ninja \
  -DCMAKE_BUILD_TYPE="${NGDF_BUILD_TYPE:-Release}" \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher" "$@"
cmake --build "$build_dir" -j "${NGDF_JOBS:-$(nproc)}"
