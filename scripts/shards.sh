#!/usr/bin/env bash
# Runs one recipe as N shard processes at once on this machine, then the merging run: the local
# twin of scripts/slurm/submit.sh. Each shard is `ngdf run RECIPE --shard K/N ARGS...` (the
# objects whose id hashes to K modulo N, in every stage); the last run is `ngdf run RECIPE
# ARGS...`, which folds the shard manifests into each stage's manifest.json and finds every
# selected stage fresh. The shards share the workspace lock; each writes only its own items.
# Usage: scripts/shards.sh RECIPE N [ngdf run options...]
#   e.g. scripts/shards.sh recipes/acronym.yaml 4 --only ingest,sample_grasps,relabel,filter,render,queries --threads 1
# Environment: NGDF (the ngdf binary; default build/apps/ngdf), NGDF_SHARD_LOGS (folder for the
# shards' logs; default the current folder).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
recipe="${1:?usage: scripts/shards.sh RECIPE N [ngdf run options...]}"
shards="${2:?usage: scripts/shards.sh RECIPE N [ngdf run options...]}"
shift 2
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "shards.sh: N must be a positive integer, got '$shards'" >&2; exit 2; }
ngdf="${NGDF:-$root/build/apps/ngdf}"
[[ -x $ngdf ]] || { echo "shards.sh: $ngdf is not built (scripts/build.sh, or set NGDF)" >&2; exit 2; }
logs="${NGDF_SHARD_LOGS:-.}"
mkdir -p "$logs"
pids=()
for ((k = 0; k < shards; ++k)); do
  "$ngdf" run "$recipe" --shard "$k/$shards" "$@" >"$logs/shard_$k.log" 2>&1 &
  pids+=($!)
done
failed=0
for ((k = 0; k < shards; ++k)); do
  if wait "${pids[$k]}"; then
    echo "shard $k/$shards: done ($logs/shard_$k.log)"
  else
    rc=$?
    echo "shard $k/$shards: exit $rc ($logs/shard_$k.log); rerun it alone with: $ngdf run $recipe --shard $k/$shards $*"
    failed=1
  fi
done
[[ $failed -eq 0 ]] || exit 1
echo "merging: $ngdf run $recipe $*"
"$ngdf" run "$recipe" "$@"
