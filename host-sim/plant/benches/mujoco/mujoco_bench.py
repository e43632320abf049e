"""MuJoCo on the plant's own model: check the equivalence, then time mj_step.

Input: the JSON of `cargo run -p plant --example mujoco_model` (the MJCF exported from the arm
files, the plant's joint order, a state, the plant's M(q) there and its free response under
constant motor torques, RK4 at the same step).

Checks (exit status 1 if one fails):
  1. M(q): MuJoCo's mj_fullM against the plant's CRBA, relative to max|M|.
  2. Free response: MuJoCo's RK4 from the same state and torques against the plant's RK4 over the
     exported steps (the same integrator and step: the only difference left is round-off).
Timing: mj_step (RK4, 4 mj_forward-equivalent evaluations) and mj_forward (one right-hand side)
from that state, single thread; the best of several repeats (the machine may be shared) and the
median. `rollout` runs the steps in C++ with no Python call per step.

Prints a human-readable report, and as its last line a JSON object for compare.sh.
Usage: python mujoco_bench.py model.json [--steps 20000] [--repeats 7]
"""

import argparse
import json
import statistics
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout


def main():
    p = argparse.ArgumentParser()
    p.add_argument("model")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--mass-tol", type=float, default=1e-12, help="max |ΔM| / max |M|")
    p.add_argument("--angle-tol", type=float, default=1e-9, help="rad, free response")
    a = p.parse_args()
    d = json.load(open(a.model))
    m = mujoco.MjModel.from_xml_string(d["mjcf"])
    data = mujoco.MjData(m)
    names = d["joint_names"]
    n = len(names)
    qadr = np.array([m.joint(nm).qposadr[0] for nm in names])
    vadr = np.array([m.joint(nm).dofadr[0] for nm in names])
    assert m.nq == n and m.nv == n and m.nu == n // 2, (m.nq, m.nv, m.nu)
    act = np.array([m.actuator("motor_" + nm[len("rotor_"):]).id for nm in names[n // 2:]])

    def set_state(x, torque):
        mujoco.mj_resetData(m, data)
        x = np.asarray(x)
        data.qpos[qadr] = x[:n]
        data.qvel[vadr] = x[n:]
        data.ctrl[act] = torque
        mujoco.mj_forward(m, data)

    ok = True
    # 1. Mass matrix.
    set_state(d["state"], d["torque_nm"])
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, data, full)
    ours = np.array(d["mass_matrix"])
    theirs = full[np.ix_(vadr, vadr)]
    rel = np.abs(theirs - ours).max() / np.abs(ours).max()
    print(f"adjustments (both sides): {'; '.join(d['adjustments'])}")
    print(f"M(q): max |M_mujoco - M_plant| / max |M| = {rel:.2e} (tolerance {a.mass_tol:.0e})")
    ok &= rel <= a.mass_tol

    # 2. Free response.
    set_state(d["state"], d["torque_nm"])
    worst_link = worst_motor = worst_vel = 0.0
    step = 0
    for s in d["free_response"]:
        while step < s["step"]:
            mujoco.mj_step(m, data)
            step += 1
        x = np.asarray(s["x"])
        dq = np.abs(data.qpos[qadr] - x[:n])
        worst_link = max(worst_link, dq[: n // 2].max())
        worst_motor = max(worst_motor, dq[n // 2:].max())
        worst_vel = max(worst_vel, np.abs(data.qvel[vadr] - x[n:]).max())
    t_free = step * d["step_s"]
    print(
        f"free response over {step} RK4 steps ({t_free * 1e3:.0f} ms): max |Δθ_l| = {worst_link:.2e} rad, "
        f"|Δθ_m| = {worst_motor:.2e} rad, |Δq̇| = {worst_vel:.2e} rad/s (tolerance {a.angle_tol:.0e} rad on θ_l)"
    )
    ok &= worst_link <= a.angle_tol

    # Timing.
    def timed(f):
        runs = []
        for _ in range(a.repeats):
            set_state(d["state"], d["torque_nm"])
            t0 = time.perf_counter()
            f()
            runs.append((time.perf_counter() - t0) / a.steps * 1e6)
        return min(runs), statistics.median(runs)

    def steps_python():
        for _ in range(a.steps):
            mujoco.mj_step(m, data)

    def forwards_python():
        for _ in range(a.steps):
            mujoco.mj_forward(m, data)

    set_state(d["state"], d["torque_nm"])
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, data, state0, spec)
    control = np.tile(data.ctrl.copy(), (1, a.steps, 1))
    out = np.zeros((1, a.steps, state0.size))

    def steps_rollout():
        rollout.rollout(m, data, state0[None, :], control, nstep=a.steps, state=out)

    steps_rollout()  # warm-up (thread pool, caches)
    step_py = timed(steps_python)
    step_c = timed(steps_rollout)
    fwd = timed(forwards_python)
    print(f"mujoco {mujoco.__version__}, nq = {m.nq}, RK4 at {d['step_s'] * 1e6:g} µs, {a.steps} steps x {a.repeats}:")
    print(f"  mj_step, rollout (C++ loop): best {step_c[0]:.2f} µs, median {step_c[1]:.2f} µs")
    print(f"  mj_step, Python loop:        best {step_py[0]:.2f} µs, median {step_py[1]:.2f} µs")
    print(f"  mj_forward, Python loop:     best {fwd[0]:.2f} µs, median {fwd[1]:.2f} µs")
    print(json.dumps({
        "ok": bool(ok),
        "mass_rel": rel,
        "free_link_rad": worst_link,
        "free_motor_rad": worst_motor,
        "step_us_best": step_c[0],
        "step_us_median": step_c[1],
        "step_python_us_best": step_py[0],
        "forward_us_best": fwd[0],
        "forward_us_median": fwd[1],
        "version": mujoco.__version__,
    }))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
