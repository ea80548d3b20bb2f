#!/usr/bin/env bash
# A one-node Slurm cluster on the loopback address for genusmap's Slurm tests and bench: `start`
# installs slurm-wlm and munge from Debian when missing, writes DIR/slurm.conf (two free ports on
# 127.0.0.1, this machine's CPUs, everything under DIR), starts munged (its own key and socket),
# slurmctld and slurmd, waits until the node is idle and writes DIR/env, which sets SLURM_CONF for
# the client commands (sbatch, squeue, scancel, scontrol, sinfo). `stop` cancels the cluster's jobs,
# stops exactly the daemons `start` started (by the pids recorded in DIR, never by name: other
# clusters or a user's daemons may run beside it) and removes DIR. Two clusters in two folders do not
# collide. Accounting is off: a job's state and exit code are read with `scontrol show job`, which
# keeps a finished job for MinJobAge seconds.
# Usage: scripts/slurm_cluster.sh start DIR   (DIR absent or empty)
#        scripts/slurm_cluster.sh stop DIR    (harmless when nothing runs or DIR is gone)
set -euo pipefail

me="genusmap slurm_cluster"
usage() { echo "usage: scripts/slurm_cluster.sh start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
action=$1
[ -n "$2" ] || usage
dir=$(realpath -m -- "$2")
marker=$dir/.genusmap-slurm-cluster
# The order stop goes through: jobs' steps need slurmd, and every daemon needs munged to talk.
daemons=(slurmd slurmctld munged)

sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)

install_missing() {
  local missing=() p
  for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  echo "$me: installing ${missing[*]}" >&2
  # Debian's maintainer scripts start munge and slurm services through invoke-rc.d; a policy that
  # forbids it keeps them from staying up beside (and outliving) the cluster this script starts.
  # An existing policy belongs to the machine and is left as it is.
  local policy=/usr/sbin/policy-rc.d own_policy=0
  if [ ! -e "$policy" ]; then
    printf '#!/bin/sh\n# written by genusmap scripts/slurm_cluster.sh while it installs slurm-wlm\nexit 101\n' |
      "${sudo_cmd[@]}" tee "$policy" > /dev/null
    "${sudo_cmd[@]}" chmod 755 "$policy"
    own_policy=1
  fi
  local rc=0
  { "${sudo_cmd[@]}" apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
      "${missing[@]}" >&2; } || rc=$?
  [ "$own_policy" -eq 0 ] || "${sudo_cmd[@]}" rm -f "$policy"
  [ "$rc" -eq 0 ] || { echo "$me: installing ${missing[*]} failed" >&2; exit "$rc"; }
}

# A TCP port of 127.0.0.1 nobody uses, below the kernel's ephemeral range (so no outgoing
# connection takes it meanwhile) and different from the ones in "$@".
free_port() {
  local port
  for _ in $(seq 200); do
    port=$((20000 + RANDOM % 12000))
    [[ " $* " == *" $port "* ]] && continue
    [ -z "$(ss -Htan "( sport = :$port )" 2>/dev/null)" ] && { echo "$port"; return 0; }
  done
  echo "$me: no free TCP port found on 127.0.0.1" >&2
  return 1
}

# The pid of DAEMON if it is alive and the one this cluster started (its command line names DIR);
# a stale pid file whose number a new process has taken is never trusted.
cluster_pid() {
  local pid
  pid=$(cat "$dir/pid/$1" 2> /dev/null) || return 1
  [[ "$pid" =~ ^[0-9]+$ ]] || return 1
  alive "$pid" && [ "$(cat "/proc/$pid/comm" 2> /dev/null)" = "$1" ] || return 1
  local cmd
  cmd=" $(tr '\0' ' ' < "/proc/$pid/cmdline" 2> /dev/null)" || return 1
  [[ "$cmd" == *[\ =]"$dir/"* ]] || return 1
  echo "$pid"
}

