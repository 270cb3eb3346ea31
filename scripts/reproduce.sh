#!/usr/bin/env bash
# One command per headline of docs/results.md: runs every recipe and seed the headline needs
# (each run resumes what is done), then prints the headline's table with the published number,
# this run's number and the spread to expect between seeds side by side.
# Usage: scripts/reproduce.sh table1|table2|category|capture|encoder|bench [--quick] [--threads N] [--base DIR]
#   --base DIR   workdirs go to DIR/<workdir name> (default: the recipes' own work/<workdir name>)
#   --quick      the demo recipe's procedural objects instead of the shared data: minutes, and
#                only the plumbing is checked (every row printed), not the published numbers
# Wall time on 2 cores, from the recipes' logged runs (2026-12): table1 about 2.5 h; table2 about
# 3 h more once table1's fields exist; category about 3.5 h; capture about 1 h; encoder (the shipped
# encoder judged on fresh renders) about 15 min; bench about 10 min.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
ngdf="${NGDF:-$root/build/apps/ngdf}"
what="${1:?usage: scripts/reproduce.sh table1|table2|category|capture|encoder|bench [--quick] [--threads N] [--base DIR]}"
shift
quick=0 threads=0 base=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1; shift ;;
    --threads) threads="${2:?--threads needs a number}"; shift 2 ;;
    --base) base="${2:?--base needs a folder}"; shift 2 ;;
    *) echo "reproduce.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ -x "$ngdf" ]] || { echo "reproduce.sh: $ngdf is missing: build first (scripts/build.sh)" >&2; exit 1; }

# The workdir of a recipe, as `ngdf status` resolves it: its own, or under --base DIR with its
# folder name (--workdir-root, which moves an `upstream:` recipe's workdir the same way).
root_flag=()
[[ -n $base ]] && root_flag=(--workdir-root "$base")
workdir_of() {
  { "$ngdf" status "$1" "${root_flag[@]}" 2>/dev/null || true; } | awk '$1 == "workdir" { print $2; exit }'
}
run() {  # run RECIPE [ngdf run options...]: the recipe into its workdir, quietly
  local recipe="$1"; shift
  echo "== ngdf run $recipe ${root_flag[*]} $*" >&2
  "$ngdf" run "$recipe" "${root_flag[@]}" --threads "$threads" --log-level warning "$@" >&2
}
# "K/N" of the level-set seeds (scripts/levelset_seeds.sh's last line) and the per-seed counts.
levelset_counts() {  # RECIPE WORKDIR "SEEDS" [levelset options]
  local out
  out=$(NGDF="$ngdf" scripts/levelset_seeds.sh "$@")
  echo "$out" >&2
  local per_seed; per_seed=$(echo "$out" | awk -F'|' '/^seed/ { split($7, s, "[/ ]+"); k[$1] += s[2] } END { for (x in k) print x, k[x] }' | sort -k2n | awk '{ printf "%s%s", sep, $3; sep = "/" }')
  echo "$(echo "$out" | tail -n 1 | awk '{ print $3 }') ($per_seed)"
}
rate() { awk -v f="$1" 'BEGIN { split(f, s, "/"); printf "%.3f", (s[2] ? s[1] / s[2] : 0) }'; }

table1() {
  echo "| object | published (seeds 0-4) | this run (seeds 0-4) | expected spread | paper |"
  echo "|---|---|---|---|---|"
  local kinds=(bottle bowl mug) published=(0.956 0.944 0.984) paper=(0.88 0.76 0.86) i
  for i in 0 1 2; do
    local recipe="recipes/table1/${kinds[$i]}.yaml"
    run "$recipe"
    local counts; counts=$(levelset_counts "$recipe" "$(workdir_of "$recipe")" "0 1 2 3 4")
    echo "| ${kinds[$i]} | ${published[$i]} | $(rate "${counts%% *}") = $counts | +-0.014 (standard error of 250 descents near 0.95; a seed moves 1-2 of 50) | ${paper[$i]} |"
  done
}

