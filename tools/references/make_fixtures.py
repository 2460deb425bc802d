#!/usr/bin/env python3
"""Reference values for the two-link arm (paper eqs. 1-2) from two independent rigid-body
libraries, Pinocchio (`pin`) and MuJoCo (`mujoco`), written as JSON test fixtures.

The Rust test `crates/armhand/tests/references.rs` compares `armhand::model::arm::ArmParams`
against these fixtures; it needs no Python. This script only regenerates them:

    python3 -m venv /tmp/refvenv
    /tmp/refvenv/bin/pip install -r tools/references/requirements.txt
    /tmp/refvenv/bin/python tools/references/make_fixtures.py

(run from the repository root, or from anywhere: paths are taken from this file's place).
The output is deterministic for given library versions (seeded RNG, no time stamps).

The physical arm
----------------
A planar serial chain in the horizontal plane (no gravity), two revolute joints about z.
Link 1 turns about the base; joint 2 sits at distance l1 along link 1, and theta2 is the
angle of link 2 *relative to link 1* (the paper's convention, and the natural one of a
serial chain in both libraries). Link i has mass m_i, its centre of mass at distance lg_i
from joint i along the link, and moment of inertia I_i about the z axis through its centre
of mass. With l1 = 0.29 m, l2 = 0.34 m and the choices lg1 = l1/2, lg2 = l2/2, m1 = 1 kg,
the paper's definitions under eq. (2),

    Z1 = m1 lg1^2 + m2 (l1^2 + lg2^2) + I1 + I2,  Z2 = m2 l1 lg2,  Z3 = m2 lg2^2 + I2,

are solved for the rest:  m2 = Z2 / (l1 lg2),  I2 = Z3 - m2 lg2^2,
I1 = Z1 - Z3 - m2 l1^2 - m1 lg1^2. For the model Z = (0.4507, 0.1575, 0.1530) this gives
m2 = 3.1947262 kg, I2 = 0.0606724 kg m^2, I1 = 0.0079985 kg m^2: all positive,
and each I_i lies between a uniform rod's m l^2/12 and the largest inertia a mass on the
segment [0, l_i] with that centre can have, m lg (l - lg). The true arm Z~ = 1.5 Z is the
same geometry with masses and inertias scaled by 1.5. The exact float values are in the
fixture, and the Rust test checks they reproduce Z to 1e-12.

MuJoCo specifics
----------------
* `gravity="0 0 0"`; no damping, armature, friction loss, springs or actuators; no geoms
  (so no contacts), explicit `<inertial>` (so nothing is inferred from geometry).
* `diaginertia` must satisfy MuJoCo's triangle inequality A + B >= C, so "tiny" x and y
  components are rejected at compile time. We use the planar-lamina values
  Ix = Iy = I/2 (perpendicular-axis theorem, Iz = Ix + Iy). They do not enter the
  dynamics: both joint axes are z and the inertia's principal axes are aligned with the
  link, so only Izz = I is ever used. The script checks this by rebuilding with
  Ix = Iy = I and asserting identical results.
* M is `mj_fullM(qM)`, H is `qfrc_bias` (Coriolis-centrifugal plus gravity, here zero),
  theta'' is `qacc` after `mj_forward` with the torque in `qfrc_applied`.

Pinocchio specifics
-------------------
A `pin.Model` built in code: two `JointModelRZ`, the second placed at (l1, 0, 0) in the
frame of the first; `pin.Inertia(m, [lg, 0, 0], diag(I/2, I/2, I))`; gravity zero.
M is `crba` (symmetrised from its upper triangle, which is all older versions fill),
H is `nonLinearEffects` (= `rnea` with zero acceleration), theta'' is `aba`.

The open-loop trajectory
------------------------
The true arm (1.5 Z) from theta = (0.2, 0.6) rad, theta' = (0.5, -0.5) rad/s under the
closed-form torque tau(t) = (0.3 sin 2t, 0.1 cos 3t) N m for 2 s, integrated by MuJoCo's
RK4 with timestep h = 1e-3 s and sampled every 10 ms.

MuJoCo holds `ctrl`/`qfrc_applied` constant over a step unless told otherwise, which
would make the torque zero-order-hold and the trajectory only O(h) accurate. Instead the
torque is written into `qfrc_applied` by a control callback (`mujoco.set_mjcb_control`),
which MuJoCo's RK4 calls at each of its four stage evaluations with `d.time` set to the
stage time (t, t + h/2, t + h/2, t + h; the script records and checks these times). So
MuJoCo integrates exactly the classic RK4 of the ODE with the time-varying torque, the
same scheme as `armhand::numerics::rk4::Rk4`. The fixture also stores, for the tolerance in the
Rust test:
* `richardson_error_estimate`: max over samples of |x_h - x_{h/2}| * 16/15 per state
  component, from a second MuJoCo run at h/2: an estimate of the global truncation error
  of the committed h = 1e-3 trajectory (RK4 is 4th order);
* `zoh_deviation`: for information, how far the naive approach (torque sampled at the
  start of each step and held, timestep 1e-4) is from the committed trajectory: the O(h)
  zero-order-hold error this script avoids.
"""

