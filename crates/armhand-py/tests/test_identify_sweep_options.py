"""identify with the CLI's options (columns, alphas, the written scenario) and sweep with
the CLI's shards and journal (resume), each against the `armhand` binary."""

import json

import numpy as np
import pytest

import armhand
from armhand import InputError, Scenario
from conftest import floats, read_csv, same, same_document


def _fits_equal(a, b):
    """Two identify documents' fingers are the same fits."""
    assert len(a["fingers"]) == len(b["fingers"])
    for fa, fb in zip(a["fingers"], b["fingers"]):
        assert fa["label"] == fb["label"]
        for br in ("positive", "negative"):
            for k in ("gain_n_per_kpa", "std_error_n_per_kpa", "interval_n_per_kpa", "delta", "noise_test"):
                assert fa[br][k] == fb[br][k], (br, k)


@pytest.fixture
def data(cli, tmp_path):
    """A small synthetic data set with gain drift (so the tests have something to reject),
    written by the CLI and read as columns."""
    cli("synth", "--sweeps", "5", "--seed", "3", "--noise", "0.004", "--drift", "0.02", "--out", "d.csv", "--quiet", check=0)
    csv = read_csv(tmp_path / "d.csv")
    return {c: (csv[c] if c == "direction" else floats(csv[c])) for c in csv}


def test_identify_column_names_are_the_clis_options(data):
    plain = armhand.identify(data, bootstrap=20)
    renamed = {"F": data["finger"], "S": data["sweep"], "p": data["pressure_kPa"], "y": data["force_N"], "dir": data["direction"]}
    mapped = armhand.identify(renamed, finger_col="F", sweep_col="S", pressure_col="p", force_col="y", direction_col="dir", bootstrap=20)
    _fits_equal(plain, mapped)
    # The document names the columns it read, as identify.json does.
    assert mapped["columns"] == {"finger": "F", "sweep": "S", "pressure": "p", "force": "y", "direction": "dir"}
    assert plain["columns"]["pressure"] == "pressure_kPa" and plain["direction_source"] == "column"
    assert mapped == {**plain, "columns": mapped["columns"]}
    # Without a direction column the direction is inferred (synth's sweeps rise only, so
    # the inference gives the same fit).
    del renamed["dir"]
    _fits_equal(plain, armhand.identify(renamed, finger_col="F", sweep_col="S", pressure_col="p", force_col="y", bootstrap=20))
    with pytest.raises(InputError, match=r"no column `force_N` \(the force; force_col= names another\)"):
        armhand.identify(renamed, finger_col="F", sweep_col="S", pressure_col="p")
    with pytest.raises(InputError, match="no column `dir`"):
        armhand.identify(renamed, finger_col="F", sweep_col="S", pressure_col="p", force_col="y", direction_col="dir")


def test_identify_alphas_give_the_clis_verdicts(cli, tmp_path, data):
    for opts, kw in (([], {}), (["--noise-alpha", "0.5", "--origin-alpha", "0"], {"noise_alpha": 0.5, "origin_alpha": 0.0})):
        cli("identify", "d.csv", "--out", "id", "--bootstrap", "20", *opts, "--quiet", check=0)
        j = json.loads((tmp_path / "id" / "identify.json").read_text())
        fit = armhand.identify(data, bootstrap=20, **kw)
        # The CLI's document, but for the names of the input and the outputs.
        same_document({**fit, "data": j["data"], "files": j["files"]}, j)
        verdicts = []
        for f in fit["fingers"]:
            for b in ("positive", "negative"):
                assert f[b]["hysteresis"] is None
                verdicts.append(f[b]["per_sweep"]["drift_detected"])
        assert fit["noise_alpha"] == j["noise_alpha"] == kw.get("noise_alpha", 0.01)
    # The drift test at α = 0.5 rejects somewhere: the option reached the fit.
    assert any(verdicts)
    with pytest.raises(InputError, match="origin_alpha"):
        armhand.identify(data, origin_alpha=1.5)
    with pytest.raises(InputError, match="noise_alpha"):
        armhand.identify(data, noise_alpha=0.0)


def test_identify_writes_the_clis_scenario(cli, tmp_path, data):
    cases = (
        ([], {}),
        (["--delta", "quantile", "--delta-quantile", "0.8", "--true-delta", "zero"], {"delta": "quantile", "delta_quantile": 0.8, "true_delta": "zero"}),
    )
    for opts, kw in cases:
        cli("identify", "d.csv", "--out", "id", "--bootstrap", "20", "--write", "cli.toml", *opts, "--quiet", check=0)
        py = tmp_path / "py.toml"
        fit = armhand.identify(data, bootstrap=20, write=py, **kw)
        # The document's `scenario` is the CLI's but for the files it names.
        j = json.loads((tmp_path / "id" / "identify.json").read_text())
        assert fit["scenario"]["base"] == j["scenario"]["base"] == "the default scenario"
        assert (fit["scenario"]["written"], j["scenario"]["written"]) == (str(py), "cli.toml")
        same_document({**fit["scenario"], "written": "cli.toml"}, j["scenario"])
        same_document({**fit, "data": j["data"], "files": j["files"], "scenario": j["scenario"]}, j)
        a = (tmp_path / "cli.toml").read_text().splitlines(keepends=True)
        b = py.read_text().splitlines(keepends=True)
        # The first line names the writer; every other byte is the CLI's.
        assert a[0] == "# Written by `armhand identify d.csv` from the default scenario.\n"
        assert b[0] == "# Written by `armhand.identify` from the default scenario.\n"
        assert a[1:] == b[1:]
        assert Scenario.load(py) == Scenario.load(tmp_path / "cli.toml")
    # A base scenario of one's own.
    base = Scenario(arm__kp=321.0)
    (tmp_path / "base.toml").write_text(base.to_toml())
    cli("identify", "d.csv", "--out", "id", "--bootstrap", "20", "--scenario", "base.toml", "--write", "cli.toml", "--quiet", check=0)
    armhand.identify(data, bootstrap=20, scenario=base, write=tmp_path / "py.toml")
    a = (tmp_path / "cli.toml").read_text().splitlines(keepends=True)
    b = (tmp_path / "py.toml").read_text().splitlines(keepends=True)
    assert b[0] == "# Written by `armhand.identify` from the given scenario.\n"
    assert a[1:] == b[1:]
    written = Scenario.load(tmp_path / "py.toml")
    assert written["arm.kp"] == 321.0
    fit = armhand.identify(data, bootstrap=20)
    f = fit["fingers"][0]
    assert written["hand.fingers[0].gains"] == [f["positive"]["gain_n_per_kpa"], f["negative"]["gain_n_per_kpa"]]
    assert fit["scenario"] is None


