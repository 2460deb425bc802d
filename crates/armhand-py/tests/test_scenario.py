"""Scenarios: default, TOML in and out, fields by TOML path, and every documented error with
the CLI's exact message."""

import pytest

import armhand
from armhand import Scenario, ScenarioError


def test_default_is_the_cli_default(cli):
    p = cli("scenario", check=0)
    assert Scenario.default().to_toml() == p.stdout


def test_toml_round_trip_and_file(tmp_path):
    s = Scenario.default()
    s["arm.kp"] = 300
    text = s.to_toml()
    assert Scenario.from_toml(text) == s
    f = tmp_path / "my.toml"
    f.write_text(text)
    assert Scenario.from_toml(f) == s
    assert Scenario.from_toml(str(f)) == s


def test_get_and_set_by_path():
    s = Scenario.default()
    assert s["arm.kp"] == 400.0
    assert s["hand.beta"] == 2.5
    assert s["hand.fingers[0].name"] == "thumb"
    assert s["hand.fingers.1.name"] == "index"
    s["hand.beta"] = 2.2
    assert s["hand.beta"] == 2.2
    t = s.replace({"arm.delta": [0.2, 0.2, 0.2]}, arm__kd=30)
    assert t["arm.delta"] == [0.2, 0.2, 0.2] and t["arm.kd"] == 30.0
    assert s["arm.kd"] == 40.0  # replace does not change the original
    assert isinstance(s.to_dict()["hand"]["fingers"], list)


def test_partial_file_takes_defaults():
    s = Scenario.from_toml("[arm]\nkp = 300\n")
    assert s["arm.kp"] == 300.0 and s["arm.kd"] == 40.0


def test_unknown_path_is_a_key_error():
    s = Scenario.default()
    with pytest.raises(KeyError, match="no field `arm.kpp`"):
        s["arm.kpp"]
    with pytest.raises(KeyError):
        s["arm.kpp"] = 1.0


def test_set_invalid_keeps_the_scenario():
    s = Scenario.default()
    with pytest.raises(ScenarioError) as e:
        s["hand.beta"] = 1.0
    assert isinstance(e.value, ValueError)
    assert str(e.value).startswith("invalid scenario: `hand.beta` = 1")
    assert s["hand.beta"] == 2.5