from __future__ import annotations

import json
import math
import pathlib
import platform
import sys

import mujoco
import numpy as np
import pinocchio as pin

SEED = 20240617
N_STATES = 256
L1 = 0.29
L2 = 0.34
Z_MODEL = (0.4507, 0.1575, 0.1530)
TRUTH_SCALE = 1.5
LG = (L1 / 2.0, L2 / 2.0)
M1 = 1.0

TRAJ_Q0 = (0.2, 0.6)
TRAJ_DQ0 = (0.5, -0.5)
TRAJ_H = 1e-3
TRAJ_T = 2.0
TRAJ_SAMPLE_EVERY = 10  # steps, so 10 ms
ZOH_H = 1e-4

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "crates" / "armhand" / "tests" / "fixtures"
COMMAND = (
    "python3 -m venv /tmp/refvenv && "
    "/tmp/refvenv/bin/pip install -r tools/references/requirements.txt && "
    "/tmp/refvenv/bin/python tools/references/make_fixtures.py"
)


def torque(t: float) -> np.ndarray:
    """The open-loop torque profile tau(t), N m."""
    return np.array([0.3 * math.sin(2.0 * t), 0.1 * math.cos(3.0 * t)])


def physical_from_z(z, scale: float = 1.0) -> dict:
    """Masses, centre-of-mass distances and inertias that give `z` (see the header)."""
    z1, z2, z3 = z
    lg1, lg2 = LG
    m2 = z2 / (L1 * lg2)
    i2 = z3 - m2 * lg2 * lg2
    i1 = z1 - z3 - m2 * L1 * L1 - M1 * lg1 * lg1
    p = {
        "m": [scale * M1, scale * m2],
        "lg": [lg1, lg2],
        "inertia": [scale * i1, scale * i2],
        "l1": L1,
        "l2": L2,
    }
    assert all(v > 0 for v in p["m"] + p["inertia"]), p
    for k in range(2):
        length = (L1, L2)[k]
        assert 0 < p["lg"][k] < length
        rod = p["m"][k] * length**2 / 12.0
        most = p["m"][k] * p["lg"][k] * (length - p["lg"][k])
        assert rod <= p["inertia"][k] <= most, (k, rod, p["inertia"][k], most)
    return p


def z_from_physical(p) -> list[float]:
    """The paper's definitions under eq. (2)."""
    (m1, m2), (lg1, lg2), (i1, i2), l1 = p["m"], p["lg"], p["inertia"], p["l1"]
    return [
        m1 * lg1 * lg1 + m2 * (l1 * l1 + lg2 * lg2) + i1 + i2,
        m2 * l1 * lg2,
        m2 * lg2 * lg2 + i2,
    ]