def test_identify_write_errors(data, tmp_path):
    with pytest.raises(InputError, match='delta = "mid"'):
        armhand.identify(data, write=tmp_path / "x.toml", delta="mid")
    with pytest.raises(InputError, match='true_delta = "up"'):
        armhand.identify(data, write=tmp_path / "x.toml", true_delta="up")
    with pytest.raises(InputError, match="write=PATH"):
        armhand.identify(data, scenario=Scenario())
    assert not (tmp_path / "x.toml").exists()


def _same_table(t, csv):
    assert t.columns == list(csv)
    for c in csv:
        if c in ("outcome", "outcome_detail"):
            assert list(t[c]) == csv[c], c
        else:
            assert same(t[c], floats(csv[c])), c


def test_sweep_shards_are_the_clis(cli, tmp_path):
    whole = armhand.sweep(samples=30, seed=5, threads=2)
    parts = []
    for k in (1, 2, 3):
        cli("sweep", "--samples", "30", "--seed", "5", "--shard", f"{k}/3", "--out", f"s{k}", "--quiet", check=0)
        csv = read_csv(tmp_path / f"s{k}" / "samples.csv")
        t = armhand.sweep(samples=30, seed=5, shard=f"{k}/3")
        _same_table(t, csv)
        assert same(armhand.sweep(samples=30, seed=5, shard=(k, 3), threads=1)["endpoint_error_max_m"], t["endpoint_error_max_m"])
        parts.append(t)
    assert [len(p) for p in parts] == [10, 10, 10]
    for c in whole.columns:
        joined = sum((list(p[c]) for p in parts), [])
        if c in ("outcome", "outcome_detail"):
            assert joined == list(whole[c])
        else:
            assert same(np.array(joined, dtype=np.float64), whole[c]), c
    for bad, msg in (("0/3", "shard"), ("4/3", "shard"), ("a/b", "shard"), ((1, 2, 3), "shard")):
        with pytest.raises(InputError, match=msg):
            armhand.sweep(samples=4, shard=bad)


def test_sweep_journal_is_the_clis_and_resumes(cli, tmp_path):
    cli("sweep", "--samples", "24", "--seed", "2", "--shard", "2/2", "--out", "c", "--quiet", check=0)
    samples_csv = (tmp_path / "c" / "samples.csv").read_text()
    csv = read_csv(tmp_path / "c" / "samples.csv")
    j = tmp_path / "j.csv"
    t = armhand.sweep(samples=24, seed=2, shard="2/2", journal=j)
    _same_table(t, csv)
    text = j.read_text()
    lines = text.splitlines(keepends=True)
    # The title names the sweep and shard; then samples.csv's bytes.
    assert lines[0].startswith("# armhand sweep journal · hash ") and " · shard 2/2 · samples 12..24 of 24" in lines[0]
    assert "".join(lines[1:]) == samples_csv
    # Without resume, a journal is refused; another sweep's journal too.
    with pytest.raises(InputError, match="holds an interrupted sweep: continue it with resume=True"):
        armhand.sweep(samples=24, seed=2, shard="2/2", journal=j)
    with pytest.raises(InputError, match="belongs to another sweep or shard: its title line"):
        armhand.sweep(samples=24, seed=3, shard="2/2", journal=j, resume=True)
    with pytest.raises(InputError, match="journal=PATH"):
        armhand.sweep(samples=24, resume=True)
    # An interruption: five whole rows and a torn one. Resumed, the same rows and bytes.
    torn = "".join(lines[:2 + 5]) + lines[7][: len(lines[7]) // 2]
    j.write_text(torn)
    seen = []
    r = armhand.sweep(samples=24, seed=2, shard="2/2", journal=j, resume=True, progress=lambda d, n: seen.append((d, n)))
    _same_table(r, csv)
    assert j.read_text() == text
    assert seen[-1] == (12, 12)
    # A finished journal resumes to the whole table, running nothing.
    seen.clear()
    _same_table(armhand.sweep(samples=24, seed=2, shard="2/2", journal=j, resume=True, progress=lambda d, n: seen.append(d)), csv)
    assert seen == []
    # The CLI continues Python's journal: its files are the uninterrupted sweep's.
    out = tmp_path / "resumed"
    out.mkdir()
    (out / "journal.csv").write_text(torn)
    cli("sweep", "--samples", "24", "--seed", "2", "--shard", "2/2", "--out", "resumed", "--resume", "--quiet", check=0)
    assert (out / "samples.csv").read_text() == samples_csv
    assert not (out / "journal.csv").exists()
