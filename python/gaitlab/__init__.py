"""gaitlab from Python: periodic gaits, stability and studies of walking models.

The bundled models (passive walkers with rolling feet, the compass gait, the simplest walker,
spring-loaded inverted pendulums and spring-loaded passive walkers) are the ones compiled into
the ``gaitlab`` command; every function here runs the same code as the command and returns its
results as Python objects:

* :func:`models` — the models, their parameters (defaults, units, docs);
* :func:`walk` — the periodic gait: a dict with exactly the keys of ``gaitlab walk --json``;
* :func:`simulate` — a time series, as a dict of NumPy column arrays (``pandas.DataFrame(r)``);
* :func:`grf`, :func:`sweep`, :func:`domain`, :func:`basin` — the rows of the CSV file the
  command writes, as NumPy column arrays, with its ``manifest.json`` as a dict
  (:class:`StudyResult`);
* :func:`merge`, :func:`read_study` — join ``shard=(k, n)`` runs, read an output directory.

Parameters are given by keyword (``gaitlab.walk("pw", mu_B=4.5, gamma="2deg")``): numbers are
in the spec's units, strings may carry a unit suffix exactly like ``--set`` (``"2deg"``,
``"30cm"``, ``"20kN/m"``), and the base name of a per-leg parameter (``k`` for ``k_A`` and
``k_B``) sets both legs. Bad input raises :class:`SpecError` or :class:`ParameterError`
(both ``ValueError``) with the command's message; no gait raises :class:`NoGaitError`.

Computations release the GIL and run on all cores (``threads=`` to limit studies); studies
show their progress as tasks done out of all (tqdm when installed); Ctrl-C raises
``KeyboardInterrupt`` at once and cancels the running study.
"""

from __future__ import annotations

import csv as _csv
import json as _json
import numbers as _numbers
import os as _os
import shutil as _shutil
import sys as _sys
import tempfile as _tempfile
import time as _time
from pathlib import Path as _Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as _np

from . import _native
from ._errors import GaitlabError, GaitlabIOError, NoGaitError, ParameterError, SpecError

__version__: str = _native.__version__


def _native_call(name: str, args: Mapping[str, Any]) -> str:
    """Calls ``gaitlab._native.<name>`` (quick ones) with its arguments as one JSON object."""
    return getattr(_native, name)(_json.dumps(args))

__all__ = [
    "models",
    "walk",
    "simulate",
    "grf",
    "sweep",
    "domain",
    "basin",
    "merge",
    "read_study",
    "read_csv",
    "StudyResult",
    "GaitlabError",
    "SpecError",
    "ParameterError",
    "NoGaitError",
    "GaitlabIOError",
]

DEFAULT_TOL = 1e-10

# Columns of the CSV files that hold text (legs, modes, statuses); all others are numbers or
# booleans.
_TEXT_COLUMNS = frozenset({"stance_leg", "leg", "mode", "status", "outcome", "detail"})


# --------------------------------------------------------------------------------------------
# Arguments