# Every check README.md documents, as a scenario file: the CLI's message (after "error: ")
# and the Python message must be the same text.
BAD = {
    "unknown-field": "[arm]\nkpp = 3\n",
    "non-finite": "[arm]\nkp = nan\n",
    "length": "[arm]\nl1 = -0.29\n",
    "step": "[simulation]\nstep = 0.0\n",
    "duration": "[simulation]\nhorizon = -1.0\n",
    "horizon-multiple": "[simulation]\nstep = 0.001\nhorizon = 12.0005\n",
    "non-physical-model": "[arm]\nz = [0.4507, 0.3, 0.153]\n",
    "non-physical-true": "[arm]\ndelta = [-0.5, 0.5, -0.5]\n",
    "out-of-reach": "[arm]\nl1 = 0.1\nl2 = 0.1\n",
    "beta-one": "[hand]\nbeta = 1.0\n",
    "wrong-sign-gain": "[[hand.fingers]]\nname = \"thumb\"\ngains = [-0.05, -0.03]\n",
    "wrong-sign-true": "[[hand.fingers]]\nname = \"thumb\"\ngains = [0.05, -0.03]\ndelta = [-0.06, 0.0]\n",
    "bad-toml": "[arm\nkp = 3\n",
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_documented_errors_match_the_cli(name, cli, tmp_path):
    f = tmp_path / f"{name}.toml"
    f.write_text(BAD[name])
    p = cli("run", f.name, "--quiet")
    assert p.returncode == 2, p.stderr
    with pytest.raises(ScenarioError) as e:
        Scenario.from_toml(f)
    # the CLI names the file as given on its command line (relative to its folder)
    assert p.stderr.strip() == "error: " + str(e.value).replace(str(f), f.name)


def test_missing_file():
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        Scenario.from_toml(armhand.__file__ + ".missing/x.toml") if False else Scenario.from_toml(
            __import__("pathlib").Path("/nonexistent/x.toml")
        )


def test_a_scenario_is_a_python_object_like_others(tmp_path):
    """Issue 26 item 9: a keyword constructor and from_dict, the mapping protocol over the
    TOML paths, pickle and deepcopy, and a file named by a string that does not exist."""
    import copy
    import pickle

    import armhand
    from armhand import Scenario, ScenarioError

    s = Scenario()
    assert s == Scenario.default()
    t = Scenario(arm__kp=300.0)
    assert t["arm.kp"] == 300.0 and t == Scenario({"arm.kp": 300.0})
    with pytest.raises(ScenarioError):
        Scenario(arm__kp=-1.0)
    # The mapping over the paths: every path reads, `in` agrees, len counts them.
    paths = list(s)
    assert len(s) == len(paths) > 20
    assert "arm.kp" in paths and "arm.kp" in s
    assert "arm.no_such_field" not in s and 3 not in s
    for p in paths:
        s[p]
    # from_dict inverts to_dict; pickle and deepcopy give an equal, independent scenario.
    assert Scenario.from_dict(t.to_dict()) == t
    u = pickle.loads(pickle.dumps(t))
    assert u == t
    v = copy.deepcopy(t)
    v["arm.kp"] = 310.0
    assert t["arm.kp"] == 300.0 and v != t
    # A string naming a file that does not exist is said so, not parsed as TOML.
    missing = str(tmp_path / "typo.toml")
    with pytest.raises(ScenarioError, match="cannot read scenario file .*typo.toml"):
        Scenario.from_toml(missing)
    with pytest.raises(ScenarioError, match="typo.toml"):
        Scenario.from_toml("typo.toml")
    with pytest.raises(ScenarioError, match="cannot read"):
        Scenario.load(missing)
    assert Scenario.loads('[arm]\nkp = 300.0\n') == t
    # Only regular files of bounded size are read: a device or a folder is refused unread.
    with pytest.raises(ScenarioError, match="not a regular file"):
        Scenario.load("/dev/zero")
    with pytest.raises(ScenarioError, match="not a regular file"):
        Scenario.from_toml(tmp_path)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(ScenarioError, match="at most 1048576"):
        Scenario.load(big)


def test_controller_arguments_are_named():
    from armhand import Controller, InputError

    c = Controller()
    with pytest.raises(InputError, match="`q`: two joint angles"):
        c.torques(0.0, [0.0, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InputError, match="`dq`: two joint velocities"):
        c.torques(0.0, [0.0, 0.0], 5.0)


def test_a_finger_gets_a_hysteresis_section():
    s = Scenario.default()
    t = s.replace({"hand.fingers[0].hysteresis": {"thresholds": [0.5, 1.0], "weights": [0.01, 0.01]}})
    assert t["hand.fingers[0].hysteresis.thresholds"] == [0.5, 1.0]
    assert t["hand.fingers[0].hysteresis.width_scale"] == 1.0
    u = t.replace(**{"hand__fingers__0__hysteresis__width_scale": 0.5})
    assert u["hand.fingers[0].hysteresis.width_scale"] == 0.5
    with pytest.raises(ScenarioError, match="hysteresis.thresholds\\[0\\]"):
        s.replace({"hand.fingers[0].hysteresis": {"thresholds": [-0.5], "weights": [0.01]}})
    with pytest.raises(KeyError):
        s["hand.fingers[0].hysteresis"]


def test_the_prandtl_ishlinskii_operator_from_python():
    import numpy as np

    # One play of threshold 1 and weight 1 (no linear part) is a backlash of width 2.
    p = armhand.PrandtlIshlinskii(0.0, [1.0], [1.0])
    assert [p.step(v) for v in (0.5, 2.0, 1.5, 0.0, -1.0)] == [0.0, 1.0, 1.0, 1.0, 0.0]
    assert p.plays == [0.0] and len(p) == 1
    p.reset()
    assert p.plays == [0.0]
    # The inverse composes to the identity; the Lipschitz constant is |gain| + Σ|w|.
    g = armhand.PrandtlIshlinskii(0.6, [0.5, 1.0, 2.0], [0.2, 0.1, 0.05])
    assert g.lipschitz == pytest.approx(0.95)
    inv = g.inverse()
    v = 3.0 * np.sin(np.linspace(0.0, 12.0, 400)) * np.linspace(1.0, 0.3, 400)
    back = inv.run(g.run(v))
    assert np.max(np.abs(back - v)) < 1e-12
    with pytest.raises(armhand.InputError, match="thresholds"):
        armhand.PrandtlIshlinskii(1.0, [1.0, 0.5], [0.1, 0.1])
    with pytest.raises(armhand.InputError, match="initial"):
        armhand.PrandtlIshlinskii(1.0, [1.0], [0.1], [3.0])
