#!/usr/bin/env bash
# The Slurm batch benchmark: one manifest of generated pairs (genusmap generate, genus 0-3, 5k-20k
# faces) and the shared real pairs of ../shared/meshes (skipped with a message when absent), run
#   - locally: genusmap --threads 2 batch MANIFEST --summary S, the baseline;
#   - as a Slurm job array on a one-node cluster on 127.0.0.1 that the bench starts itself
#     (scripts/slurm_cluster.sh), one run per layout TASKSxCPUS (default 1x2 and 2x1): genusmap batch
#     MANIFEST --slurm DIR --tasks T --cpus-per-task C, then DIR/submit.sh, waiting until squeue no
#     longer lists the array or its merge job; the wall time runs from the submission to the end of the
#     merge job (the time DIR/merge.exit is written);
#   - with --cache, once on an empty cache (every job computed and published) and once more on the
#     warm cache (a cache hit for every job that passed its checks).
# Every run writes its own output folder. Prints one table: wall time, pairs per minute, the overhead
# of the array beside the local run (in all and per task), the ok/failed/cached lines of each summary
# and whether each run's GLBs are byte-identical to the local run's. A pair that fails its quality
# checks is the tool's finding, not an error of the bench (such a pair gets no cache entry, so the
# warm run computes it again). The load average is printed with every run: another user of the CPUs
# skews the figures. The cluster and the temporary folder are removed at the end, however it ends;
# nothing but the loopback address is contacted.
# Usage: bench/slurm_batch_bench.sh [--tool PATH] [--layouts 1x2,2x1] [--meshes DIR] [--frames N]
#                                   [--timeout SECONDS]
#   --tool     the genusmap binary (default build/tools/genusmap)
#   --layouts  the array runs, TASKSxCPUS_PER_TASK, comma-separated; the last one also runs the cache
#   --meshes   the shared meshes (default ../shared/meshes)
#   --frames   frames of every pair (default 30)
#   --timeout  longest wait for one array run (default 1800 s); the run is cancelled after it
# Also run by: bash scripts/bench.sh [BUILD_DIR] --slurm [options] (with BUILD_DIR's tool).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
me="genusmap slurm_batch_bench"

tool=$root/build/tools/genusmap
layouts=1x2,2x1
meshes=$root/../shared/meshes
frames=30
timeout=1800
usage() {
  sed -n '/^# Usage:/,/^# Also run by/s/^# \{0,1\}//p' "$0" >&2
  exit 2
}
while [ $# -gt 0 ]; do
  case $1 in
    --tool) [ $# -ge 2 ] || usage; tool=$2; shift 2 ;;
    --layouts) [ $# -ge 2 ] || usage; layouts=$2; shift 2 ;;
    --meshes) [ $# -ge 2 ] || usage; meshes=$2; shift 2 ;;
    --frames) [ $# -ge 2 ] || usage; frames=$2; shift 2 ;;
    --timeout) [ $# -ge 2 ] || usage; timeout=$2; shift 2 ;;
    -h | --help) usage ;;
    *) echo "$me: unknown option '$1'" >&2; usage ;;
  esac
done
[[ "$frames" =~ ^[1-9][0-9]*$ ]] || { echo "$me: --frames needs a positive integer" >&2; exit 2; }
[[ "$timeout" =~ ^[1-9][0-9]*$ ]] || { echo "$me: --timeout needs a positive integer" >&2; exit 2; }
IFS=, read -r -a layout_list <<< "$layouts"
for layout in "${layout_list[@]}"; do
  [[ "$layout" =~ ^[1-9][0-9]*x[1-9][0-9]*$ ]] || { echo "$me: bad layout '$layout' (TASKSxCPUS)" >&2; exit 2; }
