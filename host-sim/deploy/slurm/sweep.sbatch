#!/bin/bash
# One shard of a host-sim sweep per array task: task K of 1..N runs `host-sim sweep --shard K/N`
# into a directory every node sees. Submit with submit.sh (which adds the dependent merge job),
# or by hand:
#   jid=$(sbatch --parsable --array=1-8 --export=ALL,SWEEP_OUT=/shared/sweep sweep.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,SWEEP_OUT=/shared/sweep,SWEEP_SHARDS=8 merge.sbatch
#SBATCH --job-name=host-sim-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=host-sim-sweep-%A_%a.log
set -euo pipefail

: "${SWEEP_OUT:?set SWEEP_OUT to a directory on a shared file system}"
HOST_SIM="${HOST_SIM:-host-sim}"
# Everything after the shard and the output directory: the sweep's points (the same on every
# task, or the shards are of different sweeps and the merge refuses them).
read -r -a SWEEP_ARGS <<< "${SWEEP_ARGS:-}"

K="${SLURM_ARRAY_TASK_ID:?run as an array job: sbatch --array=1-N}"
N="${SWEEP_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set SWEEP_SHARDS}}"
# The array must be 1..N: shard K of N is task K.
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-$N}" != "$N" ]; then
    echo "array must be --array=1-$N (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?})" >&2
    exit 2
fi

export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
mkdir -p "$SWEEP_OUT"
# Writes $SWEEP_OUT/sweep-K-of-N.csv, then sweep-K-of-N.complete.json; a point that fails is a
# row with its error, so the task fails only if the shard could not be written at all.
exec "$HOST_SIM" sweep "${SWEEP_ARGS[@]}" --shard "$K/$N" --out "$SWEEP_OUT"
