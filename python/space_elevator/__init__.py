"""Space-elevator dynamics (Cohen's thesis) on SUNDIALS, from Python.

Every function takes a scenario as a path (``str`` or ``os.PathLike``), TOML text, a ``dict``
with the scenario's keys, or ``None`` for the built-in defaults, and ``set={"key.path": value}``
overrides (the CLI's ``--set``), e.g. ``set={"climbers[0].speed_km_h": 200}``.

Errors raise :class:`ScenarioError` (bad input, the CLI's exit code 2) or :class:`RunError`
(a run that failed, exit code 1), both :class:`SpaceElevatorError`: ``str(e)`` is the message
the CLI prints, ``e.key`` the scenario key or flag it names (or ``None``), ``e.exit_code`` the
CLI's exit code. The GIL is released while anything is computed, so threads run in parallel.

See docs/python.md.
"""

import csv as _csv
import io as _io
import json as _json
import os as _os
import tempfile as _tempfile

import numpy as _np

from . import _core
from ._core import RunError, ScenarioError, SpaceElevatorError, SUNDIALS_VERSION

__version__ = _core.__version__
__all__ = [
    "design",
    "run",
    "modes",
    "launch",
    "bench",
    "sweep",
    "sensitivity",
    "ScenarioError",
    "RunError",
    "SpaceElevatorError",
    "SUNDIALS_VERSION",
]

try:  # pandas is optional
    import pandas as _pd
except ImportError:  # pragma: no cover - depends on the environment
    _pd = None


def _frame(columns):
    """A pandas DataFrame of ``columns`` (a dict of arrays) when pandas is installed."""
    return _pd.DataFrame(columns) if _pd is not None else columns


def _flags(options):
    """Keyword arguments as CLI flags: ``lateral_modes=40`` → ``--lateral-modes 40``, ``True``
    → a bare flag, ``False``/``None`` → nothing, a list → comma-separated values."""
    out = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            out.append(flag)
        elif isinstance(value, (list, tuple)):
            out += [flag, ",".join(str(v) for v in value)]
        else:
            out += [flag, str(value)]
    return out


def _json_command(name, scenario, set, options):
    text = _core.command(name, scenario, set, _flags(options) + ["--json"])
    return _json.loads(text)


def design(scenario=None, *, set=None, **flags):
    """Design properties of Chapter 2 (``space-elevator design --json``) as a dict in SI.

    Flags as keyword arguments, e.g. ``design(length_km=120000, stress_gpa=50)``.
    """
    return _json_command("design", scenario, set, flags)


def modes(scenario=None, *, set=None, **flags):
    """Modes of the elastic ribbon (``space-elevator modes --json``) as a dict, e.g.
    ``modes(lateral_modes=40, convergence=True)``."""
    return _json_command("modes", scenario, set, flags)


def sensitivity(scenario=None, params=(), *, outputs=(), method="forward", set=None):
    """Derivatives of a run's outputs with respect to scenario keys (``space-elevator
    sensitivity --json``): a dict ``{"outputs": {name: value}, "sensitivities": {output: {key:
    d output/d key}}, "elasticities": {…}, "parameters": {key: value}, "method": …, "counts":
    …}`` in SI, e.g. ``sensitivity("scenarios/thesis-fig4-2.toml", ["climbers[0].mass_kg",
    "base.mass_kg"])``. ``outputs`` keeps the named ones (default: all the model gives).
    """
    if isinstance(params, str):
        params = [params]
    flags = []
    for p in params:
        flags += ["--param", p]
    if outputs:
        flags += ["--output", ",".join([outputs] if isinstance(outputs, str) else outputs)]
    flags += ["--method", method, "--json"]
    return _json.loads(_core.command("sensitivity", scenario, set, flags))


def launch(scenario=None, *, set=None, **flags):
    """Orbits of payloads released from the ribbon (``space-elevator launch --json``) as a dict,
    e.g. ``launch(altitude_km=[25000, 47000])``."""
    return _json_command("launch", scenario, set, flags)


def bench(scenario=None, *, set=None, out=None, **flags):
    """Work–precision benchmark (``space-elevator bench``): the report of bench.json as a dict.

    ``out`` keeps bench.csv, bench.json and work-precision.svg in that folder (default: a
    temporary folder, removed). Flags as keyword arguments, e.g.
    ``bench(s, rtol=[1e-6, 1e-8], methods=["bdf", "adams"], repeat=1)``.
    """
    if out is not None:
        _core.command("bench", scenario, set, _flags(flags) + ["--out", _os.fspath(out)], True)
        with open(_os.path.join(_os.fspath(out), "bench.json")) as f:
            return _json.load(f)
    with _tempfile.TemporaryDirectory() as tmp:
        return bench(scenario, set=set, out=tmp, **flags)


