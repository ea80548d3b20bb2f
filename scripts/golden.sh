#!/usr/bin/env bash
# Output bytes of every genusmap command on generated pairs and on the shared meshes, as SHA-256
# hashes, compared with tests/golden/outputs.sha256 (check) or written into it (record).
# A refactoring keeps every hash. A change of behaviour re-records them and says why in its commit.
# Reports are hashed with their timing keys ("seconds", "stage_seconds", "..._per_second") removed.
# Runs whose input is missing (no ../shared/meshes) are skipped and named.
# Usage: scripts/golden.sh check|record [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-check}
build=${2:-build}
[ "$mode" = check ] || [ "$mode" = record ] || { echo "usage: scripts/golden.sh check|record [BUILD_DIR]" >&2; exit 2; }
tool=$PWD/$build/tools/genusmap
[ -x "$tool" ] || { echo "golden: $tool not built" >&2; exit 2; }
golden=$PWD/tests/golden/outputs.sha256
meshes=$PWD/../shared/meshes
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# Every path a command sees is relative (../gen/..., ../meshes/...), so reports and messages do not
# depend on where the clone or the scratch folder is.
[ -d "$meshes" ] && ln -s "$meshes" meshes
mkdir -p gen
hashes=$work/hashes.txt
: > "$hashes"
skipped=0

strip_timings() {
  python3 -c '
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items()
                if k not in ("seconds", "stage_seconds") and not k.endswith("_per_second")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
text = sys.stdin.read()
try:
    documents = [json.loads(text)]
except ValueError:
    documents = [json.loads(line) for line in text.splitlines() if line.strip()]
for d in documents:
    print(json.dumps(strip(d), sort_keys=True))
'
}

# hash NAME FILE...: one line per file, named NAME/basename.
hash() {
  local name=$1; shift
  local f
  for f in "$@"; do
    [ -f "$f" ] || { echo "golden: $name did not write $(basename "$f")" >&2; echo "missing  $name/$(basename "$f")" >> "$hashes"; continue; }
    case "$f" in
      *.json) local stripped
              stripped=$(strip_timings < "$f") || { echo "golden: $f is not JSON" >&2; exit 1; }
              echo "$(sha256sum <<< "$stripped" | cut -d' ' -f1)  $name/$(basename "$f")" >> "$hashes" ;;
      *) echo "$(sha256sum < "$f" | cut -d' ' -f1)  $name/$(basename "$f")" >> "$hashes" ;;
    esac
  done
}

# run NAME CMD...: runs CMD in NAME/ with its standard output, standard error and exit code kept.
run() {
  local name=$1; shift
  mkdir -p "$name"
  local code=0
  (cd "$name" && "$@" > stdout.txt 2> stderr.txt) || code=$?
  echo "$code" > "$name/exit.txt"
}

# json_out NAME: NAME's standard output is a JSON report: NAME/report.json, hashed without timings.
json_out() { cp "$1/stdout.txt" "$1/report.json"; }

have() {
  local f
  for f in "$@"; do
    [ -f "$meshes/$f" ] || { echo "golden: skipped runs on $f (not in $meshes)" >&2; skipped=$((skipped + 1)); return 1; }
  done
}

g=$tool
# Generated pairs: the demo's genus-3 -> genus-1 (also with a landmark tunnel) and genus-2 -> genus-0.
run gen "$g" generate --genus 3 --faces 20000 -o genus3.obj
(cd gen && "$g" generate --genus 1 --faces 12000 -o genus1.obj \
  && "$g" generate --genus 2 --faces 6000 -o genus2.ply && "$g" generate --genus 0 --faces 3000 -o genus0.off)
hash gen gen/genus3.obj gen/genus1.obj gen/genus2.ply gen/genus0.off
G=../gen
run demo "$g" morph "$G/genus3.obj" "$G/genus1.obj" -o morph.glb --frames 30 --duration 2 --frames-dir frames \
  --json report.json
