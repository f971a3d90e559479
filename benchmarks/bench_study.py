"""Whole studies, timed phase by phase, beside a baseline checkout of the project.

Run ``python benchmarks/bench_study.py --baseline /path/to/old/src`` (a checkout's ``src``
folder; without it the baseline columns are skipped). It prints, in one run:

* the cold first run: ``stiffmap study`` of the built-in study in a fresh process with an empty
  ``NUMBA_CACHE_DIR``, this code and the baseline interleaved, ``--repeats`` times, medians;
* ``optimise`` of the built-in study (warm cache, in a fresh process): this code with each
  method (``local``, the default, and ``differential_evolution``) and the baseline
  interleaved, medians, with the improvement over the grid of each case;
* whole studies of this code split into reading, evaluation, optimisation, figures and report
  (tables and JSON are counted with the report): the built-in study, and a sliced part of
  about 10⁵ turning points (a zigzag infill written as G1 lines) over 270 placements, both
  with ``optimise`` (the sliced part with each method; ``--sliced-maxiter`` generations of
  differential evolution);
* the share of CPU time the hypervisor took during each measurement (``/proc/stat``).

Each measurement runs in a child process (``--child``) so that both code bases are timed the
same way; the children import only the public names both share.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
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


def child(kind: str, study_file: str | None, out: str, method: str | None) -> dict[str, float]:
    """One whole study in this process, phase by phase (seconds); ``kind`` is ``"study"``
    or ``"optimise"``, ``method`` the optimiser's (``None``: the study's)."""
    from stiffmap.optimise import optimise_study
    from stiffmap.report import output_folder, write_outputs
    from stiffmap.study import load_study, paper_study, run_study

    times: dict[str, float] = {}
    t = time.perf_counter()
    study = load_study(study_file) if study_file else paper_study()
    if method is not None:
        study = replace(study, optimiser=replace(study.optimiser, method=method))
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


def cold_cli(src: Path, out: Path, cache: Path) -> tuple[float, float, float]:
    """Wall time of ``stiffmap study`` with an empty ``cache``, the steal share and the
    process's CPU time (user + system; stolen time and waiting for a core do not count)."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache), TQDM_DISABLE="1")
    # Each code's console script: ``cli.command`` here, ``sys.exit(cli.main())`` in 8bfc65c.
    code = (
        "import sys; from stiffmap import cli; sys.argv[0] = 'stiffmap'; "
        "cli.command() if hasattr(cli, 'command') else sys.exit(cli.main())"
    )
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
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
    wall, steal = time.perf_counter() - t, steal_share(start)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return wall, steal, cpu


def med(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} s"


def cold_runs(trees: dict[str, Path], work: Path, repeats: int) -> None:
    """The first ``stiffmap study`` with an empty Numba cache, the trees interleaved."""
    cold: dict[str, list[tuple[float, float, float]]] = {k: [] for k in trees}
    for r in range(repeats):
        for name, src in trees.items():
            out = work / f"out-{name}-{r}"  # each code its own folder (8bfc65c wrote no manifest)
            cold[name].append(cold_cli(src, out, work / f"cold-{name}-{r}"))
    print("\nfirst `stiffmap study`, empty Numba cache (wall s, CPU s; steal):")
    for name, runs in cold.items():
        walls = [round(r[0], 2) for r in runs]
        cpus = [round(r[2], 2) for r in runs]
        steal = ", ".join(f"{r[1]:.0%}" for r in runs)
        print(f"  {name:9s} wall median {med(walls)} {walls}; CPU median {med(cpus)} {cpus}; "
              f"steal {steal}")  # fmt: skip
    if "baseline" in cold:
        for k, what in ((0, "wall"), (2, "CPU")):
            this, base = (statistics.median(r[k] for r in cold[t]) for t in ("this", "baseline"))
            print(f"  this / baseline, {what}: {this / base:.2f}")


