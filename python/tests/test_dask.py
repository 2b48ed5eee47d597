"""Sweeps as Dask tasks on a real LocalCluster (worker processes): the rows the CLI's sweep
writes, byte for byte, with 1 or 2 workers and any number of tasks; the same after a worker is
killed (SIGKILL) mid-sweep; failing cases named as the CLI names them.

Skipped when dask.distributed is not installed, unless SPACE_ELEVATOR_REQUIRE_DASK=1 (CI sets
it once the install succeeded: then a missing module fails)."""

import os
import pathlib
import signal
import subprocess
import threading
import time

import pytest

import space_elevator as se

if os.environ.get("SPACE_ELEVATOR_REQUIRE_DASK") == "1":
    import distributed
else:
    distributed = pytest.importorskip(
        "distributed", reason='dask.distributed is not installed (pip install "dask[distributed]")')

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIG42 = ROOT / "scenarios" / "thesis-fig4-2.toml"
CLI = ROOT / "target" / "release" / "space-elevator"
SHORT = {"run.duration_s": 8.64e5, "run.output_interval_s": 21600.0}
SPEEDS = [150, 200, 250, 280, 320, 400]

pytestmark = pytest.mark.skipif(not CLI.exists(),
                                reason="the CLI is not built (cargo build --release)")


def cli_sweep(tmp_path, args, overrides):
    """The CSV `space-elevator sweep` writes, or its stderr and exit code when it fails."""
    out = tmp_path / "cli.csv"
    cmd = [str(CLI), "sweep", str(FIG42), "--out", str(out), "--jobs", "2", *args]
    for key, value in overrides.items():
        cmd += ["--set", f"{key}={value!r}"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    return (out.read_text(), p.returncode) if p.returncode == 0 else (p.stderr, p.returncode)


def cluster(workers):
    return distributed.LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                                    dashboard_address=":0")


@pytest.fixture(scope="module")
def client2():
    with cluster(2) as c, distributed.Client(c) as client:
        yield client


def test_rows_are_the_cli_sweep_byte_for_byte_on_1_and_2_workers(client2, tmp_path, capsys):
    grid = {"climbers[0].speed_km_h": SPEEDS, "climbers[0].time_ratio": [0.1, 1.5]}
    expected, code = cli_sweep(tmp_path, ["--param", "climbers[0].speed_km_h=150,200,250,280,320,400",
                                          "--param", "climbers[0].time_ratio=0.1,1.5"], SHORT)
    assert code == 0, expected
    sample = {"climbers[0].speed_km_h": (150.0, 300.0), "climbers[0].mass_kg": (300, 800)}
    sampled, code = cli_sweep(tmp_path, ["--sample", "7", "--seed", "3",
                                         "--param", "climbers[0].speed_km_h=150.0..300.0",
                                         "--param", "climbers[0].mass_kg=300..=800",
                                         "--column", "max_abs_base_displacement_m"], SHORT)
    assert code == 0, sampled
    with cluster(1) as c, distributed.Client(c) as client1:
        for client, tasks in [(client1, None), (client2, None), (client2, 5), (client2, 1)]:
            out = tmp_path / f"dask-{len(client.nthreads())}-{tasks}.csv"
            rows = se.sweep(FIG42, grid, set=SHORT, client=client, tasks=tasks, out=out)
            assert out.read_text() == expected, (len(client.nthreads()), tasks)
            assert list(rows["case"]) == list(range(12))
            out = tmp_path / "sample.csv"
            se.sweep(FIG42, sample, set=SHORT, sample=7, seed=3, client=client, tasks=tasks,
                     columns=["max_abs_base_displacement_m"], out=out)
            assert out.read_text() == sampled, (len(client.nthreads()), tasks)
        # Dask's own progress bar, and the same rows as the path without Dask.
        se.sweep(FIG42, grid, set=SHORT, client=client1, progress=True,
                 out=tmp_path / "progress.csv")
        assert "100% Completed" in capsys.readouterr().out
        assert (tmp_path / "progress.csv").read_text() == expected
    se.sweep(FIG42, grid, set=SHORT, out=tmp_path / "local.csv")
    assert (tmp_path / "local.csv").read_text() == expected


