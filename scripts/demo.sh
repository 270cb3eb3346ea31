#!/usr/bin/env bash
# Builds ngdf and runs recipes/demo.yaml end to end on procedural objects (no download).
# Usage: scripts/demo.sh [WORKDIR]   (default: ./work/demo)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/build.sh" "$root/build" -DNGDF_BUILD_TESTS=OFF
workdir="${1:-$root/work/demo}"
ngdf="$root/build/apps/ngdf"
"$ngdf" run "$root/recipes/demo.yaml" --workdir "$workdir"
"$ngdf" status "$root/recipes/demo.yaml" --workdir "$workdir"
echo
echo "demo outputs are under $workdir:"
for stage_dir in "$workdir"/*/; do
  [[ -f "$stage_dir/manifest.json" ]] && echo "  $stage_dir ($(ls "$stage_dir" | grep -c '\.h5$') object files)"
done
first=$(ls "$workdir"/queries/*.h5 | head -n 1)
echo "inspect any of them with: $ngdf inspect FILE   (for example: $ngdf inspect $first)"
echo
# The last stage's output: the level-set evaluation of the exported field (paths in levelset/*.png).
echo "level-set evaluation of $workdir/export/ngdf_model.h5:"
cat "$workdir/levelset/table.md"
echo
# The planner: a whole reach-and-grasp of a Franka Panda from its start pose with the field as
# goal cost, each plan executed in Bullet (pictures in plan/reach_*.png).
echo "planned reach-and-grasps with $workdir/export/ngdf_model.h5 (execution in Bullet):"
cat "$workdir/plan/table.md"
cat "$workdir/plan/timing.md"
