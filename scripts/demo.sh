#!/usr/bin/env bash
# The main job on the built-in default pair: a generated genus-3 surface mapped onto a generated
# genus-1 surface; the metamesh (SRC shape with DST as a morph target) goes to build/demo/map.glb.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
mkdir -p build/demo
build/tools/genusmap generate --genus 3 --faces 20000 -o build/demo/genus3.obj
build/tools/genusmap generate --genus 1 --faces 12000 -o build/demo/genus1.obj
build/tools/genusmap map build/demo/genus3.obj build/demo/genus1.obj -o build/demo/map.glb
echo "metamesh written to build/demo/map.glb (open it in a glTF viewer and set the morph weight to 1 for the target shape)"
