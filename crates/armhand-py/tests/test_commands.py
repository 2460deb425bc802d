"""The commands as functions: the same numbers as the CLI for run, check, sweep, identify
(and synth), compare's rows, and the errors of each."""

import json

import numpy as np
import pytest

import armhand
from armhand import InputError, Scenario
from conftest import floats, read_csv, same, same_document


def test_run_matches_the_cli(cli, tmp_path):
    cli("run", "--out", "out", "--quiet", check=0)
    r = armhand.run(Scenario.default())
    assert r.completed and r.outcome["kind"] == "completed"
    csv = read_csv(tmp_path / "out" / "run.csv")
    assert list(r.trajectory) == list(csv) == list(armhand.RUN_COLUMNS)
    for c in csv:
        assert same(r.trajectory[c], floats(csv[c])), c
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["files"] != []
    summary["files"] = []
    assert r.summary == summary
    assert abs(r.summary["metrics"]["endpoint_error_max_m"] - 9.1913e-4) < 5e-9


def test_run_of_a_changed_scenario_matches_the_cli(cli, tmp_path):
    s = Scenario.default().replace({"arm.kp": 300, "hand.beta": 2.2, "simulation.horizon": 3.0})
    (tmp_path / "s.toml").write_text(s.to_toml())
    cli("run", "s.toml", "--out", "o", "--quiet", check=0)
    r = armhand.run(s)
    csv = read_csv(tmp_path / "o" / "run.csv")
    for c in csv:
        assert same(r.trajectory[c], floats(csv[c])), c


def test_an_outcome_is_a_result_not_an_exception(cli, tmp_path):
    s = Scenario.default().replace({"hand.branch": "sign-of-error"})
    (tmp_path / "s.toml").write_text(s.to_toml())
    p = cli("run", "s.toml", "--out", "o", "--quiet")
    assert p.returncode == 3
    r = armhand.run(s)
    assert not r.completed
    assert r.outcome["kind"] == "several-loop-solutions"
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    summary["files"] = []
    assert r.summary == summary


def test_dataframes():
    r = armhand.run()
    pd = pytest.importorskip("pandas")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.shape == (12001, 19)
    pl = pytest.importorskip("polars")
    assert r.to_polars().shape == (12001, 19)


def test_check_matches_the_cli(cli):
    p = cli("check", "--json")
    assert p.returncode == 4  # the paper's scenario has conditions that fail
    r = armhand.check(Scenario.default())
    assert r == json.loads(p.stdout)
    # the keys the docstring names are the dict's (it once promised `verdict`, `fingers`)
    doc = armhand.check.__doc__
    for key in ("program", "scenario", "settings", "all_hold", "loops", "arm_certificate"):
        assert f"``{key}``" in doc and key in r, key
    assert "``verdict``" not in doc and "``fingers``" not in doc
    assert {"name", "conditions"} <= set(r["loops"][0])


def test_check_errors():
    with pytest.raises(InputError, match="`pairs` = 0"):
        armhand.check(pairs=0)
    with pytest.raises(InputError, match="`region_samples` = 0"):
        armhand.check(region_samples=0)
    with pytest.raises(InputError, match="`cover_cells` = 11: must lie in 12"):
        armhand.check(certify_box=True, cover_cells=11)
    with pytest.raises(InputError, match="certify_box"):
        armhand.check(cover_cells=24)
    with pytest.raises(InputError, match="`budget` = -1"):
        armhand.check(budget=-1.0)


def test_check_certify_box_returns_the_cover_and_what_a_budget_left():
    # The paper's box under a budget too small for any cell: the cover with its cells and
    # shares, nothing certified, every cell not done or failed, and what was cut listed.
    r = armhand.check(certify_box=True, pairs=1, region_samples=1, budget=0.2)
    cover = r["arm_certificate"]["cover"]
    assert len(cover["cells"]) == 24
    assert cover["certified_share"] == 0.0
    assert all(c["status"] != "certified" for c in cover["cells"])
    shares = sum(c["share"] for c in cover["cells"])
    assert abs(shares + cover["gap_share"] + cover["singular_share"] - 1.0) < 1e-9
    assert 0.09 < cover["singular_share"] < 0.1  # λ_min(M̃) < 6.25e-3 kg·m²
    assert any("the cover" in w for w in r["not_done"])
    assert r["arm_certificate"]["verdict"] == "estimated-only"


