#!/bin/bash
# Submit a wip batch to Slurm as a K-task job array plus its merge, run once
# every task has ended (afterany: a task's failed jobs are in the records):
#
#   scripts/slurm/submit.sh K MANIFEST [OUT_DIR]
#
# Prints the two job ids. Extra sbatch options go in SBATCH_OPTS (e.g.
# SBATCH_OPTS="--partition=short --cpus-per-task=4"), options of the merge in
# MERGE_OPTS (e.g. MERGE_OPTS=--without-times).
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 K MANIFEST [OUT_DIR]" >&2
  exit 2
fi
K=$1 MANIFEST=$2
OUT_DIR=${3:-out/$(basename "${MANIFEST%.*}")}
HERE=$(cd "$(dirname "$0")" && pwd)
# shellcheck disable=SC2086
ARRAY=$(sbatch --parsable ${SBATCH_OPTS:-} --array=0-$((K - 1)) "$HERE/wip-batch.sbatch" "$MANIFEST" "$OUT_DIR")
ARRAY=${ARRAY%%;*}
# shellcheck disable=SC2086
MERGE=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterany:"$ARRAY" "$HERE/wip-merge.sbatch" "$MANIFEST" "$OUT_DIR" ${MERGE_OPTS:-})
echo "array $ARRAY, merge ${MERGE%%;*}: results in $OUT_DIR/summary.csv"
