"""Whole studies, timed phase by phase, beside a baseline checkout of the project.

Run ``python benchmarks/bench_study.py --baseline /path/to/old/src`` (a checkout's ``src``
folder; without it the baseline columns are skipped). It prints, in one run:

* the cold first run: ``stiffmap study`` of the built-in study in a fresh process with an empty
  ``NUMBA_CACHE_DIR``, this code and the baseline interleaved, ``--repeats`` times, medians;
* ``optimise`` of the built-in study (warm cache, in a fresh process): this code and the
  baseline interleaved, medians, with the improvement over the grid of each case;
* whole studies of this code split into reading, evaluation, optimisation, figures and report
  (tables and JSON are counted with the report): the built-in study, and a sliced part of
  about 10⁵ turning points (a zigzag infill written as G1 lines) over 270 placements, both
  with ``optimise``;
* the share of CPU time the hypervisor took during each measurement (``/proc/stat``).

Each measurement runs in a child process (``--child``) so that both code bases are timed the
same way; the children import only the public names both share.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

SLICED_SIDE_MM = 150.0
SLICED_PITCH_MM = 0.3
SLICED_LAYERS = 100
SLICED_LAYER_MM = 0.5

SLICED_STUDY = """
[robot]
preset = "nachi-sc300f-02"
branch = "front-up"
[evaluation]
index = "paper"
aggregate = "sum"
[optimise]
maxiter = {maxiter}
[[study]]
name = "sliced"
angles = [0, 60, 120, 180, 240, 300]
[study.path]
kind = "gcode"
file = "part.gcode"
[study.placements]
kind = "grid"
x = [-500.0, 500.0]
y = [1200.0, 1800.0]
z = [800.0, 1400.0]
cube = 200.0
"""


def cpu_ticks() -> tuple[int, int]:
    """(steal, total) CPU ticks since boot, from /proc/stat (steal: taken by the hypervisor)."""
    with open("/proc/stat", encoding="ascii") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    return fields[7] if len(fields) > 7 else 0, sum(fields[:8])


def steal_share(start: tuple[int, int]) -> float:
    """Share of CPU time the hypervisor took since ``start`` (a :func:`cpu_ticks` reading)."""
    steal, total = cpu_ticks()
    return (steal - start[0]) / max(1, total - start[1])


def write_sliced_part(path: Path) -> int:
    """A zigzag infill as G1 lines: ``SLICED_LAYERS`` layers of tracks ``SLICED_PITCH_MM``
    apart over a ``SLICED_SIDE_MM`` square, alternate layers crosswise. Returns the number of
    moves."""
    tracks = int(SLICED_SIDE_MM / SLICED_PITCH_MM)
    lines = ["; zigzag infill written by benchmarks/bench_study.py", "G21 G90", "G0 X0 Y0 Z0"]
    for layer in range(SLICED_LAYERS):
        z = layer * SLICED_LAYER_MM
        lines.append(f"G1 Z{z:.2f} F1200")
        for t in range(tracks):
            across = t * SLICED_PITCH_MM
            ends = (0.0, SLICED_SIDE_MM) if t % 2 == 0 else (SLICED_SIDE_MM, 0.0)
            for along in ends:
                x, y = (along, across) if layer % 2 == 0 else (across, along)
                lines.append(f"G1 X{x:.2f} Y{y:.2f}")
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return len(lines)


def child(kind: str, study_file: str | None, out: str) -> dict[str, float]:
    """One whole study in this process, phase by phase (seconds); ``kind`` is ``"study"``
    or ``"optimise"``."""
    from stiffmap.optimise import optimise_study
    from stiffmap.report import output_folder, write_outputs
    from stiffmap.study import load_study, paper_study, run_study

    times: dict[str, float] = {}
    t = time.perf_counter()
    study = load_study(study_file) if study_file else paper_study()
    times["reading"] = time.perf_counter() - t
    t = time.perf_counter()
    result = run_study(study)
    times["evaluation"] = time.perf_counter() - t
    times["optimisation"] = 0.0
    if kind == "optimise":
        t = time.perf_counter()
        result = replace(result, optima=optimise_study(study, result))
        times["optimisation"] = time.perf_counter() - t
        for opt in result.optima:
            times[f"gain {opt.case}"] = opt.improvement(study.info.larger_is_better)[1]
            times[f"evaluations {opt.case}"] = opt.evaluations
    times["figures"] = times["report"] = 0.0
    last = time.perf_counter()

    def written(path: Path) -> None:
        nonlocal last
        now = time.perf_counter()
        times["figures" if path.suffix == ".png" else "report"] += now - last
        last = now

    with output_folder(Path(out), force=True) as folder:
        write_outputs(result, folder, on_written=written)
    times["n_points"] = float(sum(c.path.n_turning for c in study.cases))
    return times


def run(src: Path, args: list[str], cache: Path) -> tuple[dict[str, float], float, float]:
    """A child process on the code in ``src``: its JSON, its wall time and the steal share."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    start, t = cpu_ticks(), time.perf_counter()
    proc = subprocess.run(
        [sys.executable, __file__, *args], env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"child {args} on {src} failed:\n{proc.stderr[-3000:]}")
    lines = [x for x in proc.stdout.splitlines() if x.startswith("{")]
    return (json.loads(lines[-1]) if lines else {}), wall, steal_share(start)


