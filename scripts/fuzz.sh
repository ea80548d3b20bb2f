#!/usr/bin/env bash
# Builds genusmap's libFuzzer targets with clang (AddressSanitizer + UndefinedBehaviorSanitizer, the
# engine and io libraries instrumented too) and runs each for a bounded time.
#
#   bash scripts/fuzz.sh [BUILD_DIR]      default BUILD_DIR: build-fuzz in the repository
#
#   GENUSMAP_FUZZ_BUDGET    seconds of fuzzing in all, split evenly across the targets (default 180)
#   GENUSMAP_FUZZ_SECONDS   seconds per target instead (default: the budget's share)
#   GENUSMAP_FUZZ_JOBS      parallel compile jobs (default: Ninja's own choice)
#
# fuzz_import: a mesh file of any readable format through import, validation and the closed-surface
# gate (`genusmap info`, and what `loops`, `map`, `morph` do before their work). fuzz_loops: the loop
# search on small closed meshes decoded from the bytes, its invariants checked. fuzz_landmark_file:
# a landmark file read and its pairs resolved (`map --landmarks`). fuzz_morph_gltf: a glTF morph
# through `genusmap refine` (read, refined, written, read back). The corpora start from generated
# inputs (fuzz_seeds: procedural meshes in every written format, loop inputs, landmark files, morph
# GLB and glTF files), the meshes of ../shared/meshes when that folder exists, and the saved inputs
# of fuzz/regressions/. Exits non-zero when a target crashes, leaks, times out or breaks an
# invariant; the input is left in BUILD_DIR/artifacts/.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build-fuzz}
import_max_len=65536

# Each target: its name without fuzz_ (which is also its corpus folder and the prefix of its saved
# inputs in fuzz/regressions/), then its libFuzzer options.
targets=(
  "import -max_len=$import_max_len"
  # Loop inputs are short, and an edit list is only worth exploring whole: no slow growth of lengths.
  "loops -max_len=512 -len_control=0"
  "landmark_file -max_len=4096 -dict=$root/fuzz/landmark_file.dict"
  "morph_gltf -max_len=32768 -dict=$root/fuzz/morph_gltf.dict"
  "manifest -max_len=65536 -dict=$root/fuzz/manifest.dict"
)
budget=${GENUSMAP_FUZZ_BUDGET:-180}
seconds=${GENUSMAP_FUZZ_SECONDS:-$((budget / ${#targets[@]}))}
executables=()
for entry in "${targets[@]}"; do executables+=("fuzz_${entry%% *}"); done

command -v clang++ > /dev/null || { echo "fuzz.sh: clang++ not found (bash scripts/setup.sh installs it)" >&2; exit 1; }

# A build directory already configured with GENUSMAP_FUZZ=ON is used as it is: scripts/test.sh builds
# its sanitizer tree that way (clang, the tests and the fuzz targets in one tree). Otherwise: a tree of
# the fuzz targets alone, -O1 -g without NDEBUG, so the engine's assertions stay on while fuzzing.
mkdir -p "$build"
if ! grep -q '^GENUSMAP_FUZZ:BOOL=ON$' "$build/CMakeCache.txt" 2>/dev/null; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DGENUSMAP_FUZZ=ON -DGENUSMAP_BUILD_TESTS=OFF -DGENUSMAP_BUILD_BENCH=OFF > "$build/configure.log" 2>&1 ||
    { cat "$build/configure.log" >&2; exit 1; }
fi
cmake --build "$build" ${GENUSMAP_FUZZ_JOBS:+-j "$GENUSMAP_FUZZ_JOBS"} --target "${executables[@]}" fuzz_seeds genusmap_import

corpus=$build/corpus
artifacts=$build/artifacts
rm -rf "$corpus"
mkdir -p "$artifacts"
"$build/fuzz/fuzz_seeds" "$corpus"
for entry in "${targets[@]}"; do mkdir -p "$corpus/${entry%% *}"; done
# Batch manifests: the hand-written seeds (every key, bad jobs, broken JSON).
cp "$root"/fuzz/seeds-manifest/* "$corpus/manifest/"

# A shared mesh becomes an import input: the byte fuzz_import reads as its extension (the index in
# kImportExtensions, fuzz/fuzz_inputs.h), then the file's first bytes up to the length limit.
shared=$root/../shared/meshes
if [ -d "$shared" ]; then
  count=0
  while IFS= read -r -d '' mesh; do
    case "${mesh##*.}" in
      obj) byte='\x00' ;; off) byte='\x01' ;; ply) byte='\x02' ;; stl) byte='\x03' ;;
      glb) byte='\x04' ;; gltf) byte='\x05' ;; fbx) byte='\x06' ;; dae) byte='\x07' ;;
      *) continue ;;
    esac
    name=$(basename "$mesh")
    { printf "$byte"; head -c $((import_max_len - 1)) "$mesh"; } > "$corpus/import/shared-$name"
    count=$((count + 1))
  done < <(find "$shared" -type f -print0)
  echo "fuzz.sh: $count seeds from $shared"
else
  echo "fuzz.sh: $shared is absent: seeding from generated meshes only"
fi
for saved in "$root"/fuzz/regressions/*; do
  [ -f "$saved" ] || continue
  name=$(basename "$saved")
  if [ -d "$corpus/${name%%-*}" ]; then cp "$saved" "$corpus/${name%%-*}/"; fi
done

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
run() {
  local name=$1 target=fuzz_$1 log=$build/fuzz_$1.log
  shift
  echo "fuzz.sh: $target for ${seconds}s"
  if "$build/fuzz/$target" "$corpus/$name" -max_total_time="$seconds" "$@" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -close_fd_mask=1 -artifact_prefix="$artifacts/$target-" > "$log" 2>&1; then
    grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 | sed "s/^/fuzz.sh: $target /" || true
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' "$log" | sed "s/^/fuzz.sh: $target /" || true
  else
    status=1
    echo "fuzz.sh: $target FAILED; its report ($log):" >&2
    grep -v -E '^#[0-9]+[[:space:]]+(NEW|REDUCE|pulse|INITED|RELOAD)' "$log" | tail -60 >&2 || true
    echo "fuzz.sh: the input is in $artifacts/; save it as fuzz/regressions/$name-NAME and" \
         "tests/fuzz_regression_test.cpp replays it" >&2
  fi
}
for entry in "${targets[@]}"; do
  # shellcheck disable=SC2086  # the options are words
  run $entry
done
exit $status
