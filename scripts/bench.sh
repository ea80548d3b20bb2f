#!/usr/bin/env bash
# The throughput suite: builds the benchmarks (target bench_all) and runs every benchmark of bench/
# on generated inputs of 10k, 100k and 1M faces, one process per benchmark and size; prints the
# stage table (1 and 2 threads, speed-up, faces per second, growth with size), the baselines
# measured in the same run as ratios, and the peak memory of every process, and writes all of it
# as one JSON file. Benchmarks print figures; nothing here fails on a slow or failed benchmark.
#   bash scripts/bench.sh [BUILD_DIR] [--sizes 10k,100k,1M] [--json OUT.json]
#                         [--timeout SECONDS] [--memory-limit GIB]
# BUILD_DIR (default build) must be an optimised build; when it has not been configured yet,
# scripts/setup.sh installs the Debian packages and builds it. JSON default: BUILD_DIR/bench/suite.json,
# logs of every benchmark in BUILD_DIR/bench/suite-logs/. GENUSMAP_BENCH_JOBS sets the build's
# parallel jobs (default: all cores). Run it on a quiet machine: the suite prints the load average
# at its start and end.
#   bash scripts/bench.sh [BUILD_DIR] --real-pairs [real_pairs_bench options]
# runs the real-pair benchmark instead (bench/real_pairs_bench.cpp: `genusmap morph` itself on the
# shared mesh pairs, generated and refined pairs, quality figures from its report and its GLB, the
# OpenVDB peer beside it); JSON default: BUILD_DIR/bench/real-pairs.json.
#   bash scripts/bench.sh [BUILD_DIR] --slurm [slurm_batch_bench.sh options]
# runs the Slurm batch benchmark instead (bench/slurm_batch_bench.sh with BUILD_DIR's genusmap: a
# manifest of generated and shared pairs locally and as a Slurm job array on a one-node loopback
# cluster it starts and stops, pairs per minute and the array's overhead beside the local run).
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
if [ $# -gt 0 ] && [[ "$1" != --* ]]; then
  build_dir=$1
  shift
fi

real_pairs=0
if [ $# -gt 0 ] && [ "$1" = --real-pairs ]; then
  real_pairs=1
  shift
fi
slurm=0
if [ $# -gt 0 ] && [ "$1" = --slurm ]; then
  slurm=1
  shift
fi

if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  scripts/setup.sh "$build_dir"
fi
cache_value() { sed -n "s/^$1:[A-Z]*=//p" "$build_dir/CMakeCache.txt"; }
build_type=$(cache_value CMAKE_BUILD_TYPE)
if [ "$(cache_value GENUSMAP_SANITIZE)" = ON ] || { [ "$build_type" != Release ] && [ "$build_type" != RelWithDebInfo ]; }; then
  echo "genusmap bench: $build_dir is a ${build_type:-default} build$([ "$(cache_value GENUSMAP_SANITIZE)" = ON ] && echo ' with sanitizers');" \
       "its timings would mislead. Give an optimised build directory, e.g. scripts/bench.sh build" >&2
  exit 2
fi
if [ "$slurm" = 0 ] && [ "$(cache_value GENUSMAP_BUILD_BENCH)" = OFF ]; then
  echo "genusmap bench: $build_dir was configured with GENUSMAP_BUILD_BENCH=OFF" >&2
  exit 2
fi

# Configure again (keeping the cache) so that benchmarks added since are picked up, then build them.
cmake -S . -B "$build_dir" > /dev/null
if [ "$slurm" = 1 ]; then
  target=genusmap
elif [ "$real_pairs" = 1 ]; then
  target=real_pairs_bench
else
  target=bench_all
fi
cmake --build "$build_dir" --target "$target" -j "${GENUSMAP_BENCH_JOBS:-$(nproc)}" >&2
if [ "$slurm" = 1 ]; then
  exec bash bench/slurm_batch_bench.sh --tool "$build_dir/tools/genusmap" "$@"
fi
if [ "$real_pairs" = 1 ]; then
  exec "$build_dir/bench/real_pairs_bench" --json "$build_dir/bench/real-pairs.json" "$@"
fi
exec "$build_dir/bench/bench_suite" --bench-dir "$build_dir/bench" "$@"
