#!/usr/bin/env bash
# One array task of a sharded dataset build: `ngdf run RECIPE --shard K/N --only STAGES` with
# K = SLURM_ARRAY_TASK_ID and N = SLURM_ARRAY_TASK_COUNT. Submitted by scripts/slurm/submit.sh.
# Arguments: RECIPE STAGES [extra ngdf run options...]
#SBATCH --job-name=ngdf-shard
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --time=04:00:00
#SBATCH --output=ngdf-shard-%A_%a.log
set -euo pipefail
recipe="$1" stages="$2"
shift 2
ngdf="${NGDF:-ngdf}"
exec "$ngdf" run "$recipe" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --only "$stages" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" "$@"