def cold_cli(src: Path, out: Path, cache: Path) -> tuple[float, float]:
    """Wall time of ``stiffmap study`` with an empty ``cache``, and the steal share."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache), TQDM_DISABLE="1")
    code = "import sys; from stiffmap.cli import main; sys.exit(main(sys.argv[1:]))"
    start, t = cpu_ticks(), time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", code, "study", "--out", str(out), "--force"],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"stiffmap study on {src} failed:\n{proc.stderr[-3000:]}")
    return time.perf_counter() - t, steal_share(start)


def med(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=Path, help="the src folder of the code to compare")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sliced-maxiter", type=int, default=20)
    parser.add_argument("--child", choices=["study", "optimise"], help=argparse.SUPPRESS)
    parser.add_argument("--study-file", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    a = parser.parse_args()
    if a.child:
        print(json.dumps(child(a.child, a.study_file, a.out)))
        return
    here = Path(__file__).resolve().parents[1] / "src"
    trees = {"this": here} | ({"baseline": a.baseline.resolve()} if a.baseline else {})
    overall = cpu_ticks()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print(f"Python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load {os.getloadavg()}")
        # 1. The cold first run, interleaved.
        cold: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
        for r in range(a.repeats):
            for name, src in trees.items():
                cold[name].append(cold_cli(src, work / "out", work / f"cold-{name}-{r}"))
        print("\nfirst `stiffmap study`, empty Numba cache (wall s; steal):")
        for name, runs in cold.items():
            walls = [w for w, _ in runs]
            steal = ", ".join(f"{s:.0%}" for _, s in runs)
            print(f"  {name:9s} median {med(walls)}  runs {walls}  steal {steal}")
        if a.baseline:
            ratio = statistics.median(w for w, _ in cold["this"]) / statistics.median(
                w for w, _ in cold["baseline"]
            )
            print(f"  this / baseline: {ratio:.2f}")
        # 2. optimise of the built-in study, warm, interleaved.
        caches = {name: work / f"warm-{name}" for name in trees}
        for name, src in trees.items():
            run(src, ["--child", "study", "--out", str(work / "out")], caches[name])  # warm-up
        opt: dict[str, list] = {k: [] for k in trees}
        for _ in range(a.repeats):
            for name, src in trees.items():
                args = ["--child", "optimise", "--out", str(work / "out")]
                opt[name].append(run(src, args, caches[name]))
        print("\noptimise of the built-in study, warm cache (optimisation phase; steal):")
        for name, runs in opt.items():
            secs = [r[0]["optimisation"] for r in runs]
            gains = {k: v for k, v in runs[0][0].items() if k.startswith(("gain", "evaluations"))}
            steal = ", ".join(f"{r[2]:.0%}" for r in runs)
            print(f"  {name:9s} median {med(secs)}  runs {[round(s, 2) for s in secs]}  "
                  f"steal {steal}  {gains}")  # fmt: skip
        if a.baseline:
            ratio = statistics.median(
                r[0]["optimisation"] for r in opt["this"]
            ) / statistics.median(r[0]["optimisation"] for r in opt["baseline"])
            print(f"  this / baseline: {ratio:.2f}")
        # 3. Whole studies of this code, phase by phase.
        (work / "part.gcode").write_text("")
        moves = write_sliced_part(work / "part.gcode")
        study_file = work / "sliced.toml"
        study_file.write_text(SLICED_STUDY.format(maxiter=a.sliced_maxiter))
        cases = {
            "built-in study, optimise": [],
            "sliced part (G-code), optimise": ["--study-file", str(study_file)],
        }
        phases = ("reading", "evaluation", "optimisation", "figures", "report")
        print(f"\nwhole studies, this code ({moves} G-code lines in the sliced part):")
        print("| study | turning points | " + " | ".join(phases) + " | total | steal |")
        print("|---" * (len(phases) + 4) + "|")
        for label, extra in cases.items():
            args = ["--child", "optimise", "--out", str(work / "out"), *extra]
            res, wall, steal = run(here, args, caches["this"])
            cells = " | ".join(f"{res[p]:.2f} s" for p in phases)
            total = sum(res[p] for p in phases)
            print(f"| {label} | {int(res['n_points'])} | {cells} | {total:.2f} s | {steal:.0%} |")
            print(f"  process wall {wall:.2f} s; " + ", ".join(
                f"{k} {v:.4g}" for k, v in res.items() if k.startswith(("gain", "evaluations"))
            ))  # fmt: skip
    print(f"\nthe hypervisor took {steal_share(overall):.0%} of the CPU time over the run")


if __name__ == "__main__":
    main()
