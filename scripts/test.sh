#!/usr/bin/env bash
# Every test, in two configurations: an optimised build (gcc), and one under AddressSanitizer and
# UndefinedBehaviorSanitizer (clang); the formatting and clang-tidy checks (scripts/lint.sh); the
# golden output bytes (scripts/golden.sh); then a bounded libFuzzer run of every fuzz target. The
# sanitizer tree also holds the fuzz targets (GENUSMAP_FUZZ: the libraries carry libFuzzer's coverage
# instrumentation as well), so the engine is compiled twice, not three times. The real clients
# (glTF-Validator, three.js in headless Chromium) are installed first.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each stage's wall time goes to standard error (what to trim when the whole run grows).
start=$SECONDS
took() { echo "genusmap test: $1 took $((SECONDS - start)) s" >&2; start=$SECONDS; }
scripts/setup.sh build
took "install and optimised build"
scripts/lint.sh build
took "formatting and clang-tidy"
scripts/golden.sh check build
took "golden outputs"
scripts/clients.sh
took "clients"
(cd build && ctest --output-on-failure -j "$(nproc)")
took "optimised tests"
scripts/setup.sh build-asan -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug -DGENUSMAP_SANITIZE=ON \
  -DGENUSMAP_FUZZ=ON -DGENUSMAP_BUILD_BENCH=OFF
took "sanitizer build"
# The shared-mesh and Slurm tests, one that only repeats covered code (the same bytes on 1, 2 and 8
# threads), and those whose point is an outside client reading genusmap's files (three.js,
# Blender, gltfpack: the genusmap runs in them repeat paths the other tests cover), and the
# 100k-face regression tests (minutes under the sanitizers) are left to the optimised pass.
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure \
  -j "$(nproc)" -LE 'shared|slurm' -E 'outputs are byte-identical on 1, 2 and 8 threads|three.js|Blender|gltfpack|100k-face')
took "sanitizer tests"
GENUSMAP_FUZZ_BUDGET=${GENUSMAP_FUZZ_BUDGET:-60} scripts/fuzz.sh build-asan
took "fuzzing"

