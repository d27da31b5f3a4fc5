#!/bin/bash
# The merge of a batch, run after its job array (see submit.sh):
#
#   sbatch --dependency=afterany:ARRAY_JOB_ID scripts/slurm/wip-merge.sbatch MANIFEST [OUT_DIR] [wip batch merge options...]
#
# Writes OUT_DIR/summary.csv, summary.json and report.html (OUT_DIR: wip's
# default, out/<manifest name>, when not given). WIP as in wip-batch.sbatch.
#SBATCH --job-name=wip-merge
#SBATCH --output=wip-merge-%j.log
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: sbatch $0 MANIFEST [OUT_DIR] [wip batch merge options...]" >&2
  exit 2
fi
MANIFEST=$1
shift
OUT_DIR=()
if [ $# -ge 1 ] && [[ $1 != -* ]]; then
  OUT_DIR=(--out-dir "$1")
  shift
fi
if [ -z "${WIP:-}" ]; then
  if command -v wip >/dev/null; then WIP=wip; else WIP=target/release/wip; fi
fi
exec "$WIP" batch merge "$MANIFEST" "${OUT_DIR[@]}" "$@"