done
[ ${#layout_list[@]} -gt 0 ] || usage
if ! tool=$(realpath -e -- "$tool" 2> /dev/null) || [ ! -x "$tool" ]; then
  echo "$me: no genusmap binary at the --tool path (build it, or give --tool PATH)" >&2
  exit 2
fi

# genusmap's --slurm and --cache take no path with spaces or quotes (they go into #SBATCH lines).
work=$(mktemp -d "${TMPDIR:-/tmp}/genusmap-slurm-bench.XXXXXX")
[[ "$work" =~ ^[A-Za-z0-9_./+-]+$ ]] || { rm -rf -- "$work"; echo "$me: TMPDIR has spaces or quotes" >&2; exit 2; }
cluster=$work/cluster
cluster_started=0
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ "$cluster_started" = 1 ]; then
    bash "$root/scripts/slurm_cluster.sh" stop "$cluster" >&2 || rc=1
  fi
  rm -rf -- "$work"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

now() { date +%s.%N; }
load1() { cut -d' ' -f1 /proc/loadavg; }
echo "genusmap Slurm batch bench: $tool ($("$tool" --version 2>/dev/null || echo 'version unknown')), $(nproc) CPUs"
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"

# --- the manifest's pairs: SRC DST, absolute paths ---
mkdir -p "$work/inputs"
sources=()
targets=()
generated() {  # GENUS FACES -> path of the generated surface (made once)
  local path=$work/inputs/genus$1-$2.obj
  [ -f "$path" ] || "$tool" -q generate --genus "$1" --faces "$2" -o "$path" > /dev/null
  echo "$path"
}
# Six pairs of genus 0-3, 5k-20k faces: genus up, down and the same, small onto large and back.
for spec in "0 5000 1 10000" "1 20000 3 5000" "2 5000 0 20000" "3 10000 2 20000" "1 10000 1 15000" \
            "0 15000 3 10000"; do
  read -r g1 f1 g2 f2 <<< "$spec"
  sources+=("$(generated "$g1" "$f1")")
  targets+=("$(generated "$g2" "$f2")")
done
generated_pairs=${#sources[@]}
if [ -d "$meshes" ]; then
  meshes=$(realpath -- "$meshes")
  for pair in spot.obj:cow.off kitten-750v.obj:bunny-3k.off fertility.off:armadillo-14k.obj \
              skull-5k.obj:elephant.obj 3holes.off:fertility.off fish-945v.obj:knight-502v.off \
              torus-2304v.obj:spot.obj; do
    src=$meshes/${pair%%:*} dst=$meshes/${pair##*:}
    if [ -f "$src" ] && [ -f "$dst" ]; then
      sources+=("$src")
      targets+=("$dst")
    else
      echo "shared pair ${pair/:/->} skipped: a mesh is missing in $meshes"
    fi
  done
else
  echo "shared pairs skipped: $meshes is absent"
fi
pairs=${#sources[@]}
echo "manifest: $pairs pairs ($generated_pairs generated, $((pairs - generated_pairs)) shared), $frames frames each"

json_string() {
  local s=${1//\\/\\\\}
  printf '"%s"' "${s//\"/\\\"}"
}
# A run's own manifest: the same jobs, outputs in RUN/out (so no run skips a job as up to date).
write_manifest() {  # RUN_FOLDER
  local run=$1 i sep=
  mkdir -p "$run/out"
  {
    printf '{"jobs":[\n'
    for i in "${!sources[@]}"; do
      printf '%s{"src":%s,"dst":%s,"out":%s,"frames":%d}' "$sep" "$(json_string "${sources[$i]}")" \
        "$(json_string "${targets[$i]}")" "$(json_string "$run/out/job-$i.glb")" "$frames"
      sep=$',\n'
    done
    printf '\n]}\n'
  } > "$run/manifest.json"
}

status_count() {  # SUMMARY STATUS
  local n
  n=$(grep -c "\"status\":\"$2\"" "$1" 2> /dev/null) || n=0
  echo "$n"
}

# One table row per run: mode, wall seconds, exit status, load average at its start, summary file.
rows=()
local_wall=
same_glbs() {  # RUN_FOLDER -> "k/n" of its GLBs identical to the local run's
  local run=$1 i same=0
  for i in "${!sources[@]}"; do
    cmp -s "$work/runs/local/out/job-$i.glb" "$run/out/job-$i.glb" && same=$((same + 1))
  done
  echo "$same/$pairs"
}

# --- (1) local ---
run=$work/runs/local
write_manifest "$run"
echo "running locally: genusmap --threads 2 batch MANIFEST --summary S"
load=$(load1)
t0=$(now)
rc=0
"$tool" -q --threads 2 batch "$run/manifest.json" --summary "$run/summary.jsonl" || rc=$?
t1=$(now)
local_wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
rows+=("local --threads 2|1|$local_wall|$rc|$load|$run")

# --- (2), (3) the Slurm array ---
echo "starting a one-node Slurm cluster on 127.0.0.1"
t0=$SECONDS
cluster_started=1
bash "$root/scripts/slurm_cluster.sh" start "$cluster"
# shellcheck disable=SC1091
source "$cluster/env"
echo "cluster up in $((SECONDS - t0)) s"

# Where an array run's time went, as slurmctld recorded it (whole seconds): from the submission to the
# first task's start, from the last task's end to the merge job's start. Without accounting these
# records last MinJobAge seconds, long enough for the table.
notes=()
epoch_of() { date -d "$1" +%s 2> /dev/null || echo; }
schedule_note() {  # NAME ARRAY_ID MERGE_ID
  local submit='' first='' last='' merge_start='' line word t
  while read -r line; do
    for word in $line; do
      case $word in SubmitTime=* | StartTime=* | EndTime=*) ;; *) continue ;; esac
      t=$(epoch_of "${word#*=}")
      [ -n "$t" ] || continue
      case $word in
        SubmitTime=*) if [ -z "$submit" ] || [ "$t" -lt "$submit" ]; then submit=$t; fi ;;
        StartTime=*) if [ -z "$first" ] || [ "$t" -lt "$first" ]; then first=$t; fi ;;
        EndTime=*) if [ -z "$last" ] || [ "$t" -gt "$last" ]; then last=$t; fi ;;
      esac
    done
  done < <(scontrol -o show job "$2" 2> /dev/null)
  merge_start=$(scontrol -o show job "$3" 2> /dev/null | sed -n 's/.* StartTime=\([^ ]*\).*/\1/p')
  merge_start=$(epoch_of "$merge_start")
  if [ -n "$submit" ] && [ -n "$first" ] && [ -n "$last" ] && [ -n "$merge_start" ]; then
    echo "$1: submission to first task $((first - submit)) s, tasks $((last - first)) s," \
      "last task to merge start $((merge_start - last)) s"
  else
    echo "$1: slurmctld no longer reports its jobs' times"
  fi
}

