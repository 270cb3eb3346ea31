#!/usr/bin/env bash
# Table II over several plan workdirs (one object each, recipes/table2/latent_fit_<kind>.yaml): every row of
# their plan/table.csv, then one overall row per planner (successes and failures summed).
# Usage: scripts/plan_table.sh WORKDIR [WORKDIR...]   e.g. scripts/plan_table.sh work/plan_{bottle,bowl,mug}
set -euo pipefail
[[ $# -ge 1 ]] || { echo "usage: $0 WORKDIR [WORKDIR...]" >&2; exit 2; }
for w in "$@"; do
  [[ -f "$w/plan/table.csv" ]] || { echo "$0: $w/plan/table.csv is missing (run the plan recipe first)" >&2; exit 1; }
done
echo "| object | planner | success | failures: ik / collision / closing / lift / not converged | execution success, every plan executed | final grasp passes the shake test |"
echo "|---|---|---|---|---|---|"
# Columns are found by name in each table's header: tables of plan schema 1 (before the planner
# judged its own plans) have no not_converged or executed_successes column, and show "-" there.
awk -F, 'FNR == 1 { delete col; for (i = 1; i <= NF; ++i) col[$i] = i; next }
  $1 == "all" { next }
  { nc = ("not_converged" in col) ? $(col["not_converged"]) : "-"
    ex = ("executed_successes" in col) ? $(col["executed_successes"]) : "-"
    printf "| %s | %s%s | %d/%d = %.3f | %d / %d / %d / %d / %s | %s/%d | %d/%d |\n", substr($1, 1, index($1, "_") + 4), $2,
           ($(col["pose_known"]) == 1 ? " (pose known)" : ""), $(col["successes"]), $(col["trials"]),
           $(col["execution_success"]), $(col["ik"]), $(col["collision"]), $(col["closing"]), $(col["lift"]), nc, ex,
           $(col["trials"]), $(col["shake_test_successes"]), $(col["trials"])
    p = $2; n[p] += $(col["trials"]); k[p] += $(col["successes"]); ik[p] += $(col["ik"]); c[p] += $(col["collision"])
    cl[p] += $(col["closing"]); l[p] += $(col["lift"]); nco[p] += (nc == "-" ? 0 : nc); exs[p] += (ex == "-" ? 0 : ex)
    sh[p] += $(col["shake_test_successes"])
    if (!(p in seen)) { seen[p] = 1; order[++m] = p } }
  END { for (i = 1; i <= m; ++i) { p = order[i]
          printf "| all | %s | %d/%d = %.3f | %d / %d / %d / %d / %d | %d/%d | %d/%d |\n", p, k[p], n[p], k[p] / n[p], ik[p], c[p], cl[p], l[p], nco[p], exs[p], n[p], sh[p], n[p] } }' \
  $(for w in "$@"; do echo "$w/plan/table.csv"; done)
