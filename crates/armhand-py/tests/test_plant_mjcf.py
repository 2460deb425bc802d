"""Plant.to_mjcf(): the true arm as MJCF text. Checked as XML without MuJoCo (the inertial
parameters are read back and must give the true arm's Z̃ by the definitions under the
paper's eq. (2)); with MuJoCo installed, its forward dynamics must be Plant's."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from armhand import InputError, Plant, Scenario


def z_of_xml(text, l1):
    """Z1, Z2, Z3 of the chain the MJCF describes (planar, about z):
    Z1 = I1 + m1 lg1² + I2 + m2 (l1² + lg2²), Z2 = m2 l1 lg2, Z3 = I2 + m2 lg2²."""
    root = ET.fromstring(text)
    links = [root.find(".//body[@name='link1']"), root.find(".//body[@name='link2']")]
    out = []
    for b in links:
        i = b.find("inertial")
        lg = float(i.get("pos").split()[0])
        m = float(i.get("mass"))
        izz = float(i.get("diaginertia").split()[2])
        out.append((lg, m, izz))
    (lg1, m1, i1), (lg2, m2, i2) = out
    return (i1 + m1 * lg1**2 + i2 + m2 * (l1**2 + lg2**2), m2 * l1 * lg2, i2 + m2 * lg2**2)


@pytest.mark.parametrize("delta", [[0.5, 0.5, 0.5], [0.3, 0.2, 0.1], [0.0, 0.0, 0.0]])
def test_mjcf_parses_and_realises_the_true_z(delta):
    s = Scenario().replace({"arm.delta": delta})
    plant = Plant(s)
    text = plant.to_mjcf()
    root = ET.fromstring(text)
    assert root.tag == "mujoco"
    opt = root.find("option")
    assert float(opt.get("timestep")) == s.step and opt.get("integrator") == "RK4"
    assert opt.get("gravity") == "0 0 0"
    assert [j.get("name") for j in root.iter("joint")] == ["j1", "j2"]
    assert all(j.get("axis") == "0 0 1" and j.get("damping") == "0" for j in root.iter("joint"))
    link2 = root.find(".//body[@name='link2']")
    assert float(link2.get("pos").split()[0]) == s["arm.l1"]
    assert float(link2.find("site[@name='tip']").get("pos").split()[0]) == s["arm.l2"]
    z = z_of_xml(text, s["arm.l1"])
    assert np.allclose(z, plant.true_z, rtol=1e-13, atol=0), (z, plant.true_z)
    # the model arm (δ = 0) has m1 = 1 kg; the true one scales it with Z1
    m1 = float(root.find(".//body[@name='link1']/inertial").get("mass"))
    assert m1 == 1.0 + delta[0]


def test_mjcf_timestep_and_integrator():
    text = Plant().to_mjcf(2.5e-4, integrator="implicitfast")
    opt = ET.fromstring(text).find("option")
    assert float(opt.get("timestep")) == 2.5e-4 and opt.get("integrator") == "implicitfast"


@pytest.mark.parametrize("kw, needle", [
    ({"timestep": 0.0}, "`timestep` = 0.0"),
    ({"timestep": float("nan")}, "`timestep` = nan"),
    ({"integrator": "rk4"}, "`integrator` = 'rk4'"),
])
def test_mjcf_refuses_bad_settings(kw, needle):
    with pytest.raises(InputError, match=needle.replace("(", r"\(")):
        Plant().to_mjcf(**kw)


def test_mjcf_refuses_a_z_no_chain_realises():
    # Z̃1 = 0.95 Z1 is physical (Z̃3 (Z̃1 − Z̃3) > Z̃2²) but below Z̃3 + m2 l1² + m1 lg1² with
    # m1 = 0.95 kg: I1 would be negative; a lighter link 1 realises it
    s = Scenario().replace({"arm.delta": [-0.05, 0.0, 0.0]})
    with pytest.raises(InputError, match="I1 = .* must be positive"):
        Plant(s).to_mjcf()
    text = Plant(s).to_mjcf(m1=0.2)
    assert np.allclose(z_of_xml(text, s["arm.l1"]), Plant(s).true_z, rtol=1e-13, atol=0)


def test_mjcf_dynamics_are_plants_in_mujoco():
    mujoco = pytest.importorskip("mujoco", reason="the mujoco wheel is not installed for this Python/platform")
    s = Scenario().replace({"arm.delta": [0.3, 0.2, 0.1]})
    plant = Plant(s)
    model = mujoco.MjModel.from_xml_string(plant.to_mjcf())
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, dq, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, dq, tau
        mujoco.mj_forward(model, data)
        a = plant.arm_acceleration(q, dq, tau)
        assert np.max(np.abs(data.qacc - a)) < 1e-11 * (1 + np.max(np.abs(a)))
        assert np.allclose(data.site_xpos[model.site("tip").id][:2], plant.forward_kinematics(q), atol=1e-14)
