"""Throughput of the compiled pipeline pose → IK → J → K → index, with its baselines.

Run ``python benchmarks/bench_pipeline.py`` (``--quick`` skips the slow parts: the reference
at 10⁵ poses, the cold-cache compile, the 10⁸-pose memory run). It prints, in one run:

* forward kinematics, Jacobians and closed-form IK of 10⁶ poses, compiled and NumPy;
* poses per second of :func:`stiffmap.engine.evaluate.evaluate_poses` (index ``"paper"``) for
  N = 10³ … 10⁶ random reachable poses of the Nachi SC300F-02, beside the NumPy reference
  and per-pose Python loops with roboticstoolbox-python and pinocchio (when installed; on a
  sample, extrapolated), as medians of several repeats;
* the first-call compile time, in a subprocess with an empty ``NUMBA_CACHE_DIR``;
* the dense study: :func:`~stiffmap.engine.evaluate.evaluate_placements` of the paper's 48-point
  zigzag at 10⁶ positions, its time and peak RSS, and the peak RSS at ~10⁸ poses;
* whether each target is met.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from numba import njit

from stiffmap.engine.evaluate import (
    branch_selection,
    evaluate_placements,
    evaluate_poses,
    kernel_options,
)
from stiffmap.engine.kernels import drivers, layout, linalg
from stiffmap.engine.kernels import ik as kernel_ik
from stiffmap.engine.kernels import indices as kernel_indices
from stiffmap.engine.kernels import kinematics as kernel_kinematics
from stiffmap.engine.kinematics import fk as fk_compiled
from stiffmap.engine.kinematics import ik as ik_compiled
from stiffmap.engine.kinematics import jacobian as jacobian_compiled
from stiffmap.model.robot import Robot
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference import stiffness
from stiffmap.reference.ik import branch_mask, ik
from stiffmap.reference.kinematics import fk, jacobian
from stiffmap.reference.pipeline import evaluate_poses_reference
from stiffmap.report import save_study
from stiffmap.study import paper_study, run_study

ROBOT = "nachi-sc300f-02"
BRANCH = "front-up"
SIZES = (10**3, 10**4, 10**5, 10**6)
REFERENCE_MAX = 10**5
BASELINE_SAMPLE = 2000
TARGET_RATE = 3e6
TARGET_SPEEDUP = 10.0
TARGET_RTB_SPEEDUP = 100.0
TARGET_DENSE_S = 20.0
TARGET_RSS_GB = 2.0


def cpu_ticks() -> tuple[int, int]:
    """(steal, total) CPU ticks since boot, from /proc/stat (steal: taken by the hypervisor)."""
    with open("/proc/stat", encoding="ascii") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    return fields[7] if len(fields) > 7 else 0, sum(fields[:8])


def steal_since(start: tuple[int, int]) -> str:
    """Share of CPU time the hypervisor took since ``start`` (a :func:`cpu_ticks` reading)."""
    steal, total = cpu_ticks()
    return f"{(steal - start[0]) / max(1, total - start[1]):.0%}"


def cpu_seconds(func: Callable[[], object]) -> float:
    """CPU time of one call, all threads (stolen time is not counted), s."""
    start = time.process_time()
    func()
    return time.process_time() - start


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
    """The paper's 100 × 100 × 30 mm zigzag (10 mm layers, 20 mm track, 30 % overlap) as its
    48 turning points (:func:`stiffmap.paths.zigzag`): passes along x 14 mm apart, both ends of
    each, serpentine, origin at the footprint's centre."""
    path = zigzag(length=100.0, width=100.0, height=30.0, layer=10.0, track_width=20.0, overlap=0.3)
    return np.array(path.turning_points)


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
    start, cpu = time.perf_counter(), time.process_time()
    res = evaluate_placements(robot, pts, positions, angles, branch=BRANCH)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {
        "seconds": seconds,
        "cpu_seconds": cpu,
        "evaluations": float(len(positions) * n_angles * len(pts)),
        "rss_gb": peak_rss_gb(),
        "ok_fraction": float(np.mean(res.status == 0)),
    }


