#!/usr/bin/env bash
# The main job on the built-in default: a generated genus-3 surface, written and re-read.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
mkdir -p build/demo
build/tools/genusmap generate --genus 3 --faces 20000 -o build/demo/genus3.glb
build/tools/genusmap info build/demo/genus3.glb
