#!/usr/bin/env bash
# Runs clang-tidy (.clang-tidy) over every source file in BUILD_DIR's compile_commands.json,
# except those that passed before with the same inputs (scripts/tidy_cache.py; NGDF_TIDY_CACHE=off
# checks every file).
# Usage: scripts/tidy.sh [BUILD_DIR]   (a configured build; scripts/build.sh makes one)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="${1:-$root/build}"
command -v run-clang-tidy >/dev/null || "$root/scripts/install_deps.sh"
[[ -f "$build_dir/compile_commands.json" ]] || { echo "tidy: $build_dir/compile_commands.json is missing (run scripts/build.sh)" >&2; exit 2; }
cd "$root"
# The project's own sources, not the build's generated files.
log="$build_dir/tidy.log"
set +e
sources='^'"$root"'/(apps|core|distributed|field|geometry|io|models|perception|physics|pipeline|planner|rendering|robot|stages|trainer|viz|tests|bench|python)/'
if [[ ${NGDF_TIDY_CACHE:-} == off ]]; then
  pending="$sources"
else
  pending=$(python3 "$root/scripts/tidy_cache.py" pending "$root" "$build_dir" "$sources")
  if [[ -z $pending ]]; then
    echo "tidy: every file passed before with the same inputs"
    exit 0
  fi
fi
# The compile commands are GCC's: clang does not know some of its warning flags.
run-clang-tidy -quiet -p "$build_dir" -j "${NGDF_JOBS:-$(nproc)}" -extra-arg=-Wno-unknown-warning-option \
  "$pending" >"$log" 2>&1
status=$?
set -e
files=$(grep -c '^clang-tidy' "$log" || true)
if [[ $status -ne 0 ]]; then
  echo "tidy: findings in $files files (the whole log: $log):"
  sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -E -A3 'warning:|error:' | head -200
  exit 1
fi
if [[ $files -eq 0 ]]; then
  echo "tidy: the pattern matched no file of $build_dir/compile_commands.json" >&2
  exit 1
fi
[[ ${NGDF_TIDY_CACHE:-} == off ]] || python3 "$root/scripts/tidy_cache.py" passed "$root" "$build_dir" "$sources"
echo "tidy: $files files checked, no findings"
