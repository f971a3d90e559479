"""Wall time of a dense placement study in-process and on a 1- and a 2-worker Dask LocalCluster.

The study: 100,000 positions on a grid x −400…400, y 1300…1700, z 900…1300 mm (50 × 50 × 40),
2 angles (0°, 60°), i.e. 200,000 placements of the paper's small zigzag (48 turning points),
9.6 million pose evaluations, with the paper's index summed along the path.

- in-process: :func:`stiffmap.engine.evaluate.evaluate_placements`, the compiled kernel,
  parallel over
  placements on every core (Numba);
- N workers: :func:`stiffmap.distributed.evaluate_placements_distributed` on
  ``connect(workers=N)`` (N worker processes, 1 thread each, Numba on 1 thread per task).

Each is run once untimed (compilation or cache load, start of the workers), then ``--repeats``
times; the median is reported, and every run is checked identical to the in-process result.

Run: ``.venv/bin/python benchmarks/bench_cluster.py`` (about two minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba
import numpy as np

import stiffmap
from stiffmap.distributed import FIELDS, connect, evaluate_placements_distributed
from stiffmap.engine.evaluate import evaluate_placements


def dense_inputs(nx: int, ny: int, nz: int, n_angles: int) -> dict:
    axes = np.linspace(-400, 400, nx), np.linspace(1300, 1700, ny), np.linspace(900, 1300, nz)
    positions = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return dict(
        robot=stiffmap.Robot.preset("nachi-sc300f-02"),
        points=stiffmap.zigzag(100, 100, 30, 10, 20, 0.3).turning_points,
        positions=positions,
        angles=np.radians(np.arange(n_angles) * 60.0),
    )


def timed(run, repeats: int) -> tuple[float, list[float], dict]:
    run()  # warm-up: compilation / cache load, workers importing stiffmap
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--grid", type=int, nargs=3, default=(50, 50, 40), metavar=("NX", "NY", "NZ")
    )
    parser.add_argument("--angles", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=(1, 2))
    args = parser.parse_args()

    inputs = dense_inputs(*args.grid, args.angles)
    n_pos, n_ang, n_pts = len(inputs["positions"]), len(inputs["angles"]), len(inputs["points"])
    print(
        f"dense study: {n_pos:,} positions × {n_ang} angles = {n_pos * n_ang:,} placements × "
        f"{n_pts} turning points = {n_pos * n_ang * n_pts:,} pose evaluations"
    )
    print(
        f"machine: nproc {os.cpu_count()}, Numba threads in-process {numba.get_num_threads()}, "
        f"load average at start {os.getloadavg()[0]:.2f}; medians of {args.repeats}"
    )

    def local() -> dict:
        res = evaluate_placements(**inputs, index="paper", aggregate="sum")
        return {name: getattr(res, name) for name in FIELDS}

    rows = []
    base, times, reference = timed(local, args.repeats)
    rows.append(("in-process (Numba, all cores)", base, times))
    for n in args.workers:
        with connect(workers=n) as client:

            def remote(client=client) -> dict:
                return evaluate_placements_distributed(
                    client, **inputs, index="paper", aggregate="sum"
                )

            median, times, out = timed(remote, args.repeats)
        for name in FIELDS:
            assert np.array_equal(out[name], reference[name], equal_nan=True), name
        rows.append((f"LocalCluster, {n} worker{'s' * (n > 1)} × 1 thread", median, times))

    one = next((m for label, m, _ in rows if label.startswith("LocalCluster, 1 ")), None)
    print("\n| run | median s | runs s | vs in-process | vs 1 worker |\n|---|---:|---|---:|---:|")
    for label, median, times in rows:
        runs = ", ".join(f"{t:.2f}" for t in times)
        vs_one = f"{one / median:.2f}×" if one and label.startswith("LocalCluster") else ""
        print(f"| {label} | {median:.2f} | {runs} | {base / median:.2f}× | {vs_one} |")
    print("\nevery cluster run is identical to the in-process result")


if __name__ == "__main__":
    main()
