"""The arm as a MuJoCo model (a plant nobody here wrote), stepped by MuJoCo's Python
bindings and closed through armhand.Controller.

The model is the package's own, `Plant.to_mjcf()` (test_plant_mjcf.py checks its XML
without MuJoCo): the physical parameters of tools/references/README.md, which realise the
true arm's Z̃ = 1.5 Z exactly: l1, l2 from the scenario, centres of mass at mid-link,
m1 = 1.5 kg, m2 = Z̃2 / (l1 lg2), I2 = Z̃3 − m2 lg2², I1 = Z̃1 − Z̃3 − m2 l1² − m1 lg1². MuJoCo integrates
with its RK4 at the scenario's step; the torque from Controller is held over each step and
the disturbance torque is applied at every RK4 stage through MuJoCo's control callback.
The endpoint is MuJoCo's own (a site at the tip of link 2), not our kinematics.

What it shows: the MuJoCo loop, with Controller's own integral of the tracking error,
reproduces `armhand run` of the same scenario with the digital arm law at the step
(`simulation.arm_period = step`, RK4) to 1e-10, and differs from `armhand run` of the
default scenario (the continuous law evaluated at every integrator stage) by the effect of
holding the torque over a step — a few micrometres in the endpoint error's maximum. With the
disturbance held too (no callback), the 50 Hz ripple is sampled once per step and the
difference grows a little.
"""

import numpy as np
import pytest

import armhand
from armhand import Controller, Plant, Scenario

mujoco = pytest.importorskip("mujoco", reason="the mujoco wheel is not installed for this Python/platform")


def mujoco_loop(s, stage_disturbance=True):
    h = s.step
    model = mujoco.MjModel.from_xml_string(Plant(s).to_mjcf(h))
    data = mujoco.MjData(model)
    plant, ctl = Plant(s), Controller(s)
    data.qpos[:] = plant.initial_angles()
    data.qvel[:] = 0.0
    tip = model.site("tip").id
    held = np.zeros(2)

    def control(_m, d):
        d.qfrc_applied[:] = held + plant.disturbance_torque(d.time)

    n = s.samples
    q = np.empty((n, 2))
    p = np.empty((n, 2))
    if stage_disturbance:
        mujoco.set_mjcb_control(control)
    try:
        for k in range(n):
            t = k * h
            data.time = t
            mujoco.mj_kinematics(model, data)
            q[k] = data.qpos
            p[k] = data.site_xpos[tip][:2]
            held[:] = ctl.torques(t, data.qpos, data.qvel)
            if not stage_disturbance:
                data.qfrc_applied[:] = held + plant.disturbance_torque(t)
            if k < n - 1:
                mujoco.mj_step(model, data)
    finally:
        mujoco.set_mjcb_control(None)
    return q, p


@pytest.fixture(scope="module")
def runs():
    s = Scenario.default()
    digital = Scenario.from_toml('[simulation]\nmethod = "rk4"\narm_period = 0.001\n')
    return s, armhand.run(s).trajectory, armhand.run(digital).trajectory, mujoco_loop(digital)


def test_model_realises_the_true_z(runs):
    s = runs[0]
    model = mujoco.MjModel.from_xml_string(Plant(s).to_mjcf())
    data = mujoco.MjData(model)
    plant = Plant(s)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, dq, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, dq, tau
        mujoco.mj_forward(model, data)
        a = plant.arm_acceleration(q, dq, tau)
        assert np.max(np.abs(data.qacc - a)) < 1e-11 * (1 + np.max(np.abs(a)))


def test_mujoco_loop_reproduces_armhand_run_with_the_digital_law(runs):
    s, cont, held, (q, p) = runs
    assert np.max(np.abs(q[:, 0] - held["q1"])) < 1e-10
    assert np.max(np.abs(q[:, 1] - held["q2"])) < 1e-10
    e = np.hypot(p[:, 0] - held["x_ref"], p[:, 1] - held["y_ref"])
    assert np.max(np.abs(e - held["e_xy"])) < 1e-10


def test_endpoint_error_against_armhand_run(runs):
    s, cont, held, (q, p) = runs
    e_mj = np.hypot(p[:, 0] - cont["x_ref"], p[:, 1] - cont["y_ref"])
    e_run = cont["e_xy"]
    # Both track to a millimetre; the held torque costs a few micrometres at the peak.
    assert e_mj.max() < 1e-3 and e_run.max() < 1e-3
    diff = abs(e_mj.max() - e_run.max())
    assert 1e-7 < diff < 1e-5, diff
    print(f"\nendpoint error max: MuJoCo + Controller {e_mj.max():.6e} m, armhand run {e_run.max():.6e} m;"
          f" RMS {np.sqrt(np.mean(e_mj**2)):.6e} vs {np.sqrt(np.mean(e_run**2)):.6e} m;"
          f" largest pointwise difference {np.max(np.abs(e_mj - e_run)):.3e} m")


def test_disturbance_held_per_step_too():
    s = Scenario.default()
    cont = armhand.run(s).trajectory
    q, p = mujoco_loop(s, stage_disturbance=False)
    e = np.hypot(p[:, 0] - cont["x_ref"], p[:, 1] - cont["y_ref"])
    assert e.max() < 1e-3
    print(f"\nendpoint error max with the disturbance held per step: {e.max():.6e} m")