def _value_text(name: str, value: Any) -> str:
    """A parameter value as ``--set`` takes it: numbers exactly (shortest round-trip form),
    strings (with units) as they are."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool) or not isinstance(value, _numbers.Real):
        raise ParameterError(
            f"parameter `{name}` = {value!r}: expected a number or a string with a unit "
            f"(e.g. 2.5 or \"2deg\"), got {type(value).__name__}",
            exit_code=2,
            kind="parameter",
        )
    if isinstance(value, _numbers.Integral):
        return str(int(value))
    return repr(float(value))


def _sets(params: Mapping[str, Any] | None, parameters: Mapping[str, Any]) -> list[str]:
    merged: dict[str, Any] = {}
    if params:
        merged.update(params)
    merged.update(parameters)
    return [f"{k}={_value_text(k, v)}" for k, v in merged.items()]


def _range_text(kind: str, spec: Any) -> str:
    """``"NAME=START:STOP:COUNT"`` from that string or a tuple ``(NAME, START, STOP, COUNT)``."""
    if isinstance(spec, str):
        return spec
    try:
        name, start, stop, count = spec
    except (TypeError, ValueError):
        raise SpecError(
            f"`{kind}`: expected \"NAME=START:STOP:COUNT\" or a tuple (NAME, START, STOP, COUNT), "
            f"got {spec!r}",
            exit_code=2,
            kind="spec",
        ) from None
    if isinstance(count, bool) or not isinstance(count, _numbers.Integral):
        raise SpecError(
            f"`{kind}` {spec!r}: COUNT must be an integer", exit_code=2, kind="spec"
        )
    return f"{name}={_value_text(name, start)}:{_value_text(name, stop)}:{int(count)}"


def _shard_text(shard: Any) -> str | None:
    """``"K/N"`` (1-based K) from that string or a tuple ``(K, N)``."""
    if shard is None or isinstance(shard, str):
        return shard
    try:
        k, n = shard
        return f"{int(k)}/{int(n)}"
    except (TypeError, ValueError):
        raise SpecError(
            f"`shard`: expected (K, N) or \"K/N\" with 1 <= K <= N, got {shard!r}",
            exit_code=2,
            kind="spec",
        ) from None


def _study_args(seed: Any, shard: Any, threads: Any, figure: Any) -> dict[str, Any]:
    if threads is not None and (isinstance(threads, bool) or int(threads) < 1):
        raise SpecError(
            f"`threads`: expected a positive integer, got {threads!r}", exit_code=2, kind="spec"
        )
    if isinstance(seed, bool) or int(seed) < 0:
        raise SpecError(
            f"`seed`: expected a non-negative integer, got {seed!r}", exit_code=2, kind="spec"
        )
    return {
        "seed": int(seed),
        "shard": _shard_text(shard),
        "threads": None if threads is None else int(threads),
        "figure": str(figure),
    }


def _spec_text(spec: Any) -> str:
    if isinstance(spec, _os.PathLike):
        return _os.fspath(spec)
    if not isinstance(spec, str):
        raise SpecError(
            f"expected a model name or spec file, got {spec!r}", exit_code=2, kind="spec"
        )
    return spec


# --------------------------------------------------------------------------------------------
# Running native code: in a worker thread (the native call releases the GIL), while this thread
# waits, shows progress and stays interruptible.


class _Progress:
    """The progress of a running job: ``"label: done/total"`` from the tasks its study has
    done (``_native.progress``). A ``tqdm`` bar when tqdm is importable (``tqdm.auto``: a
    widget in notebooks), else a line on ``sys.stderr`` rewritten in place; nothing when
    disabled. Before a study's tasks start (a sweep's continuation, a basin's gait) and for
    jobs without tasks, the line shows the elapsed time once a second has passed."""

    def __init__(self, label: str, enabled: bool, job: int) -> None:
        self.label = label
        self.enabled = enabled
        self.job = job
        self.started = _time.monotonic()
        self.shown = False
        self.width = 0
        self.last: tuple[int, int, int] | None = None
        self.counts = (0, 0)
        self.bar: Any = None
        self.tqdm = _tqdm() if enabled else None

    def tick(self) -> None:
        if not self.enabled:
            return
        self.counts = tuple(_native.progress(self.job))
        done, total = self.counts
        t = _time.monotonic() - self.started
        if total == 0 and t < 1.0:
            return
        if self.tqdm is not None:
            self._tqdm_update(done, total)
            return
        # Once a second for the first minute, then every 10 s (a log file keeps every line);
        # at once when the last task is done.
        s = int(t) if t < 60 else int(t) // 10 * 10
        key = (s, done if done == total else -1, total)
        if key != self.last:
            self.last = key
            self._write(self._text(t))
            self.shown = True

    def _write(self, text: str, end: str = "") -> None:
        """Rewrites the line: padded to the length of the previous one, which it covers."""
        _sys.stderr.write(f"\r{text.ljust(self.width)}{end}")
        _sys.stderr.flush()
        self.width = len(text)

    def _text(self, t: float, state: str | None = None) -> str:
        done, total = self.counts
        what = f"{done}/{total}" if total else "running"
        return f"{self.label}: {what}, {state + ' in ' if state else ''}{t:.0f} s"

    def _tqdm_update(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = self.tqdm(total=total or None, desc=self.label, unit="task", leave=True)
        if total and self.bar.total != total:
            self.bar.total = total
            self.bar.refresh()
        if done > self.bar.n:
            self.bar.update(done - self.bar.n)

    def done(self, ok: bool, counts: tuple[int, int] | None = None) -> None:
        """Ends the display. `counts` are the job's final task counts (from `_native.wait`):
        a study that ended before the first tick still shows its last line (or bar)."""
        if not self.enabled:
            return
        if counts is not None:
            self.counts = counts
        done, total = self.counts
        if ok and total:
            self.counts = (total, total)
            if self.bar is None and not self.shown:
                if self.tqdm is not None:
                    self._tqdm_update(0, total)
                else:
                    self.shown = True
        if self.bar is not None:
            if self.bar.n < self.counts[0]:
                self.bar.update(self.counts[0] - self.bar.n)
            self.bar.close()
        elif self.shown:
            t = _time.monotonic() - self.started
            self._write(self._text(t, "done" if ok else "stopped"), end="\n")


def _tqdm() -> Any:
    """``tqdm.auto.tqdm`` when tqdm is installed, else ``None``."""
    try:
        from tqdm.auto import tqdm
    except Exception:
        return None
    return tqdm


def _run(
    name: str,
    args: Mapping[str, Any],
    *,
    label: str,
    progress: bool,
    cleanup_dir: _Path | None = None,
) -> str:
    """Runs native function ``name`` in a Rust thread of its own and waits for it here, in
    short slices without the GIL, so that other Python threads run and Ctrl-C raises
    ``KeyboardInterrupt`` at once.

    On an interrupt the job is cancelled (``_native.abandon``): a study starts no further
    task and returns without writing its outputs, so its thread ends within about one task;
    it then removes ``cleanup_dir``. Work without tasks (a walk, a simulation, ``grf``, a
    basin's search for its gait) runs to its end first, in the background, without touching
    Python.
    """
    job = _native.start(name, _json.dumps(args))
    bar = _Progress(label, progress, job)
    try:
        while True:
            r = _native.wait(job, 0.1)
            if r is not None:
                text, done, total = r
                bar.done(True, (done, total))
                return text
            bar.tick()
    except KeyboardInterrupt:
        _native.abandon(job, None if cleanup_dir is None else str(cleanup_dir))
        bar.done(False)
        raise
    except BaseException:
        bar.done(False)
        raise


# --------------------------------------------------------------------------------------------
# CSV and manifest


def _column(name: str, cells: list[str]) -> _np.ndarray:
    if name in _TEXT_COLUMNS:
        return _np.array(cells, dtype=str) if cells else _np.array([], dtype=str)
    if not cells:
        return _np.array([], dtype=_np.float64)
    present = [c for c in cells if c != ""]
    if len(present) == len(cells):
        try:
            return _np.array([int(c) for c in cells], dtype=_np.int64)
        except ValueError:
            pass
    if present and all(c in ("true", "false") for c in present):
        if len(present) == len(cells):
            return _np.array([c == "true" for c in cells], dtype=bool)
        return _np.array(
            [None if c == "" else c == "true" for c in cells], dtype=object
        )
    try:
        return _np.array(
            [float(c) if c != "" else _np.nan for c in cells], dtype=_np.float64
        )
    except ValueError:
        return _np.array(cells, dtype=str)


def read_csv(path: str | _os.PathLike) -> dict[str, _np.ndarray]:
    """Reads a gaitlab CSV file into NumPy column arrays, one per column, in file order.

    Text columns (``stance_leg``, ``leg``, ``mode``, ``status``, ``outcome``, ``detail``) are
    string arrays. Every other column is ``int64`` when all its cells are integers, ``bool``
    when all are ``true``/``false`` (``object`` with ``None`` for empty cells), else
    ``float64`` with NaN for empty cells (a gait that was not found) — as
    ``pandas.read_csv`` would read them. ``pandas.DataFrame(read_csv(p))`` is the table.
    """
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(_csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {
        name: _column(name, [r[i] if i < len(r) else "" for r in body])
        for i, name in enumerate(header)
    }


class StudyResult:
    """The outputs of a study: ``columns`` (the CSV rows as NumPy column arrays, see
    :func:`read_csv`), ``manifest`` (``manifest.json`` as a dict), ``summary`` (what the
    command prints) and ``out`` (the output directory, or ``None`` when it was temporary).

    It also behaves like a read-only dict with the keys ``"columns"`` and ``"manifest"``;
    :meth:`to_pandas` gives a DataFrame.
    """

    __slots__ = ("columns", "manifest", "summary", "out")

    def __init__(
        self,
        columns: dict[str, _np.ndarray],
        manifest: dict[str, Any],
        summary: str = "",
        out: _Path | None = None,
    ) -> None:
        self.columns = columns
        self.manifest = manifest
        self.summary = summary
        self.out = out

    def __getitem__(self, key: str) -> Any:
        if key == "columns":
            return self.columns
        if key == "manifest":
            return self.manifest
        raise KeyError(key)

    def keys(self) -> list[str]:
        return ["columns", "manifest"]

    def __len__(self) -> int:
        """The number of CSV rows."""
        for v in self.columns.values():
            return len(v)
        return 0

    def to_pandas(self):  # -> pandas.DataFrame
        """The rows as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.columns)

    def __repr__(self) -> str:
        cmd = self.manifest.get("command", "?")
        return (
            f"<gaitlab.StudyResult {cmd} of "
            f"{self.manifest.get('spec', self.manifest.get('model', '?'))}: "
            f"{len(self)} rows, columns {list(self.columns)}>"
        )


