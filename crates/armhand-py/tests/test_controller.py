"""armhand.Controller driving the project's own plant from Python.

The Controller implements the digital arm law of `armhand run` with `simulation.arm_period`
set: the law evaluated at t_k = k T and held (zero-order hold). The loop below drives the
true arm (armhand.Plant, the project's models) in its own RK4 at the scenario's step, the
held torque over each step and the disturbance torque evaluated at every RK4 stage, calls the
controller at every step (T = 2 h: every other call is a sample), and closes each finger's
algebraic loop exactly. Against the CLI's `armhand run` of the same scenario (run.csv):
  * with the plant integrating ∫(θd − θ) as a state of its ODE, as the simulator does, and
    handing it to the controller, the arm is reproduced to round-off;
  * with the controller's own integral (cubic Hermite between calls), the difference is the
    rule's error, measured and bounded here: not round-off, but 1e-12 rad;
  * the hand is reproduced to round-off (it does not depend on the arm law).
"""

import numpy as np
import pytest

from conftest import floats, read_csv

import armhand
from armhand import Controller, InputError, Plant, Scenario


def digital():
    """The default scenario integrated by RK4 (the plant below), the arm law every 2 ms."""
    # (`replace` sets fields the scenario has; an absent optional one is given as TOML)
    return Scenario.from_toml('[simulation]\nmethod = "rk4"\narm_period = 0.002\n')


def drive(s, plant_integral):
    """The closed loop of Plant and Controller, sample by sample: returns run.csv's columns
    q1, q2, tau1, tau2, F*, p* as arrays, and the controller's integral I1, I2."""
    plant, ctl = Plant(s), Controller(s)
    h = s.step
    n = s.samples
    gains = [g[0] for g in plant.true_gains]  # the positive (operating) branch
    x = np.concatenate([plant.initial_angles(), [0.0, 0.0, 0.0, 0.0]])
    names = ("q1", "q2", "tau1", "tau2", "F1", "F2", "F3", "p1", "p2", "p3", "I1", "I2")
    out = {k: np.empty(n) for k in names}

    def rhs(t, x, tau):
        d = plant.disturbance_torque(t)
        a = plant.arm_acceleration(x[:2], x[2:4], tau + d)
        r = ctl.reference(t)
        return np.array([x[2], x[3], a[0], a[1], r[0] - x[0], r[1] - x[1]])

    for k in range(n):
        t = k * h
        # hand: y = ã (u_p + u_d) with u_p = c − g y, solved exactly
        ud = plant.pressure_disturbance(t)
        law = ctl.pressure_law(t)
        forces = [a * (c + ud) / (1.0 + a * g) for a, (c, g) in zip(gains, law)]
        p = ctl.pressures(t, forces)
        if plant_integral:
            tau = ctl.torques(t, x[:2], x[2:4], integral=x[4:])
        else:
            tau = ctl.torques(t, x[:2], x[2:4])
        out["q1"][k], out["q2"][k] = x[0], x[1]
        out["tau1"][k], out["tau2"][k] = tau
        out["I1"][k], out["I2"][k] = ctl.integral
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
def cli_run(armhand_bin, tmp_path_factory):
    """`armhand run` of the digital scenario: run.csv's columns as float64 (exact)."""
    import subprocess

    d = tmp_path_factory.mktemp("digital")
    (d / "digital.toml").write_text(digital().to_toml())
    subprocess.run([armhand_bin, "run", "digital.toml", "--out", "r", "--quiet"], cwd=d, check=True)
    return {k: floats(v) for k, v in read_csv(d / "r" / "run.csv").items()}


@pytest.fixture(scope="module")
def with_plant_integral():
    return drive(digital(), plant_integral=True)


@pytest.fixture(scope="module")
def with_own_integral():
    return drive(digital(), plant_integral=False)


def test_arm_reproduces_armhand_run_with_the_plants_integral(with_plant_integral, cli_run):
    d, r = with_plant_integral, cli_run
    for c in ("q1", "q2"):
        assert np.max(np.abs(d[c] - r[c])) < 1e-14, c
    for c in ("tau1", "tau2"):
        assert np.max(np.abs(d[c] - r[c])) < 1e-12, c
    # zero-order hold at T = 2 h: the odd samples repeat the even ones
    assert np.array_equal(d["tau1"][1::2], d["tau1"][0:-1:2])


