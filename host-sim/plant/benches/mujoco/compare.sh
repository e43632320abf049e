#!/usr/bin/env bash
# The plant against MuJoCo on the same machine, in the same run, on the same model:
#   1. export puma6 from the arm files as MJCF + reference data (plant example `mujoco_model`);
#   2. criterion: the plant's RHS and RK4 step on that arm, and the closed loop (puma6, f32
#      controller, 10 kHz, 4 RK4 substeps);
#   3. MuJoCo: check M(q) and the free response against the plant, time mj_step / mj_forward;
#   4. print a Markdown table with the ratios.
# MuJoCo lives in a throwaway venv (default /tmp/mjvenv, created if missing; override with
# MUJOCO_VENV), never a dependency of the product.
#
# usage: host-sim/plant/benches/mujoco/compare.sh [extra criterion args, e.g. --measurement-time 10]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../../.." && pwd)
cd "$root"
venv=${MUJOCO_VENV:-/tmp/mjvenv}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import mujoco" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q mujoco numpy
fi
target=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
model=$(mktemp --suffix=.json)
trap 'rm -f "$model"' EXIT

echo "==> exporting puma6 (plant example mujoco_model)" >&2
cargo run -q -p plant --example mujoco_model -- puma6 25e-6 2000 > "$model"

echo "==> criterion: plant" >&2
cargo bench -q -p plant --bench plant -- 'puma6-mujoco|closed_loop' "$@" >&2

echo "==> MuJoCo" >&2
mujoco_out=$("$venv/bin/python" "$here/mujoco_bench.py" "$model") || { echo "$mujoco_out" >&2; exit 1; }
echo "$mujoco_out" >&2
mujoco_json=$(echo "$mujoco_out" | tail -n 1)

python3 - "$target/criterion" "$mujoco_json" <<'EOF'
import json, os, sys
crit, mj = sys.argv[1], json.loads(sys.argv[2])
def est(path):
    e = json.load(open(os.path.join(crit, path, "new", "estimates.json")))
    return e["median"]["point_estimate"] / 1e3  # µs
rows = []
for suffix, label in [("+reference", "before (`Solver::Reference`)"), ("+full", "`Solver::Full` (default)"), ("+link-schur", "`Solver::LinkSchur` (opt-in)")]:
    rows.append((label, est("rhs/puma6-mujoco" + suffix), est("rk4_step/puma6-mujoco" + suffix),
                 est("closed_loop/puma6_f32_10kHz_rk4x4_0.1s" + suffix)))
ticks = 1000
print()
print(f"puma6 (12 DOF; MuJoCo {mj['version']}; equivalence: max|ΔM|/max|M| = {mj['mass_rel']:.1e}, "
      f"free response over 50 ms max|Δθ_l| = {mj['free_link_rad']:.1e} rad)")
print()
fwd, mjs = mj["forward_us_median"], mj["step_us_median"]
print("| quantity | plant | MuJoCo | plant / MuJoCo |")
print("|---|---|---|---|")
for label, rhs, step, loop in rows:
    tick_us = loop / ticks
    print(f"| right-hand side, {label} (`Plant::derivative` / `mj_forward`) | {rhs:.2f} µs | {fwd:.2f} µs | {rhs / fwd:.2f} |")
    print(f"| one RK4 step of 25 µs, {label} (`rk4_step` / `mj_step`) | {step:.2f} µs | {mjs:.2f} µs | {step / mjs:.2f} |")
    print(f"| closed-loop 10 kHz tick, {label} (4 RK4 steps + f32 controller / 4 `mj_step`) | {tick_us:.2f} µs | {4 * mjs:.2f} µs | {tick_us / (4 * mjs):.2f} |")
    print(f"| closed-loop real-time factor, {label} | {100.0 / tick_us:.2f} | {100.0 / (4 * mjs):.2f} (no controller) | |")
print()
print("medians of criterion's samples and of the MuJoCo repeats; closed loop: puma6 with its harmonic-drive springs, "
      "0.1 s from the scenario's start, ideal sensors")
sys.exit(0 if mj["ok"] else 1)
EOF
