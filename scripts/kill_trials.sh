#!/usr/bin/env bash
# Kill-and-resume trials on recipes/demo.yaml: for every stage, three faults in the middle of a
# forced rerun of that stage (SIGKILL after an item is committed but before the manifest records
# it, SIGKILL with a complete temporary not yet renamed, SIGINT after an item is committed), then
# a plain rerun; the trial passes when the fault fired, the rerun succeeds, `status --verify`
# calls every stage fresh and every output file has the bytes of the uninterrupted run
# (timing.* and the manifests hold times and are left out). A SIGINT after the last item of the
# last stage has nothing left to cancel: that run ends 0.
# Usage: scripts/kill_trials.sh [SCRATCH_DIR]   (default /tmp/ngdf_kill_trials; about 10 minutes)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
scratch="${1:-/tmp/ngdf_kill_trials}"
ngdf="$root/build/apps/ngdf"
recipe="$root/recipes/demo.yaml"
[[ -x $ngdf ]] || "$root/scripts/build.sh" "$root/build" >/dev/null
rm -rf "$scratch" && mkdir -p "$scratch"
# Every trial runs in the same folder as the reference did, so paths written into files agree.
work="$scratch/work" reference="$scratch/reference"
"$ngdf" run "$recipe" --workdir "$work" >"$scratch/reference.log" 2>&1
mv "$work" "$reference"
# The recipe's stages, without those it switches off (`stage: false`).
stages=$(sed -n '/^stages:/,$p' "$recipe" | grep -E '^  [a-z_]+:' | grep -vE '^  [a-z_]+: *false' | grep -oE '^  [a-z_]+' | tr -d ' ')
last=$(echo "$stages" | tail -n 1)
compared() {
  (cd "$reference" && find . -type f ! -name 'timing.*' ! -name '.ngdf.lock' ! -name 'manifest*.json' |
    sort)
}
passed=0 failed=0
for stage in $stages; do
  for fault in "KILL item_done" "KILL before_rename" "INT item_done"; do
    read -r signal site <<<"$fault"
    rm -rf "$work" && cp -a "$reference" "$work"
    set +e
    NGDF_FAULT_SIGNAL=$signal NGDF_FAULT_KILL_AT="$site:1@$stage" \
      "$ngdf" run "$recipe" --workdir "$work" --from "$stage" --force >"$scratch/fault.log" 2>&1
    fault_rc=$?
    "$ngdf" run "$recipe" --workdir "$work" >"$scratch/rerun.log" 2>&1
    rerun_rc=$?
    "$ngdf" status "$recipe" --workdir "$work" --verify >"$scratch/status.log" 2>&1
    status_rc=$?
    set -e
    differ=0
    while read -r file; do cmp -s "$reference/$file" "$work/$file" || { differ=$((differ + 1)); echo "    differs: $file"; }; done < <(compared)
    expected_rc=137 && [[ $signal == INT ]] && expected_rc=130
    [[ $signal == INT && $stage == "$last" && $fault_rc -eq 0 ]] && expected_rc=0
    if [[ $fault_rc -eq $expected_rc && $rerun_rc -eq 0 && $status_rc -eq 0 && $differ -eq 0 ]]; then
      passed=$((passed + 1)) && verdict=pass
    else
      failed=$((failed + 1)) && verdict=FAIL
    fi
    printf '%-14s %-6s %-14s fault rc %3d, rerun rc %d, status rc %d, %d files differ: %s\n' \
      "$stage" "$signal" "$site" "$fault_rc" "$rerun_rc" "$status_rc" "$differ" "$verdict"
  done
done
echo "kill trials: $passed passed, $failed failed, $(compared | wc -l) files compared per trial"
[[ $failed -eq 0 ]]
