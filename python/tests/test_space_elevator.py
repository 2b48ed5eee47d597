"""The Python package: each function, each way to give a scenario, errors with the key,
progress, and threads running at once (the GIL released while integrating)."""

import pathlib
import sys
import threading

import numpy as np
import pytest

import space_elevator as se

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIG42 = ROOT / "scenarios" / "thesis-fig4-2.toml"
# Ten days with 6-hour outputs: a run of a fraction of a second.
SHORT = {"run.duration_s": 8.64e5, "run.output_interval_s": 21600.0}


def columns(series):
    """The series as a dict of arrays (a DataFrame when pandas is installed)."""
    return {k: np.asarray(series[k]) for k in series}


def test_run_returns_the_summary_and_numpy_series():
    summary, series = se.run(str(FIG42), set=SHORT)
    assert summary["model"] == "rigid"
    assert summary["duration_days"] == pytest.approx(10.0)
    s = columns(series)
    t = s["t_s"]
    assert t.dtype == np.float64
    assert len(t) == 41 and t[0] == 0.0 and t[-1] == pytest.approx(8.64e5)
    assert "alpha_rad" in s
    # The thesis's Fig. 4.2: the libration builds up as the climber ramps up (10⁻⁴ rad scale).
    assert 1e-6 < np.max(np.abs(s["alpha_rad"])) < 1e-2
    # The maximum comes from the solution (the roots of α'), so it is at least the rows'.
    rows_max = np.max(np.abs(s["alpha_rad"]))
    assert rows_max <= summary["max_abs_libration_rad"] == pytest.approx(rows_max, rel=1e-2)


def test_every_input_form_gives_the_same_run():
    text = FIG42.read_text()
    by_path, _ = se.run(FIG42, set=SHORT)  # os.PathLike
    by_text, _ = se.run(text, set=SHORT)
    as_dict = {
        "model": "rigid",
        "earth": {"rotation_rate_rad_s": 7.27220521664304e-5},
        "ribbon": {"length_m": 1.0e8, "stress_pa": 35.0e9, "density_kg_m3": 1300.0,
                   "modulus_pa": 1.0e12, "max_area_m2": 10.0e-6},
        "base": {"mass_kg": 5.0e7, "displacement_scale_m": 10.0, "anchor_stiffness_n_m": 0.0,
                 "anchor_damping_n_s_m": 0.0, "thrust_reaction": "internal"},
        "climbers": [{"mass_kg": 800.0, "from_fraction": 0.0, "to_fraction": 1.0,
                      "speed_km_h": 280, "time_ratio": 0.1}],
        "run": {"duration_s": 8.64e5, "output_interval_s": 21600.0, "method": "bdf",
                "rtol": 1e-9, "accept_overstress": True},
    }
    by_dict, _ = se.run(as_dict)
    for key in ("max_abs_libration_rad", "last_arrival_days"):
        assert by_path[key] == by_text[key] == by_dict[key]
    # NumPy scalars as values: an integer key takes a NumPy integer.
    numpy_set = {"run.duration_s": np.float64(8.64e5), "run.output_interval_s": 21600.0,
                 "run.max_steps": np.int64(100000)}
    by_numpy, _ = se.run(FIG42, set=numpy_set)
    assert by_numpy["max_abs_libration_rad"] == by_path["max_abs_libration_rad"]
    faster, _ = se.run(FIG42, set={**SHORT, "climbers[0].speed_km_h": 200})
    assert faster["max_abs_libration_rad"] != by_path["max_abs_libration_rad"]


def test_a_bad_key_raises_with_the_key_and_the_cli_message():
    with pytest.raises(se.ScenarioError) as e:
        se.run(FIG42, set={"climbers[0].speed_km_h": -5})
    assert e.value.key == "climbers[0].speed_km_h"
    assert e.value.exit_code == 2
    assert "km/h" in str(e.value)
    with pytest.raises(se.ScenarioError) as e:
        se.design({"ribbon": {"lenght_m": 1e8}})
    assert "unknown field `lenght_m`" in str(e.value)
    with pytest.raises(se.ScenarioError) as e:
        se.design(set={"ribbon.stress_pa": 100.1e9})
    assert e.value.key == "ribbon.stress_pa"
    assert "at most 0.1" in str(e.value)
    with pytest.raises(se.ScenarioError) as e:
        se.run("model = \"rigid\"\n[run\n")
    assert "scenario (string) is not valid TOML" in str(e.value)
    with pytest.raises(se.ScenarioError) as e:
        se.run(str(ROOT / "no-such-scenario.toml"))
    assert "cannot read scenario" in str(e.value)
    with pytest.raises(se.RunError) as e:
        se.run(FIG42, set={**SHORT, "run.max_steps": 1})
    assert e.value.exit_code == 1 and "CV_TOO_MUCH_WORK" in str(e.value)
    assert issubclass(se.RunError, se.SpaceElevatorError)


def test_progress_is_called_and_an_exception_in_it_stops_the_run():
    seen = []
    se.run(FIG42, set=SHORT, progress=seen.append)
    assert len(seen) > 10 and seen == sorted(seen) and seen[-1] == pytest.approx(1.0)

    class Stop(Exception):
        pass

    calls = []

    def stop(fraction):
        calls.append(fraction)
        if fraction > 0.2:
            raise Stop("enough")

    with pytest.raises(Stop):
        se.run(FIG42, set=SHORT, progress=stop)
    assert calls[-1] > 0.2 and calls[-1] < 1.0
    # The package still works after a cancelled run.
    summary, _ = se.run(FIG42, set=SHORT)
    assert summary["model"] == "rigid"


