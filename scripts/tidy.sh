#!/usr/bin/env bash
# Runs clang-tidy (.clang-tidy) over every source file in BUILD_DIR's compile_commands.json.
# Usage: scripts/tidy.sh [BUILD_DIR]   (a configured build; scripts/build.sh makes one)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
command -v run-clang-tidy >/dev/null || "$root/scripts/install_deps.sh"
[[ -f "$build_dir/compile_commands.json" ]] || { echo "tidy: $build_dir/compile_commands.json is missing (run scripts/build.sh)" >&2; exit 2; }
cd "$root"
# The project's own sources, not the build's generated files.
run-clang-tidy -quiet -p "$build_dir" -j "${NGDF_JOBS:-$(nproc)}" \
  '^'"$root"'/(apps|core|field|models|physics|pipeline|planner|stages|trainer|viz|tests|bench|python)/' 2>&1 |
  grep -v '^[0-9]* warnings* generated' | tee "$build_dir/tidy.log"
# run-clang-tidy exits non-zero on a finding (WarningsAsErrors).
test "${PIPESTATUS[0]}" -eq 0
