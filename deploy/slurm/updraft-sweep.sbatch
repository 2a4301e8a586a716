#!/usr/bin/env bash
# A whole sweep on a Slurm allocation: the farm on the first node of the job, an atmosphere
# and a glider on every node, a worker on every task (2 per node unless told); discovery by
# unicast from the job's node list (`updraft dds-profile`; most clusters have no multicast).
#
#   sbatch [--nodes N] [--ntasks-per-node M] deploy/slurm/updraft-sweep.sbatch EXPERIMENT OUT_DIR
#
# Submit from the repository root (or set UPDRAFT_BIN to the folder of the executables, on a
# file system every node sees, like EXPERIMENT and OUT_DIR). Under DDS-Security, set
# UPDRAFT_SECURITY to a PKI folder every node sees (`updraft pki init DIR --hosts <nodes>`):
# each process takes its own node's identity (hosts/<Slurm node name>/<role>). The farm keeps its run log in
# OUT_DIR.state: a job cancelled (scancel) or killed by its time limit resumes where it
# stopped when submitted again with the same OUT_DIR.
#SBATCH --job-name=updraft-sweep
#SBATCH --ntasks-per-node=2
#SBATCH --cpus-per-task=1
#SBATCH --output=updraft-sweep-%j.log
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch $0 EXPERIMENT OUT_DIR" >&2
  exit 2
fi
experiment=$(realpath "$1")
out=$(realpath -m "$2")
bin=${UPDRAFT_BIN:-${SLURM_SUBMIT_DIR:-$PWD}/build/bin}
[ -x "$bin/updraft-farm" ] || { echo "no updraft executables in $bin (set UPDRAFT_BIN)" >&2; exit 2; }
mkdir -p "$(dirname "$out")"

# One DDS domain per job, unless given; QoS from the job's nodes, 6 + tasks processes per
# host at most (farm, atmosphere, glider, workers, and room for a viewer).
export UPDRAFT_DOMAIN_ID=${UPDRAFT_DOMAIN_ID:-$((SLURM_JOB_ID % 200 + 20))}
nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST")
profile="$out.slurm-$SLURM_JOB_ID.xml"
"$bin/updraft" dds-profile --peers "$(paste -sd, <<<"$nodes")" \
  --participants-per-host $((SLURM_NTASKS + 6)) --out "$profile"
export FASTRTPS_DEFAULT_PROFILES_FILE="$profile"
# Secure: every process names its node's identity (expanded on the node, in each step).
if [ -n "${UPDRAFT_SECURITY:-}" ]; then export UPDRAFT_SECURITY=$(realpath "$UPDRAFT_SECURITY"); fi

# Steps beside the workers share their CPUs (--overlap); they end when the job does.
steps=()
for stage in atmosphere glider; do
  srun --ntasks="$SLURM_NNODES" --ntasks-per-node=1 --overlap --kill-on-bad-exit=0 \
    /bin/sh -c 'exec "$0" "$1" --name "$2-$SLURM_JOB_ID-$SLURMD_NODENAME" \
      ${UPDRAFT_SECURITY:+--security "$UPDRAFT_SECURITY" --security-host "$SLURMD_NODENAME"}' \
    "$bin/updraft-$stage" "$experiment" "$stage" &
  steps+=($!)
done
srun --ntasks="$SLURM_NTASKS" --overlap --kill-on-bad-exit=0 \
  /bin/sh -c 'exec "$0" "$1" --name "w$SLURM_JOB_ID-$SLURM_PROCID" \
    ${UPDRAFT_SECURITY:+--security "$UPDRAFT_SECURITY" --security-host "$SLURMD_NODENAME"}' \
  "$bin/updraft-worker" "$experiment" & steps+=($!)
# SIGTERM to the steps' tasks (not to srun, which would kill them), then wait for them.
stop_steps() {
  scancel --signal=TERM "$SLURM_JOB_ID" 2>/dev/null || true
  wait "${steps[@]}" 2>/dev/null || true
  rm -f "$profile"
}
trap stop_steps EXIT

# The farm in the batch step itself: when it is done, so is the job.
"$bin/updraft-farm" "$experiment" --out "$out" --no-plots --await-workers "$SLURM_NTASKS" \
  ${UPDRAFT_SECURITY:+--security "$UPDRAFT_SECURITY" --security-host "$SLURMD_NODENAME"}
