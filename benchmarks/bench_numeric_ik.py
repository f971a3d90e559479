"""Arms without a closed form: the compiled numeric IK against the NumPy one and against an
ortho-parallel (OPW) arm of similar reach, in the same run.

Run ``python benchmarks/bench_numeric_ik.py`` (``--repeats N``, default 5; ``--baseline-repeats
M``, default 1, for the slow NumPy route). Each arm runs the paper-small study (the 48-point
zigzag of ``stiffmap study --print-default``, 45 positions × 6 angles = 270 placements, tool
down, index ``"paper"``) with the positions scaled by the arm's reach over the Nachi's, timed
in this process (medians, after one call that compiles or loads the kernels):

* **after**: :func:`stiffmap.engine.evaluate.evaluate_placements`, the route a study takes
  (the compiled numeric IK for the CRX-10iA/L; the polished closed form for the near-ideal
  M1013 and Gen3), and the compiled numeric IK forced on every arm (``_placements_numeric``);
* **before**: the NumPy numeric IK along the path, each point warm-started from the previous
  one (``reference.ik.ik_path``'s route for an arm without the closed form; on ``main`` the
  engine took it), with the reference's stiffness;
* the OPW arm of similar reach, ``evaluate_placements`` (compiled closed form).

With ``--main SRC`` (the ``src`` folder of another checkout, e.g. ``/work/main/src``) the
CRX-10iA/L's study also runs on that code in a child process, ``evaluate_placements`` after a
warm-up call (median of ``--baseline-repeats``): the engine as it was.

Arms: the Fanuc CRX-10iA/L (vendor xacro; wrist axes 150 mm apart) against the ABB IRB 2400
preset, the Doosan M1013 as shipped (1.571-rad twists) against its exact-angle copy, and the
Kinova Gen3 6-DOF as shipped against the KUKA KR 6 R900 sixx (vendor xacro). For the M1013 the
script also compares the numeric route's ranking with the exact copy's (top-10 values).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from stiffmap.engine import evaluate as ev
from stiffmap.model.robot import Robot
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import TOOL_DOWN, place_points, tcp_poses
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference.ik import ik_numeric
from stiffmap.reference.pipeline import PlacementResult, fold_along_path, values_at_joints
from stiffmap.status import Status

VENDOR = Path(__file__).parents[1] / "tests/data/vendor"
K = [1.0e3] * 6  # N·mm/rad: the same for every arm (the timings do not depend on it)


def vendor(top: str, **args: str) -> Robot:
    return robot_from_urdf(VENDOR / top, xacro_args=args, packages=[VENDOR], stiffness=K)


def exact_copy(robot: Robot) -> Robot:
    """A near-ideal arm's ideal rows as a robot of their own (the closed form, exact)."""
    keys = ("name", "theta_offset", "tool", "joint_limits", "joint_stiffness", "controller_sign",
            "controller_offset", "home", "base")  # fmt: skip
    g = robot.ideal
    return Robot(d=g.d, a=g.a, alpha=g.alpha, **{k: getattr(robot, k) for k in keys})


def small_study(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper-small study's path, positions (scaled by reach) and angles."""
    scale = robot.reach / Robot.preset("nachi-sc300f-02").reach
    path = zigzag(length=100.0, width=100.0, height=30.0, layer=10.0, track_width=20.0, overlap=0.3)
    x, y, z = np.arange(-400.0, 401.0, 200.0), [1300.0, 1500.0, 1700.0], [900.0, 1100.0, 1300.0]
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    pos = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1) * scale
    return np.array(path.turning_points), pos, np.radians(np.arange(0.0, 360.0, 60.0))


def numeric(robot: Robot, pts: np.ndarray, pos: np.ndarray, ang: np.ndarray) -> PlacementResult:
    """The compiled numeric IK's route, whatever the arm's geometry."""
    opts = ev.kernel_options("paper", None, rotation=TOOL_DOWN)
    return ev._placements_numeric(robot, pts, pos, ang, opts, False, None, "sum", False)


def numpy_numeric(
    robot: Robot, pts: np.ndarray, pos: np.ndarray, ang: np.ndarray
) -> PlacementResult:
    """The NumPy numeric IK's route (``reference.ik.ik_path``'s for an arm without the closed
    form: each point from the previous point's solution), whatever the arm's geometry, then the
    reference's stiffness and fold."""
    T = tcp_poses(place_points(pts, pos[:, None, :], ang[None, :]), TOOL_DOWN)  # (P, A, N, 4, 4)
    q = np.empty((*T.shape[:-2], 6))
    st = np.empty(T.shape[:-2], dtype=np.int8)
    prev = np.broadcast_to(robot.home, (*T.shape[:2], 6))
    for i in range(T.shape[2]):
        res = ik_numeric(robot, T[:, :, i], q0=prev)
        q[:, :, i], st[:, :, i] = res.q, res.status
        prev = np.where((res.status <= Status.SINGULAR)[..., None], res.q, prev)
    values, status = values_at_joints(robot, q, st, "paper", None, False)
    return fold_along_path(values, status, "sum", True)


#: The child's program: the CRX-10iA/L study on another checkout's ``evaluate_placements``.
CHILD = """
import statistics, sys, time
import numpy as np
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.model.urdf import robot_from_urdf
robot = robot_from_urdf(sys.argv[1], packages=[sys.argv[2]], stiffness=[1e3] * 6)
pts, pos, ang = (np.load(sys.argv[3])[k] for k in ("pts", "pos", "ang"))
evaluate_placements(robot, pts, pos[:1], ang[:1], branch=None)
times = []
for _ in range(int(sys.argv[4])):
    start = time.perf_counter()
    res = evaluate_placements(robot, pts, pos, ang, branch=None)
    times.append(time.perf_counter() - start)
print(statistics.median(times), int((res.status == 0).sum()))
"""


