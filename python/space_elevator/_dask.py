"""Sweeps as Dask tasks: ``space_elevator.sweep(..., client=...)`` (docs/sweeps.md).

The study is checked on the client (every case's scenario, its model built) before any task is
submitted. Task k of n computes shard k/n of the study — the cases i ≡ k (mod n), through the
code of ``space-elevator sweep --shard k/n``, the GIL released — and returns its part file;
the client merges the parts as ``sweep merge`` does. So the rows are byte for byte the CLI's,
in case order, whatever the number of workers or tasks.

:func:`run_shards` is not specific to sweeps: a study that splits into shards of a pure
function of (study, k, n) runs through it the same way. The ``sensitivity`` studies are meant
to take ``client=`` through it once that command exists; it does not yet.
"""

import functools
import uuid

from . import _core

#: Most tasks a study is split into by default (one per case below it).
MAX_DEFAULT_TASKS = 1000


def _sweep_task(study, index, count, jobs):
    """One task: shard ``index``/``count`` of ``study`` (as ``_core.sweep_study`` gives it
    with the design's arguments), on ``jobs`` threads with the GIL released."""
    return _core.sweep_part(*study, index, count, jobs)


def run_shards(client, task, study, count, *, name, retries, progress):
    """Runs ``task(study, k, count)`` for k in 0 … count − 1 as Dask futures (keys
    ``{name}-k``, so the dashboard groups them under ``name``) and returns their results in
    k order.

    Each result is brought to the client as soon as its task is done and its future released:
    a worker that dies later costs only the tasks it was running (the scheduler reruns them on
    the other workers, up to ``distributed.scheduler.allowed-failures`` times each); a task
    that raises is rerun ``retries`` times. On an error the remaining tasks are cancelled.
    """
    from distributed import as_completed
    from distributed import progress as show_progress

    keys = [f"{name}-{k}" for k in range(count)]
    futures = client.map(task, [study] * count, range(count), [count] * count, key=keys,
                         retries=retries, pure=False)
    shard = {f.key: k for k, f in enumerate(futures)}
    results = [None] * count
    pending = dict(shard)
    try:
        if progress:
            show_progress(futures)
        for f in as_completed(futures):
            results[shard[f.key]] = f.result()
            del pending[f.key]
            f.release()
    finally:
        if pending:
            client.cancel([futures[k] for k in pending.values()])
    return results


def sweep(client, scenario, params, set, sample, seed, sampling, columns, *, jobs, tasks,
          retries, progress):
    """The CSV text of a sweep run on ``client``'s cluster (see ``space_elevator.sweep``)."""
    for key, value in (("tasks", tasks), ("jobs", jobs)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1):
            raise _input(f"{key} must be an integer ≥ 1, found {value!r}", key)
    text, origin, overrides, total, fingerprint = _core.sweep_study(
        scenario, params, set, sample, seed, sampling, columns, True)
    count = min(tasks or MAX_DEFAULT_TASKS, total)
    study = (text, origin, overrides, params, sample, seed, sampling, columns)
    results = run_shards(
        client,
        functools.partial(_sweep_task, jobs=jobs or 1),
        study,
        count,
        # The study's hash, and a token: a study submitted again gets new keys.
        name=f"space-elevator-sweep-{fingerprint}-{uuid.uuid4().hex[:8]}",
        retries=2 if retries is None else retries,
        progress=progress,
    )
    return _core.sweep_gather(results, total)


def _input(message, key):
    e = _core.ScenarioError(message)
    e.key, e.exit_code = key, 2
    return e
