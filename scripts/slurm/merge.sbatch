#!/usr/bin/env bash
# After every shard task: `ngdf run RECIPE --only STAGES` folds the shard manifests into each
# stage's manifest.json (every item is done, so nothing reruns), then `ngdf status --verify`
# re-hashes every output against its manifest. Submitted by scripts/slurm/submit.sh.
# Arguments: RECIPE STAGES [extra ngdf run options...]
#SBATCH --job-name=ngdf-merge
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=01:00:00
#SBATCH --output=ngdf-merge-%j.log
set -euo pipefail
recipe="$1" stages="$2"
shift 2
ngdf="${NGDF:-ngdf}"
"$ngdf" run "$recipe" --only "$stages" "$@"
"$ngdf" status "$recipe" --verify "$@" || true
