#!/usr/bin/env bash
# Table I: runs the per-object recipes (Bottle, Bowl, Mug) with and without the contact filter
# and gathers their level-set tables into one. Usage: scripts/levelset_table.sh [OUT.md] [--set k=v ...]
# Each run keeps its own workdir (work/acronym_perobj_<kind>[_nofilter]), so a rerun resumes.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/work/levelset_table.md}"
shift || true
ngdf="${NGDF:-$root/build/apps/ngdf}"  # NGDF=path: another binary (e.g. a copy while rebuilding)
[[ -x "$ngdf" ]] || "$root/scripts/build.sh" "$root/build"
{
  echo "| object | filter | trained on | samples | predicted distance (m) | train-set error (m), mean +- std | grasp success | failures: collision / closing / linear / rotational / linear2 |"
  echo "|---|---|---|---|---|---|---|---|"
} > "$out.tmp"
for filter in filter relabel; do
  for kind in bottle bowl mug; do
    workdir="$root/work/acronym_perobj_${kind}"
    [[ "$filter" == relabel ]] && workdir="${workdir}_nofilter"
    "$ngdf" run "$root/recipes/perobj/${kind}.yaml" --workdir "$workdir" \
      --set stages.queries.positives="$filter" "$@"
    label=$([[ "$filter" == filter ]] && echo "with" || echo "without")
    grep '^| [A-Z]' "$workdir/levelset/table.md" | sed "s/^| \([^|]*\) |/| \1 | $label |/" >> "$out.tmp"
  done
done
mv "$out.tmp" "$out"
cat "$out"
