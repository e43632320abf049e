#!/bin/bash
# Submit a sharded host-sim sweep and its merge:
#   host-sim/deploy/slurm/submit.sh N OUT_DIR [host-sim sweep arguments…]
# e.g. submit.sh 8 /shared/sweeps/run1 --speeds 0.25,0.5,1,2,4 --controllers ff7,ff8
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: $0 N OUT_DIR [host-sim sweep arguments...]" >&2
    exit 2
fi
N="$1"
OUT="$2"
shift 2
here="$(cd "$(dirname "$0")" && pwd)"
export SWEEP_OUT="$OUT" SWEEP_SHARDS="$N" SWEEP_ARGS="$*"
jid=$(sbatch --parsable --array="1-$N" --export=ALL "$here/sweep.sbatch")
mid=$(sbatch --parsable --dependency="afterok:$jid" --export=ALL "$here/merge.sbatch")
echo "shards: job array $jid (1-$N); merge: job $mid (after all shards succeed); output: $OUT"
