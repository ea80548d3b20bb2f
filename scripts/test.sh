#!/usr/bin/env bash
# Every test, in two configurations: an optimised build, and one under AddressSanitizer and
# UndefinedBehaviorSanitizer; then a bounded libFuzzer run of the import and loop targets (clang,
# ASan + UBSan). The real clients (glTF-Validator, three.js in headless Chromium) are installed first.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
scripts/clients.sh
(cd build && ctest --output-on-failure -j "$(nproc)")
scripts/setup.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DGENUSMAP_SANITIZE=ON -DGENUSMAP_BUILD_BENCH=OFF
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j "$(nproc)")
GENUSMAP_FUZZ_SECONDS=${GENUSMAP_FUZZ_SECONDS:-60} scripts/fuzz.sh build-fuzz