def peak_rss_gb() -> float:
    """Peak resident set size of this process image, GB (``VmHWM``; ``getrusage`` would also
    count the parent's pages from before ``exec``)."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 2**20
    raise RuntimeError("no VmHWM in /proc/self/status")


def run_child(args: list[str], env: dict[str, str] | None = None) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, *args], check=True, capture_output=True, text=True, env=env
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------- profile
def profile(robot: Robot, T: np.ndarray) -> None:
    """Single-thread CPU time per pose of the pipeline's stages (cumulative), from the
    kernels' own helpers, beside the cost of the libm calls they make."""
    P = layout.pack_robot(robot)
    mask, need, _ = branch_selection(robot, BRANCH)

    @njit
    def stages(P, T, mask, need, upto):
        qs = np.empty((8, 6))
        st = np.empty(8, dtype=np.int64)
        trig = np.empty((8, 12))
        F06 = np.empty((3, 4))
        F = np.empty((8, 4, 4))
        J = np.empty((6, 6))
        Jinv = np.empty((6, 6))
        acc = 0.0
        for i in range(T.shape[0]):
            valid = kernel_ik.valid_pose(T, i)
            if upto >= 1:
                kernel_ik.flange_pose(P, T, i, F06)
                kernel_ik.ik_solutions(P, F06, valid, mask, need, qs, st, trig, layout.OFF)
                _, b = kernel_ik.choose_any(P, qs, st, mask, need)
                acc += trig[b, 0]
            if upto >= 2:
                kernel_kinematics.chain_frames(P, trig, b, F)
                kernel_kinematics.jacobian_from_frames(F, J)
            if upto >= 3:
                linalg.inverse_spherical(F, Jinv)
            if upto >= 4:
                acc += linalg.cond_bracket(J, Jinv, True, 1e-3, 1e6)
            if upto >= 5:
                acc += kernel_indices.paper_value(P, Jinv)
            acc += valid + J[0, 0] + Jinv[0, 0]
        return acc

    @njit
    def libm(x, which):
        acc = 0.0
        for i in range(x.size - 1):
            if which == 0:
                acc += np.arctan2(x[i], x[i + 1])
            elif which == 1:
                acc += np.sqrt(x[i] + acc * 1e-300)
            else:
                acc += x[i] / (x[i + 1] + acc * 1e-300)
        return acc

    names = ["valid_pose", "+ IK (one shoulder-elbow, choose_any)", "+ frames, J",
             "+ J⁻¹ (3×3 blocks)", "+ condition bracket", "+ paper index E"]  # fmt: skip
    Ts = np.ascontiguousarray(T[:50_000])
    n = len(Ts)
    print("\nprofile: single-thread CPU ns/pose, cumulative (min of 7)")
    previous = 0.0
    for k, name in enumerate(names):
        stages(P, Ts[:10], mask, need, k)
        ns = min(cpu_seconds(lambda k=k: stages(P, Ts, mask, need, k)) for _ in range(7)) / n * 1e9
        print(f"  {name:40s} {ns:7.0f}  (+{ns - previous:.0f})")
        previous = ns
    v, s = np.empty(n), np.empty(n, dtype=np.int8)
    for label, branch in (
        (f"whole kernel, '{BRANCH}'", BRANCH),
        ("whole kernel, all branches", None),
    ):
        m, nd, fast = branch_selection(robot, branch)
        opts = kernel_options("paper", None)
        sw = layout.switches(robot, geometric=False, fast=fast)

        def run(m: np.ndarray = m, nd: np.ndarray = nd, opts: np.ndarray = opts, sw=sw) -> None:
            drivers.evaluate_stripe(P, opts, *sw, Ts, m, nd, v, s, 0, 1)

        run()
        ns = min(cpu_seconds(run) for _ in range(7)) / n * 1e9
        print(f"  {label:40s} {ns:7.0f}")
    q_out, st_out, br_out = np.empty((n, 6)), np.empty(n, dtype=np.int8), np.empty(n, np.int8)
    home = robot.home.reshape(1, 6).copy()
    all8 = branch_mask(None)

    def ik8() -> None:
        kernel_ik.ik_stripe(P, layout.OFF, layout.OFF, Ts, all8, home, q_out, st_out, br_out, 0, 1)

    ik8()
    ns = min(cpu_seconds(ik8) for _ in range(7)) / n * 1e9
    print(f"  {'ik_compiled, 8 branches':40s} {ns:7.0f}")
    x = np.random.default_rng(0).uniform(0.1, 3.0, 10**6)
    for which, name in enumerate(("atan2", "sqrt (dependent)", "division (dependent)")):
        libm(x[:10], which)
        ns = min(cpu_seconds(lambda w=which: libm(x, w)) for _ in range(5)) / x.size * 1e9
        print(f"  one {name:36s} {ns:7.1f}")


