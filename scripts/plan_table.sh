#!/usr/bin/env bash
# Table II over several plan workdirs (one object each, recipes/plan_<kind>.yaml): every row of
# their plan/table.csv, then one overall row per planner (successes and failures summed).
# Usage: scripts/plan_table.sh WORKDIR [WORKDIR...]   e.g. scripts/plan_table.sh work/plan_{bottle,bowl,mug}
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: $0 WORKDIR [WORKDIR...]" >&2; exit 2; }
for w in "$@"; do
  [[ -f "$w/plan/table.csv" ]] || { echo "$0: $w/plan/table.csv is missing (run the plan recipe first)" >&2; exit 1; }
done
echo "| object | planner | execution success | failures: ik / collision / closing / lift | final grasp passes the shake test |"
echo "|---|---|---|---|---|"
# columns: object,planner,pose_known,trials,successes,execution_success,ik,collision,closing,lift,shake_test_successes,field_distance_m
awk -F, 'FNR == 1 { next }
  $1 == "all" { next }
  { printf "| %s | %s%s | %d/%d = %.3f | %d / %d / %d / %d | %d/%d |\n", substr($1, 1, index($1, "_") + 4), $2,
           ($3 == 1 ? " (pose known)" : ""), $5, $4, $6, $7, $8, $9, $10, $11, $4
    n[$2] += $4; k[$2] += $5; ik[$2] += $7; c[$2] += $8; cl[$2] += $9; l[$2] += $10; sh[$2] += $11
    if (!($2 in seen)) { seen[$2] = 1; order[++m] = $2 } }
  END { for (i = 1; i <= m; ++i) { p = order[i]
          printf "| all | %s | %d/%d = %.3f | %d / %d / %d / %d | %d/%d |\n", p, k[p], n[p], k[p] / n[p], ik[p], c[p], cl[p], l[p], sh[p], n[p] } }' \
  $(for w in "$@"; do echo "$w/plan/table.csv"; done)