def test_sweep_matches_the_cli_at_every_thread_count(cli, tmp_path):
    cli("sweep", "--samples", "40", "--seed", "3", "--out", "sw", "--quiet", check=0)
    csv = read_csv(tmp_path / "sw" / "samples.csv")
    for threads, lanes in ((1, None), (2, None), (1, 4), (2, 2)):
        t = armhand.sweep(Scenario.default(), samples=40, seed=3, threads=threads, lanes=lanes)
        assert t.columns == list(csv)
        for c in csv:
            if c in ("outcome", "outcome_detail"):
                assert list(t[c]) == csv[c], c
            else:
                assert same(t[c], floats(csv[c])), c
    assert sum(t.counts().values()) == 40
    # Every outcome is a key, zeros included, as the sweep's summary.json counts them.
    summary = json.loads((tmp_path / "sw" / "summary.json").read_text())
    named = {k: v for k, v in summary["counts"].items() if k in armhand.OUTCOMES}
    assert t.counts() == named and set(named) == set(armhand.OUTCOMES)
    assert t.counts()["diverged"] == 0


def test_sweep_method_and_errors(cli, tmp_path):
    cli("sweep", "--method", "corners", "--out", "c", "--quiet")
    csv = read_csv(tmp_path / "c" / "samples.csv")
    t = armhand.sweep(method="corners")
    assert len(t) == len(csv["sample"])
    assert same(t["endpoint_error_max_m"], floats(csv["endpoint_error_max_m"]))
    with pytest.raises(InputError):
        armhand.sweep(method="corners", samples=3)
    with pytest.raises(InputError, match="threads"):
        armhand.sweep(samples=2, threads=0)
    with pytest.raises(InputError, match="`lanes` = 3"):
        armhand.sweep(samples=2, lanes=3)
    with pytest.raises(armhand.ScenarioError, match="uncertainty.method"):
        armhand.sweep(samples=2, method="no-such-method")


def test_sweep_table_as_dataframe():
    t = armhand.sweep(samples=8, seed=1)
    pl = pytest.importorskip("polars")
    assert t.to_polars().columns == t.columns


def test_synth_and_identify_match_the_cli(cli, tmp_path):
    cli("synth", "--sweeps", "6", "--seed", "4", "--noise", "0.004", "--drift", "0.01", "--out", "d.csv", "--quiet", check=0)
    csv = read_csv(tmp_path / "d.csv")
    d = armhand.synth(Scenario.default(), sweeps=6, seed=4, noise=0.004, drift=0.01)
    for c in csv:
        if c == "direction":
            assert list(d[c]) == csv[c]
        else:
            assert same(d[c], floats(csv[c])), c
    cli("identify", "d.csv", "--out", "id", "--quiet", check=0)
    j = json.loads((tmp_path / "id" / "identify.json").read_text())
    # Python's identify is the document the CLI writes, value for value (types and key
    # order too), but for the two fields that name the input and the outputs.
    fit = armhand.identify(d)
    assert fit["data"] == "the table" and fit["files"] == []
    assert j["data"] == "d.csv" and "identify.json" in j["files"]
    same_document({**fit, "data": j["data"], "files": j["files"]}, j)
    pd = pytest.importorskip("pandas")
    same_document(armhand.identify(pd.read_csv(tmp_path / "d.csv")), fit)
    # Without the direction column it is inferred, and the document says so.
    inferred = armhand.identify(pd.read_csv(tmp_path / "d.csv").drop(columns=["direction"]))
    assert inferred["columns"]["direction"] is None and j["columns"]["direction"] == "direction"
    assert inferred["direction_source"] == "inferred from the order within each sweep"
    assert [f["label"] for f in inferred["fingers"]] == [f["label"] for f in j["fingers"]]
    for f, jf in zip(inferred["fingers"], j["fingers"]):
        for b in ("positive", "negative"):
            for k in ("gain_n_per_kpa", "std_error_n_per_kpa", "interval_n_per_kpa", "residual_rms_n"):
                assert f[b][k] == jf[b][k], (b, k)


def test_identify_errors():
    with pytest.raises(InputError, match="no column `force_N`"):
        armhand.identify({"finger": [1], "sweep": [1], "pressure_kPa": [1.0]})
    with pytest.raises(InputError, match="no readings"):
        armhand.identify({"finger": [], "sweep": [], "pressure_kPa": np.array([]), "force_N": np.array([])})
    with pytest.raises(InputError, match="direction"):
        armhand.identify({"finger": [1], "sweep": [1], "pressure_kPa": [1.0], "force_N": [1.0], "direction": ["up"]})
    with pytest.raises(InputError, match="same length"):
        armhand.identify(
            {"finger": [1, 1], "sweep": [1, 1], "pressure_kPa": [1.0, 2.0], "force_N": [1.0, 2.0], "direction": ["rising"]}
        )
    with pytest.raises(InputError, match="sweeps"):
        armhand.synth(sweeps=0)


