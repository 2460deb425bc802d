"""Every public name has a docstring and a type stub; help() is useful."""

import inspect
import pathlib

import armhand


def test_every_public_name_is_documented_and_stubbed():
    stub = (pathlib.Path(armhand.__file__).parent / "__init__.pyi").read_text()
    for name in armhand.__all__:
        obj = getattr(armhand, name)
        if isinstance(obj, (tuple, list)):  # the constants RUN_COLUMNS, OUTCOMES
            # immutable, as the stub says: a caller cannot change them for everyone
            assert isinstance(obj, tuple), name
            assert f"{name}: Tuple[str, ...]" in stub, name
            continue
        assert inspect.getdoc(obj), name
        assert f"def {name}(" in stub or f"class {name}" in stub, name
        if inspect.isclass(obj):
            for m, v in vars(obj).items():
                if not m.startswith("_") and callable(v) or isinstance(v, property):
                    if not m.startswith("_"):
                        assert inspect.getdoc(getattr(obj, m)), f"{name}.{m}"
                        assert f"def {m}(" in stub, f"{name}.{m}"


def test_help_of_run_says_what_it_returns():
    doc = inspect.getdoc(armhand.run)
    assert "summary.json" in doc and "run.csv" in doc


def test_the_package_docstring_example_holds():
    r = armhand.run(armhand.Scenario.default())
    assert r.outcome["kind"] == "completed"
    assert round(r.summary["metrics"]["endpoint_error_max_m"], 8) == 0.00091913
