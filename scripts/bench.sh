#!/usr/bin/env bash
# Builds the benchmarks and runs each beside its Python peer (shared/bench/peers) in the same run.
# Usage: scripts/bench.sh [render|queries|relabel|train|plan|parallel|all]   (needs the shared data beside the checkout)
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

if [[ $which == train || $which == all ]]; then
  echo "== train: NGDF decoder training step, planner pose gradient and GEMM beside train_throughput.py, pose_grad.py, sgemm.py"
  if [[ $have_torch == 0 ]]; then
    echo "train peers skipped: python3-torch is not installed (apt-get install python3-torch)"
    "$root/build/bench/train_bench" 3
  else
    # The peer's best BLAS here: Debian's OpenBLAS, extracted privately by the peers' setup script.
    blas=system
    cache="${XDG_CACHE_HOME:-$HOME/.cache}/ngdf-peers/root/usr/lib/x86_64-linux-gnu"
    [[ -f $cache/openblas-openmp/libblas.so.3 ]] || bash "$peers/setup_openblas.sh" >/dev/null 2>&1 || true
    [[ -f $cache/openblas-openmp/libblas.so.3 ]] && blas=openblas-omp
    ours=$("$root/build/bench/train_bench" 3 | tee /dev/stderr | grep '^RESULT')
    for batch in 20 256; do
      line=$(/usr/bin/python3 "$peers/train_throughput.py" --batch "$batch" --threads 2 --blas "$blas" | result)
      echo "$line"
      peer=$(echo "$line" | awk '{print $3}')
      mine=$(echo "$ours" | awk -v b="train_wn_b${batch}_t2_ngdf" '$2 == b {print $3}')
      echo "training batch $batch, 2 threads: ngdf $mine vs peer $peer samples/s = $(awk -v a="$mine" -v b="$peer" 'BEGIN {printf "%.2f", a / b}')x"
    done
    [[ $blas == openblas-omp ]] && pose_blas=openblas || pose_blas=system
    line=$(/usr/bin/python3 "$peers/pose_grad.py" --threads 1 --blas "$pose_blas" | result)
    echo "$line"
    peer=$(echo "$line" | awk '{print $3}')
    mine=$(echo "$ours" | awk '$2 == "posegrad_folded_b1_t1_ngdf" {print $3}')
    echo "pose gradient, batch 1, 1 thread: ngdf $mine us vs peer $peer us = $(awk -v a="$peer" -v b="$mine" 'BEGIN {printf "%.1f", a / b}')x faster"
    line=$(/usr/bin/python3 "$peers/sgemm.py" --n 2048 --threads 2 --blas "$blas" | result)
    echo "$line (the machine's float32 GEMM peak as the peer's BLAS reaches it)"
  fi
fi

if [[ $which == plan || $which == all ]]; then
  echo "== plan: one 500-iteration reach-and-grasp plan (8 x 512 field) beside shared/bench/peers/plan_loop.py"
  ours=$("$root/build/bench/plan_bench" 3 | tee /dev/stderr | grep '^RESULT')
  if [[ $have_torch == 0 ]]; then
    echo "plan peer skipped: python3-torch is not installed (apt-get install python3-torch)"
  else
    cache="${XDG_CACHE_HOME:-$HOME/.cache}/ngdf-peers/root/usr/lib/x86_64-linux-gnu"
    [[ -f $cache/openblas-pthread/libblas.so.3 ]] || bash "$peers/setup_openblas.sh" >/dev/null 2>&1 || true
    blas=system
    [[ -f $cache/openblas-pthread/libblas.so.3 ]] && blas=openblas
    line=$(/usr/bin/python3 "$peers/plan_loop.py" --threads 1 --blas "$blas" --plans 3 | tee /dev/stderr | result)
    peer=$(echo "$line" | awk '{print $3}')
    mine=$(echo "$ours" | awk '$2 == "plan_500it_t1" {print $3}')
    echo "plan, 1 thread: ngdf $mine s vs peer $peer s per plan = $(awk -v a="$peer" -v b="$mine" 'BEGIN {printf "%.1f", a / b}')x faster"
  fi
fi

if [[ $which == parallel || $which == all ]]; then
  echo "== parallel: data-parallel training (8 x 512 field), MPI ranks against threads of one process, same run"
  if ! command -v mpirun > /dev/null; then
    echo "mpirun not found (openmpi-bin): skipped"
  else
    mpi=(mpirun --oversubscribe)
    [[ $(id -u) -eq 0 ]] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    bench="$root/build/bench/data_parallel_bench"
    for batch in 256 20; do
      base=$("$bench" "$batch" 1 2 3 | result)
      echo "$base"
      base_rate=$(echo "$base" | sed -E 's/.*samples_per_second=([0-9.]+).*/\1/')
      for run in "1 2 2" "1 2 1" "2 2 1"; do
        read -r ranks micro threads <<< "$run"
        if [[ $ranks == 1 ]]; then line=$("$bench" "$batch" "$micro" "$threads" 3 | result)
        else line=$("${mpi[@]}" -np "$ranks" "$bench" "$batch" "$micro" "$threads" 3 | result); fi
        rate=$(echo "$line" | sed -E 's/.*samples_per_second=([0-9.]+).*/\1/')
        echo "$line ratio_to_1x2_unsplit=$(awk -v a="$rate" -v b="$base_rate" 'BEGIN {printf "%.2f", a / b}')"
      done
    done
  fi
fi
