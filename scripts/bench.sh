#!/usr/bin/env bash
# Builds the benchmarks and runs each beside its Python peer (shared/bench/peers) in the same run.
# Usage: scripts/bench.sh [render|queries|relabel|all]   (needs the shared data beside the checkout)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
which="${1:-all}"
peers="$root/../shared/bench/peers"
"$root/scripts/build.sh" "$root/build" -DNGDF_BUILD_BENCHMARKS=ON
# The peers need numpy (and torch for the torch variants) from Debian's packages.
for pkg in python3-numpy; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
    { [[ $(id -u) -eq 0 ]] && apt-get install -y -qq "$pkg" || sudo apt-get install -y -qq "$pkg"; }
done
have_torch=0
/usr/bin/python3 -c "import torch" 2>/dev/null && have_torch=1

result() { grep '^RESULT' | tail -n "${1:-1}"; }

if [[ $which == render || $which == all ]]; then
  echo "== render: 4-view clouds + FPS on Mug_10f6, and FPS 1500 of 20,000 beside shared/bench/peers/fps.py"
  ours=$("$root/build/bench/render_bench" "" 200 | tee /dev/stderr | grep '^RESULT')
  numpy_line=$(/usr/bin/python3 "$peers/fps.py" --impl numpy --threads 1 | result)
  echo "$numpy_line"
  ours_fps=$(echo "$ours" | awk '/fps_ngdf/ {print $3}')
  peer_numpy=$(echo "$numpy_line" | awk '{print $3}')
  echo "fps ratio: numpy peer / ngdf = $(awk -v a="$peer_numpy" -v b="$ours_fps" 'BEGIN {printf "%.1f", a / b}')x"
  if [[ $have_torch == 1 ]]; then
    torch_line=$(/usr/bin/python3 "$peers/fps.py" --impl torch --threads 2 | result)
    echo "$torch_line"
    peer_torch=$(echo "$torch_line" | awk '{print $3}')
    echo "fps ratio: torch peer (2 threads) / ngdf (1 thread) = $(awk -v a="$peer_torch" -v b="$ours_fps" 'BEGIN {printf "%.1f", a / b}')x"
  else
    echo "torch peer skipped: python3-torch is not installed (apt-get install python3-torch)"
  fi
fi

if [[ $which == queries || $which == all ]]; then
  echo "== queries: 1M nearest-grasp labels vs Mug_10f6's positives, beside shared/bench/peers/nn_label.py"
  ours=$("$root/build/bench/nn_label_bench" "" 1000000 | tee /dev/stderr | grep '^RESULT')
  ours_plain=$(echo "$ours" | awk '/plain_.*_t2/ {print $3}')
  ours_sym=$(echo "$ours" | awk '/symmetric_.*_t2/ {print $3}')
  for impl in numpy-dimloop torch-cdist; do
    if [[ $impl == torch-* && $have_torch == 0 ]]; then
      echo "peer $impl skipped: python3-torch is not installed"; continue
    fi
    line=$(/usr/bin/python3 "$peers/nn_label.py" --impl "$impl" --threads 2 | tee /dev/stderr | result)
    peer=$(echo "$line" | awk '{print $3}')
    echo "ratio vs $impl (2 threads): plain $(awk -v a="$ours_plain" -v b="$peer" 'BEGIN {printf "%.1f", a / b}')x," \
         "symmetric $(awk -v a="$ours_sym" -v b="$peer" 'BEGIN {printf "%.1f", a / b}')x (queries/s, higher is better)"
  done
fi

if [[ $which == relabel || $which == all ]]; then
  # No Python peer: the reference runs PyBullet with a whole arm, one grasp at a time.
  echo "== relabel: shake tests per second on Mug_10f6 with 1 and 2 threads, and the FleX agreement"
  "$root/build/bench/shake_bench" "" 200
fi
