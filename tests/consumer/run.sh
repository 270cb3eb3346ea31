#!/usr/bin/env bash
# The installed package test: installs BUILD_DIR into a fresh prefix, builds the consumer project
# against it, and checks that it loads an exported field and gives the in-tree build's latent,
# distances and pose gradients exactly.
# Usage: tests/consumer/run.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
source="$2"
prefix="$(mktemp -d /tmp/ngdf_install_XXXXXX)"
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix/install.log"
for file in bin/ngdf include/ngdf/planner/grasp_field.h include/ngdf/field/model_file.h lib/libngdf_planner.a \
            lib/cmake/ngdf/ngdfConfig.cmake lib/cmake/ngdf/ngdfTargets.cmake; do
  [[ -e "$prefix/$file" ]] || { echo "FAIL: the install has no $file"; exit 1; }
done
cmake -S "$source/tests/consumer" -B "$prefix/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DPROBE_SOURCE="$source/tests/tools/field_probe.cc" > "$prefix/configure.log" ||
  { cat "$prefix/configure.log"; exit 1; }
cmake --build "$prefix/consumer" > "$prefix/build.log" || { cat "$prefix/build.log"; exit 1; }
"$build/tests/field_probe" write "$prefix/model.h5"
"$build/tests/field_probe" eval "$prefix/model.h5" > "$prefix/in_tree.json"
"$prefix/consumer/consumer" eval "$prefix/model.h5" > "$prefix/installed.json"
if ! cmp -s "$prefix/in_tree.json" "$prefix/installed.json"; then
  echo "FAIL: the consumer built against the installed package gives other values"
  diff "$prefix/in_tree.json" "$prefix/installed.json" | head -20
  exit 1
fi
echo "consumer: $(head -c 300 "$prefix/installed.json")..."
echo "1 passed, 0 failed"
