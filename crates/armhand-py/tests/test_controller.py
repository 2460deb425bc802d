"""armhand.Controller driving the project's own plant from Python.

The Controller implements the continuous arm law sampled at the caller's times, the torque
held until the next call, A1's integral by the rectangle rule on the held error. The loop
below drives the true arm (armhand.Plant, the project's models) with that held torque in
its own RK4 at the scenario's step, the disturbance torque evaluated at every RK4 stage, and
closes each finger's algebraic loop exactly. It must reproduce, to round-off:
  * the hand of `armhand run` (the hand loop does not depend on the arm law), and
  * the arm of armhand.run_sampled, the library's own simulation of the same held law.
`armhand run` itself evaluates the continuous law at every RK4 stage; the held law differs
from it by O(h) within a step, which the last test measures.
"""

import numpy as np
import pytest

import armhand
from armhand import Controller, InputError, Plant, Scenario


def drive(s, horizon=None):
    """The closed loop of Plant and Controller, sample by sample: returns run.csv's columns
    q1, q2, tau1, tau2, F*, p* as arrays."""
    plant, ctl = Plant(s), Controller(s)
    h = s.step
    n = s.samples if horizon is None else int(round(horizon / h)) + 1
    gains = [g[0] for g in plant.true_gains]  # the positive (operating) branch
    x = np.concatenate([plant.initial_angles(), [0.0, 0.0]])
    out = {k: np.empty(n) for k in ("q1", "q2", "tau1", "tau2", "F1", "F2", "F3", "p1", "p2", "p3")}

    def rhs(t, x, tau):
        d = plant.disturbance_torque(t)
        a = plant.arm_acceleration(x[:2], x[2:], tau + d)
        return np.array([x[2], x[3], a[0], a[1]])

    for k in range(n):
        t = k * h
        # hand: y = ã (u_p + u_d) with u_p = c − g y, solved exactly
        ud = plant.pressure_disturbance(t)
        law = ctl.pressure_law(t)
        forces = [a * (c + ud) / (1.0 + a * g) for a, (c, g) in zip(gains, law)]
        p = ctl.pressures(t, forces)
        tau = ctl.torques(t, x[:2], x[2:])
        out["q1"][k], out["q2"][k] = x[0], x[1]
        out["tau1"][k], out["tau2"][k] = tau
        for i in range(3):
            out[f"F{i + 1}"][k] = forces[i]
            out[f"p{i + 1}"][k] = p[i]
        # RK4 with the torque held over [t, t + h), as the library's Rk4 combines stages
        half = 0.5 * h
        k1 = rhs(t, x, tau)
        k2 = rhs(t + half, x + k1 * half, tau)
        k3 = rhs(t + half, x + k2 * half, tau)
        k4 = rhs(t + h, x + k3 * h, tau)
        x = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    return out


@pytest.fixture(scope="module")
def driven():
    return drive(Scenario.default())


def test_hand_reproduces_armhand_run(driven):
    r = armhand.run(Scenario.default()).trajectory
    for c in ("F1", "F2", "F3"):
        assert np.max(np.abs(driven[c] - r[c])) < 1e-14, c
    for c in ("p1", "p2", "p3"):
        assert np.max(np.abs(driven[c] - r[c])) < 1e-12, c


def test_arm_reproduces_the_librarys_held_law(driven):
    r = armhand.run_sampled(Scenario.default())
    assert r.completed
    tr = r.trajectory
    for c in ("q1", "q2"):
        assert np.max(np.abs(driven[c] - tr[c])) < 1e-12, c
    for c in ("tau1", "tau2"):
        assert np.max(np.abs(driven[c] - tr[c])) < 1e-9, c


def test_held_law_against_the_continuous_law(driven):
    cont = armhand.run(Scenario.default()).trajectory
    held = armhand.run_sampled(Scenario.default())
    # O(h) apart, both within a millimetre of the path; the difference is not round-off.
    e_cont = cont["e_xy"].max()
    e_held = held.trajectory["e_xy"].max()
    assert e_cont < 1e-3 and e_held < 2e-3
    dq = np.max(np.abs(driven["q1"] - cont["q1"]))
    assert 1e-9 < dq < 1e-3


def test_state_and_reset():
    s = Scenario.default()
    c = Controller(s)
    assert np.all(c.integral == 0) and np.all(c.estimates == 0)
    q0 = Plant(s).initial_angles()
    off = q0 + 0.01
    c.torques(0.0, off, [0, 0])
    tau = c.torques(0.01, off, [0, 0])
    ref0 = c.reference(0.0)[:2]
    assert np.allclose(c.integral, (ref0 - off) * 0.01, rtol=0, atol=1e-18)
    c.pressures(0.0, [0.1, 0.1, 0.1])
    assert np.all(c.estimates != 0)
    c.reset()
    assert np.all(c.integral == 0) and np.all(c.estimates == 0)
    c.torques(0.0, off, [0, 0])
    assert np.array_equal(c.torques(0.01, off, [0, 0]), tau)  # the same after a reset


def test_controller_errors():
    c = Controller()
    c.torques(0.0, [0.1, 0.2], [0, 0])
    with pytest.raises(InputError, match="not after the previous"):
        c.torques(0.0, [0.1, 0.2], [0, 0])
    with pytest.raises(InputError, match="theta_dot_2"):
        c.torques(1.0, [0.1, 0.2], [0, float("nan")])
    with pytest.raises(InputError, match="2 forces for 3 fingers"):
        c.pressures(0.0, [0.1, 0.2])
    with pytest.raises(InputError, match="force"):
        c.pressures(0.0, [0.1, 0.2, float("inf")])


def test_delayed_force_measurement_diverges():
    """findings §3: with the force measured one sample late the loop is the iteration
    y_k = (β y_{k−1} − r)/(β − 1) (up to the observer), growing by β/(β − 1) per step."""
    s = Scenario.default()
    c, plant = Controller(s), Plant(s)
    a = plant.true_gains[0][0]
    y = [0.05] * 3
    peak = 0.0
    for k in range(60):
        t = k * s.step
        p = c.pressures(t, y)
        y = [a * (pi + plant.pressure_disturbance(t)) for pi in p]
        peak = max(peak, abs(y[0]))
    assert peak > 1e3