# A daemon that has exited but is not reaped yet (its parent is init, which on some machines reaps
# late) counts as gone.
alive() {
  local stat
  stat=$(cat "/proc/$1/stat" 2> /dev/null) || return 1
  stat=${stat##*) }
  [ "${stat%% *}" != Z ]
}

# SIGTERM, up to 10 s for it to go, then SIGKILL; returns once the process is gone.
end_process() {
  local pid=$1 name=$2
  kill -TERM "$pid" 2> /dev/null || return 0
  for _ in $(seq 100); do
    alive "$pid" || return 0
    sleep 0.1
  done
  echo "$me: $name (pid $pid) still up 10 s after SIGTERM, sending SIGKILL" >&2
  kill -KILL "$pid" 2> /dev/null || return 0
  while alive "$pid"; do sleep 0.1; done
}

holds_dir_file() {
  local fd
  for fd in "$1"/fd/*; do
    [[ "$(readlink "$fd" 2> /dev/null)" == "$dir/"* ]] && return 0
  done
  return 1
}

# A job step's slurmstepd outlives slurmd by design. Those of this cluster hold slurmd's
# log file (DIR/log/slurmd.log); each job script runs in a process group of its own under it, which
# goes with its step.
end_orphan_steps() {
  local p pid victims=() child
  for p in /proc/[0-9]*; do
    pid=${p#/proc/}
    [ "$(cat "$p/comm" 2> /dev/null)" = slurmstepd ] || continue
    holds_dir_file "$p" || continue
    victims+=("$pid")
    for child in $(ps -o pid= --ppid "$pid" 2> /dev/null); do victims+=("-$child"); done
  done
  [ ${#victims[@]} -gt 0 ] || return 0
  echo "$me: killing leftover job steps and their process groups: ${victims[*]}" >&2
  kill -KILL -- "${victims[@]}" 2> /dev/null || true
}

stop_daemons() {
  export SLURM_CONF=$dir/slurm.conf
  local name pid i
  # Cancel every job first, so each gets SIGTERM, KillWait, SIGKILL and its step ends while slurmd
  # can still report it.
  if cluster_pid slurmctld > /dev/null && cluster_pid slurmd > /dev/null; then
    local jobs
    jobs=$(squeue -h -o %A 2> /dev/null | sort -u | tr '\n' ' ') || jobs=
    if [ -n "${jobs// /}" ]; then
      # shellcheck disable=SC2086
      scancel $jobs 2> /dev/null || true
      for i in $(seq 200); do
        [ -z "$(squeue -h -o %A 2> /dev/null)" ] && break
        sleep 0.1
      done
    fi
  fi
  for name in "${daemons[@]}"; do
    pid=$(cluster_pid "$name") || continue
    end_process "$pid" "$name"
  done
  end_orphan_steps
}

log_tails() {
  local f
  for f in "$dir"/log/*.log; do
    [ -s "$f" ] || continue
    echo "--- last lines of $f" >&2
    tail -n 15 "$f" >&2
  done
}

fail() {
  echo "$me: $*" >&2
  exit 1
}

# Runs when start exits before the cluster is up: the daemons go, the folder (logs) stays.
abort_start() {
  local rc=$?
  trap - EXIT
  log_tails
  stop_daemons
  echo "$me: start failed; daemons stopped, logs kept in $dir (scripts/slurm_cluster.sh stop $dir removes it)" >&2
  exit $((rc == 0 ? 1 : rc))
}

wait_for() {  # SECONDS WHAT COMMAND...
  local limit=$1 what=$2
  shift 2
  for _ in $(seq $((limit * 10))); do
    "$@" > /dev/null 2>&1 && return 0
    sleep 0.1
  done
  fail "$what not ready after $limit s"
}

node_idle() {
  [ "$(sinfo -h -N -n "$host" -o %T 2> /dev/null)" = idle ]
}

start() {
  if [ -e "$dir" ] && { [ ! -d "$dir" ] || [ -n "$(ls -A "$dir")" ]; }; then
    fail "$dir exists and is not an empty folder"
  fi
  local t0=$SECONDS
  install_missing
  local t_install=$((SECONDS - t0))

  mkdir -p "$dir"
  trap abort_start EXIT
  touch "$marker"
  mkdir -m 700 "$dir/state" "$dir/spool" "$dir/log" "$dir/pid"
  # munged wants the folder of its socket open to everyone (a job of another user authenticates
  # through it); the key inside stays readable by its owner only.
  mkdir -m 755 "$dir/munge"
  host=$(hostname -s)
  local ctld_port d_port user
  ctld_port=$(free_port)
  d_port=$(free_port "$ctld_port")
  user=$(id -un)
  export SLURM_CONF=$dir/slurm.conf

  # KillWait: a cancelled or timed-out task gets SIGTERM, then SIGKILL 5 s later.
  # MinJobAge: a finished job (its state, ExitCode) stays visible to `scontrol show job` this many
  # seconds, the only record without accounting.
  # NoCtldInAddrAny, NoInAddrAny: slurmctld and slurmd listen on their addresses here (127.0.0.1),
  # not on every interface as they otherwise do.
  # config_overrides: the node is what this file says, so no hardware detail (sockets, memory)
  # drains it.
  cat > "$SLURM_CONF" << EOF
# One-node loopback cluster written by genusmap scripts/slurm_cluster.sh; stop it with
# scripts/slurm_cluster.sh stop $dir
ClusterName=genusmap
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/pid/slurmctld
SlurmdPidFile=$dir/pid/slurmd
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
MailProg=/bin/true
ReturnToService=2
SlurmdParameters=config_overrides
JobRequeue=1
KillWait=5
MinJobAge=300
InactiveLimit=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=genusmap Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

  # munged with a key of its own: the cluster trusts no other munged on the machine.
  mungekey --create --keyfile="$dir/munge/munge.key" 2> "$dir/log/mungekey.log" ||
    fail "mungekey could not create $dir/munge/munge.key"
  munged --force --socket="$dir/munge/munge.sock" --key-file="$dir/munge/munge.key" \
    --seed-file="$dir/munge/munged.seed" --pid-file="$dir/pid/munged" \
    --log-file="$dir/log/munged.log" 2>> "$dir/log/munged.log" || fail "munged did not start"
  wait_for 10 munged munge -n -S "$dir/munge/munge.sock"

  slurmctld -f "$SLURM_CONF" -i 2>> "$dir/log/slurmctld.log" || fail "slurmctld did not start"
  wait_for 30 slurmctld scontrol ping
  slurmd -f "$SLURM_CONF" 2>> "$dir/log/slurmd.log" || fail "slurmd did not start"
  local i name
  for i in $(seq 600); do
    node_idle && break
    [ "$i" -lt 600 ] || fail "node $host not idle after 60 s (sinfo: $(sinfo -h -N -o '%N %T' 2>&1))"
    sleep 0.1
  done
  for name in "${daemons[@]}"; do
    cluster_pid "$name" > /dev/null || fail "$name is not running"
  done

  printf '# source this file to use the genusmap test cluster in %s\nexport SLURM_CONF=%s\n' \
    "$dir" "$SLURM_CONF" > "$dir/env"
  trap - EXIT
  echo "$me: cluster up in $((SECONDS - t0)) s (install $t_install s): node $host, $(nproc) CPUs," \
    "slurmctld 127.0.0.1:$ctld_port, slurmd 127.0.0.1:$d_port; source $dir/env"
}

stop() {
  if [ ! -e "$dir" ]; then
    echo "$me: $dir is gone, nothing to stop" >&2
    return 0
  fi
  [ -e "$marker" ] || fail "$dir is not a folder scripts/slurm_cluster.sh start made; left alone"
  local t0=$SECONDS
  stop_daemons
  rm -rf -- "$dir"
  echo "$me: cluster in $dir stopped and removed in $((SECONDS - t0)) s"
}

case $action in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
