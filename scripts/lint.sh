#!/usr/bin/env bash
# Formatting and static analysis, as CI runs them:
#   1. every C++ file of the repository is formatted as the committed .clang-format says
#      (Debian's clang-format 14; `clang-format -i FILE` fixes a file);
#   2. clang-tidy (Debian's clang-tidy 14, the committed .clang-tidy: bugprone-*, performance-*,
#      a few readability checks) finds nothing in the engine's sources and headers.
# Usage: scripts/lint.sh [BUILD_DIR]   BUILD_DIR: a configured build (its compile_commands.json);
#        default build. scripts/setup.sh configures with CMAKE_EXPORT_COMPILE_COMMANDS=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
for tool in clang-format clang-tidy run-clang-tidy; do
  command -v "$tool" > /dev/null || { echo "lint: $tool not found (scripts/setup.sh installs it)" >&2; exit 1; }
done
[ -f "$build/compile_commands.json" ] || { echo "lint: $build/compile_commands.json missing: configure $build first" >&2; exit 1; }

mapfile -t sources < <(git ls-files '*.cpp' '*.h')
if ! clang-format --dry-run -Werror "${sources[@]}" 2> "$build/clang-format.log"; then
  grep -E '^[^ ]+:[0-9]+:[0-9]+: error' "$build/clang-format.log" | cut -d: -f1 | sort -u |
    sed 's/^/lint: not formatted: /' >&2
  echo "lint: run clang-format -i on these files" >&2
  exit 1
fi
echo "lint: ${#sources[@]} files formatted" >&2

# The engine's translation units; headers are checked through them (HeaderFilterRegex).
if ! run-clang-tidy -quiet -p "$build" -j "$(nproc)" "$PWD/engine/.*\\.cpp\$" > "$build/clang-tidy.log" 2>&1; then
  sed 's/\x1b\[[0-9;]*m//g' "$build/clang-tidy.log" | grep -E '(warning|error):' | sort -u >&2 || true
  echo "lint: clang-tidy found the above (full log: $build/clang-tidy.log)" >&2
  exit 1
fi
echo "lint: clang-tidy clean on $(grep -c '"file": ".*/engine/' "$build/compile_commands.json") engine files" >&2
