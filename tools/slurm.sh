#!/usr/bin/env bash
# A one-machine Slurm cluster for the farm's tests and for trying `facewarp farm` without a farm:
# one controller and one node with this machine's CPUs and memory, munge for authentication, on the
# loopback only. As root (it installs Debian's packages and writes /etc/slurm/slurm.conf).
#   tools/slurm.sh start    install what is missing, configure, start, wait until the node takes jobs
#   tools/slurm.sh stop     stop the daemons (the configuration stays)
#   tools/slurm.sh status   what sinfo says
set -euo pipefail

conf=/etc/slurm/slurm.conf
marker="# written by facewarp's tools/slurm.sh"
state=/var/lib/facewarp-slurm
logs=/var/log/facewarp-slurm
run=/run/facewarp-slurm

need_root() {
  if [ "$(id -u)" != 0 ]; then
    echo "tools/slurm.sh: run as root (it installs packages and starts daemons)" >&2
    exit 1
  fi
}

install() {
  local missing=()
  for package in slurm-wlm munge procps; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "tools/slurm.sh: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null || {
      apt-get update -q >/dev/null
      apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
    }
  fi
}

configure() {
  if [ -f "$conf" ] && ! grep -q "^$marker" "$conf"; then
    echo "tools/slurm.sh: $conf exists and is not this script's; leaving it (and this cluster) alone" >&2
    exit 1
  fi
  mkdir -p /etc/slurm "$state/ctld" "$state/d" "$logs" "$run"
  local host node
  host=$(hostname -s)
  # This machine as slurmd sees it (CPUs, sockets, cores, memory), on the loopback.
  node=$(slurmd -C | head -n 1)
  cat > "$conf.tmp" <<CONF
$marker
ClusterName=facewarp-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$run/slurmctld.pid
SlurmdPidFile=$run/slurmd.pid
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MaxArraySize=100001
# Start what is queued promptly (a test cluster: jobs of seconds).
SchedulerParameters=bf_interval=1,sched_interval=1
MaxJobCount=200000
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  mv "$conf.tmp" "$conf"
}

# Whether munged answers (a credential can be made).
munge_answers() { munge -n < /dev/null > /dev/null 2>&1; }

start_munge() {
  if munge_answers; then return; fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --force 2>/dev/null || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
  fi
  chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
  chmod 0700 /etc/munge
  chmod 0400 /etc/munge/munge.key
  # A munged still shutting down holds its socket for a moment.
  for _ in $(seq 1 25); do pgrep -x munged > /dev/null || break; sleep 0.2; done
  if id munge > /dev/null 2>&1; then
    su -s /bin/sh munge -c munged 2> /dev/null || munged --force
  else
    munged --force
  fi
  for _ in $(seq 1 50); do munge_answers && return; sleep 0.1; done
  echo "tools/slurm.sh: munged does not answer; see /var/log/munge/munged.log" >&2
  exit 1
}

start() {
  need_root
  install
  configure
  start_munge
  pgrep -x slurmctld >/dev/null || slurmctld -f "$conf"
  pgrep -x slurmd >/dev/null || slurmd -f "$conf"
  # The node takes jobs once it is idle (or mixed/allocated, when jobs already run).
  for _ in $(seq 1 60); do
    if sinfo --noheader --format=%T 2>/dev/null | grep -Eq "^(idle|mixed|allocated)"; then
      echo "tools/slurm.sh: cluster facewarp-local up: $(sinfo --noheader --format='%D node(s), %c CPUs, partition %P')"
      return
    fi
    # A node that came back after a stop may be down; tell the controller it is fine.
    scontrol update nodename="$(hostname -s)" state=resume >/dev/null 2>&1 || true
    sleep 1
  done
  echo "tools/slurm.sh: the node did not come up; see $logs/slurmctld.log and $logs/slurmd.log" >&2
  sinfo >&2 || true
  exit 1
}

stop() {
  need_root
  for daemon in slurmd slurmctld; do
    if pgrep -x "$daemon" >/dev/null; then
      pkill -x "$daemon" || true
      for _ in $(seq 1 50); do pgrep -x "$daemon" >/dev/null || break; sleep 0.2; done
      pkill -9 -x "$daemon" 2>/dev/null || true
    fi
  done
  echo "tools/slurm.sh: stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) sinfo ;;
  *)
    echo "usage: tools/slurm.sh start|stop|status" >&2
    exit 2
    ;;
esac
