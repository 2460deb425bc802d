"""Speed figures of the Python package (docs/python.md): run, sweep, Controller calls, and
python-control's input_output_response on the same arm loop (if `control` is installed).

    python crates/armhand-py/bench/speed.py [--threads N] [--samples N]

Figures, not gates: best of several timeit repeats on whatever machine runs it.
"""

import argparse
import math
import time
import timeit

import numpy as np

import armhand
from armhand import Controller, Plant, Scenario


def best(stmt, number, repeat=7):
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--samples", type=int, default=2000)
    a = ap.parse_args()
    s = Scenario.default()

    # Interleaved single calls, minimum of each (robust to a shared, loaded machine):
    # armhand.run against the Rust simulate with a Trajectory recorder timed inside Rust,
    # plus the copy of the trajectory (a memcpy of its 19 columns, timed on numpy copies).
    runs, rusts, copies = [], [], []
    for _ in range(100):
        t0 = time.perf_counter()
        r = armhand.run(s)
        runs.append(time.perf_counter() - t0)
        rusts.append(armhand._armhand.simulate_seconds(s._native, 1))
        t0 = time.perf_counter()
        _ = [v.copy() for v in r.trajectory.values()]
        copies.append(time.perf_counter() - t0)
    t_run, t_rust, t_copy = min(runs), min(rusts), min(copies)
    print(f"armhand.run(Scenario.default()): {t_run * 1e3:.2f} ms per call; Rust simulate + "
          f"trajectory {t_rust * 1e3:.2f} ms, copy of the trajectory {t_copy * 1e3:.2f} ms; "
          f"run / (simulate + copy) = {t_run / (t_rust + t_copy):.2f}")

    # Sweep: Python and the CLI alternately, the best of three each.
    import os
    import subprocess
    import tempfile

    exe = os.environ.get("ARMHAND_BIN", os.path.join(os.path.dirname(__file__), "../../../target/release/armhand"))
    py_t, cli_t = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        armhand.sweep(s, samples=a.samples, seed=0, threads=a.threads)
        py_t.append(time.perf_counter() - t0)
        if os.path.exists(exe):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                subprocess.run([exe, "sweep", "--samples", str(a.samples), "--threads", str(a.threads),
                                "--out", d, "--quiet"], check=True)
                cli_t.append(time.perf_counter() - t0)
    cli = f"; armhand sweep (CLI, with its outputs): {a.samples / min(cli_t):.0f} samples/s" if cli_t else ""
    print(f"armhand.sweep({a.samples} samples, threads={a.threads}): {a.samples / min(py_t):.0f} samples/s{cli}")

    q, dq = Plant(s).initial_angles(), np.zeros(2)
    forces = [0.05, 0.05, 0.05]
    k = [0]
    c = Controller(s)

    def arm():
        k[0] += 1
        c.torques(k[0] * 1e-3, q, dq)

    def hand():
        k[0] += 1
        c.pressures(k[0] * 1e-3, forces)

    def both():
        k[0] += 1
        t = k[0] * 1e-3
        c.torques(t, q, dq)
        c.pressures(t, forces)

    t_arm, t_hand, t_both = (best(f, number=1000, repeat=60) for f in (arm, hand, both))
    print(f"Controller.torques: {t_arm * 1e6:.2f} µs per call; .pressures: {t_hand * 1e6:.2f} µs; "
          f"both: {t_both * 1e6:.2f} µs")

    try:
        import control as ct
    except ImportError:
        print("python-control not installed: no comparison")
        return
    # The same arm loop (true arm, continuous RRCF law, disturbance torque) as a
    # python-control nonlinear system, integrated by its default solver (scipy's RK45,
    # max step 1 ms) on the same 12,001 output times.
    plant, law = Plant(s), Controller(s)  # law: only for the reference r1(t)
    kp, kd, ki = s["arm.kp"], s["arm.kd"], s["arm.ki"]
    z = s["arm.z"]
    eps = 1e-6

    def d1(q, dq, ddq):
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        m = np.array([[z[0] + 2 * z[1] * c2, z[2] + z[1] * c2], [z[2] + z[1] * c2, z[2]]])
        h = np.array([-z[1] * s2 * (dq[1] ** 2 + 2 * dq[0] * dq[1]), z[1] * dq[0] ** 2 * s2])
        return m @ ddq + h

    def update(t, x, u, params):
        q, dq, ie = x[:2], x[2:4], x[4:]
        r = law.reference(t)
        ddqd = (law.reference(t + eps)[2:] - r[2:]) / eps
        tau = d1(r[:2], r[2:], ddqd) + kp * (r[:2] - q) + kd * (r[2:] - dq) + ki * ie
        acc = plant.arm_acceleration(q, dq, tau + plant.disturbance_torque(t))
        return np.concatenate([dq, acc, r[:2] - q])

    sys_ = ct.nlsys(update, None, states=6, inputs=0, outputs=6)
    T = np.arange(s.samples) * s.step
    x0 = np.concatenate([plant.initial_angles(), np.zeros(4)])
    t0 = time.perf_counter()
    resp = ct.input_output_response(sys_, T, 0, x0, solve_ivp_kwargs={"max_step": 1e-3})
    dt = time.perf_counter() - t0
    q_run = armhand.run(s).trajectory["q1"]
    print(f"python-control input_output_response, same arm loop, 12 s: {dt:.2f} s "
          f"({dt / t_run:.0f}x armhand.run); max |q1 − armhand.run's q1| = "
          f"{np.max(np.abs(resp.states[0] - q_run)):.2e} rad")


if __name__ == "__main__":
    main()
