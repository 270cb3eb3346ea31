#!/usr/bin/env bash
# The shake test's 5,000-grasp subset against FleX: every third ACRONYM object of the shared set
# (sorted by file name), its first 200 grasps, through build/bench/shake_bench with the given
# key=value settings; one dump line per grasp is appended to DUMP (scripts/shake_dump_table.py
# turns dumps into the P(success | FleX success) / P(success | FleX failure) table).
#   scripts/shake_subset.sh DUMP [key=value ...]     e.g. scripts/shake_subset.sh /tmp/arm.txt arm=1
set -euo pipefail
if [[ $# -lt 1 ]]; then
  sed -n '2,6p' "$0"
  exit 2
fi
dump=$1
shift
here=$(cd "$(dirname "$0")/.." && pwd)
root=${NGDF_ACRONYM_ROOT:-$here/../shared/data/acronym}
bench=$here/build/bench/shake_bench
[[ -x $bench ]] || { echo "shake_subset: $bench is missing; build with benchmarks on (scripts/build.sh)" >&2; exit 1; }
[[ -d $root/grasps ]] || { echo "shake_subset: no ACRONYM grasps under $root (set NGDF_ACRONYM_ROOT)" >&2; exit 1; }
: >"$dump"
i=0
for file in $(ls "$root/grasps" | sort); do
  if (( i % 3 == 0 )); then
    "$bench" "$root" 200 "${file%.h5}" threads="${NGDF_THREADS:-2}" dump="$dump" "$@" | grep -E "P\(bullet|grasp tests/s"
  fi
  i=$((i + 1))
done
/usr/bin/python3 "$here/scripts/shake_dump_table.py" "$dump"
