"""A near-ideal arm's study against its exact-angle copy: time and ranking.

Run ``python benchmarks/bench_near_ideal.py`` (``--repeats N``, default 3). The built-in paper
study (``stiffmap study --print-default``: two zigzag paths, 270 and 48 placements) runs with
two robot files written here: the Nachi SC300F-02 preset as it is, and the same arm with every
±90° twist written as ±1.571 rad, as Doosan writes it (89.9883°, 2e-4 rad off). The second is
solved by the ideal arm's closed form, polished by Newton's method on its true rows. Each study
runs ``--repeats`` times as a console-script process after one warm-up run of each (Numba's
cache filled); the script prints the median wall times, their ratio, and how the rankings of
``results.csv`` compare (the top ten placements' values, relative difference).

Then the Doosan M1013 as its vendor ships it (``tests/data/vendor/dsr_description2``, twists
1.571 rad, axes 5 and 6 meeting 0.025 mm off the wrist centre) against its exact-angle copy (the
ideal arm's rows): the paper-small study (48-point zigzag, 45 positions × 6 angles) with the
positions scaled by the arm's reach over the Nachi's, :func:`evaluate_placements` timed in this
process (median of ``--repeats`` after a compile), and the two rankings compared.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from stiffmap.cli import main as cli_main
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.toolpath import zigzag

M1013 = Path(__file__).parents[1] / "tests/data/vendor/dsr_description2/urdf/m1013.white.urdf"


def rounded(robot: Robot, quarter: float = 1.571) -> Robot:
    """``robot`` with every ±90° twist written as ±``quarter`` rad."""
    alpha = np.where(np.isclose(np.abs(robot.alpha), np.pi / 2), np.sign(robot.alpha) * quarter,
                     robot.alpha)  # fmt: skip
    keys = ("name", "d", "a", "theta_offset", "tool", "joint_limits", "joint_stiffness",
            "controller_sign", "controller_offset", "home", "base", "description", "source",
            "notes", "stiffness_source")  # fmt: skip
    return Robot(alpha=alpha, **{k: getattr(robot, k) for k in keys})


def study_file(folder: Path, robot_file: str) -> Path:
    """The built-in study with ``[robot] file = robot_file``."""
    out = folder / "default.toml"
    if not out.exists():
        with open(out, "w", encoding="utf-8") as fh:
            sys.stdout, saved = fh, sys.stdout
            try:
                cli_main(["study", "--print-default"])
            finally:
                sys.stdout = saved
    text = out.read_text(encoding="utf-8")
    text = text.replace('preset = "nachi-sc300f-02"', f'file = "{robot_file}"', 1)
    path = folder / f"study-{robot_file}"
    path.write_text(text, encoding="utf-8")
    return path


def run(study: Path, out: Path) -> float:
    """Wall time, s, of ``stiffmap study STUDY --out OUT --force``."""
    start = time.perf_counter()
    subprocess.run(
        ["stiffmap", "study", str(study), "--out", str(out), "--force"],
        check=True,
        stdout=subprocess.DEVNULL,
        env=os.environ,
    )
    return time.perf_counter() - start


def ranking(path: Path) -> dict[str, list[tuple[str, float]]]:
    """Per study: ``(placement, value)`` in rank order, from results.csv."""
    rows = list(csv.DictReader(path.open(encoding="utf-8")))
    by: dict[str, list[tuple[int, str, float]]] = {}
    for r in rows:
        if r.get("rank", "") in ("", "nan"):
            continue
        key = f"{r['position']}@{r['angle_deg']}"
        by.setdefault(r["study"], []).append((int(r["rank"]), key, float(r["value"])))
    return {s: [(k, v) for _, k, v in sorted(x)] for s, x in by.items()}


def small_study(scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper-small study's path, positions (scaled) and angles."""
    path = zigzag(length=100.0, width=100.0, height=30.0, layer=10.0, track_width=20.0, overlap=0.3)
    x, y, z = np.arange(-400.0, 401.0, 200.0), [1300.0, 1500.0, 1700.0], [900.0, 1100.0, 1300.0]
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    pos = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1) * scale
    return np.array(path.turning_points), pos, np.radians(np.arange(0.0, 360.0, 60.0))


