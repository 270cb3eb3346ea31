#!/usr/bin/env bash
# Data-parallel training over MPI: one rank per task, rank 0 runs `ngdf run RECIPE --only
# STAGE` (train, the default) and the other ranks compute their share of every batch. The
# recipe's stages.train.micro_batches must be at least the number of tasks; the weights are then
# the bytes of a one-process run. Submit after the dataset is built, e.g.
#   sbatch --ntasks=8 scripts/slurm/train.sbatch RECIPE
#   sbatch --ntasks=8 --dependency=afterok:MERGE_JOB scripts/slurm/train.sbatch RECIPE
# Arguments: RECIPE [STAGE] [extra ngdf run options...]
#SBATCH --job-name=ngdf-mpi-train
#SBATCH --ntasks=8
#SBATCH --cpus-per-task=8
#SBATCH --mem-per-cpu=4G
#SBATCH --time=12:00:00
#SBATCH --output=ngdf-mpi-train-%j.log
set -euo pipefail
recipe="$1" stage="${2:-train}"
shift $(( $# >= 2 ? 2 : 1 ))
ngdf="${NGDF:-ngdf}"
# Open MPI's mpirun reads the Slurm allocation (nodes, tasks) itself. MPIRUN may carry options
# ("mpirun --bind-to core"), so it is split into words on purpose.
# shellcheck disable=SC2086
exec ${MPIRUN:-mpirun} "$ngdf" run "$recipe" --only "$stage" --threads "${SLURM_CPUS_PER_TASK:-0}" "$@"
