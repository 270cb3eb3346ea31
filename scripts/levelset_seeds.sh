#!/usr/bin/env bash
# The level-set evaluation of one trained workdir at several seeds (other start poses and clouds).
# Usage: scripts/levelset_seeds.sh RECIPE WORKDIR "SEEDS" [--model M.h5 ...] [--set k=v ...]
#   e.g. scripts/levelset_seeds.sh recipes/perobj/mug.yaml work/acronym_perobj_mug_robust "0 1 2" \
#          --set stages.filter.robust_offsets=8 --set stages.filter.robust_min_held=0.875 \
#          --set stages.levelset.clearance_weight=100
# Pass the same --set keys as the run that made WORKDIR, or the recipe will not match its stages.
# --model (repeatable, before the --set keys) descends those exported fields, as their mean when
# there are several, in place of WORKDIR's exported fields (export/ngdf_model.h5 and, for a
# train stage with ensemble: N, its members export/ngdf_model_member_<k>.h5); WORKDIR then only
# needs the queries and clouds they were trained on.
# Keeps each seed's table as WORKDIR/levelset/table_seed<S>.md and prints the rows and the total.
set -euo pipefail
[[ $# -ge 3 ]] || { echo "usage: $0 RECIPE WORKDIR \"SEEDS\" [--model M.h5 ...] [--set k=v ...]" >&2; exit 2; }
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
recipe="$1"; workdir="$2"; seeds="$3"; shift 3
ngdf="${NGDF:-$root/build/apps/ngdf}"
models=()
while [[ $# -ge 2 && "$1" == --model ]]; do models+=("$2"); shift 2; done
if [[ ${#models[@]} -eq 0 ]]; then
  models=("$workdir/export/ngdf_model.h5")
  while IFS= read -r member; do models+=("$member"); done < <(ls "$workdir"/export/ngdf_model_member_*.h5 2>/dev/null | sort -V)
fi
for model in "${models[@]}"; do
  [[ -f "$model" ]] || { echo "$0: $model not found: run the recipe into its workdir first" >&2; exit 1; }
done
held=0; total=0
for seed in $seeds; do
  "$ngdf" levelset "${models[@]}" "$recipe" --workdir "$workdir" --seed "$seed" "$@" --log-level warning >/dev/null
  table="$workdir/levelset/table.md"
  cp "$table" "$workdir/levelset/table_seed${seed}.md"
  # The object rows: every table row but the header and the separator (object ids of any case).
  rows='/^\| / && !/^\| object \|/ && !/^\|---/'
  awk "$rows" "$table" | sed "s/^/seed $seed: /"
  # the success cell (7th field, after "trained on") reads "K/N = x.xxx"
  read -r k n < <(awk -F'|' "$rows"' { split($7, s, "[/ ]+"); k += s[2]; n += s[3] } END { print k + 0, n + 0 }' "$table")
  held=$((held + k)); total=$((total + n))
done
awk -v h="$held" -v t="$total" 'BEGIN { printf "all seeds: %d/%d = %.3f\n", h, t, (t ? h / t : 0) }'