def read_study(out: str | _os.PathLike, summary: str = "") -> StudyResult:
    """Reads the output directory of a study (``sweep``, ``domain``, ``basin`` — from Python
    or from the ``gaitlab`` command, whole or merged): its CSV and ``manifest.json``."""
    out = _Path(out)
    try:
        manifest = _json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    except OSError as e:
        raise GaitlabIOError(
            f"cannot read {out / 'manifest.json'}: {e}", exit_code=2, kind="io"
        ) from None
    name = {"sweep": "sweep.csv", "domain": "domain.csv", "basin": "basin.csv"}.get(
        manifest.get("command", ""), None
    )
    if name is None:
        csvs = [o for o in manifest.get("outputs", []) if o.endswith(".csv")]
        name = csvs[0] if csvs else None
    columns = read_csv(out / name) if name else {}
    return StudyResult(columns, manifest, summary, out)


class _OutDir:
    """The output directory of a study: the one given, or a temporary one removed after use."""

    def __init__(self, out: str | _os.PathLike | None) -> None:
        self.temporary = out is None
        self.path = _Path(_tempfile.mkdtemp(prefix="gaitlab-")) if out is None else _Path(out)

    def cleanup(self) -> None:
        if self.temporary:
            _shutil.rmtree(self.path, ignore_errors=True)