def run(scenario=None, *, set=None, progress=None):
    """Integrates a scenario (``space-elevator run``) with any model.

    Returns ``(summary, series)``: ``summary`` is summary.json as a dict; ``series`` the
    time series (timeseries.csv's columns, SI units in the names) as a pandas DataFrame when
    pandas is installed, else a dict of NumPy arrays. ``progress(fraction)`` is called as the
    run advances (at most about a thousand times); an exception raised in it stops the run and
    is raised again here.
    """
    summary, columns, data, rows = _core.run(scenario, set, progress)
    table = _np.frombuffer(data, dtype=_np.float64).reshape(rows, len(columns))
    series = {name: table[:, j].copy() for j, name in enumerate(columns)}
    return _json.loads(summary), _frame(series)


def _literal(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _param_texts(params, sample):
    """``params`` as the CLI's ``--param`` texts."""
    texts = []
    for key, spec in params.items():
        if sample is not None and isinstance(spec, tuple) and len(spec) == 2:
            lo, hi = spec
            if isinstance(lo, int) and isinstance(hi, int) and not isinstance(lo, bool):
                texts.append(f"{key}={lo}..={hi}")
            else:
                texts.append(f"{key}={float(lo)!r}..{float(hi)!r}")
        elif isinstance(spec, str):
            texts.append(f"{key}={spec}")
        else:
            values = spec if isinstance(spec, (list, tuple)) else [spec]
            texts.append(f"{key}=" + ",".join(_literal(v) for v in values))
    return texts


def _table(text):
    """A sweep's CSV text as columns: ``case`` as integers, numbers as floats (each value
    read back exactly: the CSV writes the shortest text that does), other values as text."""
    reader = _csv.reader(_io.StringIO(text))
    header = next(reader)
    rows = list(reader)
    out = {}
    for j, name in enumerate(header):
        raw = [r[j] for r in rows]
        if name == "case":
            out[name] = _np.array([int(v) for v in raw], dtype=_np.int64)
            continue
        try:
            out[name] = _np.array([float(v) for v in raw])
        except ValueError:
            out[name] = _np.array(raw)
    return _frame(out)


def sweep(scenario, params, *, set=None, sample=None, seed=0, sampling="latin-hypercube",
          columns=(), jobs=None, client=None, tasks=None, retries=None, progress=False,
          out=None):
    """Runs a parameter study (``space-elevator sweep``), any model, in parallel.

    ``params`` maps scenario keys to a list of values (a grid: the Cartesian product, the last
    key varying fastest) or, with ``sample=N``, to a range ``(lo, hi)``: real values uniform
    in [lo, hi), or integers uniform in lo..=hi when both bounds are ``int``. ``sampling`` is
    ``"latin-hypercube"`` or ``"random"``; ``seed`` fixes the sample. ``columns`` adds numeric
    keys of the model's summary.json to the default columns.

    Without ``client`` the cases run here on ``jobs`` threads (default: all cores). With a
    ``dask.distributed.Client`` they run as Dask tasks on its cluster (``pip install
    "space-elevator[dask]"``; docs/sweeps.md): ``tasks`` of them (default one per case, at
    most 1000), task k computing the cases i ≡ k (mod tasks) as ``sweep --shard k/tasks``
    does, on ``jobs`` threads (default 1); a task that raises is retried ``retries`` times
    (default 2), one lost with its worker is rerun by the scheduler; ``progress=True`` shows
    ``distributed.progress``. The rows are the same either way, byte for byte the CLI's.

    Returns the rows (column ``case``, the parameters, the summary columns) as a DataFrame
    when pandas is installed, else a dict of NumPy arrays. ``out`` also writes them to that
    file: the CSV ``space-elevator sweep --out`` writes, byte for byte. Cases that fail raise
    :class:`RunError` naming each one (index, parameter values, error), as the CLI does.
    """
    texts = _param_texts(params, sample)
    if client is not None:
        from . import _dask

        text = _dask.sweep(client, scenario, texts, set, sample, seed, sampling, list(columns),
                           jobs=jobs, tasks=tasks, retries=retries, progress=progress)
    elif tasks is not None or retries is not None or progress:
        raise TypeError("sweep: tasks, retries and progress are for a Dask sweep (client=)")
    else:
        study = _core.sweep_study(scenario, texts, set, sample, seed, sampling, list(columns),
                                  False)
        part = _core.sweep_part(*study[:3], texts, sample, seed, sampling, list(columns), 0, 1,
                                jobs)
        text = _core.sweep_gather([part], study[3])
    if out is not None:
        with open(out, "w", encoding="utf-8", newline="") as f:
            f.write(text)
    return _table(text)
