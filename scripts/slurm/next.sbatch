#!/usr/bin/env bash
# The stages after a sharded build, in one job (training wants one node): `ngdf run RECIPE
# --from STAGE`. Submitted by scripts/slurm/submit.sh after the merge.
# Arguments: RECIPE STAGE [extra ngdf run options...]
#SBATCH --job-name=ngdf-train
#SBATCH --cpus-per-task=32
#SBATCH --mem=64G
#SBATCH --time=12:00:00
#SBATCH --output=ngdf-train-%j.log
set -euo pipefail
recipe="$1" stage="$2"
shift 2
ngdf="${NGDF:-ngdf}"
exec "$ngdf" run "$recipe" --from "$stage" --threads "${SLURM_CPUS_PER_TASK:-0}" "$@"
