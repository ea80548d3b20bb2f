#!/usr/bin/env bash
# The main job on the built-in default pair: a generated genus-3 surface morphed into a generated
# genus-1 surface (two of its tunnels close, one stays). Writes build/demo/morph.glb (the animated
# glTF), build/demo/frames/frame_0000.obj ... (one OBJ per keyframe) and build/demo/report.json.
# Then the same pair with a landmark tunnel: SRC's loop 0 is mapped onto DST's tunnel and stays open
# at every keyframe (build/demo/morph-landmark-tunnel.glb, report-landmark-tunnel.json).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
mkdir -p build/demo
build/tools/genusmap generate --genus 3 --faces 20000 -o build/demo/genus3.obj
build/tools/genusmap generate --genus 1 --faces 12000 -o build/demo/genus1.obj
build/tools/genusmap morph build/demo/genus3.obj build/demo/genus1.obj -o build/demo/morph.glb \
  --frames 30 --duration 2 --frames-dir build/demo/frames --json build/demo/report.json
printf '{"tunnels": [{"src": 0, "dst": 0}], "silhouette": true}\n' > build/demo/landmarks.json
build/tools/genusmap morph build/demo/genus3.obj build/demo/genus1.obj -o build/demo/morph-landmark-tunnel.glb \
  --frames 30 --duration 2 --landmarks build/demo/landmarks.json --json build/demo/report-landmark-tunnel.json
echo "animated morph written to build/demo/morph.glb: open it in a glTF viewer (the three.js editor, Babylon's"
echo "sandbox, Blender: File > Import > glTF 2.0) and play its animation; keyframes as OBJ in build/demo/frames/"
echo "with SRC's tunnel 0 as a landmark tunnel (mapped onto DST's tunnel, open throughout): build/demo/morph-landmark-tunnel.glb"
