"""A Monte Carlo sweep of climber schedules as Dask tasks (docs/sweeps.md).

    pip install "space-elevator[dask]"     # or: pip install "dask[distributed]"
    python examples/dask_sweep.py                       # a LocalCluster of 2 worker processes
    python examples/dask_sweep.py tcp://scheduler:8786  # an existing cluster's scheduler

Each case runs in a worker process through the code of `space-elevator sweep` (the GIL
released); the rows are the ones `space-elevator sweep` writes for the same study, byte for
byte, whatever the number of workers. The rows are written to dask-sweep.csv.
"""

import pathlib
import sys

from distributed import Client, LocalCluster

import space_elevator as se

SCENARIO = pathlib.Path(__file__).resolve().parents[1] / "scenarios" / "thesis-fig4-2.toml"


def main(address=None):
    # 64 climbers drawn by Latin hypercube: speed and ramp time ratio (Fig. 4.4's parameter).
    params = {"climbers[0].speed_km_h": (150.0, 400.0), "climbers[0].time_ratio": (0.001, 1.5)}
    # 70 days each: past the last arrival of every case (the slowest, 150 km/h with the longest
    # ramps, arrives after about 45 days).
    short = {"run.duration_s": 6.048e6, "run.output_interval_s": 21600.0}
    if address is None:
        cluster = LocalCluster(n_workers=2, processes=True, threads_per_worker=1)
    else:
        cluster = None
    with Client(cluster if cluster is not None else address) as client:
        print("dashboard:", client.dashboard_link)
        rows = se.sweep(SCENARIO, params, set=short, sample=64, seed=1, client=client,
                        out="dask-sweep.csv")
    if cluster is not None:
        cluster.close()
    residual = rows["residual_libration_rad"]
    ratio = rows["climbers[0].time_ratio"]
    slow, fast = residual[ratio < 0.1], residual[ratio > 1.0]
    print(f"{len(residual)} cases written to dask-sweep.csv")
    print(f"mean residual libration: T_R < 0.1: {slow.mean():.3e} rad, "
          f"T_R > 1: {fast.mean():.3e} rad")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