def test_threads_run_at_once_with_the_gil_released():
    # With a switch interval of 100 s, the GIL changes hands only when it is released: two runs
    # in threads interleave their progress calls only if each releases it while integrating
    # (else one run would end before the other starts).
    events = []
    barrier = threading.Barrier(2)

    def record(name):
        barrier.wait()
        se.run(FIG42, set={"run.duration_s": 8.64e5, "run.output_interval_s": 600.0},
               progress=lambda f: events.append(name))

    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        threads = [threading.Thread(target=record, args=(n,)) for n in "AB"]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(old)
    switches = sum(a != b for a, b in zip(events, events[1:]))
    assert events.count("A") == events.count("B") > 100
    assert switches >= 2, f"the runs did not overlap: {switches} switch(es)"

    # Two runs in threads give what they give one after the other.
    results = [None, None]

    def one(i, speed):
        results[i] = se.run(FIG42, set={**SHORT, "climbers[0].speed_km_h": speed})[0]

    threads = [threading.Thread(target=one, args=(i, v)) for i, v in enumerate((200, 280))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    serial = [se.run(FIG42, set={**SHORT, "climbers[0].speed_km_h": v})[0] for v in (200, 280)]
    assert [r["max_abs_libration_rad"] for r in results] == \
        [r["max_abs_libration_rad"] for r in serial]


def test_design_modes_launch_and_bench():
    d = se.design()
    assert d["self_balanced_length_m"] == pytest.approx(1.44e8, rel=0.01)
    longer = se.design(length_km=120000)
    assert longer["stretched_length_m"] == pytest.approx(1.2e8)
    by_text = se.design("[ribbon]\nlength_m = 1.2e8\n")
    by_dict = se.design({"ribbon": {"length_m": 1.2e8}})
    by_set = se.design(set={"ribbon.length_m": 1.2e8})
    assert by_text == by_dict == by_set == longer
    m = se.modes(set={"elastic.longitudinal_modes": 3, "elastic.lateral_modes": 3})
    assert len(m["lateral_frequencies"]) == 4 and m["lateral_frequencies"][0] > 0
    launch = se.launch(altitude_km=[25000, 47000])
    assert [r["altitude_m"] for r in launch["releases"]] == [2.5e7, 4.7e7]
    with pytest.raises(se.ScenarioError) as e:
        se.launch(alpha_res_rad=[0.5])
    assert e.value.key == "--alpha-res-rad"
    b = se.bench(str(FIG42), set=SHORT, rtol=[1e-6], methods=["bdf", "adams"], repeat=1)
    assert {r["method"] for r in b["rows"]} == {"bdf", "adams"}


def test_sweep_grid_and_sample():
    grid = columns(se.sweep(FIG42, {"climbers[0].speed_km_h": [200, 280],
                                    "climbers[0].time_ratio": [0.1]}, set=SHORT, jobs=2))
    assert list(grid["case"]) == [0, 1]
    assert list(grid["climbers[0].speed_km_h"]) == [200.0, 280.0]
    assert np.all(grid["solver.steps"] > 0)
    lhs = columns(se.sweep(FIG42, {"climbers[0].speed_km_h": (150.0, 300.0),
                                   "climbers[0].mass_kg": (300, 800)},
                           set=SHORT, sample=5, seed=7, columns=["max_abs_base_displacement_m"]))
    v = lhs["climbers[0].speed_km_h"]
    assert len(v) == 5 and np.all((v >= 150) & (v < 300))
    assert sorted(((v - 150) / 150 * 5).astype(int)) == [0, 1, 2, 3, 4]
    assert np.all(lhs["climbers[0].mass_kg"] == np.round(lhs["climbers[0].mass_kg"]))
    assert np.all(lhs["max_abs_base_displacement_m"] > 0)
    with pytest.raises(se.ScenarioError) as e:
        se.sweep(FIG42, {"climbers[0].speed_km_h": [200]}, sample=3)
    assert "--sample needs a range" in str(e.value)


CLI = ROOT / "target" / "release" / "space-elevator"


@pytest.mark.skipif(not CLI.exists(), reason="the CLI is not built (cargo build --release)")
def test_errors_carry_the_message_the_cli_prints(tmp_path):
    import subprocess

    bad = {"climbers[0].sped_km_h": 200}
    with pytest.raises(se.ScenarioError) as e:
        se.run(str(FIG42), set=bad)
    cli = subprocess.run([str(CLI), "run", str(FIG42), "--set", "climbers[0].sped_km_h=200",
                          "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert cli.returncode == e.value.exit_code == 2
    assert cli.stderr.strip() == f"error: {e.value}"
    assert e.value.key == "climbers[0].sped_km_h"


def test_sensitivity_returns_the_commands_json():
    s = se.sensitivity(
        FIG42,
        ["climbers[0].mass_kg", "base.mass_kg"],
        set={"run.duration_s": 1.728e6, "run.output_interval_s": 21600},
    )
    res = s["outputs"]["residual_libration_rad"]
    d = s["sensitivities"]["residual_libration_rad"]["climbers[0].mass_kg"]
    e = s["elasticities"]["residual_libration_rad"]["climbers[0].mass_kg"]
    assert e == pytest.approx(d * 800.0 / res, rel=1e-12)
    assert 0.9 < e < 1.1
    assert s["method"].startswith("forward")
    only = se.sensitivity(
        FIG42,
        "climbers[0].mass_kg",
        outputs="max_abs_libration_rad",
        set={"run.duration_s": 1.728e6},
    )
    assert list(only["outputs"]) == ["max_abs_libration_rad"]
    with pytest.raises(se.SpaceElevatorError, match="has no value for it"):
        se.sensitivity(FIG42, ["climbers[0].color"])