def optimise_runs(
    trees: dict[str, Path], work: Path, caches: dict[str, Path], repeats: int
) -> None:
    """``optimise`` of the built-in study, warm, interleaved: this code with each method
    and the baseline."""
    variants = {"this": ("this", "local"), "this, DE": ("this", "differential_evolution")}
    if "baseline" in trees:
        variants["baseline"] = ("baseline", None)
    opt: dict[str, list] = {k: [] for k in variants}
    for _ in range(repeats):
        for name, (tree, method) in variants.items():
            args = ["--child", "optimise", "--out", str(work / f"out-{tree}")]  # see cold_runs
            args += ["--method", method] if method else []
            opt[name].append(run(trees[tree], args, caches[tree]))
    print("\noptimise of the built-in study, warm cache (optimisation phase; steal):")
    for name, runs in opt.items():
        secs = [round(r[0]["optimisation"], 2) for r in runs]
        gains = {
            k: round(v, 6) for k, v in runs[0][0].items() if k.startswith(("gain", "evaluations"))
        }
        steal = ", ".join(f"{r[2]:.0%}" for r in runs)
        print(f"  {name:9s} median {med(secs)}  runs {secs}  steal {steal}  {gains}")
    if "baseline" in opt:
        base = statistics.median(r[0]["optimisation"] for r in opt["baseline"])
        for name in ("this", "this, DE"):
            ratio = statistics.median(r[0]["optimisation"] for r in opt[name]) / base
            print(f"  {name} / baseline: {ratio:.3f}")


def whole_runs(here: Path, work: Path, cache: Path, sliced_maxiter: int) -> None:
    """Whole studies of this code, phase by phase; the sliced part with both methods."""
    moves = write_sliced_part(work / "part.gcode")
    study_file = work / "sliced.toml"
    study_file.write_text(SLICED_STUDY.format(maxiter=sliced_maxiter))
    sliced = ["--study-file", str(study_file)]
    cases = {
        "built-in study, optimise": [],
        "sliced part (G-code), optimise": sliced,
        "sliced part, optimise by DE": [*sliced, "--method", "differential_evolution"],
    }
    phases = ("reading", "evaluation", "optimisation", "figures", "report")
    print(f"\nwhole studies, this code ({moves} G-code lines in the sliced part):")
    print("| study | turning points | " + " | ".join(phases) + " | total | steal |")
    print("|---" * (len(phases) + 4) + "|")
    for label, extra in cases.items():
        args = ["--child", "optimise", "--out", str(work / "out"), *extra]
        res, wall, steal = run(here, args, cache)
        cells = " | ".join(f"{res[p]:.2f} s" for p in phases)
        total = sum(res[p] for p in phases)
        print(f"| {label} | {int(res['n_points'])} | {cells} | {total:.2f} s | {steal:.0%} |")
        extras = ", ".join(
            f"{k} {v:.6g}" for k, v in res.items() if k.startswith(("gain", "evaluations"))
        )
        print(f"  process wall {wall:.2f} s; {extras}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=Path, help="the src folder of the code to compare")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sliced-maxiter", type=int, default=20, help="DE on the sliced part")
    parser.add_argument("--sections", default="cold,optimise,whole", help="of cold,optimise,whole")
    parser.add_argument("--child", choices=["study", "optimise"], help=argparse.SUPPRESS)
    parser.add_argument("--study-file", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    parser.add_argument("--method", help=argparse.SUPPRESS)
    a = parser.parse_args()
    if a.child:
        print(json.dumps(child(a.child, a.study_file, a.out, a.method)))
        return
    here = Path(__file__).resolve().parents[1] / "src"
    trees = {"this": here} | ({"baseline": a.baseline.resolve()} if a.baseline else {})
    sections = a.sections.split(",")
    overall = cpu_ticks()
    print(f"Python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load {os.getloadavg()}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if "cold" in sections:
            cold_runs(trees, work, a.repeats)
        caches = {name: work / f"warm-{name}" for name in trees}
        for name, src in trees.items():
            warm_out = str(work / f"out-{name}")  # each code its own folder: see cold_runs
            run(src, ["--child", "optimise", "--out", warm_out], caches[name])  # warm-up
        if "optimise" in sections:
            optimise_runs(trees, work, caches, a.repeats)
        if "whole" in sections:
            whole_runs(here, work, caches["this"], a.sliced_maxiter)
    print(f"\nthe hypervisor took {steal_share(overall):.0%} of the CPU time over the run")


if __name__ == "__main__":
    main()
