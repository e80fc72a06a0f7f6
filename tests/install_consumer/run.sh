#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, then configures, builds and runs two outside
# projects against it: this folder's consumer and examples/embed_stage.
#   run.sh BUILD_DIR SOURCE_DIR CXX_COMPILER
set -euo pipefail
build=$1 src=$2 cxx=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
for project in "$src/tests/install_consumer" "$src/examples/embed_stage"; do
  name=$(basename "$project")
  cmake -S "$project" -B "$work/$name" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
  cmake --build "$work/$name" >/dev/null
done
"$work/install_consumer/stream_filter"
"$work/install_consumer/render_cpu"
"$work/embed_stage/embed_stage" --require-validation
