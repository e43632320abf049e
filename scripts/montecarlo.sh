#!/usr/bin/env bash
# The full Monte Carlo of issue 14 item 4: 1,000 seeded runs over the shipped arms with the
# test-profile host-sim binary (the profile the test suite builds; no separate release build).
#
#   scripts/montecarlo.sh [OUT_DIR] [extra host-sim montecarlo arguments, e.g. --shard 2/4]
#
# Writes OUT_DIR/montecarlo.csv (one row per run), summary.md, summary.txt,
# detection_latency.svg, cases/case-NNNNN.toml for every failed case, and complete.json last.
# With --shard K/N only montecarlo-K-of-N.csv and its marker; merge the shards with
#   cargo run --profile test -p host-sim -- montecarlo-merge --out OUT_DIR OUT_DIR/montecarlo-*-of-N.csv
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-montecarlo-out}"
shift || true
start=$(date +%s)
# Short moves (0.1-0.2 s, 0.05 s holds): the campaign recorded in docs/results.md ran so on a
# shared 2-core machine; drop the two flags for the default 0.25-0.8 s moves with 0.15 s holds.
cargo run --profile test -p host-sim -- montecarlo --runs 1000 --seed 1 --move-s 0.1,0.2 --hold-s 0.05 --out "$out" "$@"
echo "wall time: $(( $(date +%s) - start )) s"
