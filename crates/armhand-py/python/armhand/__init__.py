"""armhand: operator-based robust control (RRCF) of a two-link arm carrying a soft
pneumatic micro-hand, from Python.

Every computation is the Rust library's; this package converts values, releases the GIL
during long calls and turns Ctrl-C into ``KeyboardInterrupt``.

>>> import armhand
>>> s = armhand.Scenario.default()
>>> r = armhand.run(s)
>>> r.outcome["kind"]
'completed'
>>> round(r.summary["metrics"]["endpoint_error_max_m"], 8)
0.00091913

Names: :class:`Scenario`, :class:`ScenarioError`, :class:`InputError`, :func:`run`,
:class:`RunResult`, :func:`check`, :func:`sweep`, :class:`SweepResult`, :func:`identify`,
:func:`synth`, :func:`compare`, :class:`CompareResult`, :class:`Controller`, :class:`Plant`.
See docs/python.md.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _armhand
from ._armhand import InputError, OffBranchError, PrandtlIshlinskii, ScenarioError

__version__ = _armhand.__version__

__all__ = [
    "OUTCOMES",
    "Scenario",
    "ScenarioError",
    "InputError",
    "OffBranchError",
    "run",
    "RunResult",
    "check",
    "sweep",
    "SweepResult",
    "identify",
    "synth",
    "compare",
    "CompareResult",
    "Controller",
    "Plant",
    "PrandtlIshlinskii",
    "RUN_COLUMNS",
]

#: Every outcome name, in the order of the library's ``OutcomeKind::ALL`` (summary.json's
#: ``counts``): a run's seven and a sweep's two skips.
OUTCOMES = (
    "completed",
    "diverged",
    "no-loop-solution",
    "several-loop-solutions",
    "loop-continuum",
    "off-branch",
    "integrator-failure",
    "non-physical",
    "invalid",
)

#: The columns of ``run.csv`` (for three fingers), the keys of :attr:`RunResult.trajectory`.
RUN_COLUMNS = tuple(
    "t q1 q2 q1_ref q2_ref x y x_ref y_ref e_xy tau1 tau2 F1 F2 F3 F_ref p1 p2 p3".split()
)


class Scenario:
    """A validated scenario: every field of the scenario file, with its default.

    ``Scenario()`` is the reference scenario; ``Scenario(arm__kp=300)`` or
    ``Scenario({"arm.kp": 300})`` the same with fields set (as :meth:`replace`).
    Fields are read and set by their TOML paths: ``s["arm.kp"]``, ``s["arm.kp"] = 300``,
    ``s["hand.fingers[0].model"]``; ``"arm.kp" in s``, ``len(s)`` and ``for path in s``
    treat the scenario as a mapping from those paths to values (every field that has a
    value). Setting validates at once and raises :class:`ScenarioError` (a ``ValueError``)
    with the CLI's message, leaving the scenario unchanged. :meth:`replace` returns a changed
    copy. A scenario pickles and copies (``pickle``, ``copy.deepcopy``, so multiprocessing
    and joblib can ship one) by its TOML text.
    """

    __slots__ = ("_native",)

    def __init__(self, changes: Optional[Mapping[str, Any]] = None, /, **kw: Any) -> None:
        native = _armhand.NativeScenario.default()
        if changes or kw:
            native = Scenario._wrap(native).replace(changes, **kw)._native
        self._native = native

    @classmethod
    def _wrap(cls, native: "_armhand.NativeScenario") -> "Scenario":
        s = object.__new__(cls)
        s._native = native
        return s

    @staticmethod
    def default() -> "Scenario":
        """The reference scenario ("paper"), the CLI's embedded default."""
        return Scenario._wrap(_armhand.NativeScenario.default())

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Scenario":
        """A scenario from nested dicts and lists as :meth:`to_dict` gives them (a section or
        field left out takes its default; ``None`` is a field without a value)."""

        def strip(v: Any) -> Any:
            if isinstance(v, Mapping):
                return {k: strip(x) for k, x in v.items() if x is not None}
            if isinstance(v, (list, tuple)):
                return [strip(x) for x in v]
            return v

        if not isinstance(d, Mapping):
            raise TypeError(f"from_dict takes a mapping, not {type(d).__name__}")
        return Scenario._wrap(_armhand.NativeScenario.default().replace(strip(d)))

    @staticmethod
    def load(path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """A scenario from the TOML file at ``path`` (as ``tomllib.load``; a missing file is a
        :class:`ScenarioError` naming it)."""
        import stat

        path = os.fspath(path)
        limit = 1 << 20  # the CLI's bound on a scenario file (README's bounds table)
        try:
            st = os.stat(path)
            if not stat.S_ISREG(st.st_mode):
                raise ScenarioError(
                    f"scenario file {path}: not a regular file (a folder, FIFO or device is not read)"
                )
            if st.st_size > limit:
                raise ScenarioError(f"scenario file {path}: {st.st_size} bytes; at most {limit} are accepted")
            with open(path, encoding="utf-8") as f:
                text = f.read(limit + 1)
        except OSError as e:
            raise ScenarioError(f"cannot read scenario file {path}: {e.strerror or e}") from None
        except UnicodeDecodeError:
            raise ScenarioError(f"scenario file {path}: not UTF-8 text") from None
        if len(text) > limit:
            raise ScenarioError(f"scenario file {path}: more than {limit} bytes; at most {limit} are accepted")
        return Scenario._wrap(_armhand.NativeScenario.from_toml(text, path))

    @staticmethod
    def loads(text: str) -> "Scenario":
        """A scenario from TOML text (as ``tomllib.loads``)."""
        return Scenario._wrap(_armhand.NativeScenario.from_toml(text))

    @staticmethod
    def from_toml(text_or_path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """A scenario from TOML text, or from a file (a path object, or a string that names
        an existing file). Fields left out take their defaults; unknown fields are errors.

        Raises :class:`ScenarioError` with the CLI's message (for a file, prefixed with its
        path, as ``armhand run FILE`` prints after ``error: ``).
        """
        if isinstance(text_or_path, os.PathLike):
            return Scenario.load(text_or_path)
        if (
            isinstance(text_or_path, str)
            and "\n" not in text_or_path
            and "=" not in text_or_path
            and (
                os.path.isfile(text_or_path)
                or text_or_path.endswith(".toml")
                or os.sep in text_or_path
            )
        ):
            # One line, no `=`, and named like a file: a path (a missing one is said so,
            # not parsed as TOML). Use load/loads to say which.
            return Scenario.load(text_or_path)
        return Scenario.loads(text_or_path)

    def to_toml(self) -> str:
        """The scenario as the commented TOML file ``armhand scenario`` prints."""
        return self._native.to_toml()

    def to_dict(self) -> Dict[str, Any]:
        """Every field as nested dicts and lists (the ``scenario`` of summary.json)."""
        import json

        return json.loads(self._native.to_json())

    def __getitem__(self, path: str) -> Any:
        return self._native.get(path)

    def __setitem__(self, path: str, value: Any) -> None:
        self._native = self._native.replace({path: value})

    def replace(self, changes: Optional[Mapping[str, Any]] = None, **kw: Any) -> "Scenario":
        """A copy with the fields of ``changes`` (TOML path → value) set, validated together.
        Keyword arguments use ``__`` for the dots: ``replace(arm__kp=300)``."""
        all_changes = dict(changes or {})
        all_changes.update({k.replace("__", "."): v for k, v in kw.items()})
        return Scenario._wrap(self._native.replace(all_changes))

    @property
    def samples(self) -> int:
        """Number of samples ``n + 1`` at ``t_k = k h``."""
        return self._native.samples()

    @property
    def step(self) -> float:
        """The step ``h`` (s)."""
        return self._native.step()

    def _paths(self) -> List[str]:
        def walk(prefix: str, v: Any):
            if isinstance(v, dict):
                for k, x in v.items():
                    yield from walk(f"{prefix}.{k}" if prefix else k, x)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for i, x in enumerate(v):
                    yield from walk(f"{prefix}[{i}]", x)
            elif v is not None:
                yield prefix

        return list(walk("", self.to_dict()))

    def __contains__(self, path: object) -> bool:
        if not isinstance(path, str):
            return False
        try:
            self._native.get(path)
        except (KeyError, IndexError, ValueError):
            return False
        return True

    def __iter__(self):
        return iter(self._paths())

    def __len__(self) -> int:
        return len(self._paths())

    def keys(self) -> List[str]:
        """Every field's TOML path (those with a value), in the file's order."""
        return self._paths()

    def __reduce__(self):
        return (Scenario.loads, (self.to_toml(),))

    def __copy__(self) -> "Scenario":
        return Scenario._wrap(self._native)

    def __deepcopy__(self, memo: Any) -> "Scenario":
        return Scenario.loads(self.to_toml())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self._native == other._native

    def __repr__(self) -> str:
        return f"Scenario(name={self['name']!r}, samples={self.samples}, step={self.step})"


def _pair(name: str, v: Any, what: str) -> tuple:
    """Two floats, one per joint, or an :class:`InputError` naming the argument."""
    try:
        xs = [float(x) for x in v]
    except TypeError:
        raise InputError(f"`{name}`: two joint {what} expected, got {type(v).__name__}") from None
    if len(xs) != 2:
        raise InputError(f"`{name}`: two joint {what} expected, got {len(xs)}")
    return xs[0], xs[1]


class RunResult:
    """The result of :func:`run`.

    Attributes:
        outcome: why the run stopped: ``{"kind": "completed", "t_s": 12.0, "message": ...}``
            (the ``outcome`` of summary.json).
        summary: summary.json's content as a dict (``files`` is empty: nothing was written).
        trajectory: run.csv's columns (:data:`RUN_COLUMNS`) as float64 numpy arrays, one
            entry per sample.
    """

    __slots__ = ("outcome", "summary", "trajectory")

    def __init__(self, outcome: Dict[str, Any], summary: Dict[str, Any], trajectory: Dict[str, np.ndarray]):
        self.outcome = outcome
        self.summary = summary
        self.trajectory = trajectory

    @property
    def completed(self) -> bool:
        """Whether the run reached its horizon."""
        return self.outcome["kind"] == "completed"

    def to_pandas(self):
        """The trajectory as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.trajectory)

    def to_polars(self):
        """The trajectory as a ``polars.DataFrame`` (needs polars)."""
        import polars as pl

        return pl.DataFrame(self.trajectory)

    def __repr__(self) -> str:
        return f"RunResult(outcome={self.outcome['message']!r}, samples={len(self.trajectory['t'])})"


def run(scenario: Optional[Scenario] = None) -> RunResult:
    """Simulate a scenario (the default without one), as ``armhand run`` does, and return
    the outcome, summary.json's content and run.csv's columns. Writes nothing. The GIL is
    released while the simulation runs.

    A run that does not reach its horizon is a result, not an exception: see
    ``result.outcome``.
    """
    s = scenario or Scenario.default()
    outcome, summary, traj = _armhand.run(s._native)
    return RunResult(outcome, summary, traj)


def check(scenario: Optional[Scenario] = None, *, seed: Optional[int] = None, pairs: Optional[int] = None, certify_box: bool = False, region_samples: Optional[int] = None, cover_cells: Optional[int] = None, budget: Optional[float] = None) -> Dict[str, Any]:
    """The paper's conditions computed from the scenario's operators: the dict
    ``armhand check --json`` prints (``program``, ``scenario``, ``settings``, ``all_hold`` — whether every
    counted condition holds —, ``loops`` — the arm's and each finger's conditions, each with
    its figure, bound and verdict —, ``arm_certificate``: the arm's condition (4) with its
    lower bound, certified upper bound and what it covers; with ``certify_box`` on a δ box of
    three dimensions, ``arm_certificate["cover"]``: the cover of the box's physical part —
    ``cells`` (each with ``vertices``, ``share``, ``status``, ``upper_bound``, ``inner_gain``, ``storage_decay``,
    ``region_margin``, ``margin``, ``why_not``, ``vertex_bound``) and the shares ``certified_share``,
    ``failed_share``, ``failed_at_an_arm_share``, ``not_done_share``, ``gap_share``, ``singular_share``
    (docs/check.md);
    ``hysteresis``, only when a finger is
    hysteretic: per such finger condition (4) with its hysteresis without and with the model's
    PI inverse in front — ``uncompensated`` / ``compensated``, each with ``figure``,
    ``certified``, ``width_scale_certified`` (the largest width scale the bound certifies, by
    bisection), ``width_scale_certified_low``, ``width_scale_simulated`` (the largest a sweep
    of simulated runs tolerates) and ``consistent`` (docs/check.md); ``not_done``, only with a
    ``budget`` it cut: what was left estimated). ``seed``, ``pairs``, ``certify_box``,
    ``region_samples``, ``cover_cells`` and ``budget`` (seconds) as the CLI's options. Releases
    the GIL (it takes about 9 s on 2 cores, most of it the arm's certificate; minutes to hours
    with ``certify_box``: two SDPs and a region proof per cell)."""
    s = scenario or Scenario.default()
    return _armhand.check(s._native, seed, pairs, certify_box, region_samples, cover_cells, budget)


class SweepResult:
    """The samples table of :func:`sweep`: ``samples.csv``'s columns in its order.

    ``columns`` lists them; ``table[name]`` is a numpy array (float64; ``sample`` uint64) or,
    for ``outcome`` and ``outcome_detail``, a list of strings. An empty CSV cell is NaN.
    """

    __slots__ = ("columns", "table")

    def __init__(self, table: Dict[str, Any], columns: List[str]):
        self.table = table
        self.columns = columns

    def __getitem__(self, name: str):
        return self.table[name]

    def __len__(self) -> int:
        return len(self.table["sample"])

    def counts(self) -> Dict[str, int]:
        """Samples per outcome: every outcome name (``OUTCOMES``), zeros included, as the
        sweep's ``summary.json`` counts them, so ``counts()["diverged"]`` is 0, never a
        ``KeyError``."""
        out: Dict[str, int] = {k: 0 for k in OUTCOMES}
        for k in self.table["outcome"]:
            out[k] = out.get(k, 0) + 1
        return out

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame({c: self.table[c] for c in self.columns})

    def to_polars(self):
        """The table as a ``polars.DataFrame`` (needs polars)."""
        import polars as pl

        return pl.DataFrame({c: self.table[c] for c in self.columns})

    def __repr__(self) -> str:
        return f"SweepResult({len(self)} samples, {self.counts()})"


def _bar(done: int, total: int) -> None:
    width = 30
    n = width * done // max(total, 1)
    sys.stderr.write(f"\r[{'#' * n}{'.' * (width - n)}] {done}/{total}")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def sweep(
    scenario: Optional[Scenario] = None,
    *,
    samples: Optional[int] = None,
    seed: int = 0,
    method: Optional[str] = None,
    levels: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Union[bool, Callable[[int, int], None]] = False,
    lanes: Optional[int] = None,
    shard: Union[None, str, Tuple[int, int]] = None,
    journal: Union[None, str, "os.PathLike[str]"] = None,
    resume: bool = False,
) -> SweepResult:
    """Run the scenario across its declared uncertainty set, as ``armhand sweep`` does, and
    return the samples table (the same rows and numbers as samples.csv for the same seed,
    whatever ``threads``).

    Args:
        samples: count for ``monte-carlo`` and ``latin-hypercube`` (corners and grid set
            their own; give none, or exactly that count).
        seed: base seed.
        method: ``"monte-carlo"``, ``"latin-hypercube"``, ``"corners"`` or ``"grid"``;
            default the scenario's ``uncertainty.method``.
        levels: values per parameter of a grid.
        threads: worker threads (default: every core).
        progress: ``True`` for a bar on stderr, or a callable ``(done, total)``.
        lanes: samples side by side in SIMD lanes, 1, 2 or 4 (``armhand sweep --lanes``;
            the rows are the same to the bit whatever the width).
        shard: ``"K/N"`` or ``(K, N)``: only part ``K`` of ``N`` of the samples
            (``armhand sweep --shard K/N``: the same indices and rows as that shard's
            samples.csv).
        journal: a file that every finished sample is appended to, one flushed line in
            index order, as ``armhand sweep`` writes its ``journal.csv`` (the same bytes).
            It is kept when the sweep ends.
        resume: continue the sweep whose journal is ``journal`` (``armhand sweep
            --resume``): the journal must be this sweep's and shard's (the same scenario,
            samples, seed, method, levels and shard); its rows up to the first torn or
            invalid line are kept, the rest run. A journal of ``armhand sweep`` (an
            interrupted ``OUT/journal.csv``) resumes here, and this one there. Without
            ``resume``, an existing journal is refused.

    The GIL is released while samples run; Ctrl-C stops the workers (they are joined before
    ``KeyboardInterrupt`` is raised; the journal keeps every sample finished before).
    """
    s = scenario or Scenario.default()
    cb = _bar if progress is True else (progress or None)
    if isinstance(shard, tuple):
        if len(shard) != 2:
            raise InputError(f"`shard` = {shard!r}: must be (K, N) or \"K/N\"")
        shard = f"{int(shard[0])}/{int(shard[1])}"
    path = None if journal is None else os.fspath(journal)
    table, columns = _armhand.sweep(
        s._native, samples, seed, method, levels, threads, cb, lanes, shard, path, bool(resume)
    )
    return SweepResult(table, columns)


def _column(table: Any, name: str):
    try:
        col = table[name]
    except (KeyError, IndexError, TypeError):
        return None
    if hasattr(col, "to_numpy"):
        col = col.to_numpy()
    return col


def identify(
    table: Any,
    *,
    finger_col: str = "finger",
    sweep_col: str = "sweep",
    pressure_col: str = "pressure_kPa",
    force_col: str = "force_N",
    direction_col: Optional[str] = None,
    confidence: float = 0.95,
    delta_quantile: float = 0.95,
    origin_alpha: float = 1e-6,
    noise_alpha: float = 0.01,
    pi_thresholds: int = 8,
    pi_span: float = 0.25,
    bootstrap: int = 1000,
    bootstrap_seed: int = 1,
    write: Union[None, str, "os.PathLike[str]"] = None,
    scenario: Optional[Scenario] = None,
    delta: str = "max",
    true_delta: str = "bound",
) -> Dict[str, Any]:
    """Fit eq. (5)'s two gains per finger from force-pressure readings, as
    ``armhand identify`` does, with its options; returns the document it writes as
    identify.json.

    ``table`` is anything indexable by column name (a dict of arrays, a pandas or polars
    DataFrame, :func:`synth`'s result) with the finger label, sweep label, pressure (kPa)
    and force (N) columns, by default ``finger``, ``sweep``, ``pressure_kPa``, ``force_N``
    (``finger_col=`` … ``force_col=`` name others, as ``--finger-col`` … ``--force-col``),
    and optionally a direction column (``rising``/``falling``): ``direction_col=`` names
    it (then it must exist), else a column ``direction`` is used when present; without
    one the direction is inferred per sweep from the order taken.

    ``origin_alpha`` (0 switches the through-origin test off) and ``noise_alpha`` (the
    lack-of-fit and drift tests) are ``--origin-alpha`` and ``--noise-alpha``.

    Returns identify.json's document, the same dict as ``json.load`` of the file
    ``armhand identify`` writes for the same readings and options (built from the same typed
    document; docs/identify.md and docs/columns.md name its fields, with their units as
    suffixes): the settings (``confidence``, ``delta_quantile``, ``origin_alpha``, …), the
    ``definitions`` of every figure in words, ``all_within_noise``, and ``fingers``, one
    dict per finger by label with ``label``, ``name``, ``readings``, ``sweeps``,
    ``zero_pressure`` and per branch (``positive``, ``negative``) ``gain_n_per_kpa``,
    ``std_error_n_per_kpa``, ``interval_n_per_kpa``, ``residual_rms_n``, ``delta``
    (``max_n_per_kpa``, ``quantile_n_per_kpa``), ``noise_test`` (``within_noise``: the
    lack-of-fit test's verdict, ``None`` when untestable), ``through_origin_test``
    (``rejected``), ``per_sweep`` (``gains_n_per_kpa``, ``drift_detected``: ``None`` with
    one sweep), ``hysteresis`` (``width_n``; ``None`` without both directions), ….
    Where the CLI names its input and outputs, this names the call's: ``data`` is
    ``"the table"``, ``columns`` the column names used, ``files`` is empty, and
    ``scenario`` (``None`` without ``write``) names ``"the default scenario"`` or
    ``"the given scenario"`` and the written path.

    With rising and falling readings a finger's ``pi`` is the Prandtl–Ishlinskii fit
    ``force = a₁ p⁺ + a₂ p⁻ + Σ wᵢ F_rᵢ[p]`` (``None`` otherwise): ``thresholds_kpa`` (a
    grid of ``pi_thresholds`` up to ``pi_span`` of the pressure range),
    ``weights_n_per_kpa`` (≥ 0), ``gains_n_per_kpa``, ``width_n`` (``2 Σ wᵢ rᵢ``), their
    percentile intervals from a bootstrap over sweeps (``weight_intervals_n_per_kpa``,
    ``gain_intervals_n_per_kpa``, ``width_interval_n``; ``bootstrap`` replicates, seeded
    by ``bootstrap_seed``) and ``lack_of_fit``: the three nested models (``none``,
    ``width``, ``pi``) with their F-tests and the ``chosen`` one (docs/identify.md).

    ``write=PATH`` writes the base scenario (``scenario``, default the embedded one) with
    the identified gains and Δ intervals, as ``armhand identify --write PATH [--scenario
    FILE] --delta --true-delta`` does: the same text from the same function (its first
    line names ``armhand.identify`` and "the given scenario" where the CLI names its
    command and files). ``delta``: ``"max"`` or ``"quantile"``; ``true_delta``:
    ``"bound"``, ``"keep"`` or ``"zero"``.
    """
    names = {"finger": finger_col, "sweep": sweep_col, "pressure": pressure_col, "force": force_col}
    cols = {}
    for what, name in names.items():
        c = _column(table, name)
        if c is None:
            raise InputError(f"the table has no column `{name}` (the {what}; {what}_col= names another)")
        cols[what] = c
    if direction_col is not None:
        direction = _column(table, direction_col)
        if direction is None:
            raise InputError(f"the table has no column `{direction_col}` (direction_col=, rising or falling)")
    else:
        direction = _column(table, "direction")
        direction_col = None if direction is None else "direction"
    return _armhand.identify_fit(
        [int(v) for v in cols["finger"]],
        [int(v) for v in cols["sweep"]],
        np.ascontiguousarray(cols["pressure"], dtype=np.float64),
        np.ascontiguousarray(cols["force"], dtype=np.float64),
        None if direction is None else [str(v) for v in direction],
        float(confidence),
        float(delta_quantile),
        int(pi_thresholds),
        float(pi_span),
        int(bootstrap),
        int(bootstrap_seed),
        float(origin_alpha),
        float(noise_alpha),
        None if scenario is None else scenario._native,
        None if write is None else os.fspath(write),
        delta,
        true_delta,
        (finger_col, sweep_col, pressure_col, force_col, direction_col),
    )


def synth(
    scenario: Optional[Scenario] = None,
    *,
    sweeps: int = 50,
    seed: int = 1,
    noise: float = 0.005,
    drift: float = 0.0,
    hysteresis: Optional[float] = None,
    pi: bool = False,
) -> Dict[str, Any]:
    """A synthetic force-pressure data set from the scenario's true gains after the paper's
    protocol (−16 to 40 kPa by 1 kPa), as ``armhand synth`` writes it: columns ``finger``,
    ``sweep``, ``direction``, ``pressure_kPa``, ``force_N``. ``hysteresis``: a loop of
    constant width (N); ``pi=True``: each finger's ``[hand.fingers.hysteresis]``
    (Prandtl–Ishlinskii), as ``armhand synth --pi``."""
    s = scenario or Scenario.default()
    return _armhand.synth(s._native, sweeps, seed, noise, drift, hysteresis, pi)


class CompareResult:
    """What ``armhand compare`` writes, as Python objects.

    Attributes:
        json: compare.json's content (a dict): the rows with their outcomes and figures,
            how the rows are defined, the gains, the PI's tuning, the scenario; built from
            the typed document that compare.json's text is printed from, equal to
            ``json.load`` of the file (keys in its order, lists, ``None`` for ``null``).
        table: compare.csv's columns (dict of column name → float64 array or list of str):
            one row per controller, the same numbers as the file.
        csv: compare.csv's text, byte for byte.
        json_text: compare.json's text, byte for byte.
        curves: single comparison: ``{controller: (t, y)}``, the endpoint error (m) of an
            arm row or the largest force error (N) of a hand row at every sample (the
            curves of compare.png); ``None`` over a sweep.
        samples: over a sweep: compare_samples.csv's columns (one row per sample and
            controller); ``None`` for a single comparison.
        samples_csv: over a sweep: compare_samples.csv's text; else ``None``.
    """

    __slots__ = ("json", "table", "csv", "json_text", "curves", "samples", "samples_csv")

    def __init__(
        self,
        csv: str,
        json_text: str,
        json: Dict[str, Any],
        table: Dict[str, Any],
        curves=None,
        samples_csv: Optional[str] = None,
        samples: Optional[Dict[str, Any]] = None,
    ) -> None:
        self.csv = csv
        self.json_text = json_text
        self.json = json
        self.table = table
        self.curves = curves
        self.samples_csv = samples_csv
        self.samples = samples

    @property
    def rows(self) -> List[Dict[str, Any]]:
        """compare.json's ``rows``: one dict per controller."""
        return self.json["rows"]

    def to_pandas(self, samples: bool = False):
        """compare.csv (or, with ``samples=True`` over a sweep, compare_samples.csv) as a
        pandas DataFrame (needs pandas)."""
        import pandas as pd

        t = self.samples if samples else self.table
        if t is None:
            raise InputError("a single comparison has no samples table")
        return pd.DataFrame(t)

    def __repr__(self) -> str:
        kind = "sweep" if self.samples is not None else "single"
        return f"CompareResult({kind}, {len(self.rows)} controllers)"


def compare(
    scenario: Optional[Scenario] = None,
    *,
    sweep: bool = False,
    samples: Optional[int] = None,
    seed: int = 0,
    method: Optional[str] = None,
    levels: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Union[bool, Callable[[int, int], None]] = False,
    lanes: Optional[int] = None,
) -> CompareResult:
    """The RRCF design and the classical baselines run on the scenario, as
    ``armhand compare`` does; returns what it writes (:class:`CompareResult`: compare.csv
    and compare.json, the same bytes and numbers).

    Each controller runs its own loop alone (an arm controller without the hand, a hand
    controller with the arm at rest); a row's figures are its loop's: endpoint error max and
    RMS and peak torques for an arm row, force error max (all samples and after the settle
    time), force-error RMS over the fingers and samples and peak pressure for a hand row.

    With ``sweep=True``, as ``armhand compare --sweep``: every controller on every sample
    of the uncertainty set (the samples of :func:`sweep` with the same ``samples``,
    ``seed``, ``method``, ``levels``), with outcome counts and nearest-rank quantiles over
    the completed samples per controller (compare.csv) and one row per sample and
    controller (compare_samples.csv, :attr:`CompareResult.samples`). ``threads``,
    ``progress`` and ``lanes`` as for :func:`sweep`; Ctrl-C stops the workers (``KeyboardInterrupt``).
    The GIL is released while the runs go.
    """
    s = scenario or Scenario.default()
    if not sweep:
        if (samples, method, levels, threads, lanes) != (None,) * 5 or seed != 0 or progress:
            raise InputError(
                "samples, seed, method, levels, threads, lanes and progress need sweep=True"
            )
        csv, json_text, doc, table, curves = _armhand.compare(s._native)
        return CompareResult(csv, json_text, doc, table, curves=dict(zip(table["controller"], curves)))
    cb = _bar if progress is True else (progress or None)
    csv, samples_csv, json_text, doc, table, samples_table = _armhand.compare_sweep(
        s._native, samples, seed, method, levels, threads, cb, lanes
    )
    return CompareResult(csv, json_text, doc, table, samples_csv=samples_csv, samples=samples_table)


class Controller:
    """The scenario's arm law and hand loops, stepped by the caller at its sample times,
    for a plant the library does not own (MuJoCo, PyBullet, hardware).

    Arm (:meth:`torques`): **the digital law that ``armhand run`` runs with
    ``simulation.arm_period`` set** (zero-order hold). At its sample times ``t_k = k T``
    (``T`` = :attr:`period`, the scenario's ``arm_period``; without one every call is a
    sample) it returns ``τ_k = D1(r1(t_k)) + Kp e_k + Kd ė_k + Ki I(t_k)`` with
    ``e = θd − θ``, ``ė = θ̇d − θ̇``, ``I(t) = ∫₀ᵗ e dt``; a call between two sample times
    returns the held ``τ_k``. Call it as often as the plant steps (every call is a
    measurement) or only at the sample times.

    The integral ``I``: ``armhand run`` integrates it as a state of the arm's ODE, from the
    continuous error between samples, which a controller that sees the plant only at its
    calls cannot know exactly. So:

    * pass ``integral=`` (rad·s, per joint) when your plant integrates ``∫(θd − θ) dt`` as
      a state of its own ODE (the reference from :meth:`reference`): the law is then
      exactly ``armhand run``'s, and the project's own plant driven so reproduces
      ``armhand run`` to round-off (3e-16 rad, 1e-13 N·m measured);
    * without it, the controller integrates the measured error between consecutive calls
      by the cubic Hermite rule ``Δ/2 (e₀ + e₁) + Δ²/12 (ė₀ − ė₁)`` (exact for a cubic;
      the torque is held over the interval, so the error is smooth there): on the paper's
      run, within 8.5e-13 rad·s of ``armhand run``'s integral, 9.7e-13 rad and 4.5e-10 N·m
      (docs/python.md).

    Hand (:meth:`pressures`): per finger, ``e = r2(t) − β y``, ``u = B2⁻¹(e)``, pressure
    ``u_p = u − d̂``, then the observer's delayed estimate ``d̂ ← R(y) − u_p``. In the
    paper's loop ``y`` is the force caused by this very pressure (an algebraic loop);
    :meth:`pressure_law` gives the law as ``u_p = c − g·y`` so a plant can close it exactly.
    A force measured one sample late makes the loop diverge for β in (2, 3)
    (findings §3).

    State: :attr:`integral` (A1's ``I`` at the last call, rad·s), the held torque, and
    :attr:`estimates` (``d̂`` per finger, kPa); :meth:`reset` returns them to zero. Times
    must increase from call to call.
    """

    __slots__ = ("_native", "_scenario")

    def __init__(self, scenario: Optional[Scenario] = None) -> None:
        self._scenario = scenario or Scenario.default()
        self._native = _armhand.NativeController(self._scenario._native)

    def to_iosys(self, *, name: str = "rrcf") -> Any:
        """The scenario's continuous arm law as a python-control ``NonlinearIOSystem``
        (inputs ``q1 q2 dq1 dq2``, states ``I1 I2``, outputs ``tau1 tau2``), for
        ``control.interconnect`` / ``input_output_response``: :func:`armhand.iosys.arm_law`
        (needs python-control; a fresh law, independent of this object's state)."""
        from . import iosys

        return iosys.arm_law(self._scenario, name=name)

    def torques(
        self,
        t: float,
        q: Iterable[float],
        dq: Iterable[float],
        integral: Optional[Iterable[float]] = None,
    ) -> np.ndarray:
        """Joint torques (N·m) to hold from ``t`` (s), for the measured angles ``q`` (rad)
        and velocities ``dq`` (rad/s): a new torque at a sample time, else the held one.

        ``integral``: the plant's ``∫₀ᵗ (θd − θ) dt`` (rad·s) per joint, if it integrates
        it; without it the controller's own integral (class doc). Raises
        :class:`InputError` for a time not after the previous call's or a non-finite
        measurement."""
        q1, q2 = _pair("q", q, "angles (rad)")
        d1, d2 = _pair("dq", dq, "velocities (rad/s)")
        i = None if integral is None else _pair("integral", integral, "integrals (rad·s)")
        return np.array(self._native.torques(float(t), float(q1), float(q2), float(d1), float(d2), i))

    @property
    def period(self) -> Optional[float]:
        """The arm law's sample period ``T`` (s), the scenario's ``simulation.arm_period``;
        ``None``: every call is a sample."""
        return self._native.period()

    def pressures(self, t: float, forces: Iterable[float]) -> np.ndarray:
        """Commanded pressures (kPa, before the plant's pressure disturbance) for the finger
        forces (N) measured at ``t`` (s); advances the observers.

        Raises :class:`OffBranchError` (a ``RuntimeError``) when a commanded pressure is off
        the finger's declared operating branch, where ``armhand run`` ends with the outcome
        ``off-branch`` (the observers are then not advanced); :class:`InputError` for a time
        not after the previous call's, a non-finite force or a wrong number of forces."""
        return np.array(self._native.pressures(float(t), [float(f) for f in forces]))

    def pressure_law(self, t: float) -> np.ndarray:
        """The hand law at ``t`` as rows ``(c, g)`` with ``u_p = c − g·y`` (kPa, kPa/N), for
        the current observer state; nothing advances."""
        return np.array(self._native.affine(float(t)))

    def reference(self, t: float) -> np.ndarray:
        """The joint reference at ``t``: ``(θd1, θd2, θ̇d1, θ̇d2)``."""
        return np.array(self._native.reference(float(t)))

    def force_reference(self, t: float) -> float:
        """The force reference ``r2(t)`` (N)."""
        return self._native.force_reference(float(t))

    @property
    def integral(self) -> np.ndarray:
        """A1's integral ``I`` of the tracking error (rad·s), per joint."""
        return np.array(self._native.integral())

    @property
    def estimates(self) -> np.ndarray:
        """The observers' delayed estimates ``d̂`` (kPa) for the next call, per finger."""
        return np.array(self._native.estimates())

    def reset(self) -> None:
        """Return to the initial state (``I = 0``, nothing held, ``d̂ = 0``, no previous
        time)."""
        self._native.reset()


class Plant:
    """The scenario's true plant (the project's own models), for a loop driven from Python:
    the arm ``θ̈ = M̃⁻¹(τ − H̃)``, the disturbance torque, the fingers' force model and the
    pressure disturbance."""

    __slots__ = ("_native", "_scenario")

    def __init__(self, scenario: Optional[Scenario] = None) -> None:
        self._scenario = scenario or Scenario.default()
        self._native = _armhand.NativePlant(self._scenario._native)

    def to_iosys(self, *, disturbance: bool = True, name: str = "arm") -> Any:
        """The true arm as a python-control ``NonlinearIOSystem`` (inputs ``tau1 tau2``,
        states ``q1 q2 dq1 dq2``, outputs ``q1 q2 dq1 dq2 x y``; the disturbance torque
        added inside unless ``disturbance=False``): :func:`armhand.iosys.arm_plant`."""
        from . import iosys

        return iosys.arm_plant(self._scenario, disturbance=disturbance, name=name)

    def to_mjcf(self, timestep: Optional[float] = None, integrator: str = "RK4", *, m1: Optional[float] = None) -> str:
        """The true arm as a MuJoCo model: the MJCF text for ``mujoco.MjModel.from_xml_string``.

        A planar serial chain in the horizontal plane (no gravity), hinge joints ``j1``,
        ``j2`` about z (``θ2`` relative to link 1, the paper's convention), no damping,
        friction, armature or actuators (apply the torque through ``data.qfrc_applied``), a
        site ``tip`` at the endpoint. The physical parameters realise the true arm's
        ``Z̃ = (1 + δ) Z`` exactly (tools/references/README.md): ``l1``, ``l2`` from the
        scenario, centres of mass at mid-link, ``m1 = (1 + δ1)`` kg (1 kg for the model
        arm; ``m1=`` sets another), ``m2 = Z̃2/(l1 lg2)``, ``I2 = Z̃3 − m2 lg2²``, ``I1 = Z̃1 − Z̃3 − m2 l1² − m1 lg1²``
        (``diaginertia`` ``I/2 I/2 I``: only the z component enters the planar dynamics).

        ``timestep``: MuJoCo's step (s), the scenario's ``simulation.step`` by default;
        ``integrator``: MuJoCo's (``RK4``, ``Euler``, ``implicit``, ``implicitfast``).
        Raises :class:`InputError` when a mass or inertia would not be positive (a ``Z̃``
        no such chain realises), or for a step that is not a positive number.
        """
        s = self._scenario
        h = s.step if timestep is None else float(timestep)
        if not (h > 0.0 and np.isfinite(h)):
            raise InputError(f"`timestep` = {h}: must be a positive number of seconds")
        if integrator not in ("RK4", "Euler", "implicit", "implicitfast"):
            raise InputError(f"`integrator` = {integrator!r}: must be RK4, Euler, implicit or implicitfast")
        z1, z2, z3 = self.true_z
        l1, l2 = float(s["arm.l1"]), float(s["arm.l2"])
        lg1, lg2 = l1 / 2, l2 / 2
        if m1 is None:
            m1 = 1.0 * (1 + float(s["arm.delta"][0]))  # the model arm's m1 = 1 kg, scaled with Z
        m1 = float(m1)
        m2 = z2 / (l1 * lg2)
        i2 = z3 - m2 * lg2**2
        i1 = z1 - z3 - m2 * l1**2 - m1 * lg1**2
        for name, v in (("m1", m1), ("m2", m2), ("I1", i1), ("I2", i2)):
            if not v > 0.0:
                raise InputError(
                    f"the true arm Z̃ = ({z1!r}, {z2!r}, {z3!r}) has no chain with centres at mid-link "
                    f"and m1 = {m1!r} kg: {name} = {v!r} must be positive (a smaller m1= raises I1)"
                )

        def inertial(lg: float, m: float, i: float) -> str:
            return f'<inertial pos="{lg!r} 0 0" mass="{m!r}" diaginertia="{i / 2!r} {i / 2!r} {i!r}"/>'

        joint = 'type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" stiffness="0"'
        return (
            '<mujoco model="armhand arm, true parameters"><compiler angle="radian"/>'
            f'<option gravity="0 0 0" integrator="{integrator}" timestep="{h!r}"/>'
            f'<worldbody><body name="link1"><joint name="j1" {joint}/>{inertial(lg1, m1, i1)}'
            f'<body name="link2" pos="{l1!r} 0 0"><joint name="j2" {joint}/>{inertial(lg2, m2, i2)}'
            f'<site name="tip" pos="{l2!r} 0 0"/></body></body></worldbody></mujoco>'
        )

    def arm_acceleration(self, q, dq, tau) -> np.ndarray:
        """``θ̈`` (rad/s²) of the true arm at ``(θ, θ̇)`` under the total torque ``τ`` (N·m)."""
        return np.array(self._native.arm_acceleration(q[0], q[1], dq[0], dq[1], tau[0], tau[1]))

    def disturbance_torque(self, t: float) -> float:
        """``τ_d(t)`` (N·m), the same on both joints."""
        return self._native.disturbance_torque(t)

    def pressure_disturbance(self, t: float) -> float:
        """``u2d(t)`` (kPa)."""
        return self._native.pressure_disturbance(t)

    def finger_force(self, finger: int, pressure: float) -> float:
        """The true force (N) of finger ``finger`` (0-based) at actuator pressure (kPa)."""
        return self._native.finger_force(finger, pressure)

    @property
    def true_gains(self) -> List[tuple]:
        """The fingers' true gains ``(ã1, ã2)`` (N/kPa)."""
        return self._native.true_gains()

    @property
    def true_z(self) -> tuple:
        """The true arm's ``Z̃ = (1 + δ) Z``."""
        return self._native.true_z()

    def forward_kinematics(self, q) -> np.ndarray:
        """The endpoint (m) at the joint angles ``q``."""
        return np.array(self._native.forward_kinematics(q[0], q[1]))

    def initial_angles(self) -> np.ndarray:
        """``θ(0) = r1(0)``."""
        return np.array(self._native.initial_angles())
