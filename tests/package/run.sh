#!/usr/bin/env bash
# Installs a genusmap build into a fresh prefix, builds tests/package against it and runs the
# consumer. Usage: run.sh BUILD_DIR WORK_DIR CXX_COMPILER BUILD_TYPE [CXX_FLAGS [LINKER_FLAGS]]
set -euo pipefail
build=$1 work=$2 cxx=$3 type=$4 cxx_flags=${5:-} link_flags=${6:-}
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >"$work/install.log"
cmake -S "$here" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE="$type" \
  -DCMAKE_CXX_FLAGS="$cxx_flags" -DCMAKE_EXE_LINKER_FLAGS="$link_flags" >"$work/configure.log"
cmake --build "$work/build" -j 1
"$work/build/genusmap_consumer" "$work/genus2.obj"
test -s "$work/genus2.obj" || { echo "no mesh written to $work/genus2.obj" >&2; exit 1; }
echo "package: consumer wrote $(wc -l <"$work/genus2.obj") lines to $work/genus2.obj"