def _study(
    fn: str,
    args: dict[str, Any],
    *,
    label: str,
    out: str | _os.PathLike | None,
    progress: bool,
) -> StudyResult:
    d = _OutDir(out)
    abandoned = False
    try:
        # The library's own terminal bar stays off: `_Progress` shows the same counts here, in
        # a terminal or a notebook alike.
        args = {**args, "out": str(d.path), "progress": False}
        summary = _run(
            fn, args, label=label, progress=progress,
            cleanup_dir=d.path if d.temporary else None,
        )
        r = read_study(d.path, summary)
        if d.temporary:
            r.out = None
        return r
    except KeyboardInterrupt:
        abandoned = True
        raise
    finally:
        if not abandoned:
            d.cleanup()


# --------------------------------------------------------------------------------------------
# The API


def models() -> list[dict[str, Any]]:
    """The bundled models.

    Returns a list of dicts, one per model, with the keys ``name``, ``title``, ``spec_file``,
    ``parameters`` (a list of dicts with ``name``, ``default``, ``unit``, ``doc`` and ``leg``:
    ``None`` or ``{"base": "mu", "leg": "A"}`` for per-leg parameters), ``legs`` (``None`` or
    ``{"names": [...], "per_leg": [base names]}``), ``coordinates`` (``name``, ``unit``,
    ``doc``), ``state_components`` (the names :func:`basin` grids take) and
    ``double_support`` (whether :func:`grf` applies).
    """
    return _json.loads(_native_call("models_json", {}))