def on_checkout(src: str, study: tuple[np.ndarray, ...], repeats: int) -> tuple[float, int]:
    """Median time, s, of the CRX-10iA/L study on the checkout ``src``, and its placements OK."""
    with tempfile.TemporaryDirectory() as folder:
        arrays = Path(folder) / "study.npz"
        np.savez(arrays, pts=study[0], pos=study[1], ang=study[2])
        top = VENDOR / "fanuc_crx10ia_support/urdf/crx10ial.xacro"
        argv = [sys.executable, "-c", CHILD, str(top), str(VENDOR), str(arrays), str(repeats)]
        out = subprocess.run(argv, check=True, capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": src}).stdout  # fmt: skip
    seconds, ok = out.split()
    return float(seconds), int(ok)


def timed(run: Callable[[], PlacementResult], repeats: int) -> tuple[float, PlacementResult]:
    """Median wall time, s, of ``repeats`` calls, and the last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        res = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), res


def summary(res: PlacementResult) -> str:
    """Placements solved at every point, and the failed ones' worst statuses."""
    st = res.status.ravel()
    parts = [f"{(st == Status.OK).sum()} OK"]
    parts += [f"{(st == s).sum()} {s.label}" for s in Status if s != Status.OK and (st == s).any()]
    return ", ".join(parts)


def top10(a: PlacementResult, b: PlacementResult) -> str:
    """How ``b``'s ranking compares with ``a``'s: top-10 values, relative, and the order."""
    x, y = a.value.ravel(), b.value.ravel()
    order_x = np.argsort(-np.where(np.isfinite(x), x, -np.inf), kind="stable")
    order_y = np.argsort(-np.where(np.isfinite(y), y, -np.inf), kind="stable")
    top = order_x[:10]
    rel = float(np.max(np.abs(y[top] / x[top] - 1.0)))
    return f"top-10 values within {rel:.2e} relative, same top-10 order: " + str(
        bool(np.array_equal(top, order_y[:10]))
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--baseline-repeats", type=int, default=1)
    parser.add_argument("--main", metavar="SRC", help="also time this checkout's src (CRX)")
    args = parser.parse_args()
    m1013 = vendor("dsr_description2/xacro/m1013.urdf.xacro")
    arms = (
        ("Fanuc CRX-10iA/L", vendor("fanuc_crx10ia_support/urdf/crx10ial.xacro"),
         "ABB IRB 2400", Robot.preset("abb-irb2400")),
        ("Doosan M1013 as shipped", m1013, "its exact-angle copy", exact_copy(m1013)),
        ("Kinova Gen3 6-DOF", vendor("kortex_description/robots/gen3.xacro", dof="6"),
         "KUKA KR 6 R900 sixx", vendor("kuka_kr6_support/urdf/kr6r900sixx.xacro")),
    )  # fmt: skip
    print(f"paper-small study (270 placements x 48 points), medians of {args.repeats} "
          f"(NumPy: {args.baseline_repeats})")  # fmt: skip
    print("| arm | route | s | vs OPW arm | placements |")
    print("|---|---|---|---|---|")
    for name, robot, opw_name, opw in arms:
        pts, pos, ang = small_study(robot)
        opw_pts, opw_pos, _ = small_study(opw) if opw.name != robot.name else (pts, pos, ang)
        assert opw.closed_form and opw.ideal is None
        ev.evaluate_placements(opw, opw_pts, opw_pos[:1], ang[:1], branch=None)  # compile
        ev.evaluate_placements(robot, pts, pos[:1], ang[:1], branch=None)
        numeric(robot, pts, pos[:1], ang[:1])
        t_opw, r_opw = timed(
            partial(ev.evaluate_placements, opw, opw_pts, opw_pos, ang, branch=None), args.repeats
        )
        t_num, r_num = timed(partial(numeric, robot, pts, pos, ang), args.repeats)
        rows = [(f"{opw_name} (OPW, compiled)", t_opw, r_opw)]
        notes: list[str] = []
        if robot.closed_form:
            route = "polished closed form" if robot.ideal is not None else "closed form"
            t, r = timed(
                partial(ev.evaluate_placements, robot, pts, pos, ang, branch=None), args.repeats
            )
            rows.append((f"{name}, {route} (its study's route)", t, r))
            if opw.name == robot.name:  # the M1013 and its exact copy: same study
                notes.append(f"  {route} vs the exact copy: {top10(r_opw, r)}")
        rows.append((f"{name}, numeric IK compiled" + ("" if robot.closed_form else
                     " (its study's route)"), t_num, r_num))  # fmt: skip
        t_ref, r_ref = timed(
            partial(numpy_numeric, robot, pts, pos, ang),
            args.baseline_repeats,
        )
        rows.append((f"{name}, numeric IK NumPy (before)", t_ref, r_ref))
        for label, t, r in rows:
            print(f"| {label} | {t:.4g} | {t / t_opw:.1f}x | {summary(r)} |")
        if args.main and not robot.closed_form:
            t_main, ok = on_checkout(args.main, (pts, pos, ang), args.baseline_repeats)
            print(f"| {name}, `evaluate_placements` of {args.main} (before) | {t_main:.4g} | "
                  f"{t_main / t_opw:.1f}x | {ok} OK |")  # fmt: skip
        for note in notes:
            print(note)
        same = np.array_equal(r_num.status, r_ref.status)
        print(f"  compiled vs NumPy numeric: same statuses {same}; {top10(r_ref, r_num)}")
        if opw.name == robot.name:  # the M1013 and its exact copy: same study
            print(f"  numeric route vs the exact copy: {top10(r_opw, r_num)}")


if __name__ == "__main__":
    main()
