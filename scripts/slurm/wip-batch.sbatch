#!/bin/bash
# One task of a job array running a wip batch: the task whose array index is
# I runs shard I/K, the jobs of the manifest whose index modulo K is I
# (`wip batch --shard I/K`). K is given, not read from the array, so that a
# resubmission of some tasks (`--array=3,5`) runs those shards. The tasks
# share the output folder (a shared file system, several hosts): each job's
# output and record are written atomically, tasks never touch each other's
# temporary files, and a task that is requeued or resubmitted skips the jobs
# already done.
#
#   sbatch --array=0-$((K-1)) scripts/slurm/wip-batch.sbatch K MANIFEST [OUT_DIR] [wip batch options...]
#
# OUT_DIR defaults to wip's own (out/<manifest name>); WIP (environment) is
# the wip binary (default: `wip` on the PATH, else target/release/wip of the
# submit folder). Threads per task: the CPUs Slurm gives it
# (--cpus-per-task), else 1. The task's exit code is wip's: 1 when a job
# failed or did not converge (Slurm marks the task FAILED; the merge, run
# afterany, still gathers every record). See scripts/slurm/submit.sh.
#SBATCH --job-name=wip-batch
#SBATCH --output=wip-batch-%A_%a.log
#SBATCH --cpus-per-task=1
set -euo pipefail
usage="usage: sbatch --array=0-(K-1) $0 K MANIFEST [OUT_DIR] [wip batch options...]"
if [ $# -lt 2 ]; then
  echo "$usage" >&2
  exit 2
fi
K=$1 MANIFEST=$2
shift 2
if ! [[ $K =~ ^[1-9][0-9]{0,8}$ ]]; then
  echo "wip-batch.sbatch: K must be a whole number of tasks ≥ 1, got '$K'; $usage" >&2
  exit 2
fi
OUT_DIR=()
if [ $# -ge 1 ] && [[ $1 != -* ]]; then
  OUT_DIR=(--out-dir "$1")
  shift
fi
if [ -z "${WIP:-}" ]; then
  if command -v wip >/dev/null; then WIP=wip; else WIP=target/release/wip; fi
fi
TASK=${SLURM_ARRAY_TASK_ID:-}
if ! [[ $TASK =~ ^[0-9]+$ ]]; then
  echo "wip-batch.sbatch: not a task of a job array (SLURM_ARRAY_TASK_ID is '$TASK'); $usage" >&2
  exit 2
fi
if [ "$TASK" -ge "$K" ]; then
  echo "wip-batch.sbatch: array index $TASK is not a shard of $K (0 to $((K - 1))): submit with --array within 0-$((K - 1))" >&2
  exit 2
fi
exec "$WIP" batch "$MANIFEST" "${OUT_DIR[@]}" --shard "$TASK/$K" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" -q "$@"
