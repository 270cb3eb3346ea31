#!/usr/bin/env bash
# Formats every C++ file of the tree with .clang-format (clang-format from scripts/deps.txt).
# Usage: scripts/format.sh           rewrite files in place
#        scripts/format.sh --check   list unformatted files and exit 1 if there are any
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
command -v clang-format >/dev/null || "$root/scripts/install_deps.sh"
mapfile -t files < <(git ls-files '*.cc' '*.h' '*.cpp')
if [[ "${1:-}" == "--check" ]]; then
  bad=()
  for f in "${files[@]}"; do
    clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
  if ((${#bad[@]})); then
    echo "format: ${#bad[@]} file(s) differ from .clang-format (run scripts/format.sh):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format: ${#files[@]} files formatted"
else
  clang-format -i "${files[@]}"
fi
