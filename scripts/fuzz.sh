#!/usr/bin/env bash
# libFuzzer runs of the fuzz targets under tests/fuzz (clang, ASan + UBSan, coverage-guided).
# Usage: scripts/fuzz.sh TARGET[,TARGET...]|all SECONDS [JOBS]   fuzz each for SECONDS (JOBS processes each)
#        scripts/fuzz.sh seeds                       rewrite tests/fuzz/corpus/hdf5_raw/ from tests/fuzz/seeds.yaml
# Targets: recipe hdf5 hdf5_raw mesh cloud depth (hdf5 covers every schema reader, the model and SDF
# readers included; depth the .npy/.png depth images and camera files; hdf5_raw reaches libhdf5's own
# bugs: see hdf5_fuzz.cc). The scheduled run, outside CI: scripts/fuzz.sh all 600 (10 minutes each). Each run reads the seeds in tests/fuzz/corpus/TARGET/ and keeps
# what it finds in build-fuzz/corpus/TARGET/ (outside the tree); a crash is saved as
# build-fuzz/artifacts/TARGET/crash-* and ends the run with a non-zero exit. Rerun one with
# build-fuzz/tests/fuzz/TARGET_fuzz FILE, or with the ordinary build's TARGET_replay FILE.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build-fuzz"
targets=(recipe hdf5 hdf5_raw mesh cloud depth)
what="${1:?usage: scripts/fuzz.sh TARGET|all SECONDS [JOBS] | seeds}"

configure() {
  "$root/scripts/install_deps.sh" >/dev/null
  # clang and libFuzzer's runtime, beyond what the ordinary build needs.
  local missing=()
  for pkg in clang libclang-rt-14-dev; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  if [[ ${#missing[@]} -gt 0 ]]; then
    echo "fuzz.sh: installing ${missing[*]}"
    local sudo_cmd=()
    [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
  # Through ccache as scripts/build.sh does (NGDF_CCACHE=0: plain).
  local launcher
  launcher=$("$root/scripts/ccache_launcher.sh" "$root")
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DNGDF_BUILD_FUZZERS=ON \
    -DNGDF_BUILD_TESTS=OFF -DNGDF_BUILD_PYTHON=OFF -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" \
    -DCMAKE_C_COMPILER_LAUNCHER="$launcher" >/dev/null
}

if [[ $what == seeds ]]; then
  # One file of every ngdf.* schema from the smallest pipeline, each behind the target's
  # selector byte (the reader's index).
  "$root/scripts/build.sh" "$root/build" | tail -n 1
  rm -rf "$build/seed_work"
  "$root/build/apps/ngdf" run "$root/tests/fuzz/seeds.yaml" >/dev/null
  work="$build/seed_work" corpus="$root/tests/fuzz/corpus/hdf5_raw"
  mkdir -p "$corpus"
  seed() { { printf "\\x$(printf %02x "$1")"; cat "$2"; } >"$corpus/$3"; }
  seed 0 "$work/sample_grasps/procedural_mug_000.h5" grasps
  seed 1 "$work/filter/procedural_mug_000.h5" valid_grasps
  seed 2 "$work/render/procedural_mug_000.h5" clouds
  seed 3 "$work/occupancy/procedural_mug_000.h5" occupancy
  seed 4 "$work/embed/procedural_mug_000.h5" latents
  seed 5 "$work/relabel/procedural_mug_000.h5" labels
  seed 6 "$work/queries/procedural_mug_000.h5" queries
  seed 7 "$work/ingest/procedural_mug_000.h5" object
  seed 8 "$work/export/ngdf_model.h5" model
  seed 9 "$work/train/model.h5" checkpoint
  seed 10 "$work/pretrain/encoder.h5" encoder
  echo "wrote $(ls "$corpus" | wc -l) seeds to $corpus"
  exit 0
fi

seconds="${2:?usage: scripts/fuzz.sh TARGET|all SECONDS [JOBS]}"
jobs="${3:-1}"
parallel=()
[[ $jobs -gt 1 ]] && parallel=(-jobs="$jobs" -workers="$jobs")
# NGDF_FUZZ_SEED fixes libFuzzer's random seed (CI sets it, so its short runs repeat themselves).
[[ -n ${NGDF_FUZZ_SEED:-} ]] && parallel+=(-seed="$NGDF_FUZZ_SEED")
[[ $what == all ]] && selected=("${targets[@]}") || IFS=, read -r -a selected <<<"$what"
for target in "${selected[@]}"; do
  [[ " ${targets[*]} " == *" $target "* ]] || { echo "fuzz.sh: unknown target '$target' (${targets[*]})" >&2; exit 2; }
done
configure
ninja -C "$build" $(printf '%s_fuzz ' "${selected[@]}") >/dev/null
status=0
for target in "${selected[@]}"; do
  mkdir -p "$build/corpus/$target" "$build/artifacts/$target"
  log="$build/fuzz_$target.log"
  echo "== $target: ${seconds} s x $jobs job(s), seeds tests/fuzz/corpus/$target ($(ls "$root/tests/fuzz/corpus/$target" | wc -l))"
  set +e
  # allocator_may_return_null: a huge malloc returns NULL as glibc's does (libhdf5 asks for sizes
  # it read from a corrupt header and handles the NULL), instead of ASan stopping the run.
  # NGDF_MESH_IMPORT_FORK: LoadMesh keeps assimp in a child process here too (see io/mesh_io.cc);
  # NGDF_HDF5_PROBE_FORK: hdf5_raw's untrusted files are read apart in a child first (io/hdf5_file.h).
  (cd "$build" && NGDF_MESH_IMPORT_FORK=1 NGDF_HDF5_PROBE_FORK=1 ASAN_OPTIONS="allocator_may_return_null=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}" LSAN_OPTIONS="suppressions=$root/tests/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}" \
    UBSAN_OPTIONS="print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}" "$build/tests/fuzz/${target}_fuzz" -max_total_time="$seconds" -timeout=25 -rss_limit_mb=4096 -malloc_limit_mb=65536 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/$target/" "${parallel[@]}" \
    "$build/corpus/$target" "$root/tests/fuzz/corpus/$target") >"$log" 2>&1
  rc=$?
  set -e
  # With -jobs, each worker logs to fuzz-N.log in the working folder.
  if [[ $jobs -gt 1 ]]; then cat "$build"/fuzz-*.log >>"$log" 2>/dev/null && rm -f "$build"/fuzz-*.log; fi
  runs=$(grep -h 'stat::number_of_executed_units' "$log" | awk '{s += $2} END {print s + 0}')
  echo "   executions: $runs; corpus now $(ls "$build/corpus/$target" | wc -l) inputs; exit $rc (log $log)"
  if [[ $rc -ne 0 ]]; then
    grep -h -m 3 -E 'ERROR|escaped|SUMMARY' "$log" || true
    ls "$build/artifacts/$target"
    status=1
  fi
done
exit $status
