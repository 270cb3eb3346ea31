#!/usr/bin/env bash
# The one test command: installs missing packages, builds with tests and runs them all.
# Usage: scripts/test.sh [BUILD_DIR] [extra cmake args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
shift || true
"$root/scripts/build.sh" "$build_dir" -DNGDF_BUILD_TESTS=ON "$@"
cd "$build_dir"
ctest --output-on-failure -j "${NGDF_JOBS:-$(nproc)}" --timeout 900
