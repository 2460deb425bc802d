"""Every ```python block of docs/python.md runs: in the page's order, in one namespace (a
block uses what an earlier one defined, as in a notebook), in a temporary working folder.
A block whose imports are not installed (matplotlib, polars, mujoco, control) is skipped
with that reason; every other failure fails the test of that block.

What the page says a value is, it is: a line `expr  # VALUE` whose comment is a Python
literal (`# {'kind': 'completed', …}`, `# 400.0 — …`) must evaluate to it, and one whose
comment begins with digits and an ellipsis (`# 0.00091913… (m)`) to a number so written."""

import ast
import importlib.util
import io
import os
import re
import tokenize

import pytest

from conftest import ROOT

os.environ.setdefault("MPLBACKEND", "Agg")  # no display: the plots draw into memory

DOC = ROOT / "docs" / "python.md"


def blocks():
    text = DOC.read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"^```python\n(.*?)^```", text, flags=re.S | re.M):
        line = text.count("\n", 0, m.start()) + 2
        out.append((line, m.group(1)))
    return out


BLOCKS = blocks()


def imports(code):
    mods = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            mods.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            mods.add(node.module.split(".")[0])
    return mods


def test_the_page_has_its_blocks():
    # the notebook session, the MuJoCo loop, the python-control loop (a block lost to a
    # broken fence would otherwise go unnoticed)
    assert len(BLOCKS) >= 3, BLOCKS
    joined = "".join(code for _, code in BLOCKS)
    for needle in ("armhand.run(s)", "to_mjcf()", "to_iosys()"):
        assert needle in joined, needle


@pytest.fixture(scope="module")
def namespace(tmp_path_factory):
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("docs"))
    try:
        yield {"__name__": "docs_python_md"}
    finally:
        os.chdir(here)
        try:
            import matplotlib.pyplot as plt

            plt.close("all")
        except ImportError:
            pass


def comments(code):
    """{line (1-based in the block): comment text after `#`}."""
    out = {}
    for tok in tokenize.generate_tokens(io.StringIO(code).readline):
        if tok.type == tokenize.COMMENT:
            out[tok.start[0]] = tok.string[1:].strip()
    return out


def expectation(comment):
    """What a comment says the value is: ("equal", v), ("prefix", digits) or None (prose)."""
    for cand in (comment, comment.split(" — ")[0]):
        try:
            return ("equal", ast.literal_eval(cand))
        except (ValueError, SyntaxError):
            pass
    m = re.match(r"(-?[0-9][0-9.e+-]*)…", comment)
    return ("prefix", m.group(1)) if m else None


def test_expectations_are_read_as_meant():
    assert expectation("{'kind': 'completed', 't_s': 12.0}") == ("equal", {"kind": "completed", "t_s": 12.0})
    assert expectation("400.0 — fields by their TOML paths") == ("equal", 400.0)
    assert expectation("0.00091913… (m) — summary.json's content") == ("prefix", "0.00091913")
    assert expectation("numpy float64, 12,001 samples: run.csv's columns") is None


@pytest.mark.parametrize("line, code", BLOCKS, ids=[f"line{line}" for line, _ in BLOCKS])
def test_block_runs(namespace, line, code):
    missing = sorted(m for m in imports(code) if importlib.util.find_spec(m) is None)
    if missing:
        pytest.skip(f"docs/python.md:{line} needs {', '.join(missing)}, not installed")
    name = f"docs/python.md:{line}"
    notes = comments(code)
    tree = ast.parse(code)
    ast.increment_lineno(tree, line - 1)  # tracebacks name the page's lines
    for stmt in tree.body:
        if isinstance(stmt, ast.Expr):
            value = eval(compile(ast.Expression(stmt.value), name, "eval"), namespace)
            said = expectation(notes.get(stmt.end_lineno - line + 1, ""))
            if said is None:
                continue
            kind, v = said
            where = f"docs/python.md line {stmt.end_lineno}"
            if kind == "equal":
                assert value == v, f"{where}: the page says {v!r}, the package gives {value!r}"
            else:
                assert repr(float(value)).startswith(v), f"{where}: the page says {v}…, the package gives {value!r}"
        else:
            exec(compile(ast.Module([stmt], type_ignores=[]), name, "exec"), namespace)
