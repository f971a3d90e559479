"""Throughput of the compiled pipeline pose → IK → J → K → index, with its baselines.

Run ``python benchmarks/bench_pipeline.py`` (``--quick`` skips the slow parts: the reference
at 10⁵ poses, the cold-cache compile, the 10⁸-pose memory run). It prints, in one run:

* forward kinematics, Jacobians and closed-form IK of 10⁶ poses, compiled and NumPy;
* poses per second of :func:`stiffmap.evaluate.evaluate_poses` (index ``"paper"``) for
  N = 10³ … 10⁶ random reachable poses of the Nachi SC300F-02, beside the NumPy reference
  and per-pose Python loops with roboticstoolbox-python and pinocchio (when installed; on a
  sample, extrapolated), as medians of several repeats;
* the first-call compile time, in a subprocess with an empty ``NUMBA_CACHE_DIR``;
* the dense study: :func:`~stiffmap.evaluate.evaluate_placements` of the paper's 48-point
  zigzag at 10⁶ positions, its time and peak RSS, and the peak RSS at ~10⁸ poses;
* whether each target is met.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

import numba
import numpy as np

from stiffmap import stiffness
from stiffmap.evaluate import (
    evaluate_placements,
    evaluate_poses,
    evaluate_poses_reference,
    fk_compiled,
    ik_compiled,
    jacobian_compiled,
)
from stiffmap.ik import ik
from stiffmap.kinematics import fk, jacobian
from stiffmap.robot import Robot

ROBOT = "nachi-sc300f-02"
BRANCH = "front-up"
SIZES = (10**3, 10**4, 10**5, 10**6)
REFERENCE_MAX = 10**5
BASELINE_SAMPLE = 2000
TARGET_RATE = 3e6
TARGET_SPEEDUP = 10.0
TARGET_DENSE_S = 20.0
TARGET_RSS_GB = 2.0


def median_time(func: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``repeats`` calls, s (one untimed call first)."""
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def reachable_configurations(robot: Robot, n: int, seed: int) -> np.ndarray:
    """``(n, 6)`` joint vectors within limits on the benchmark branch, away from
    singularities (condition number of the reach-scaled Jacobian below 1e3)."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.joint_limits[:, 0] + 0.05, robot.joint_limits[:, 1] - 0.05
    kept: list[np.ndarray] = []
    count = 0
    while count < n:
        q = rng.uniform(lo, hi, size=(200_000, 6))
        res = ik_compiled(robot, fk_compiled(robot, q), branch=BRANCH, q_prev=q)
        same = (res.status == 0) & (np.max(np.abs(res.q - q), axis=-1) < 1e-9)
        q = q[same]
        cond = stiffness.condition_number(jacobian_compiled(robot, q), robot.reach)
        q = q[cond < 1e3]
        kept.append(q)
        count += len(q)
    return np.concatenate(kept)[:n]


def paper_zigzag() -> np.ndarray:
    """The paper's 100 × 100 × 30 mm zigzag as 48 turning points: passes along x at
    y = 0, 14, …, 98, layers z = 0, 10, 20, both ends of each pass, serpentine; origin at the
    footprint's centre."""
    pts = []
    k = 0
    for z in (0.0, 10.0, 20.0):
        for y in np.arange(0.0, 99.0, 14.0):
            ends = (0.0, 100.0) if k % 2 == 0 else (100.0, 0.0)
            pts += [(x - 50.0, y - 50.0, z) for x in ends]
            k += 1
    return np.array(pts)


def dense_positions(n_side: int) -> np.ndarray:
    """``n_side³`` positions over x −400…400, y 1300…1700, z 900…1300 mm."""
    x = np.linspace(-400.0, 400.0, n_side)
    y = np.linspace(1300.0, 1700.0, n_side)
    z = np.linspace(900.0, 1300.0, n_side)
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    return np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1)


