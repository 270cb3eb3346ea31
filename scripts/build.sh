#!/usr/bin/env bash
# Configures and builds ngdf. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# Environment: NGDF_BUILD_TYPE (Release), NGDF_JOBS (all cores).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
shift || true
"$root/scripts/install_deps.sh"
cmake -S "$root" -B "$build_dir" -G Ninja \
  -DCMAKE_BUILD_TYPE="${NGDF_BUILD_TYPE:-Release}" "$@"
cmake --build "$build_dir" -j "${NGDF_JOBS:-$(nproc)}"
