#!/usr/bin/env bash
# Submits a sharded ngdf build to Slurm: a job array of N shard tasks over the dataset stages,
# a merge job that starts when every task succeeded, and (with --then STAGE) one job that runs
# STAGE and everything after it once the merge succeeded.
# Usage: scripts/slurm/submit.sh RECIPE N [--stages S1,S2,...] [--then STAGE] [-- extra ngdf run options]
#   default stages: ingest,sample_grasps,relabel,filter,render,queries
#   e.g. scripts/slurm/submit.sh recipes/acronym.yaml 64 --then occupancy
# The workdir must be on a file system every node sees, with working flock(2) (NFS v4 does;
# Lustre needs its `flock` mount option). Put `ngdf` on PATH or set NGDF=/path/to/ngdf; the
# #SBATCH lines in scripts/slurm/*.sbatch set the resources (override with SBATCH_* variables
# or edit them). SBATCH=echo prints the commands instead of submitting.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
usage="usage: scripts/slurm/submit.sh RECIPE N [--stages S1,S2,...] [--then STAGE] [-- ngdf run options]"
recipe="${1:?$usage}"
shards="${2:?$usage}"
shift 2
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: N must be a positive integer, got '$shards'" >&2; exit 2; }
stages="ingest,sample_grasps,relabel,filter,render,queries"
then_stage=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --stages) stages="${2:?--stages needs a list}"; shift 2 ;;
    --then) then_stage="${2:?--then needs a stage}"; shift 2 ;;
    --) shift; break ;;
    *) echo "submit.sh: unknown option '$1'; $usage" >&2; exit 2 ;;
  esac
done
sbatch="${SBATCH:-sbatch}"
recipe="$(realpath "$recipe")"
array=$($sbatch --parsable --array="0-$((shards - 1))" "$here/shard.sbatch" "$recipe" "$stages" "$@")
echo "shards: job $array (array 0-$((shards - 1)))"
merge=$($sbatch --parsable --dependency="afterok:${array%%;*}" "$here/merge.sbatch" "$recipe" "$stages" "$@")
echo "merge: job $merge (after $array)"
if [[ -n $then_stage ]]; then
  next=$($sbatch --parsable --dependency="afterok:${merge%%;*}" "$here/next.sbatch" "$recipe" "$then_stage" "$@")
  echo "from $then_stage: job $next (after $merge)"
fi