def built_in_study() -> None:
    """The paper's study through the CLI's engine, results and report written to a temporary
    folder."""

    with tempfile.TemporaryDirectory() as out:
        save_study(run_study(paper_study()), Path(out) / "out")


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
    parser.add_argument("--profile", action="store_true", help="only the per-stage profile")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        if args.child[0] == "compile":
            result = child_compile()
        else:
            result = child_dense(int(args.child[1]), int(args.child[2]))
        print(json.dumps(result))
        return

    run_ticks = cpu_ticks()
    robot = Robot.preset(ROBOT)
    targets: list[tuple[str, bool, str]] = []
    q = reachable_configurations(robot, max(SIZES), seed=1)
    T = fk_compiled(robot, q)
    n = len(q)
    if args.profile:
        profile(robot, T)
        return
    print(f"machine: {os.cpu_count()} CPUs, {cpu_model()}")
    print(
        f"numba {numba.__version__} ({numba.threading_layer()} threading layer, "
        f"{numba.get_num_threads()} threads), numpy {np.__version__}, "
        f"Python {platform.python_version()}; load average {os.getloadavg()[0]:.2f} at start"
    )

    ticks = cpu_ticks()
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
    print(f"  (CPU time stolen by the hypervisor meanwhile: {steal_since(ticks)})")
    ticks = cpu_ticks()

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
    print(f"  (CPU time stolen by the hypervisor meanwhile: {steal_since(ticks)})")
    best = rates[max(SIZES)]
    cpu = cpu_seconds(lambda: evaluate_poses(robot, T, branch=BRANCH))
    threads = numba.get_num_threads()
    print(
        f"  CPU time per pose at 10⁶: {cpu / n * 1e9:.0f} ns, i.e. "
        f"{n * threads / cpu:.3e} poses/s on {threads} cores the hypervisor leaves alone"
    )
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
        ok = best / rate >= TARGET_RTB_SPEEDUP
        targets.append(("≥ 100× the roboticstoolbox loop", ok, f"×{best / rate:,.0f}"))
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

    # --- the built-in study end to end (warm cache), outputs included
    study_s = median_time(built_in_study, 3)
    print(f"\nbuilt-in study (`stiffmap study`, both paths, report written): {study_s:.2f} s")

    # --- dense study (compile the parallel placement kernel here first, so that the child's
    # peak RSS is the evaluation's, not the compiler's)
    evaluate_placements(robot, paper_zigzag(), dense_positions(10), [0.0], branch=BRANCH)
    ticks = cpu_ticks()
    dense = run_child(["--child", "dense", "100", "1"])
    rate = dense["evaluations"] / dense["seconds"]
    print(
        f"\ndense study, 10⁶ positions × 1 angle × 48 points = {dense['evaluations']:.1e} poses: "
        f"{dense['seconds']:.1f} s ({rate:.2e} poses/s), peak RSS {dense['rss_gb']:.2f} GB, "
        f"{dense['ok_fraction']:.1%} of placements OK; CPU time stolen: {steal_since(ticks)}"
    )
    print(
        f"  CPU time {dense['cpu_seconds']:.1f} s: {dense['cpu_seconds'] / threads:.1f} s on "
        f"{threads} cores the hypervisor leaves alone"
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

    print(
        f"\nload average at end: {os.getloadavg()[0]:.2f}; CPU time stolen by the hypervisor "
        f"over the run: {steal_since(run_ticks)}\ntargets:"
    )
    for name, ok, figure in targets:
        print(f"  {verdict(ok):6s} {name}: {figure}")


if __name__ == "__main__":
    main()