hash demo demo/morph.glb demo/report.json demo/frames/*.obj demo/exit.txt
printf '{"tunnels": [{"src": 0, "dst": 0}], "silhouette": true}\n' > gen/landmarks.json
run demo-landmark "$g" morph "$G/genus3.obj" "$G/genus1.obj" -o morph.glb --frames 30 --landmarks "$G/landmarks.json" \
  --json report.json
hash demo-landmark demo-landmark/morph.glb demo-landmark/report.json demo-landmark/exit.txt
run gen-map "$g" map "$G/genus2.ply" "$G/genus0.off" -o meta.glb --json
json_out gen-map
hash gen-map gen-map/meta.glb gen-map/report.json gen-map/exit.txt
run gen-morph "$g" morph "$G/genus2.ply" "$G/genus0.off" -o morph.gltf --frames 9 --frames-dir frames \
  --preview sheet.png --subdiv 1 --json report.json
hash gen-morph gen-morph/morph.gltf gen-morph/sheet.png gen-morph/report.json gen-morph/frames/*.obj gen-morph/exit.txt
run gen-loops "$g" loops "$G/genus3.obj" --json -o loops.glb
hash gen-loops gen-loops/loops.glb gen-loops/stdout.txt gen-loops/exit.txt
"$g" generate --genus 3 --faces 4000 -o gen/plate3.obj
hash gen gen/plate3.obj
run gen-loops-retrace "$g" loops "$G/plate3.obj" --json --tunnel-orientation 1:0,0,1:1,0,0 -o loops.obj
hash gen-loops-retrace gen-loops-retrace/loops.obj gen-loops-retrace/stdout.txt gen-loops-retrace/exit.txt
run gen-loops-refused "$g" loops "$G/genus2.ply" --tunnel-orientation 1:1,0,0:0,0,-1 -o loops.obj
hash gen-loops-refused gen-loops-refused/stderr.txt gen-loops-refused/exit.txt
run gen-refine "$g" refine ../gen-morph/morph.gltf -o refined.glb --level 1 --json report.json
hash gen-refine gen-refine/refined.glb gen-refine/report.json gen-refine/exit.txt
printf '{"jobs": [{"src": "gen/genus2.ply", "dst": "gen/genus0.off", "out": "batch/a.glb", "frames": 5},
 {"src": "gen/genus0.off", "dst": "gen/genus2.ply", "out": "batch/b.glb", "frames": 4, "subdiv": 1},
 {"src": "gen/missing.obj", "dst": "gen/genus0.off", "out": "batch/c.glb"}]}\n' > manifest.json
mkdir -p batch
run batch "$g" batch ../manifest.json -j 2 --summary summary.json
hash batch batch/a.glb batch/b.glb batch/summary.json batch/exit.txt

# The shared meshes: info on every one (also the bad ones), loops, maps, morphs and refinements.
if [ -d "$meshes" ]; then
  M=../meshes
  for f in $(cd "$meshes" && ls *.obj *.off bad/*.obj | sort); do
    name=info-$(echo "$f" | tr / -)
    run "$name" "$g" info "$M/$f" --json
    hash "$name" "$name/stdout.txt" "$name/stderr.txt" "$name/exit.txt"
  done
  run info-text "$g" info "$M/fertility.off"
  hash info-text info-text/stdout.txt
  for f in torus-25v.obj torus-1600v.obj kitten-750v.obj skull-5k.obj 3holes.off fertility.off bad/hand-open-boundary.obj; do
    have "$f" || continue
    name=loops-$(basename "${f%.*}")
    run "$name" "$g" loops "$M/$f" --json -o loops.obj
    hash "$name" "$name/stdout.txt" "$name/stderr.txt" "$name/exit.txt"
    [ -f "$name/loops.obj" ] && hash "$name" "$name/loops.obj"
  done
  for pair in kitten-750v.obj:bunny-3k.off 3holes.off:fertility.off fish-945v.obj:knight-502v.off \
              torus-2304v.obj:spot.obj cube-26v.obj:torus-25v.obj; do
    a=${pair%%:*}; b=${pair##*:}
    have "$a" "$b" || continue
    name=map-${a%.*}-${b%.*}
    run "$name" "$g" map "$M/$a" "$M/$b" -o meta.glb --json
    json_out "$name"
    hash "$name" "$name/meta.glb" "$name/report.json" "$name/exit.txt"
  done
  for pair in skull-5k.obj:elephant.obj spot.obj:cow.off fertility.off:armadillo-14k.obj \
              bunny-30k.obj:kitten-750v.obj 3holes.off:torus-1600v.obj; do
    a=${pair%%:*}; b=${pair##*:}
    have "$a" "$b" || continue
    name=morph-${a%.*}-${b%.*}
    run "$name" "$g" morph "$M/$a" "$M/$b" -o morph.glb --frames 12 --preview sheet.png --json report.json
    hash "$name" "$name/morph.glb" "$name/sheet.png" "$name/report.json" "$name/exit.txt"
  done
  if have skull-5k.obj fertility.off; then
    printf '{"vertices": [{"src": [0.0, 0.5, 0.3], "dst": [0.0, 0.2, 0.1]}], "tunnels": [{"src": 0, "dst": 1}]}\n' \
      > landmarks-skull.json
    run morph-landmarks "$g" morph "$M/skull-5k.obj" "$M/fertility.off" -o morph.glb --frames 6 \
      --landmarks ../landmarks-skull.json --json report.json
    hash morph-landmarks morph-landmarks/stderr.txt morph-landmarks/exit.txt
    [ -f morph-landmarks/morph.glb ] && hash morph-landmarks morph-landmarks/morph.glb morph-landmarks/report.json
  fi
  for spec in spot-829v.obj:loop:2:obj fandisk.off:catmark:1:ply torus-100v.obj:bilinear:3:glb; do
    IFS=: read -r f scheme level ext <<< "$spec"
    have "$f" || continue
    name=refine-${f%.*}-$scheme
    run "$name" "$g" refine "$M/$f" -o "refined.$ext" --level "$level" --scheme "$scheme" --json report.json
    hash "$name" "$name/refined.$ext" "$name/report.json" "$name/exit.txt"
  done
  run bad-morph "$g" morph "$M/bad/beetle-nonmanifold.obj" "$M/spot.obj" -o morph.glb
  hash bad-morph bad-morph/stderr.txt bad-morph/exit.txt
else
  echo "golden: skipped the shared meshes ($meshes is absent)" >&2
  skipped=$((skipped + 1))
fi

sort -k2 "$hashes" -o "$hashes"
if [ "$mode" = record ]; then
  mkdir -p "$(dirname "$golden")"
  cp "$hashes" "$golden"
  echo "golden: recorded $(wc -l < "$hashes") hashes into tests/golden/outputs.sha256" >&2
  exit 0
fi
# check: every hash computed here must be the recorded one; a recorded output not produced here
# is a failure unless its run was skipped for a missing input.
status=0
if ! diff <(cut -d' ' -f3 "$hashes") <(cut -d' ' -f3 "$golden") > /dev/null; then
  missing=$(comm -13 <(cut -d' ' -f3 "$hashes" | sort) <(cut -d' ' -f3 "$golden" | sort) | wc -l)
  extra=$(comm -23 <(cut -d' ' -f3 "$hashes" | sort) <(cut -d' ' -f3 "$golden" | sort))
  [ -n "$extra" ] && { echo "golden: outputs not in the record: $extra" >&2; status=1; }
  if [ "$missing" -gt 0 ] && [ "$skipped" -eq 0 ]; then
    echo "golden: $missing recorded outputs were not produced" >&2
    status=1
  fi
fi
changed=$(join -1 2 -2 2 <(sort -k2 "$hashes") <(sort -k2 "$golden") | awk '$2 != $3 {print $1}')
if [ -n "$changed" ]; then
  echo "golden: these outputs changed:" >&2
  echo "$changed" | sed 's/^/  /' >&2
  status=1
fi
[ $status -eq 0 ] && echo "golden: $(wc -l < "$hashes") outputs byte-identical to the record" >&2
exit $status
