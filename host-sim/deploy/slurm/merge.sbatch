#!/bin/bash
# Merge a finished sweep's shards (run after the array job: --dependency=afterok:<array job id>).
# `host-sim sweep-merge` refuses, writing nothing, unless every shard 1..N is there with its
# completion marker.
#SBATCH --job-name=host-sim-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:20:00
#SBATCH --output=host-sim-sweep-merge-%j.log
set -euo pipefail

: "${SWEEP_OUT:?set SWEEP_OUT to the directory of the shards}"
: "${SWEEP_SHARDS:?set SWEEP_SHARDS to N}"
HOST_SIM="${HOST_SIM:-host-sim}"

files=()
for k in $(seq 1 "$SWEEP_SHARDS"); do
    files+=("$SWEEP_OUT/sweep-$k-of-$SWEEP_SHARDS.csv")
done
exec "$HOST_SIM" sweep-merge --out "$SWEEP_OUT" "${files[@]}"