def closed_form(z, q, dq, tau):
    """Eq. (2), for the script's own sanity check only."""
    z1, z2, z3 = z
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    m = np.array([[z1 + 2 * z2 * c2, z3 + z2 * c2], [z3 + z2 * c2, z3]])
    h = np.array([-z2 * s2 * (dq[1] ** 2 + 2 * dq[0] * dq[1]), z2 * dq[0] ** 2 * s2])
    return m, h, np.linalg.solve(m, tau - h)


def pinocchio_model(p, transverse: float = 0.5):
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    parent = 0
    placement = pin.SE3.Identity()
    for k in range(2):
        j = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{k + 1}")
        i = p["inertia"][k]
        inertia = pin.Inertia(
            p["m"][k],
            np.array([p["lg"][k], 0.0, 0.0]),
            np.diag([transverse * i, transverse * i, i]),
        )
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
        parent = j
        placement = pin.SE3(np.eye(3), np.array([p["l1"], 0.0, 0.0]))
    assert not np.any(model.armature) and not np.any(model.damping)
    assert not np.any(model.friction)
    return model


def mjcf(p, timestep: float, transverse: float = 0.5) -> str:
    def inertial(k):
        i = p["inertia"][k]
        return (
            f'<inertial pos="{p["lg"][k]!r} 0 0" mass="{p["m"][k]!r}" '
            f'diaginertia="{transverse * i!r} {transverse * i!r} {i!r}"/>'
        )

    return (
        '<mujoco model="armhand two-link arm">'
        '<compiler angle="radian"/>'
        f'<option gravity="0 0 0" integrator="RK4" timestep="{timestep!r}"/>'
        "<worldbody>"
        '<body name="link1">'
        '<joint name="joint1" type="hinge" axis="0 0 1" damping="0" armature="0" '
        'frictionloss="0" stiffness="0"/>'
        f"{inertial(0)}"
        f'<body name="link2" pos="{p["l1"]!r} 0 0">'
        '<joint name="joint2" type="hinge" axis="0 0 1" damping="0" armature="0" '
        'frictionloss="0" stiffness="0"/>'
        f"{inertial(1)}"
        "</body></body></worldbody></mujoco>"
    )


def mujoco_model(p, timestep: float = TRAJ_H, transverse: float = 0.5):
    model = mujoco.MjModel.from_xml_string(mjcf(p, timestep, transverse))
    assert model.nq == 2 and model.nv == 2 and model.nu == 0
    assert not np.any(model.dof_armature) and not np.any(model.dof_damping)
    assert not np.any(model.dof_frictionloss) and not np.any(model.jnt_stiffness)
    assert not np.any(model.opt.gravity)
    return model


def pinocchio_eval(model, data, q, dq, tau):
    m = np.array(pin.crba(model, data, q))
    m = np.triu(m) + np.triu(m, 1).T
    h = np.array(pin.nonLinearEffects(model, data, q, dq))
    h_rnea = np.array(pin.rnea(model, data, q, dq, np.zeros(2)))
    assert np.allclose(h, h_rnea, rtol=0, atol=1e-14)
    ddq = np.array(pin.aba(model, data, q, dq, tau))
    return m, h, ddq


def mujoco_eval(model, data, q, dq, tau):
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q
    data.qvel[:] = dq
    data.qfrc_applied[:] = tau
    mujoco.mj_forward(model, data)
    m = np.zeros((2, 2))
    mujoco.mj_fullM(model, data, m)
    return m, data.qfrc_bias.copy(), data.qacc.copy()


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(1.0, np.abs(b))))


