"""Shared fixtures: the `armhand` binary of this checkout, and CSV reading."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> str:
    env = os.environ.get("ARMHAND_BIN")
    if env:
        return env
    return str(ROOT / "target" / "release" / "armhand")


@pytest.fixture(scope="session")
def armhand_bin():
    b = _binary()
    if not os.path.exists(b):
        pytest.fail(f"the armhand binary is not built: {b} (cargo build --release -p armhand-cli)")
    return b


@pytest.fixture
def cli(armhand_bin, tmp_path):
    """Runs the CLI in tmp_path: returns CompletedProcess (text)."""

    def go(*args, check=None):
        p = subprocess.run([armhand_bin, *map(str, args)], cwd=tmp_path, capture_output=True, text=True)
        if check is not None:
            assert p.returncode == check, (p.returncode, p.stdout, p.stderr)
        return p

    return go


def read_csv(path):
    """A CSV as {column: list of str} (exact text, no float parsing by a library)."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    return {h: [r[i] for r in rows] for i, h in enumerate(header)}


def floats(cells):
    """CSV cells as float64, the empty cell as NaN (Python's float() is correctly rounded,
    and the CLI writes shortest round-trip text, so this is exact)."""
    return np.array([float(c) if c != "" else np.nan for c in cells])


def same(a, b):
    """Bit-for-bit equality of two float arrays (NaN equal to NaN)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def same_document(a, b, where="$"):
    """`a == b` for two JSON documents as Python objects, and more: the same types at every
    place (a list is no tuple, an int no float) and every dict's keys in the same order (the
    file's), so that a document built in Rust reads as `json.load` of the file."""
    assert type(a) is type(b), (where, type(a), type(b))
    if isinstance(a, dict):
        assert list(a) == list(b), (where, list(a), list(b))
        for k in a:
            same_document(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), (where, len(a), len(b))
        for i, (x, y) in enumerate(zip(a, b)):
            same_document(x, y, f"{where}[{i}]")
    else:
        assert a == b, (where, a, b)
