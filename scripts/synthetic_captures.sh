#!/usr/bin/env bash
# Plans for synthetic captures of an object whose true mesh is known: the ingested object stands
# upright on a table and is rendered as one depth image at each of N turns about its axis
# (build/tests/render_capture), perceived (ngdf perceive), given its true mesh as reference.obj,
# and planned for (ngdf plan --capture MODEL). Prints one line per turn and the counts.
# With REGISTER_MESH (a field in the object's axes), perceive registers that mesh to the cloud
# (--reference-mesh) and the plan takes the field's object axes from the registration
# (--registered-pose); the execution check still runs on the true mesh.
# MODEL may be a comma-separated list (an ensemble).
# Usage: scripts/synthetic_captures.sh MODEL.h5[,MODEL2.h5..] OBJECT.h5 OUT_DIR [TURNS=12] [DISTANCE_M=0.45] [REGISTER_MESH]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
model="$1" object="$2" out="$3" turns="${4:-12}" distance="${5:-0.45}" register="${6:-}"
ngdf="${NGDF:-$root/build/apps/ngdf}" render="${RENDER_CAPTURE:-$root/build/tests/render_capture}"
mkdir -p "$out"
models=()
IFS=, read -ra files <<<"$model"
for f in "${files[@]}"; do models+=(--model "$f"); done
success=0 shake=0
for ((k = 0; k < turns; ++k)); do
  turn=$((k * 360 / turns))
  "$render" "$object" "$out" "turn$turn" "$turn" 20 -40 "$distance" >/dev/null
  perceive=() plan=()
  [[ -n "$register" ]] && perceive=(--reference-mesh "$register") plan=(--registered-pose)
  "$ngdf" perceive "$out/turn${turn}_depth.npy" --out "$out/turn$turn" "${perceive[@]}" --log-level error >/dev/null
  cp "$out/turn${turn}_reference.obj" "$out/turn$turn/reference.obj"
  set +e
  line=$("$ngdf" plan --capture "$out/turn$turn" "${models[@]}" "${plan[@]}" --log-level error | head -1)
  set -e
  echo "turn $turn: $line"
  [[ "$line" == *"execution success"* ]] && success=$((success + 1))
  [[ "$line" == *"shake test success"* ]] && shake=$((shake + 1))
done
echo "execution success $success/$turns, final grasp passes the shake test $shake/$turns"