def reference_states(rng) -> list[dict]:
    arms = []
    z_truth = tuple(TRUTH_SCALE * z for z in Z_MODEL)
    for name, z, scale in (("model", Z_MODEL, 1.0), ("truth", z_truth, TRUTH_SCALE)):
        p = physical_from_z(Z_MODEL, scale)
        assert rel(z_from_physical(p), z) < 1e-15, (z_from_physical(p), z)
        pm = pinocchio_model(p)
        pd = pm.createData()
        pm_alt = pinocchio_model(p, transverse=1.0)
        pd_alt = pm_alt.createData()
        mm = mujoco_model(p)
        md = mujoco.MjData(mm)
        mm_alt = mujoco_model(p, transverse=1.0)
        md_alt = mujoco.MjData(mm_alt)
        states = []
        worst = {"pin-mj": 0.0, "pin-eq2": 0.0, "transverse": 0.0}
        for _ in range(N_STATES):
            q = rng.uniform(-math.pi, math.pi, 2)
            dq = rng.uniform(-4.0, 4.0, 2)
            tau = rng.uniform(-3.0, 3.0, 2)
            pr = pinocchio_eval(pm, pd, q, dq, tau)
            mr = mujoco_eval(mm, md, q, dq, tau)
            cf = closed_form(z, q, dq, tau)
            # Sanity checks only; the Rust test is the comparison that matters.
            for a, b, c, d2, e in zip(
                pr, mr, cf, pinocchio_eval(pm_alt, pd_alt, q, dq, tau),
                mujoco_eval(mm_alt, md_alt, q, dq, tau),
            ):
                worst["pin-mj"] = max(worst["pin-mj"], rel(a, b))
                worst["pin-eq2"] = max(worst["pin-eq2"], rel(a, c))
                worst["transverse"] = max(worst["transverse"], rel(a, d2), rel(b, e))
            states.append(
                {
                    "q": q.tolist(),
                    "dq": dq.tolist(),
                    "tau": tau.tolist(),
                    "pinocchio": {"m": pr[0].tolist(), "h": pr[1].tolist(), "ddq": pr[2].tolist()},
                    "mujoco": {"m": mr[0].tolist(), "h": mr[1].tolist(), "ddq": mr[2].tolist()},
                }
            )
        print(f"{name}: Z = {z_from_physical(p)}; worst relative differences {worst}")
        assert max(worst.values()) < 1e-12, worst
        arms.append(
            {
                "name": name,
                "z": list(z),
                "physical": p,
                "mjcf": mjcf(p, TRAJ_H),
                "states": states,
            }
        )
    return arms


def run_mujoco(p, h: float, stage_exact: bool, sample_dt: float = 0.01):
    """Integrates the open-loop run; returns samples (t, q, dq) every `sample_dt`."""
    model = mujoco_model(p, timestep=h)
    data = mujoco.MjData(model)
    data.qpos[:] = TRAJ_Q0
    data.qvel[:] = TRAJ_DQ0
    n = round(TRAJ_T / h)
    every = round(sample_dt / h)
    assert abs(every * h - sample_dt) < 1e-15 and abs(n * h - TRAJ_T) < 1e-12
    stage_times = []

    def control(_m, d):
        stage_times.append(d.time)
        d.qfrc_applied[:] = torque(d.time)

    samples = [(0.0, data.qpos.copy(), data.qvel.copy())]
    if stage_exact:
        mujoco.set_mjcb_control(control)
    try:
        for k in range(n):
            if not stage_exact:
                data.qfrc_applied[:] = torque(data.time)
            mujoco.mj_step(model, data)
            if (k + 1) % every == 0:
                samples.append(((k + 1) * h, data.qpos.copy(), data.qvel.copy()))
    finally:
        mujoco.set_mjcb_control(None)
    if stage_exact:
        # Four evaluations a step, at t, t + h/2, t + h/2, t + h.
        assert len(stage_times) == 4 * n, len(stage_times)
        st = np.array(stage_times).reshape(n, 4)
        t0 = np.arange(n) * h
        expect = np.stack([t0, t0 + h / 2, t0 + h / 2, t0 + h], axis=1)
        assert np.max(np.abs(st - expect)) < 1e-12, np.max(np.abs(st - expect))
    return samples


