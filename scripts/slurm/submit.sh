#!/bin/bash
# Submit a wip batch to Slurm as a K-task job array plus its merge, run once
# every task has ended (afterany: a task's failed jobs are in the records).
# It needs a Slurm cluster that `sbatch` reaches (tests/batch_slurm.rs
# starts a one-node cluster on localhost).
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
if ! command -v sbatch >/dev/null; then
  echo "submit.sh: sbatch is not installed: this script needs a Slurm cluster" >&2
  exit 2
fi
# shellcheck disable=SC2086
if ! ARRAY=$(sbatch --parsable ${SBATCH_OPTS:-} --array=0-$((K - 1)) "$HERE/wip-batch.sbatch" "$K" "$MANIFEST" "${OUT_DIR[@]}"); then
  echo "submit.sh: sbatch could not submit the array (is a Slurm controller reachable?)" >&2
  exit 2
fi
ARRAY=${ARRAY%%;*}
# shellcheck disable=SC2086
MERGE=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterany:"$ARRAY" "$HERE/wip-merge.sbatch" "$MANIFEST" "${OUT_DIR[@]}" ${MERGE_OPTS:-})
echo "array $ARRAY, merge ${MERGE%%;*}: results in ${3:-the default folder of wip batch, out/<manifest name>}"
