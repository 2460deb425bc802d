"""armhand.iosys: the arm loop as python-control systems, against `armhand.run`.

The paper's scenario as is (the continuous RRCF law, the true arm, the disturbance torque),
once by `armhand.run` (the library's Dormand-Prince 5(4), rtol = atol = 1e-9) and once as
`control.interconnect` of `Plant.to_iosys()` and `Controller.to_iosys()`, integrated by
python-control's `input_output_response` with scipy's DOP853 (rtol 1e-10, atol 1e-12) on the
run's 12,001 sample times.

The tolerance: the two integrators' own errors. `armhand.run` at its default tolerances
differs from the same run at rtol = atol = 1e-12 by 1.3e-11 rad in θ and 2.0e-7 N·m in τ
(measured; τ carries Kd = 40 and Ki = 2000 times the errors in θ̇ and ∫e); the DOP853
solution differs from that tight run by 3.3e-11 rad and 2.6e-7 N·m. So the two are bounded
by 1e-9 rad (and 1e-9 m at the endpoint) and 2e-6 N·m: some 30 and 8 times what was
measured, four orders of magnitude below what a wrong model gives (leaving out the
disturbance torque moves θ by more than 1e-5 rad within a second, checked below).
"""

import numpy as np
import pytest

import armhand
from armhand import Controller, InputError, Plant, Scenario

ct = pytest.importorskip("control", reason="python-control is not installed (pip install control)")
from armhand import iosys  # noqa: E402


def respond(s, **kw):
    tr = armhand.run(s).trajectory
    resp = ct.input_output_response(
        iosys.arm_loop(s, **kw),
        tr["t"],
        0,
        iosys.initial_state(s),
        solve_ivp_method="DOP853",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
    )
    y = dict(zip(["q1", "q2", "x", "y", "tau1", "tau2"], resp.outputs))
    return y, tr


def test_the_loop_in_python_control_is_armhand_runs():
    s = Scenario()
    y, tr = respond(s)
    d = {c: float(np.max(np.abs(y[c] - tr[c]))) for c in y}
    print(f"\npython-control (DOP853) against armhand.run: {d}")
    for c in ("q1", "q2", "x", "y"):
        assert d[c] < 1e-9, (c, d)
    for c in ("tau1", "tau2"):
        assert d[c] < 2e-6, (c, d)


def test_the_comparison_sees_a_missing_disturbance():
    s = Scenario().replace({"simulation.horizon": 1.0})
    y, tr = respond(s, disturbance=False)
    assert np.max(np.abs(y["q1"] - tr["q1"])) > 1e-5


def test_the_systems_are_the_controller_and_the_plant():
    s = Scenario()
    law, arm = Controller(s).to_iosys(), Plant(s).to_iosys()
    assert (law.ninputs, law.nstates, law.noutputs) == (4, 2, 2)
    assert (arm.ninputs, arm.nstates, arm.noutputs) == (2, 4, 6)
    assert law.input_labels == ["q1", "q2", "dq1", "dq2"] and law.output_labels == ["tau1", "tau2"]
    assert arm.output_labels == ["q1", "q2", "dq1", "dq2", "x", "y"]
    plant, ctl = Plant(s), Controller(s)
    rng = np.random.default_rng(2)
    for t in (0.0, 0.7, 4.4, 4.4, 11.9):  # the same time twice: the system is stateless
        q, dq, i, tau = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1e-3, 1e-3, 2), rng.uniform(-3, 3, 2)
        ctl.reset()
        assert np.array_equal(law.output(t, i, np.concatenate([q, dq])), ctl.torques(t, q, dq, integral=i))
        r = ctl.reference(t)
        assert np.array_equal(law.dynamics(t, i, np.concatenate([q, dq])), r[:2] - q)
        a = plant.arm_acceleration(q, dq, tau + plant.disturbance_torque(t))
        assert np.array_equal(arm.dynamics(t, np.concatenate([q, dq]), tau), np.concatenate([dq, a]))
        assert np.array_equal(arm.output(t, np.concatenate([q, dq]), tau)[4:], plant.forward_kinematics(q))


def test_the_digital_law_is_refused():
    s = Scenario.loads("[simulation]\narm_period = 0.002\n")
    with pytest.raises(InputError, match="`simulation.arm_period` = 0.002"):
        Controller(s).to_iosys()
    with pytest.raises(InputError, match="arm_period"):
        iosys.arm_loop(s)