# Table II: the plan stage of each plan_revolution recipe at orientation seeds 0-3, every
# seed's plan/table.csv kept as plan/table_seed<S>.csv (a seed already kept is not rerun).
table2() {
  local kind seed csvs=()
  for kind in bottle bowl mug; do
    run "recipes/table1/$kind.yaml"
    local recipe="recipes/table2/$kind.yaml" w; w=$(workdir_of "$recipe")
    for seed in 0 1 2 3; do
      if [[ ! -f "$w/plan/table_seed$seed.csv" ]]; then
        run "$recipe" --set "stages.plan.seed=$seed"
        cp "$w/plan/table.csv" "$w/plan/table_seed$seed.csv"
      fi
      csvs+=("$w/plan/table_seed$seed.csv")
    done
  done
  summarize_plans "${csvs[@]}"
}
# One row per planner over the given plan/table.csv files: the planner's success (its own
# checks and the execution) and the execution-only count the published numbers use.
summarize_plans() {
  echo "| planner | published (execution only, 360 trials) | this run: execution only | this run: the planner's checks too | expected spread | paper |"
  echo "|---|---|---|---|---|---|"
  awk -F, -v quick="$quick" 'FNR == 1 { delete col; for (i = 1; i <= NF; ++i) col[$i] = i; next }
    $1 == "all" { next }
    { p = $2; n[p] += $(col["trials"]); k[p] += $(col["successes"])
      e[p] += ("executed_successes" in col) ? $(col["executed_successes"]) : $(col["successes"])
      if (!(p in seen)) { seen[p] = 1; order[++m] = p } }
    END { pub["ngdf"] = "0.819"; pub["ngdf_known_axes"] = "0.856"; pub["o1"] = "0.950"; pub["no_adam"] = "0.178"
          pub["no_initial_ik"] = "0.861"; paper["ngdf"] = "0.61"; paper["o1"] = "0.96"
          if (quick) { delete pub; delete paper }  # the demo objects are not the published ones
          for (i = 1; i <= m; ++i) { p = order[i]
            printf "| %s | %s | %d/%d = %.3f | %d/%d = %.3f | +-0.02 per 90-trial seed | %s |\n", p,
                   (p in pub) ? pub[p] : "-", e[p], n[p], e[p] / n[p], k[p], n[p], k[p] / n[p], (p in paper) ? paper[p] : "-" } }' "$@"
}