def test_compare_is_what_the_cli_writes(cli, tmp_path):
    cli("compare", "--out", "cmp", "--quiet", check=0)
    r = armhand.compare()
    # the same bytes as compare.csv and compare.json
    assert r.csv == (tmp_path / "cmp" / "compare.csv").read_text()
    assert r.json_text == (tmp_path / "cmp" / "compare.json").read_text()
    # compare.json's document, built from the typed document, not parsed from the text:
    # equal to json.load of the file, types and key order included
    same_document(r.json, json.loads((tmp_path / "cmp" / "compare.json").read_text()))
    # and the same numbers, column by column (force-error RMS and peak pressure included)
    f = read_csv(tmp_path / "cmp" / "compare.csv")
    assert list(r.table) == list(f)
    for c in f:
        if c in ("controller", "loop", "outcome"):
            assert r.table[c] == f[c], c
        else:
            assert same(r.table[c], floats(f[c])), c
    hand = [i for i, p in enumerate(r.table["loop"]) if p == "hand"]
    assert np.all(np.isfinite(r.table["force_error_rms_n"][hand]))
    assert np.all(r.table["pressure_peak_kpa"][hand] > 0)
    assert [row["controller"] for row in r.rows] == list(r.curves)
    t, y = r.curves["rrcf-arm"]
    assert len(t) == len(y) == Scenario.default().samples
    assert np.max(y) == r.rows[0]["endpoint_error_max_m"]


def test_compare_sweep_is_what_the_cli_writes(cli, tmp_path):
    cli("compare", "--sweep", "--samples", "12", "--seed", "4", "-j", "2", "--out", "cs", "--quiet", check=0)
    r = armhand.compare(sweep=True, samples=12, seed=4, threads=1)
    d = tmp_path / "cs"
    assert r.csv == (d / "compare.csv").read_text()
    assert r.samples_csv == (d / "compare_samples.csv").read_text()
    assert r.json_text == (d / "compare.json").read_text()
    same_document(r.json, json.loads((d / "compare.json").read_text()))
    f = read_csv(d / "compare_samples.csv")
    assert list(r.samples) == list(f)
    for c in ("endpoint_error_max_m", "force_error_rms_n", "pressure_peak_kpa"):
        assert same(r.samples[c], floats(f[c])), c
    assert r.curves is None and r.json["sweep"]["samples"] == 12
    # compare.csv over the sweep, column by column (its counts as numbers, its labels as str)
    f = read_csv(d / "compare.csv")
    assert list(r.table) == list(f)
    for c in f:
        if c in ("controller", "loop", "unit"):
            assert r.table[c] == f[c], c
        else:
            assert same(r.table[c], floats(f[c])), c
    assert r.table["samples"].dtype == np.float64 and list(r.table["samples"]) == [12.0] * len(r.rows)
    f = read_csv(d / "compare_samples.csv")
    for c in ("controller", "loop", "outcome"):
        assert r.samples[c] == f[c], c
    assert same(r.samples["sample"], floats(f["sample"]))
    # whatever the thread count and the lane width
    assert armhand.compare(sweep=True, samples=12, seed=4, threads=2).samples_csv == r.samples_csv
    four = armhand.compare(sweep=True, samples=12, seed=4, threads=2, lanes=4)
    assert four.samples_csv == r.samples_csv and four.csv == r.csv
    with pytest.raises(InputError, match="need sweep=True"):
        armhand.compare(samples=3)
    with pytest.raises(InputError, match="need sweep=True"):
        armhand.compare(lanes=2)
    with pytest.raises(InputError, match="lanes"):
        armhand.compare(sweep=True, samples=3, lanes=3)
    with pytest.raises(InputError, match="threads"):
        armhand.compare(sweep=True, samples=3, threads=0)


def test_sweep_parquet_reads_back_as_the_python_table(cli, tmp_path):
    pl = pytest.importorskip("polars")
    cli("sweep", "--samples", "30", "--seed", "9", "--out", "pq", "--format", "parquet", "--quiet", check=0)
    df = pl.read_parquet(tmp_path / "pq" / "samples.parquet")
    t = armhand.sweep(samples=30, seed=9)
    assert df.columns == t.columns
    for c in t.columns:
        if c in ("outcome", "outcome_detail"):
            assert df[c].to_list() == list(t[c]), c
        else:
            assert same(df[c].cast(pl.Float64).fill_null(float("nan")).to_numpy(), t[c]), c