def test_a_worker_killed_mid_sweep_costs_only_its_tasks(tmp_path):
    # Cases of about 0.2 s (350 days of the rigid ribbon), one task each, on 2 workers.
    long = {"run.duration_s": 3e7, "run.output_interval_s": 1e5}
    speeds = list(range(150, 350, 20))
    expected, code = cli_sweep(
        tmp_path, ["--param", "climbers[0].speed_km_h=" + ",".join(map(str, speeds))], long)
    assert code == 0, expected
    with cluster(2) as c, distributed.Client(c) as client:
        pids = client.run(os.getpid)
        result = {}

        def run():
            try:
                se.sweep(FIG42, {"climbers[0].speed_km_h": speeds}, set=long, client=client,
                         retries=3, out=tmp_path / "dask.csv")
            except BaseException as e:  # noqa: BLE001 - reported by the test thread
                result["error"] = e

        sweeping = threading.Thread(target=run)
        sweeping.start()
        # Kill a worker while it runs a task, once another task is done: a key seen running
        # that runs no longer.
        seen, done, victim = set(), set(), None
        deadline = time.monotonic() + 60
        while victim is None and sweeping.is_alive() and time.monotonic() < deadline:
            running = {w: [k for k in keys if "space-elevator-sweep" in str(k)]
                       for w, keys in client.processing().items()}
            now = {k for keys in running.values() for k in keys}
            done |= seen - now
            seen |= now
            busy = [w for w, keys in running.items() if keys and w in pids]
            if done and busy:
                victim = busy[0]
                os.kill(pids[victim], signal.SIGKILL)
            time.sleep(0.005)
        assert victim is not None, "no worker was killed mid-sweep"
        assert 1 <= len(done) < len(speeds)
        sweeping.join(120)
        assert not sweeping.is_alive() and "error" not in result, result
        assert (tmp_path / "dask.csv").read_text() == expected
        assert pids[victim] not in client.run(os.getpid).values()


def test_failing_cases_are_named_as_the_cli_names_them(client2, tmp_path):
    steps = [100000, 1, 100000, 2]
    with pytest.raises(se.RunError) as e:
        se.sweep(FIG42, {"run.max_steps": steps}, set=SHORT, client=client2, tasks=3)
    assert e.value.exit_code == 1
    lines = str(e.value).splitlines()
    assert lines[0] == "2 of 4 case(s) failed:"
    assert lines[1].startswith("case 1 (1): ") and lines[2].startswith("case 3 (2): ")
    assert "CV_TOO_MUCH_WORK" in lines[1]
    stderr, code = cli_sweep(tmp_path, ["--param", "run.max_steps=100000,1,100000,2"], SHORT)
    assert code == 1
    assert stderr.strip().splitlines()[1:] == lines[1:]
    with pytest.raises(se.RunError) as local:
        se.sweep(FIG42, {"run.max_steps": steps}, set=SHORT)
    assert str(local.value) == str(e.value)
    # Bad input is refused on the client, before any task, with the CLI's message.
    with pytest.raises(se.ScenarioError) as bad:
        se.sweep(FIG42, {"climbers[0].sped_km_h": [1]}, client=client2)
    assert bad.value.key == "climbers[0].sped_km_h"
    with pytest.raises(se.ScenarioError) as col:
        se.sweep(FIG42, {"run.max_steps": [100000]}, set=SHORT, columns=["nope"], client=client2)
    assert "--column nope: not a numeric entry" in str(col.value)
    with pytest.raises(se.ScenarioError, match="tasks must be an integer ≥ 1, found 0"):
        se.sweep(FIG42, {"run.max_steps": [100000]}, client=client2, tasks=0)
    with pytest.raises(TypeError, match="client="):
        se.sweep(FIG42, {"run.max_steps": [100000]}, tasks=2)