array_run() {  # NAME TASKS CPUS [CACHE]
  local name=$1 tasks=$2 cpus=$3 cache=${4:-}
  local run=$work/runs/${name// /-}
  write_manifest "$run"
  local args=("$run/manifest.json" --slurm "$run/slurm" --tasks "$tasks" --cpus-per-task "$cpus")
  [ -z "$cache" ] || args+=(--cache "$cache")
  "$tool" -q batch "${args[@]}" > /dev/null
  echo "running as a Slurm array: $name"
  local load ids array merge start end waited=0 queue
  load=$(load1)
  start=$(now)
  ids=$(bash "$run/slurm/submit.sh")
  read -r _ array _ merge <<< "$ids"
  [ -n "$merge" ] || { echo "$me: submit.sh printed '$ids', not 'array ID merge ID'" >&2; exit 1; }
  # A job that has left squeue is done; an unknown id (purged after MinJobAge) is done too. Any
  # other failure of squeue (slurmctld busy) is asked again.
  while true; do
    if queue=$(squeue -h -j "$array,$merge" 2>&1); then
      [ -n "$queue" ] || break
    elif [[ "$queue" == *"Invalid job id"* ]]; then
      break
    fi
    if awk -v a="$start" -v b="$(now)" -v t="$timeout" 'BEGIN { exit !(b - a > t) }'; then
      echo "$me: $name still queued or running after $timeout s; cancelled" >&2
      scancel "$array" "$merge" 2> /dev/null || true
      waited=1
      break
    fi
    sleep 0.1
  done
  end=$(now)
  local rc=missing
  if [ -f "$run/slurm/merge.exit" ]; then
    end=$(date -r "$run/slurm/merge.exit" +%s.%N)
    rc=$(cat "$run/slurm/merge.exit")
  elif [ "$waited" = 0 ]; then
    echo "$me: $name: the merge job wrote no merge.exit; last lines of its logs:" >&2
    tail -n 5 "$run/slurm/logs/"*.log >&2 2> /dev/null || true
  fi
  local wall
  wall=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.2f", b - a }')
  rows+=("$name|$tasks|$wall|$rc|$load|$run")
  notes+=("$(schedule_note "$name" "$array" "$merge")")
  [ -f "$run/slurm/summary.jsonl" ] && cp "$run/slurm/summary.jsonl" "$run/summary.jsonl"
  return 0
}

for layout in "${layout_list[@]}"; do
  array_run "array ${layout}" "${layout%x*}" "${layout#*x}"
done
last=${layout_list[${#layout_list[@]}-1]}
array_run "array ${last} cache cold" "${last%x*}" "${last#*x}" "$work/cache"
array_run "array ${last} cache warm" "${last%x*}" "${last#*x}" "$work/cache"

# --- the table ---
echo
echo "wall: local from start to exit; array from submit.sh to the end of the merge job."
echo "overhead: array wall - local wall, in all and per array task. load: 1-minute load average at the run's start."
printf '%-26s %5s %8s %9s %10s %9s %4s %6s %6s %9s %5s %5s\n' mode pairs "wall s" pairs/min \
  "overhead s" "per task" ok failed cached "same GLBs" exit load
for row in "${rows[@]}"; do
  IFS='|' read -r name tasks wall rc load run <<< "$row"
  summary=$run/summary.jsonl
  if [ "$name" = "local --threads 2" ]; then
    overhead=- per_task=- same=-
  else
    overhead=$(awk -v a="$wall" -v b="$local_wall" 'BEGIN { printf "%+.2f", a - b }')
    per_task=$(awk -v a="$wall" -v b="$local_wall" -v t="$tasks" 'BEGIN { printf "%+.2f", (a - b) / t }')
    same=$(same_glbs "$run")
  fi
  rate=$(awk -v n="$pairs" -v w="$wall" 'BEGIN { if (w > 0) printf "%.1f", 60 * n / w; else print "-" }')
  printf '%-26s %5d %8s %9s %10s %9s %4d %6d %6d %9s %5s %5s\n' "$name" "$pairs" "$wall" "$rate" \
    "$overhead" "$per_task" "$(status_count "$summary" ok)" "$(status_count "$summary" failed)" \
    "$(status_count "$summary" cached)" "$same" "$rc" "$load"
done
echo
identical=1
for row in "${rows[@]:1}"; do
  IFS='|' read -r name _ _ _ _ run <<< "$row"
  same=$(same_glbs "$run")
  [ "$same" = "$pairs/$pairs" ] || { identical=0; echo "GLBs of $name: only $same byte-identical to the local run's"; }
done
[ "$identical" = 0 ] || echo "GLBs: every array run's $pairs GLBs are byte-identical to the local run's."
local_failed=$(status_count "$work/runs/local/summary.jsonl" failed)
warm=$work/runs/array-${last}-cache-warm/summary.jsonl
echo "warm cache: $(status_count "$warm" cached) of $pairs jobs were cache hits; the $local_failed pairs" \
  "that fail their checks have no cache entry (a rerun retries them) and were computed again."
echo "exit: the run's exit status (1 when a pair failed its checks)."
echo "scheduling, as slurmctld recorded it (whole seconds):"
printf '  %s\n' "${notes[@]}"
echo "pairs that failed their checks in the local run (the tool's finding, not an error of the bench):"
sed -n 's/.*"dst":"\([^"]*\)".*"error":"\([^"]*\)".*"src":"\([^"]*\)".*"status":"failed".*/  \3 -> \1: \2/p' \
  "$work/runs/local/summary.jsonl" | sed "s#$work/inputs/##g; s#$meshes/##g"
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
