#!/bin/bash
# Submit a wip batch to Slurm as a K-task job array plus its merge, run once
# every task has ended (afterany: a task's failed jobs are in the records).
# It needs a Slurm cluster that `sbatch` reaches (tests/batch_slurm.rs
# starts a one-node cluster on localhost); without one it says so and exits 2,
# submitting nothing.
#
#   scripts/slurm/submit.sh K MANIFEST [OUT_DIR]
#
# Prints the two job ids. OUT_DIR defaults to wip's own (out/<manifest
# name>). Extra sbatch options go in SBATCH_OPTS (e.g.
# SBATCH_OPTS="--partition=short --cpus-per-task=4"), options of the merge in
# MERGE_OPTS (e.g. MERGE_OPTS=--without-times).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 K MANIFEST [OUT_DIR]" >&2
  exit 2
fi
K=$1 MANIFEST=$2
if ! [[ $K =~ ^[1-9][0-9]{0,8}$ ]]; then
  echo "submit.sh: K must be a whole number of tasks ≥ 1, got '$K'" >&2
  exit 2
fi
OUT_DIR=("${@:3:1}")
HERE=$(cd "$(dirname "$0")" && pwd)
# What to say when there is no cluster to submit to: plainly that, and how
# to run the same batch on this machine instead.
no_cluster() {
  echo "submit.sh: $1, so nothing was submitted." >&2
  echo "  This script needs a Slurm cluster: a running Slurm controller (slurmctld) that sbatch reaches." >&2
  echo "  Without one, run the batch on this machine: wip batch $MANIFEST --jobs N, then wip batch merge $MANIFEST" >&2
  exit 2
}
if ! command -v sbatch >/dev/null; then
  no_cluster "sbatch is not installed (Slurm's client)"
fi
SAID=$(mktemp)
trap 'rm -f "$SAID"' EXIT
# shellcheck disable=SC2086
if ! ARRAY=$(sbatch --parsable ${SBATCH_OPTS:-} --array=0-$((K - 1)) "$HERE/wip-batch.sbatch" "$K" "$MANIFEST" "${OUT_DIR[@]}" 2>"$SAID"); then
  if ! scontrol ping >/dev/null 2>&1; then
    no_cluster "no Slurm cluster is reachable from here ($(tail -n 1 "$SAID"))"
  fi
  echo "submit.sh: sbatch refused the job array, so nothing was submitted; it said:" >&2
  cat "$SAID" >&2
  exit 2
fi
ARRAY=${ARRAY%%;*}
# shellcheck disable=SC2086
if ! MERGE=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterany:"$ARRAY" "$HERE/wip-merge.sbatch" "$MANIFEST" "${OUT_DIR[@]}" ${MERGE_OPTS:-} 2>"$SAID"); then
  echo "submit.sh: the job array $ARRAY was submitted but its merge was not; sbatch said:" >&2
  cat "$SAID" >&2
  echo "  Submit the merge yourself (sbatch --dependency=afterany:$ARRAY $HERE/wip-merge.sbatch $MANIFEST ${OUT_DIR[*]}), or cancel the array: scancel $ARRAY" >&2
  exit 1
fi
echo "array $ARRAY, merge ${MERGE%%;*}: results in ${3:-the default folder of wip batch, out/<manifest name>}"
