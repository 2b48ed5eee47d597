#!/usr/bin/env python3
"""The fixed cost of one `space-elevator` process, A/B: docs/benchmarks.md, "The run's fixed cost".

    python3 scripts/fixed_cost.py [--runs 30] BINARY [BINARY ...]

For each binary: `--version`, the Fig. 4.2 run cut to one hour (start-up, parsing, a few
steps, the whole output set), the whole Fig. 4.2 run at rtol 1e-6 and the elastic N = 5, M = 50
benchmark design cut to 60 s (issue 21: model set-up and summary), plus `/bin/true` (a C
program on libc alone: the floor of any process on this machine). The commands are run in
turn, interleaved (binary after binary, repeat after repeat), so that the machine's drift
falls on all of them alike. Each repeat is one `perf stat` (the wall time it prints, fork to
exit, as in issue 10's figures; task-clock; page faults). Prints medians as a Markdown table.
Run from the repository root; outputs go to a temporary folder.
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

SCENARIO = "scenarios/thesis-fig4-2.toml"
ELASTIC = "scenarios/bench/elastic-n5-m50.toml"


def commands(binary, out):
    return [
        ("--version", [binary, "--version"]),
        ("1-hour run", [binary, "run", SCENARIO, "--set", "run.rtol=1e-6",
                        "--set", "run.duration_s=3600", "--out", out + "-1h"]),
        ("full run", [binary, "run", SCENARIO, "--set", "run.rtol=1e-6", "--out", out + "-full"]),
        ("elastic n5-m50 60 s", [binary, "run", ELASTIC, "--set", "run.duration_s=60",
                                 "--out", out + "-elastic"]),
    ]


def perf_stat(argv):
    """(wall ms, task-clock ms, page faults) of one run of `argv`."""
    p = subprocess.run(["perf", "stat", "-e", "task-clock,page-faults", "--"] + argv,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    task = faults = wall = None
    for line in p.stderr.splitlines():
        f = line.split()
        if len(f) > 2 and f[2] == "task-clock":
            task = float(f[0].replace(",", ""))
        elif len(f) > 1 and f[1] == "page-faults":
            faults = float(f[0].replace(",", ""))
        elif "seconds time elapsed" in line:
            wall = float(f[0]) * 1e3
    if p.returncode != 0 or None in (task, faults, wall):
        sys.exit(f"failed: {' '.join(argv)}\n{p.stderr}")
    return wall, task, faults


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("binaries", nargs="+")
    args = ap.parse_args()
    if shutil.which("perf") is None:
        sys.exit("perf is needed (Debian: linux-perf)")
    tmp = tempfile.mkdtemp(prefix="fixed-cost-")
    rows = [("/bin/true", "floor", ["/bin/true"])]
    for k, b in enumerate(args.binaries):
        # A copy per binary, so that a binary rebuilt meanwhile cannot change under the runs.
        copy = os.path.join(tmp, f"bin{k}")
        shutil.copy2(b, copy)
        rows += [(b, name, argv) for name, argv in commands(copy, os.path.join(tmp, f"out{k}"))]
    samples = {i: ([], [], []) for i in range(len(rows))}
    for _ in range(args.runs):
        for i, (_, _, argv) in enumerate(rows):
            for sample, value in zip(samples[i], perf_stat(argv)):
                sample.append(value)
    print(f"| binary | command | wall (median of {args.runs}) | task-clock | page faults |")
    print("| --- | --- | --- | --- | --- |")
    for i, (b, name, _) in enumerate(rows):
        w, t, f = (statistics.median(s) for s in samples[i])
        print(f"| {b} | {name} | {w:.2f} ms | {t:.2f} ms | {f:.0f} |")
    # Each command over the same binary's `--version` (issue 21's ratios), medians of the
    # per-repeat ratios (interleaved: the machine's drift cancels).
    print()
    print("| binary | command | wall over `--version` (median of per-repeat ratios) |")
    print("| --- | --- | --- |")
    for i, (b, name, _) in enumerate(rows):
        base = next((j for j, r in enumerate(rows) if r[0] == b and r[1] == "--version"), None)
        if base is None or name == "--version":
            continue
        ratios = [a / v for a, v in zip(samples[i][0], samples[base][0])]
        print(f"| {b} | {name} | {statistics.median(ratios):.2f}× |")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
