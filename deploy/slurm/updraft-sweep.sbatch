#!/usr/bin/env bash
# A whole sweep on a Slurm allocation: the farm, the atmosphere and the glider on the first
# node of the job, a worker on every task; discovery by unicast from the job's node list
# (`updraft dds-profile`; most clusters have no multicast).
#
#   sbatch [--nodes N] [--ntasks M] deploy/slurm/updraft-sweep.sbatch EXPERIMENT OUT_DIR
#
# Submit from the repository root (or set UPDRAFT_BIN to the folder of the executables, on a
# file system every node sees, like EXPERIMENT and OUT_DIR). The farm keeps its run log in
# OUT_DIR.state: a job cancelled (scancel) or killed by its time limit resumes where it
# stopped when submitted again with the same OUT_DIR.
#SBATCH --job-name=updraft-sweep
#SBATCH --ntasks=2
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

# One DDS domain per job, unless given; QoS from the job's nodes, 4 + tasks processes per
# node at most (farm, atmosphere, glider, workers).
export UPDRAFT_DOMAIN_ID=${UPDRAFT_DOMAIN_ID:-$((SLURM_JOB_ID % 200 + 20))}
nodes=$(scontrol show hostnames "$SLURM_JOB_NODELIST")
first=$(head -1 <<<"$nodes")
profile="$out.slurm-$SLURM_JOB_ID.xml"
"$bin/updraft" dds-profile --peers "$(paste -sd, <<<"$nodes")" \
  --participants-per-host $((SLURM_NTASKS + 6)) --out "$profile"
export FASTRTPS_DEFAULT_PROFILES_FILE="$profile"

# Steps beside the workers share their CPUs (--overlap); they end when the job does.
steps=()
srun --nodes=1 --ntasks=1 --nodelist="$first" --overlap --kill-on-bad-exit=0 \
  "$bin/updraft-atmosphere" "$experiment" --name "atmosphere-$SLURM_JOB_ID" & steps+=($!)
srun --nodes=1 --ntasks=1 --nodelist="$first" --overlap --kill-on-bad-exit=0 \
  "$bin/updraft-glider" "$experiment" --name "glider-$SLURM_JOB_ID" & steps+=($!)
srun --ntasks="$SLURM_NTASKS" --overlap --kill-on-bad-exit=0 \
  /bin/sh -c 'exec "$0" "$1" --name "w$SLURM_JOB_ID-$SLURM_PROCID"' "$bin/updraft-worker" "$experiment" & steps+=($!)
# SIGTERM to the steps' tasks (not to srun, which would kill them), then wait for them.
stop_steps() {
  scancel --signal=TERM "$SLURM_JOB_ID" 2>/dev/null || true
  wait "${steps[@]}" 2>/dev/null || true
  rm -f "$profile"
}
trap stop_steps EXIT

# The farm in the batch step itself: when it is done, so is the job.
"$bin/updraft-farm" "$experiment" --out "$out" --no-plots --await-workers "$SLURM_NTASKS"