def test_arm_with_the_controllers_own_integral(with_own_integral, with_plant_integral, cli_run):
    d, r = with_own_integral, cli_run
    di = max(np.max(np.abs(d[c] - with_plant_integral[c])) for c in ("I1", "I2"))
    dq = max(np.max(np.abs(d[c] - r[c])) for c in ("q1", "q2"))
    dtau = max(np.max(np.abs(d[c] - r[c])) for c in ("tau1", "tau2"))
    print(f"\nown integral vs armhand run: I {di:.2e} rad·s, θ {dq:.2e} rad, τ {dtau:.2e} N·m")
    # The Hermite rule's error on the integral, carried by Ki to the torque: bounded, and
    # not round-off (measured 8.5e-13 rad·s, 9.7e-13 rad, 4.5e-10 N·m).
    assert di < 2e-12 and dq < 2e-12 and dtau < 1e-9
    assert dtau > 1e-12


def test_hand_reproduces_armhand_run(with_own_integral, cli_run):
    d, r = with_own_integral, cli_run
    for c in ("F1", "F2", "F3"):
        assert np.max(np.abs(d[c] - r[c])) < 1e-14, c
    for c in ("p1", "p2", "p3"):
        assert np.max(np.abs(d[c] - r[c])) < 1e-12, c


def test_period_and_hold():
    s = digital()
    c = Controller(s)
    assert c.period == 2 * s.step
    assert Controller().period is None
    q0 = Plant(s).initial_angles()
    tau0 = c.torques(0.0, q0, [0, 0])
    assert np.array_equal(c.torques(0.001, q0 + 0.01, [0, 0]), tau0)  # held
    assert not np.array_equal(c.torques(0.002, q0 + 0.01, [0, 0]), tau0)  # a sample


def test_state_and_reset():
    s = Scenario.default()
    c = Controller(s)
    assert np.all(c.integral == 0) and np.all(c.estimates == 0)
    q0 = Plant(s).initial_angles()
    off = q0 + 0.01
    c.torques(0.0, off, [0, 0])
    tau = c.torques(0.01, off, [0, 0])
    r0, r1 = c.reference(0.0), c.reference(0.01)
    e0, e1 = r0[:2] - off, r1[:2] - off
    hermite = 0.005 * (e0 + e1) + (0.01**2 / 12.0) * (r0[2:] - r1[2:])
    assert np.allclose(c.integral, hermite, rtol=0, atol=1e-18)
    c.pressures(0.0, [0.1, 0.1, 0.1])
    assert np.all(c.estimates != 0)
    c.reset()
    assert np.all(c.integral == 0) and np.all(c.estimates == 0)
    c.torques(0.0, off, [0, 0])
    assert np.array_equal(c.torques(0.01, off, [0, 0]), tau)  # the same after a reset
    # the plant's integral replaces the controller's
    c.torques(0.02, off, [0, 0], integral=[1e-3, -1e-3])
    assert np.array_equal(c.integral, [1e-3, -1e-3])


def test_controller_errors():
    c = Controller()
    c.torques(0.0, [0.1, 0.2], [0, 0])
    with pytest.raises(InputError, match="not after the previous"):
        c.torques(0.0, [0.1, 0.2], [0, 0])
    with pytest.raises(InputError, match="theta_dot_2"):
        c.torques(1.0, [0.1, 0.2], [0, float("nan")])
    with pytest.raises(InputError, match="integral_error_1"):
        c.torques(1.0, [0.1, 0.2], [0, 0], integral=[float("nan"), 0])
    with pytest.raises(InputError, match="2 forces for 3 fingers"):
        c.pressures(0.0, [0.1, 0.2])
    with pytest.raises(InputError, match="force"):
        c.pressures(0.0, [0.1, 0.2, float("inf")])


def test_delayed_force_measurement_leaves_the_branch():
    """findings §3: with the force measured one sample late the loop is the iteration
    y_k = (β y_{k−1} − r)/(β − 1) (up to the observer), growing by β/(β − 1) per step, so
    the commanded pressure soon leaves the operating branch. The controller says so as
    `armhand run` would (its outcome off-branch), instead of settling on the other branch."""
    s = Scenario.default()
    c, plant = Controller(s), Plant(s)
    a = plant.true_gains[0][0]
    y = [0.05] * 3
    with pytest.raises(armhand.OffBranchError, match="off-branch at t = ") as e:
        for k in range(60):
            t = k * s.step
            p = c.pressures(t, y)
            assert all(pi >= 0.0 for pi in p)
            y = [a * (pi + plant.pressure_disturbance(t)) for pi in p]
    assert isinstance(e.value, RuntimeError)
    assert "positive operating branch" in str(e.value)
    # Nothing advanced: the same call is refused again.
    with pytest.raises(armhand.OffBranchError):
        c.pressures(t + 0.5 * s.step, y)
