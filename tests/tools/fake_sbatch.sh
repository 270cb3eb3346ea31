#!/usr/bin/env bash
# A stand-in for Slurm's sbatch, for testing scripts/slurm/ on one machine: runs the batch script
# at once (array tasks in parallel, with SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT /
# SLURM_CPUS_PER_TASK set) and prints a job id as `sbatch --parsable` does. Because each
# submission finishes before the next, --dependency=afterok:ID holds by order; it still checks
# that ID names a job that succeeded. Logs go to $FAKE_SBATCH_DIR (default: the current folder).
set -uo pipefail
dir="${FAKE_SBATCH_DIR:-.}"
mkdir -p "$dir"
array="" dependency=""
while [[ $# -gt 0 && $1 == --* ]]; do
  case "$1" in
    --array=*) array="${1#--array=}" ;;
    --dependency=*) dependency="${1#--dependency=}" ;;
    --parsable) ;;
    *) echo "fake_sbatch: unsupported option $1" >&2; exit 2 ;;
  esac
  shift
done
script="$1"
shift
if [[ -n $dependency ]]; then
  id="${dependency#afterok:}"
  [[ -f "$dir/job_$id.ok" ]] || { echo "fake_sbatch: dependency $dependency not satisfied" >&2; exit 1; }
fi
job=$(( $(ls "$dir" | grep -c '^job_[0-9]*\.submitted$') + 1000 ))
touch "$dir/job_$job.submitted"
export SLURM_CPUS_PER_TASK=1 SLURM_JOB_ID=$job
status=0
if [[ -n $array ]]; then
  first="${array%-*}" last="${array#*-}"
  pids=()
  for ((task = first; task <= last; ++task)); do
    SLURM_ARRAY_TASK_ID=$task SLURM_ARRAY_TASK_COUNT=$((last - first + 1)) bash "$script" "$@" \
      >"$dir/job_${job}_$task.log" 2>&1 &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid" || status=1; done
else
  bash "$script" "$@" >"$dir/job_$job.log" 2>&1 || status=1
fi
[[ $status -eq 0 ]] && touch "$dir/job_$job.ok"
echo "$job"
