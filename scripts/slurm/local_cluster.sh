#!/usr/bin/env bash
# A real single-node Slurm cluster for tests and for trying submit.sh on one machine (Debian's
# slurmctld, slurmd, slurm-client and munge; no systemd: the daemons are started here and
# stopped by PID). Needs root.
# usage: SLURM_CI_DIR=/tmp/slurm-ci scripts/slurm/local_cluster.sh up|down
#   up:   writes $SLURM_CI_DIR/slurm.conf (one node `localhost`, this machine's CPUs), starts
#         munged, slurmctld and slurmd, and waits until the node is idle (about 2 s).
#   down: stops the daemons it started (a munged that was already running is reused, not
#         started, and left running).
# Clients need `export SLURM_CONF=$SLURM_CI_DIR/slurm.conf`. SLURM_CI_PORTS="CTLD D" chooses the
# daemons' TCP ports (default "6817 6818", Slurm's), so two clusters can be up at once.
set -euo pipefail
R=${SLURM_CI_DIR:?set SLURM_CI_DIR to a scratch folder (the same for up and down)}; export SLURM_CONF=$R/slurm.conf
w(){ for i in $(seq 200); do kill -0 "$1" 2>/dev/null || return 0; sleep 0.05; done; return 1; }
CPUS=$(nproc)
read -r CTLD_PORT D_PORT <<<"${SLURM_CI_PORTS:-6817 6818}"
case "${1:-}" in up|down) ;; *) echo "usage: $0 up|down" >&2; exit 2;; esac
if [ "$1" = up ]; then
  rm -rf "$R"; mkdir -p "$R"/{ctld,spool,log}
  cat > "$SLURM_CONF" <<EOF
ClusterName=ci
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$D_PORT
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$R/ctld
SlurmdSpoolDir=$R/spool
SlurmctldPidFile=$R/slurmctld.pid
SlurmdPidFile=$R/slurmd.pid
SlurmctldLogFile=$R/log/slurmctld.log
SlurmdLogFile=$R/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$CPUS Sockets=1 CoresPerSocket=$CPUS ThreadsPerCore=1 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  install -d -o munge -g munge -m 755 /run/munge
  [ -s /etc/munge/munge.key ] || runuser -u munge -- /usr/sbin/mungekey --create   # Debian postinst already makes one
  if munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    : # a munged already answers (another cluster, or the system's): share it
  else
    runuser -u munge -- /usr/sbin/munged && cp /run/munge/munged.pid "$R/munged.mypid"
  fi
  setsid nohup slurmctld -D -c -f "$SLURM_CONF" >"$R/log/ctld.out" 2>&1 </dev/null & echo $! >"$R/ctld.mypid"
  setsid nohup slurmd -D -N localhost -f "$SLURM_CONF" >"$R/log/d.out" 2>&1 </dev/null & echo $! >"$R/d.mypid"
  for i in $(seq 150); do sinfo -h -o %T 2>/dev/null | grep -qx idle && exit 0; sleep 0.2; done
  echo "slurm did not come up"; tail "$R"/log/*; exit 1
else
  P="$(cat "$R"/d.mypid "$R"/ctld.mypid "$R"/munged.mypid 2>/dev/null || true)"
  [ -n "$P" ] || { echo "$0: no daemons of $R to stop" >&2; exit 0; }
  # shellcheck disable=SC2086 # P is a list of PIDs
  kill -TERM $P 2>/dev/null || true
  for p in $P; do w "$p" || kill -KILL "$p"; done
fi
