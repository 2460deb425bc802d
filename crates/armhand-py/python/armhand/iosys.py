"""The arm loop as python-control systems (``pip install armhand[control]``).

* :func:`arm_law` — the scenario's RRCF arm law as a continuous-time
  ``control.NonlinearIOSystem``: inputs ``q1 q2 dq1 dq2`` (rad, rad/s), state ``I1 I2``
  (``I = ∫₀ᵗ (θd − θ) dt``, rad·s), outputs ``tau1 tau2`` (N·m),
  ``τ = D1(r1(t)) + Kp e + Kd ė + Ki I``, ``dI/dt = θd(t) − θ``. The torque is
  :class:`armhand.Controller`'s (``torques`` with the state's integral, evaluated afresh at
  every call: the law of ``armhand run`` without ``simulation.arm_period``, the continuous
  law at every integrator stage).
* :func:`arm_plant` — the true arm (:class:`armhand.Plant`): inputs ``tau1 tau2``, state
  ``q1 q2 dq1 dq2``, outputs ``q1 q2 dq1 dq2 x y`` (the endpoint, m),
  ``θ̈ = M̃⁻¹(τ + τ_d(t) − H̃)`` with the scenario's disturbance torque ``τ_d`` added inside
  (``disturbance=False`` leaves it out).
* :func:`arm_loop` — the two interconnected by signal name (``control.interconnect``): no
  inputs, outputs ``q1 q2 x y tau1 tau2``; :func:`initial_state` is its ``x0`` (``θ(0) =
  r1(0)``, at rest, ``I = 0``, as ``armhand run`` starts).

>>> import control as ct, numpy as np, armhand
>>> from armhand import iosys
>>> s = armhand.Scenario()
>>> loop = iosys.arm_loop(s)
>>> T = np.arange(s.samples) * s.step
>>> r = ct.input_output_response(loop, T, 0, iosys.initial_state(s),
...                              solve_ivp_method="DOP853",
...                              solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})  # doctest: +SKIP

The digital law (``simulation.arm_period`` set) is a sampled system: python-control
interconnects systems of one time base only, so these functions refuse such a scenario.
The hand is not here: its loop is algebraic (the force is caused by the very pressure it
commands), and python-control does not solve algebraic loops (``interconnect``'s systems pass
their outputs round n + 1 times and raise "algebraic loop detected" if they have not settled);
a fixed-point iteration would be that of findings §3, which diverges for β in (2, 3). Close
it exactly with :meth:`armhand.Controller.pressure_law` instead.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import Controller, InputError, Plant, Scenario

__all__ = ["arm_law", "arm_plant", "arm_loop", "initial_state"]


def _ct():
    try:
        import control
    except ImportError:
        raise ImportError(
            "armhand.iosys needs python-control: pip install control (or armhand[control])"
        ) from None
    return control


def _continuous(s: Scenario) -> None:
    period = Controller(s).period
    if period is not None:
        raise InputError(
            f"`simulation.arm_period` = {period}: the digital law is a sampled system, and "
            "python-control interconnects systems of one time base only; leave arm_period out "
            "for the continuous law"
        )


def arm_law(scenario: Optional[Scenario] = None, *, name: str = "rrcf") -> Any:
    """The scenario's continuous RRCF arm law as a ``control.NonlinearIOSystem`` (module
    doc): inputs ``q1 q2 dq1 dq2``, states ``I1 I2``, outputs ``tau1 tau2``."""
    ct = _ct()
    s = scenario or Scenario.default()
    _continuous(s)
    law = Controller(s)

    def update(t, x, u, params):
        r = law.reference(t)
        return np.array([r[0] - u[0], r[1] - u[1]])

    def output(t, x, u, params):
        # A stateless evaluation of the Controller's law: after reset() a call is the first
        # sample, so the torque is D1(r1(t)) + A1 at (e, ė, I) with I the state given here.
        law.reset()
        return law.torques(t, u[:2], u[2:4], integral=x)

    return ct.nlsys(
        update,
        output,
        inputs=["q1", "q2", "dq1", "dq2"],
        states=["I1", "I2"],
        outputs=["tau1", "tau2"],
        name=name,
    )


def arm_plant(scenario: Optional[Scenario] = None, *, disturbance: bool = True, name: str = "arm") -> Any:
    """The scenario's true arm as a ``control.NonlinearIOSystem`` (module doc): inputs
    ``tau1 tau2``, states ``q1 q2 dq1 dq2``, outputs ``q1 q2 dq1 dq2 x y``."""
    ct = _ct()
    plant = Plant(scenario or Scenario.default())

    def update(t, x, u, params):
        d = plant.disturbance_torque(t) if disturbance else 0.0
        a = plant.arm_acceleration(x[:2], x[2:4], (u[0] + d, u[1] + d))
        return np.array([x[2], x[3], a[0], a[1]])

    def output(t, x, u, params):
        p = plant.forward_kinematics(x[:2])
        return np.array([x[0], x[1], x[2], x[3], p[0], p[1]])

    return ct.nlsys(
        update,
        output,
        inputs=["tau1", "tau2"],
        states=["q1", "q2", "dq1", "dq2"],
        outputs=["q1", "q2", "dq1", "dq2", "x", "y"],
        name=name,
    )


def arm_loop(scenario: Optional[Scenario] = None, *, disturbance: bool = True) -> Any:
    """The closed arm loop, :func:`arm_plant` and :func:`arm_law` interconnected by signal
    name: no inputs, states ``arm_q1 … arm_dq2, rrcf_I1, rrcf_I2`` (that order, see
    :func:`initial_state`), outputs ``q1 q2 x y tau1 tau2``."""
    ct = _ct()
    s = scenario or Scenario.default()
    return ct.interconnect(
        [arm_plant(s, disturbance=disturbance), arm_law(s)],
        inplist=[],
        outlist=["q1", "q2", "x", "y", "tau1", "tau2"],
        outputs=["q1", "q2", "x", "y", "tau1", "tau2"],
        name="arm_loop",
    )


def initial_state(scenario: Optional[Scenario] = None) -> np.ndarray:
    """:func:`arm_loop`'s initial state as ``armhand run`` starts: ``θ(0) = r1(0)``,
    ``θ̇(0) = 0``, ``I(0) = 0``."""
    s = scenario or Scenario.default()
    return np.concatenate([Plant(s).initial_angles(), np.zeros(4)])
