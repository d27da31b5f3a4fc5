#!/bin/bash
# One task of a job array running a wip batch: task I of K runs the jobs of
# the manifest whose index modulo K is I (`wip batch --shard I/K`). The tasks
# share the output folder (a shared file system); each job's output and record
# are written atomically, so tasks never see each other's half-written files,
# and a task that is requeued or resubmitted skips the jobs already done.
#
#   sbatch --array=0-$((K-1)) scripts/slurm/wip-batch.sbatch MANIFEST [OUT_DIR] [wip batch options...]
#
# OUT_DIR defaults to out/<manifest name>; WIP (environment) is the wip binary
# (default: `wip` on the PATH, else target/release/wip of the submit folder).
# Threads per task: the CPUs Slurm gives it (--cpus-per-task), else 1.
# See scripts/slurm/submit.sh for the array and the merge as a dependent job.
#SBATCH --job-name=wip-batch
#SBATCH --output=wip-batch-%A_%a.log
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: sbatch --array=0-(K-1) $0 MANIFEST [OUT_DIR] [wip batch options...]" >&2
  exit 2
fi
MANIFEST=$1
OUT_DIR=${2:-out/$(basename "${MANIFEST%.*}")}
shift $(( $# >= 2 ? 2 : 1 ))
if [ -z "${WIP:-}" ]; then
  if command -v wip >/dev/null; then WIP=wip; else WIP=target/release/wip; fi
fi
: "${SLURM_ARRAY_TASK_ID:?not in a job array: submit with sbatch --array=0-(K-1)}"
COUNT=${SLURM_ARRAY_TASK_COUNT:-1}
# The index of this task among the array's (the array may not start at 0).
INDEX=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))
# Exit 1 (a job failed or did not converge; recorded) is not a failure of the task.
status=0
"$WIP" batch "$MANIFEST" --out-dir "$OUT_DIR" --shard "$INDEX/$COUNT" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" -q "$@" || status=$?
if [ "$status" -eq 1 ]; then exit 0; fi
exit "$status"
