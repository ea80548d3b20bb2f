#!/usr/bin/env bash
# Every test, in two configurations: an optimised build, and one under AddressSanitizer and
# UndefinedBehaviorSanitizer. The real clients (glTF-Validator) are installed first.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
scripts/clients.sh
(cd build && ctest --output-on-failure -j "$(nproc)")
scripts/setup.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DGENUSMAP_SANITIZE=ON -DGENUSMAP_BUILD_BENCH=OFF
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j "$(nproc)")
