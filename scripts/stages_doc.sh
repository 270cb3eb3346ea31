#!/usr/bin/env bash
# Writes docs/stages.md, the stages reference, from `ngdf stages` (the options' Visit lists are
# the one source of every option's name, default and meaning). With --check, exits 1 when
# docs/stages.md differs from what this build would write (a ctest test runs that).
# Usage: scripts/stages_doc.sh [--check] [NGDF_BINARY]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
check=0
if [[ "${1:-}" == "--check" ]]; then check=1; shift; fi
ngdf="${1:-$root/build/apps/ngdf}"
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
{
  echo "# Stages reference"
  echo
  echo "Every stage this build registers, in pipeline order, with each option's default and meaning, as"
  echo "\`ngdf stages\` prints them (written by \`scripts/stages_doc.sh\`; a test fails when this page and"
  echo "the build disagree). A recipe sets an option as \`stages.<stage>.<option>\`; the ingest stage's"
  echo "sources are the recipe's \`objects:\` section (\`docs/formats.md\`, README)."
  echo
  echo '```'
  "$ngdf" stages
  echo '```'
} > "$out"
if ((check)); then
  if ! diff -u "$root/docs/stages.md" "$out"; then
    echo "docs/stages.md is out of date: run scripts/stages_doc.sh"
    exit 1
  fi
  echo "1 passed, 0 failed"
else
  cp "$out" "$root/docs/stages.md"
fi
