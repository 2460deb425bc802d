"""armhand.identify's Prandtl–Ishlinskii fit: the same numbers as ``armhand identify``'s
identify.json, a known model recovered inside its intervals, and the settings' bounds."""

import json

import numpy as np
import pytest

import armhand
from armhand import InputError, Scenario
from conftest import same_document

THUMB = """name = "thumb-pi"
[[hand.fingers]]
name = "thumb"
gains = [0.057468, -0.034316]
delta = [0.02, 0.02]
[hand.fingers.hysteresis]
thresholds = [3.5, 7.0, 10.5, 14.0]
weights = [0.004, 0.002, 0.002, 0.001]
"""
WEIGHTS = [0.004, 0.002, 0.002, 0.001]


def test_pi_fit_recovers_a_known_model_and_matches_the_cli(cli, tmp_path):
    (tmp_path / "thumb.toml").write_text(THUMB)
    d = armhand.synth(Scenario.loads(THUMB), sweeps=20, seed=3, pi=True)
    assert set(d["direction"]) == {"rising", "falling"}
    (fit,) = armhand.identify(d, pi_thresholds=4, bootstrap=300)["fingers"]
    pi = fit["pi"]
    assert pi["thresholds_kpa"] == [3.5, 7.0, 10.5, 14.0]
    assert pi["lack_of_fit"]["chosen"] == "pi"
    assert [m["model"] for m in pi["lack_of_fit"]["models"]] == ["none", "width", "pi"]
    assert pi["lack_of_fit"]["pi_vs_width"]["rejected"]
    for w, (lo, hi) in zip(WEIGHTS, pi["weight_intervals_n_per_kpa"]):
        assert lo <= w <= hi
    width = 2 * sum(r * w for r, w in zip(pi["thresholds_kpa"], WEIGHTS))
    lo, hi = pi["width_interval_n"]
    assert lo <= width <= hi
    assert pi["bootstrap"]["replicates"] == 300
    # The CLI on the same data gives the same numbers.
    cli("synth", "thumb.toml", "--pi", "--sweeps", "20", "--seed", "3", "--out", "d.csv", "--quiet", check=0)
    cli("identify", "d.csv", "--pi-thresholds", "4", "--bootstrap", "300", "--out", "id", "--quiet", check=0)
    j = json.loads((tmp_path / "id" / "identify.json").read_text())["fingers"][0]["pi"]
    same_document(pi, j)


def test_memoryless_data_choose_none_and_one_direction_has_no_pi():
    s = Scenario.default()
    (f, *_) = armhand.identify(armhand.synth(s, sweeps=10, hysteresis=0.0), bootstrap=50)["fingers"]
    assert f["pi"]["lack_of_fit"]["chosen"] == "none"
    (f, *_) = armhand.identify(armhand.synth(s, sweeps=10))["fingers"]
    assert f["pi"] is None


@pytest.mark.parametrize(
    "kw, needle",
    [
        ({"pi_thresholds": 0}, "pi_thresholds = 0"),
        ({"pi_thresholds": 257}, "pi_thresholds = 257"),
        ({"bootstrap": -1}, "bootstrap = -1"),
        ({"bootstrap": 10**9}, "bootstrap = 1000000000"),
        ({"pi_span": float("nan")}, "pi_span"),
        ({"pi_span": 2.0}, "pi_span"),
    ],
)
def test_bad_pi_settings_are_input_errors(kw, needle):
    d = armhand.synth(Scenario.default(), sweeps=2, hysteresis=0.01)
    with pytest.raises(InputError, match=needle.replace("(", r"\(")):
        armhand.identify(d, **kw)


def test_synth_pi_needs_a_section():
    with pytest.raises(InputError, match="hysteresis"):
        armhand.synth(Scenario.default(), pi=True)