category() {
  echo "| category field | held-out object | published (seeds 0-2) | this run (seeds 0-2) | goal |"
  echo "|---|---|---|---|---|"
  local recipes=(recipes/category/bottle_ensemble.yaml recipes/category/bowl_ensemble.yaml recipes/category/mug_canonical.yaml)
  local objects=(Bottle_10d3 Bowl_1be9 Mug_d309) published=(0.907 0.960 0.520) i
  for i in 0 1 2; do
    run "${recipes[$i]}"
    local counts; counts=$(levelset_counts "${recipes[$i]}" "$(workdir_of "${recipes[$i]}")" "0 1 2" --objects "${objects[$i]}")
    echo "| $(r="${recipes[$i]#recipes/}"; echo "${r%.yaml}") | ${objects[$i]} | ${published[$i]} | $(rate "${counts%% *}") = $counts | 0.85 |"
  done
  # The mug field on the shipped encoder's latent and frame (no object axes), on the 4 held-out
  # mugs whose mesh no training mug shares.
  local recipe=recipes/category/mug_frame_head.yaml
  local mugs=Mug_1ea9ea99ac8ed233bf355ac8109b9988_0.00016407252808445613,Mug_b7841572364fd9ce1249ffc39a0c3c0b_0.0003944227048461527,Mug_cf777e14ca2c7a19b4aad3cc5ce7ee8_0.0014629281758254072,Mug_d0a3fdd33c7e1eb040bc4e38b9ba163e_0.000838958303236852
  run "$recipe"
  local counts; counts=$(levelset_counts "$recipe" "$(workdir_of "$recipe")" "0 1 2" --objects "$mugs")
  echo "| category/mug_frame_head (the cloud alone) | 4 held-out mugs | 0.692 | $(rate "${counts%% *}") = $counts | 0.85 |"
}

capture() {
  local recipe=recipes/capture/mustard_registered.yaml w; w=$(workdir_of "$recipe")
  run "$recipe"
  "$ngdf" perceive ../shared/data/real-captures/mustard_depth.npy --out "$w/capture" \
    --reference-mesh ../shared/data/ycb/mustard_bottle/textured.obj --log-level warning >&2
  local models=(--model "$w/export/ngdf_model.h5") m rc=0
  for m in $(ls "$w"/export/ngdf_model_member_*.h5 2>/dev/null | sort -V); do models+=(--model "$m"); done
  "$ngdf" plan --capture "$w/capture" --registered-pose "${models[@]}" --log-level warning >&2 || rc=$?
  echo "| capture | published | this run |"
  echo "|---|---|---|"
  echo "| mustard, three members, registered pose | execution check and shake test pass | $([[ $rc -eq 0 ]] && echo pass || echo "fail (exit $rc; $w/capture/plan.json)") |"
}

# The shipped encoder on fresh renders of the shared objects (seeded: the same clouds every run):
# held-out means of the per-object IoU, medians of the per-object frame errors.
encoder() {
  local out="${base:-$root/work}" encoder=models/pretrained/vn_encoder.h5
  mkdir -p "$out"
  echo "| clouds | published: IoU at logit 0 / best / frame z / handle | this run |"
  echo "|---|---|---|"
  local views published=("" "0.216 / 0.364 / 13.2 deg / 23.2 deg" "" "" "0.493 / 0.603 / 1.5 deg / 4.8 deg")
  for views in 4 1; do
    echo "== ngdf eval-encoder $encoder --views $views" >&2
    # Exit 1: some objects gave no cloud (one view of a small object sees too few points); the
    # others are judged. Anything else stops the headline.
    local rc=0
    "$ngdf" eval-encoder "$encoder" --objects-root ../shared/data/acronym --clouds 8 \
      --canonical-turn farthest_along_x --views "$views" --workdir "$out/eval_encoder_v$views" \
      --out "$out/eval_encoder_v$views.csv" --threads "$threads" --log-level warning >&2 || rc=$?
    [[ $rc -le 1 ]] || exit "$rc"
    echo "| $views view(s), held out | ${published[$views]} | $(heldout_summary "$out/eval_encoder_v$views.csv") |"
  done
  "$ngdf" eval-encoder "$encoder" --objects-root ../shared/data/ycb --mesh-pattern '*/textured.obj' --clouds 8 \
    --canonical-turn farthest_along_x --workdir "$out/eval_encoder_ycb" --out "$out/eval_encoder_ycb.csv" \
    --threads "$threads" --log-level warning >&2
  echo "| 4 views, YCB mustard (never seen) | 0.701 / - / 1.5 deg / - | $(awk -F, '$2 == "mustard" { printf "%.3f / - / %.1f deg / -", $5, $13 }' "$out/eval_encoder_ycb.csv") |"
}
# The median of the numbers on standard input, one a line, to one decimal.
median() { sort -g | awk '{ v[NR] = $1 } END { printf "%.1f", NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
# "IoU / best / z / handle" over the held-out rows of an eval-encoder CSV.
heldout_summary() {
  local csv="$1"
  local means; means=$(awk -F, '$3 == "held_out" { n++; iou += $5; best += $6 } END { printf "%.3f / %.3f", iou / n, best / n }' "$csv")
  local z; z=$(awk -F, '$3 == "held_out" { print $13 }' "$csv" | median)
  local x; x=$(awk -F, '$3 == "held_out" && $2 == "Mug" && $14 >= 0 { print $14 }' "$csv" | median)
  echo "$means / $z deg / $x deg"
}

# The demo's procedural objects through every stage: the level-set and plan tables in the form
# of the headlines. Checks that the runs complete and every row prints, not the numbers.
quick() {
  local recipe=recipes/demo.yaml w; w=$(workdir_of "$recipe")
  run "$recipe"
  case "$what" in
    table1|category)
      echo "| object | this run (seeds 0-1) |"
      echo "|---|---|"
      local counts; counts=$(levelset_counts "$recipe" "$w" "0 1")
      echo "| demo objects | $(rate "${counts%% *}") = $counts |" ;;
    table2) summarize_plans "$w/plan/table.csv" ;;
    capture|encoder|bench) echo "reproduce.sh: --quick covers table1, table2 and category" >&2; exit 2 ;;
  esac
}

case "$what" in
  table1|table2|category|capture|encoder) if [[ $quick -eq 1 ]]; then quick; else "$what"; fi ;;
  bench) scripts/bench.sh all ;;
  *) echo "reproduce.sh: unknown headline '$what' (table1, table2, category, capture, encoder, bench)" >&2; exit 2 ;;
esac