def walk(
    spec: str | _os.PathLike,
    *,
    tol: float = DEFAULT_TOL,
    search: str | None = None,
    seed: int = 1,
    attempts: int = 500,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> dict[str, Any]:
    """Finds the periodic gait of a model: ``gaitlab walk SPEC --json``.

    Args:
        spec: a bundled model (``"pw"``) or its spec file (``"specs/pw.toml"``).
        tol: integration tolerance (relative and absolute), as ``--tol``.
        search: how to find the first gait, as ``--search`` (``None``: the command's default).
        seed, attempts: of ``search="random"``.
        params: parameter overrides as a dict (for names that are not Python identifiers).
        **parameters: parameter overrides, ``NAME=VALUE`` as ``--set``: numbers in the spec's
            units or strings with a unit (``gamma="2deg"``); a per-leg base name (``k``)
            sets both legs.

    Returns:
        The JSON object ``gaitlab walk --json`` prints, as a dict with exactly its keys
        (``model``, ``parameters``, ``period``, ``stable``, ``floquet``, ``fixed_point``,
        ``steps``, ...).

    Raises:
        SpecError: unknown model or search. ParameterError: unknown parameter or bad value.
        NoGaitError: no periodic gait (``reason`` says why).
    """
    args = {
        "spec": _spec_text(spec),
        "sets": _sets(params, parameters),
        "tol": float(tol),
        "search": None if search is None else str(search),
        "seed": int(seed),
        "attempts": int(attempts),
    }
    text = _run("walk_json", args, label="gaitlab walk", progress=False)
    return _json.loads(text)


def simulate(
    spec: str | _os.PathLike,
    steps: int = 10,
    *,
    dt: float = 0.01,
    tol: float = DEFAULT_TOL,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> dict[str, _np.ndarray]:
    """Simulates ``steps`` steps from the spec's initial state: ``gaitlab simulate --csv``.

    Returns the CSV's columns as NumPy arrays, sampled every ``dt`` seconds: ``time``, every
    coordinate, every rate (``<coordinate>_dot``), ``kinetic_energy``, ``potential_energy``,
    ``total_energy`` (``float64``), ``stance_leg`` (str), ``step`` (``int64``) and ``mode``
    (str). ``pandas.DataFrame(result)`` is the table with these column names.

    Raises NoGaitError when the walker falls before ``steps`` steps.
    """
    d = _OutDir(None)
    csv_path = str(d.path / "simulate.csv")
    abandoned = False
    try:
        args = {
            "spec": _spec_text(spec),
            "sets": _sets(params, parameters),
            "tol": float(tol),
            "steps": int(steps),
            "dt": float(dt),
            "csv": csv_path,
        }
        _run(
            "simulate",
            args,
            label="gaitlab simulate",
            progress=False,
            cleanup_dir=d.path,
        )
        return read_csv(csv_path)
    except KeyboardInterrupt:
        abandoned = True
        raise
    finally:
        if not abandoned:
            d.cleanup()


def grf(
    spec: str | _os.PathLike,
    *,
    tol: float = DEFAULT_TOL,
    plot: str | _os.PathLike | None = None,
    progress: bool = True,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> StudyResult:
    """Ground reaction forces of both legs over one stride of the periodic gait:
    ``gaitlab grf --csv`` (spring-legged models only).

    Returns a :class:`StudyResult` whose ``columns`` are the CSV's: ``time``,
    ``t_normalised``, ``leg``, ``fx``, ``fy``, ``fx_bw``, ``fy_bw``; its ``manifest`` holds
    ``command``, ``model``, ``parameters``, ``stride_time`` [s] and ``body_weight`` [N]
    (recovered from the rows). ``plot="grf.svg"`` also draws the figure.
    """
    spec_s, sets = _spec_text(spec), _sets(params, parameters)
    resolved = _json.loads(_native_call("resolve", {"spec": spec_s, "sets": sets}))
    d = _OutDir(None)
    csv_path = str(d.path / "grf.csv")
    abandoned = False
    try:
        args = {
            "spec": spec_s,
            "sets": sets,
            "tol": float(tol),
            "csv": csv_path,
            "plot": None if plot is None else _os.fspath(plot),
        }
        summary = _run(
            "grf",
            args,
            label="gaitlab grf",
            progress=progress,
            cleanup_dir=d.path,
        )
        cols = read_csv(csv_path)
    except KeyboardInterrupt:
        abandoned = True
        raise
    finally:
        if not abandoned:
            d.cleanup()
    manifest: dict[str, Any] = {"command": "grf", **resolved, "tol": float(tol)}
    t, tn = cols.get("time"), cols.get("t_normalised")
    if t is not None and len(t) and tn[-1] > 0:
        manifest["stride_time"] = float(t[-1] / tn[-1])
    fy, fyb = cols.get("fy"), cols.get("fy_bw")
    if fy is not None and len(fy):
        i = int(_np.argmax(_np.abs(fy)))
        if fyb[i] != 0:
            manifest["body_weight"] = float(fy[i] / fyb[i])
    return StudyResult(cols, manifest, summary, None)


def sweep(
    spec: str | _os.PathLike,
    vary: str | tuple,
    *,
    method: str = "continuation",
    steps: int = 300,
    keep: int = 32,
    seed: int = 1,
    shard: tuple[int, int] | str | None = None,
    threads: int | None = None,
    out: str | _os.PathLike | None = None,
    figure: str = "sweep.svg",
    progress: bool = True,
    tol: float = DEFAULT_TOL,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> StudyResult:
    """How the gait changes as one parameter varies: ``gaitlab sweep``.

    Args:
        vary: ``"mu_B=2.5:5:200"`` or ``("mu_B", 2.5, 5, 200)`` (start/stop may be strings
            with units, ``("gamma", "1deg", "8deg", 50)``).
        method: ``"continuation"`` or ``"brute"`` (run ``steps`` steps per value, keep the last
            ``keep``).
        seed: seed of every random choice. shard: ``(k, n)`` runs the k-th (1-based) of n
            slices; :func:`merge` joins them. threads: worker threads (default all cores).
        out: output directory to keep (CSV, figure, manifest); default a temporary one.
        progress: show ``"gaitlab sweep: done/total"`` values (a tqdm bar when tqdm is
            installed, else a line on stderr); ``False``: nothing.
        **parameters: fixed parameter overrides, as for :func:`walk`.

    Returns:
        A :class:`StudyResult`: ``columns`` are the rows of ``sweep.csv`` (value, branch,
        step, stance_leg, stable, period, the per-step characteristics, status).
    """
    args = {
        "spec": _spec_text(spec),
        "sets": _sets(params, parameters),
        "tol": float(tol),
        "vary": _range_text("vary", vary),
        "method": str(method),
        "steps": int(steps),
        "keep": int(keep),
        **_study_args(seed, shard, threads, figure),
    }
    return _study("sweep", args, label="gaitlab sweep", out=out, progress=progress)


def domain(
    spec: str | _os.PathLike,
    vary: Sequence[str | tuple],
    *,
    seed: int = 1,
    shard: tuple[int, int] | str | None = None,
    threads: int | None = None,
    out: str | _os.PathLike | None = None,
    figure: str = "domain.svg",
    progress: bool = True,
    tol: float = DEFAULT_TOL,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> StudyResult:
    """The stable-walking region over 2 or 3 parameters: ``gaitlab domain``.

    ``vary`` is a list of 2 or 3 ranges (``"k=14kN/m:24kN/m:21"`` or tuples, as in
    :func:`sweep`). ``columns`` are the rows of ``domain.csv``: the varied values, status,
    stable, period, grf_peaks, speed, step_length, fy1, fy2.
    """
    vary_list = [vary] if isinstance(vary, str) else list(vary)
    args = {
        "spec": _spec_text(spec),
        "sets": _sets(params, parameters),
        "tol": float(tol),
        "vary": [_range_text("vary", v) for v in vary_list],
        **_study_args(seed, shard, threads, figure),
    }
    return _study("domain", args, label="gaitlab domain", out=out, progress=progress)


def basin(
    spec: str | _os.PathLike,
    grid: Sequence[str | tuple],
    *,
    max_steps: int = 50,
    seed: int = 1,
    shard: tuple[int, int] | str | None = None,
    threads: int | None = None,
    out: str | _os.PathLike | None = None,
    figure: str = "basin.svg",
    progress: bool = True,
    tol: float = DEFAULT_TOL,
    params: Mapping[str, Any] | None = None,
    **parameters: Any,
) -> StudyResult:
    """The basin of attraction over a 2-D slice of initial states: ``gaitlab basin``.

    ``grid`` is two axes over free state components at the section
    (``["theta1=-0.45:-0.15:64", "theta1_dot=0.95:1.65:64"]`` or tuples; see
    ``models()[i]["state_components"]``). ``columns`` are the rows of ``basin.csv``: the two
    components, outcome (converges / falls / wanders / invalid), steps, detail.
    """
    args = {
        "spec": _spec_text(spec),
        "sets": _sets(params, parameters),
        "tol": float(tol),
        "grid": [_range_text("grid", g) for g in ([grid] if isinstance(grid, str) else grid)],
        "max_steps": int(max_steps),
        **_study_args(seed, shard, threads, figure),
    }
    return _study("basin", args, label="gaitlab basin", out=out, progress=progress)


def merge(dirs: Iterable[str | _os.PathLike], out: str | _os.PathLike) -> StudyResult:
    """Joins the output directories of ``shard=(k, n)`` runs into the outputs of a single run
    (``gaitlab merge DIRS --out OUT``) and reads them back."""
    ds = [_os.fspath(d) for d in dirs]
    summary = _run(
        "merge",
        {"dirs": ds, "out": _os.fspath(out)},
        label="gaitlab merge",
        progress=False,
    )
    return read_study(out, summary)