def trajectory() -> dict:
    p = physical_from_z(Z_MODEL, TRUTH_SCALE)
    main = run_mujoco(p, TRAJ_H, stage_exact=True)
    half = run_mujoco(p, TRAJ_H / 2, stage_exact=True)
    zoh = run_mujoco(p, ZOH_H, stage_exact=False)
    assert len(main) == len(half) == len(zoh)

    def state(s):
        return np.concatenate([s[1], s[2]])

    richardson = np.max(
        [np.abs(state(a) - state(b)) * 16.0 / 15.0 for a, b in zip(main, half)], axis=0
    )
    zoh_dev = np.max([np.abs(state(a) - state(b)) for a, b in zip(main, zoh)], axis=0)
    print(f"trajectory: Richardson error estimate {richardson}, ZOH deviation {zoh_dev}")
    return {
        "arm": "truth",
        "z": [TRUTH_SCALE * z for z in Z_MODEL],
        "physical": p,
        "torque": "tau(t) = [0.3 sin(2 t), 0.1 cos(3 t)] N m",
        "q0": list(TRAJ_Q0),
        "dq0": list(TRAJ_DQ0),
        "integrator": "MuJoCo RK4, torque in qfrc_applied set by mjcb_control at each stage time",
        "timestep": TRAJ_H,
        "duration": TRAJ_T,
        "sample_every_steps": TRAJ_SAMPLE_EVERY,
        "richardson_error_estimate": richardson.tolist(),
        "richardson_note": "max over samples of |x_h - x_{h/2}| * 16/15 per (q1, q2, dq1, dq2), "
        "from a second MuJoCo run at h/2",
        "zoh_timestep": ZOH_H,
        "zoh_deviation": zoh_dev.tolist(),
        "zoh_note": "max over samples of |x_zoh - x| per component, for a run with the torque "
        "sampled at each step start and held (timestep zoh_timestep): the O(h) error avoided",
        "mjcf": mjcf(p, TRAJ_H),
        "samples": [{"t": t, "q": q.tolist(), "dq": dq.tolist()} for t, q, dq in main],
    }


def dump(obj, indent: str = "") -> str:
    """JSON with one state or sample a line: short, readable and diff-friendly.

    Floats are written by `repr`, the shortest text that reads back as the same double."""
    inner = indent + " "
    if isinstance(obj, dict):
        items = [f"{inner}{json.dumps(k)}: {dump(v, inner)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    if isinstance(obj, list) and obj and isinstance(obj[0], dict):
        def nested(v):
            return any(isinstance(x, list) and x and isinstance(x[0], dict) for x in v.values())

        if any(nested(v) for v in obj):
            rows = [inner + dump(v, inner) for v in obj]
        else:
            rows = [inner + json.dumps(v, separators=(",", ":")) for v in obj]
        return "[\n" + ",\n".join(rows) + "\n" + indent + "]"
    return json.dumps(obj)


def main() -> None:
    generator = {
        "script": "tools/references/make_fixtures.py",
        "command": COMMAND,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "mujoco": mujoco.__version__,
        "seed": SEED,
    }
    rng = np.random.default_rng(SEED)
    states = {
        "description": "Two-link planar arm (paper eqs. 1-2): M(theta), H(theta', theta) and "
        "forward dynamics theta'' at random states, from Pinocchio and MuJoCo.",
        "generator": generator,
        "convention": "theta2 is link 2 relative to link 1; horizontal plane, no gravity; "
        "q rad, dq rad/s, tau N m, m kg m^2, h N m, ddq rad/s^2; "
        "q ~ U(-pi, pi), dq ~ U(-4, 4), tau ~ U(-3, 3) per component",
        "sampling": {"n_states_per_arm": N_STATES},
        "arms": reference_states(rng),
    }
    traj = {
        "description": "Open-loop trajectory of the true arm under a closed-form torque, "
        "integrated by MuJoCo.",
        "generator": generator,
        "convention": "theta2 is link 2 relative to link 1; t s, q rad, dq rad/s",
        **trajectory(),
    }
    OUT.mkdir(parents=True, exist_ok=True)
    for name, obj in (
        ("arm_reference_states.json", states),
        ("arm_reference_trajectory.json", traj),
    ):
        path = OUT / name
        path.write_text(dump(obj) + "\n")
        print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size} bytes)")


if __name__ == "__main__":
    if sys.version_info < (3, 9):
        sys.exit("needs Python >= 3.9")
    main()