def m1013(repeats: int) -> None:
    """The M1013 as shipped against its exact-angle copy (see the module docstring)."""
    shipped = robot_from_urdf(M1013, stiffness=[1e3] * 6)
    assert shipped.ideal is not None
    keys = ("name", "theta_offset", "tool", "joint_limits", "joint_stiffness", "controller_sign",
            "controller_offset", "home", "base")  # fmt: skip
    g = shipped.ideal
    exact = Robot(d=g.d, a=g.a, alpha=g.alpha, **{k: getattr(shipped, k) for k in keys})
    assert exact.ideal is None and exact.opw is not None
    pts, pos, ang = small_study(shipped.reach / Robot.preset("nachi-sc300f-02").reach)
    med, res = {}, {}
    for label, robot in (("exact", exact), ("shipped", shipped)):
        evaluate_placements(robot, pts, pos[:1], ang[:1])  # compile
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            res[label] = evaluate_placements(robot, pts, pos, ang)
            times.append(time.perf_counter() - start)
        med[label] = statistics.median(times)
    ratio = med["shipped"] / med["exact"]
    print(f"M1013 paper-small, median of {repeats} (s): exact angles {med['exact']:.4f}, "
          f"as shipped {med['shipped']:.4f}, ratio {ratio:.2f}")  # fmt: skip
    a, b = res["exact"].value.ravel(), res["shipped"].value.ravel()
    solved = np.isfinite(a) & np.isfinite(b)
    print(f"  placements with every point OK: exact {np.isfinite(a).sum()}, "
          f"shipped {np.isfinite(b).sum()} of {a.size}")  # fmt: skip
    order_a = np.argsort(-np.where(np.isfinite(a), a, -np.inf), kind="stable")
    order_b = np.argsort(-np.where(np.isfinite(b), b, -np.inf), kind="stable")
    top = order_a[:10]
    print(f"  top-10 values within {np.max(np.abs(b[top] / a[top] - 1.0)):.2e} relative, "
          f"same top-10 order: {bool(np.array_equal(top, order_b[:10]))}, ranks agreeing: "
          f"{100 * np.mean((order_a == order_b)[: solved.sum()]):.1f} %")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    m1013(max(args.repeats, 5))
    folder = Path(tempfile.mkdtemp(prefix="bench-near-ideal-"))
    exact = Robot.preset("nachi-sc300f-02")
    exact.to_file(folder / "exact.toml")
    near = rounded(exact)
    near.to_file(folder / "near.toml")
    assert Robot.from_file(folder / "near.toml").ideal is not None
    assert Robot.from_file(folder / "exact.toml").ideal is None
    times = {}
    for name in ("exact", "near"):
        study = study_file(folder, f"{name}.toml")
        run(study, folder / f"out-{name}")  # warm-up: compile or load the cache
        times[name] = [run(study, folder / f"out-{name}") for _ in range(args.repeats)]
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"built-in study, median of {args.repeats} (s): exact {med['exact']:.2f}, "
          f"1.571 rad {med['near']:.2f}, ratio {med['near'] / med['exact']:.2f}")  # fmt: skip
    got = ranking(folder / "out-near" / "results.csv")
    want = ranking(folder / "out-exact" / "results.csv")
    for study, rows in want.items():
        top = rows[:10]
        other = dict(got[study])
        rel = max(abs(other[k] / v - 1.0) for k, v in top)
        same = [k for k, _ in top] == [k for k, _ in got[study][:10]]
        agree = np.mean([a[0] == b[0] for a, b in zip(rows, got[study], strict=False)])
        print(f"{study}: top-10 values within {rel:.2e} relative, same top-10 order: {same}, "
              f"ranks agreeing: {100 * agree:.1f} %")  # fmt: skip


if __name__ == "__main__":
    main()