# ---------------------------------------------------------------------- baselines
def rtb_loop(robot: Robot, T: np.ndarray) -> tuple[float, float, float]:
    """Per-pose roboticstoolbox loop: ik_LM, jacob0, inv → E. Returns (s, success, |ΔJ|)."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    # Metres for the solver's conditioning; J's translational rows are scaled back to mm.
    links = [
        rtb.RevoluteDH(
            d=robot.d[i] / 1e3,
            a=robot.a[i] / 1e3,
            alpha=robot.alpha[i],
            offset=robot.theta_offset[i],
            qlim=robot.joint_limits[i],
        )
        for i in range(6)
    ]
    tool = robot.tool.copy()
    tool[:3, 3] /= 1e3
    model = rtb.DHRobot(links, tool=SE3(tool, check=False), name=robot.name)
    kq = np.diag(robot.joint_stiffness)
    to_mm = np.array([1e3] * 3 + [1.0] * 3)[:, None]
    Tm = T.copy()
    Tm[:, :3, 3] /= 1e3
    home = robot.home.copy()  # the compiled solver wants a writable array
    ok = 0
    worst = 0.0
    start = time.perf_counter()
    for i in range(len(T)):
        sol = model.ik_LM(Tm[i], q0=home, tol=1e-20, ilimit=100, slimit=10)
        ok += bool(sol.success)
        J = model.jacob0(sol.q) * to_mm
        Jinv = np.linalg.inv(J)
        K = Jinv.T @ kq @ Jinv
        _ = np.trace(K) + np.abs(K).sum() - np.abs(np.diag(K)).sum()
    seconds = time.perf_counter() - start
    q_true = ik_compiled(robot, T[:50], branch=BRANCH).q
    for i in range(50):
        worst = max(
            worst, float(np.abs(model.jacob0(q_true[i]) * to_mm - jacobian(robot, q_true[i])).max())
        )
    return seconds, ok / len(T), worst


def pinocchio_loop(robot: Robot, T: np.ndarray) -> tuple[float, float]:
    """Per-pose pinocchio loop: stiffmap's compiled closed-form IK, computeFrameJacobian
    (LOCAL_WORLD_ALIGNED at the TCP), inv → E. Returns (s, |ΔJ|)."""
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i in range(6):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        placement = dh_se3(pin, robot, i)
    tcp = placement * pin.SE3(robot.tool[:3, :3].copy(), robot.tool[:3, 3].copy())
    frame = model.addFrame(pin.Frame("tcp", parent, 0, tcp, pin.FrameType.OP_FRAME))
    data = model.createData()
    kq = np.diag(robot.joint_stiffness)
    start = time.perf_counter()
    for i in range(len(T)):
        q = ik_compiled(robot, T[i], branch=BRANCH).q + robot.theta_offset
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        Jinv = np.linalg.inv(J)
        K = Jinv.T @ kq @ Jinv
        _ = np.trace(K) + np.abs(K).sum() - np.abs(np.diag(K)).sum()
    seconds = time.perf_counter() - start
    q = ik_compiled(robot, T[:50], branch=BRANCH).q
    worst = 0.0
    for i in range(50):
        J = pin.computeFrameJacobian(
            model, data, q[i] + robot.theta_offset, frame, pin.LOCAL_WORLD_ALIGNED
        )
        worst = max(worst, float(np.abs(J - jacobian(robot, q[i])).max()))
    return seconds, worst


def dh_se3(pin: object, robot: Robot, i: int) -> object:
    """``Tz(d) Tx(a) Rx(α)`` of DH row ``i`` as a pinocchio SE3 (the part after the joint)."""
    ca, sa = np.cos(robot.alpha[i]), np.sin(robot.alpha[i])
    R = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    return pin.SE3(R, np.array([robot.a[i], 0.0, robot.d[i]]))  # type: ignore[attr-defined]


# ---------------------------------------------------------------------- subprocesses
def child_compile() -> dict[str, float]:
    """First calls in a fresh interpreter (the parent sets an empty NUMBA_CACHE_DIR)."""
    start = time.perf_counter()
    robot = Robot.preset(ROBOT)
    # Enough poses for the parallel kernels (small batches run serially, a second kernel).
    q = np.tile(robot.home, (4096, 1))
    T = fk_compiled(robot, q)
    t_fk = time.perf_counter()
    evaluate_poses(robot, T, branch=BRANCH)
    t_eval = time.perf_counter()
    evaluate_placements(robot, paper_zigzag(), T[:100, :3, 3], [0.0])
    t_place = time.perf_counter()
    ik_compiled(robot, T)
    t_ik = time.perf_counter()
    return {
        "import_fk": t_fk - start,
        "evaluate_poses": t_eval - t_fk,
        "evaluate_placements": t_place - t_eval,
        "ik": t_ik - t_place,
        "total": t_ik - start,
    }


def child_dense(n_side: int, n_angles: int) -> dict[str, float]:
    """The dense study in a fresh interpreter: seconds and peak RSS."""
    robot = Robot.preset(ROBOT)
    pts = paper_zigzag()
    positions = dense_positions(n_side)
    angles = np.radians(np.arange(n_angles) * 60.0)
    # Load the compiled (parallel) kernel first: enough work to leave the serial path.
    evaluate_placements(robot, pts, positions[:1000], angles, branch=BRANCH)
    start = time.perf_counter()
    res = evaluate_placements(robot, pts, positions, angles, branch=BRANCH)
    seconds = time.perf_counter() - start
    return {
        "seconds": seconds,
        "evaluations": float(len(positions) * n_angles * len(pts)),
        "rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
        "ok_fraction": float(np.mean(res.status == 0)),
    }


def run_child(args: list[str], env: dict[str, str] | None = None) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, *args], check=True, capture_output=True, text=True, env=env
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------- main
def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def cpu_model() -> str:
    with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the slow measurements")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        if args.child[0] == "compile":
            result = child_compile()
        else:
            result = child_dense(int(args.child[1]), int(args.child[2]))
        print(json.dumps(result))
        return

    robot = Robot.preset(ROBOT)
    targets: list[tuple[str, bool, str]] = []
    q = reachable_configurations(robot, max(SIZES), seed=1)
    T = fk_compiled(robot, q)
    n = len(q)
    print(f"machine: {os.cpu_count()} CPUs, {cpu_model()}")
    print(
        f"numba {numba.__version__} ({numba.threading_layer()} threading layer, "
        f"{numba.get_num_threads()} threads), numpy {np.__version__}, "
        f"Python {platform.python_version()}; load average {os.getloadavg()[0]:.2f} at start"
    )

    # --- kinematics at 10⁶
    print(f"\nkinematics of {n:.0e} poses, s (compiled: median of 3; NumPy: 10⁵ poses × 10)")
    rows = [
        ("fk", lambda: fk_compiled(robot, q), lambda: fk(robot, q[:REFERENCE_MAX])),
        (
            "jacobian",
            lambda: jacobian_compiled(robot, q),
            lambda: jacobian(robot, q[:REFERENCE_MAX]),
        ),
        ("ik, 8 branches", lambda: ik_compiled(robot, T), lambda: ik(robot, T[:REFERENCE_MAX])),
        (
            f"ik, {BRANCH}",
            lambda: ik_compiled(robot, T, branch=BRANCH),
            lambda: ik(robot, T[:REFERENCE_MAX], branch=BRANCH),
        ),
    ]
    for name, compiled, reference in rows:
        t_c = median_time(compiled, 3)
        t_r = median_time(reference, 1) * n / REFERENCE_MAX
        print(f"  {name:16s} compiled {t_c:7.3f}   NumPy {t_r:7.2f}   ratio {t_r / t_c:6.1f}")
        targets.append((f"{name} of 10⁶ poses well under 1 s", t_c < 1.0, f"{t_c:.3f} s"))

    # --- pipeline throughput
    print(f"\nevaluate_poses, index 'paper', branch '{BRANCH}', poses/s (median of repeats)")
    print(f"  {'N':>7s} {'compiled':>10s} {'NumPy':>10s} {'ratio':>7s}")
    rates = {}
    reference_max = 10**4 if args.quick else REFERENCE_MAX
    for size in SIZES:
        Ts = T[:size]
        repeats = 7 if size <= 10**4 else 5 if size <= 10**5 else 3
        t_c = median_time(lambda Ts=Ts: evaluate_poses(robot, Ts, branch=BRANCH), repeats)
        rates[size] = size / t_c
        if size > reference_max:
            print(f"  {size:7.0e} {rates[size]:10.3e} {'skipped':>10s}")
            continue
        ref_repeats = 3 if size <= 10**4 else 1
        t_r = median_time(
            lambda Ts=Ts: evaluate_poses_reference(robot, Ts, branch=BRANCH), ref_repeats
        )
        ratio = rates[size] * t_r / size
        print(f"  {size:7.0e} {rates[size]:10.3e} {size / t_r:10.3e} {ratio:7.1f}")
        if size == reference_max:
            targets.append(("≥ 10× the NumPy reference", ratio >= TARGET_SPEEDUP, f"×{ratio:.0f}"))
    print(f"  (the reference is skipped above {reference_max:.0e}: it runs at the rate above)")
    t_all = median_time(lambda: evaluate_poses(robot, T), 3)
    print(f"  branch=None (all 8 branches, nearest home), 10⁶: {n / t_all:.3e} poses/s")
    best = rates[max(SIZES)]
    targets.append(("pipeline ≥ 3·10⁶ poses/s", best >= TARGET_RATE, f"{best:.2e} poses/s"))

    # --- baselines
    sample = T[:BASELINE_SAMPLE]
    print(f"\nper-pose Python loops on {BASELINE_SAMPLE} poses (IK, J, K, E), extrapolated")
    if importlib.util.find_spec("roboticstoolbox") is not None:
        seconds, success, dj = rtb_loop(robot, sample)
        rate = BASELINE_SAMPLE / seconds
        print(
            f"  roboticstoolbox-python ik_LM + jacob0 + inv: {rate:9.3e} poses/s "
            f"(kernel ×{best / rate:,.0f}); IK success {success:.1%}; max |ΔJ| {dj:.1e}"
        )
    else:
        print("  roboticstoolbox-python: not installed, skipped")
    if importlib.util.find_spec("pinocchio") is not None:
        seconds, dj = pinocchio_loop(robot, sample)
        rate = BASELINE_SAMPLE / seconds
        print(
            f"  pinocchio computeFrameJacobian + inv (stiffmap IK): {rate:9.3e} poses/s "
            f"(kernel ×{best / rate:,.0f}); max |ΔJ| {dj:.1e}"
        )
    else:
        print("  pinocchio: not installed, skipped")

    # --- compile time
    if not args.quick:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            cold = run_child(["--child", "compile"], env)
            warm = run_child(["--child", "compile"], env)
        print("\nfirst calls in a fresh process, s: cold cache / warm cache")
        for key in ("import_fk", "evaluate_poses", "evaluate_placements", "ik", "total"):
            print(f"  {key:20s} {cold[key]:6.1f} / {warm[key]:5.2f}")

    # --- dense study
    dense = run_child(["--child", "dense", "100", "1"])
    rate = dense["evaluations"] / dense["seconds"]
    print(
        f"\ndense study, 10⁶ positions × 1 angle × 48 points = {dense['evaluations']:.1e} poses: "
        f"{dense['seconds']:.1f} s ({rate:.2e} poses/s), peak RSS {dense['rss_gb']:.2f} GB, "
        f"{dense['ok_fraction']:.1%} of placements OK"
    )
    ok = dense["seconds"] < TARGET_DENSE_S
    targets.append(("dense study under 20 s", ok, f"{dense['seconds']:.1f} s"))
    if not args.quick:
        big = run_child(["--child", "dense", "100", "2"])
        print(
            f"10⁶ positions × 2 angles × 48 points = {big['evaluations']:.1e} poses: "
            f"{big['seconds']:.1f} s, peak RSS {big['rss_gb']:.2f} GB"
        )
        ok = big["rss_gb"] < TARGET_RSS_GB
        targets.append(("memory < 2 GB at ~10⁸ poses", ok, f"{big['rss_gb']:.2f} GB"))

    print(f"\nload average at end: {os.getloadavg()[0]:.2f}\ntargets:")
    for name, ok, figure in targets:
        print(f"  {verdict(ok):6s} {name}: {figure}")


if __name__ == "__main__":
    main()
