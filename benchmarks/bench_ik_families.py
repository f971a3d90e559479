"""IK speed by family: the ortho-parallel (OPW) kernel, the offset-wrist kernel, the numeric IK.

Run ``python benchmarks/bench_ik_families.py`` (``--repeats N``, default 5). It prints, in one
run, medians of the repeats:

* poses per second of :func:`stiffmap.engine.kinematics.ik` on 10⁵ random reachable poses
  (q uniform in the limits → FK) of an OPW arm (KUKA KR 6 R700 sixx preset) and of a UR5
  (offset wrist), and of :func:`stiffmap.reference.ik.ik_numeric` on 10⁴ poses of a UR5
  whose twist α3 is 2·10⁻³ rad off (beyond the near-ideal tolerance of 10⁻³ rad, so that it
  takes the numeric route) and of the conftest's
  bent arm;
* the paper's small study (48-point zigzag, 45 grid positions × 6 angles = 270 placements,
  index ``"paper"``, branch ``"front-up"``) with the positions scaled by the robot's reach
  over the Nachi SC300F-02's, for the UR5 and UR10 beside OPW arms of similar size (KR 6
  R700 sixx, ABB IRB 2400), and for the UR5 again on the numeric route; time and the number
  of placements solved at every point.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.engine.kinematics import ik as ik_compiled
from stiffmap.model.robot import Robot
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference.ik import ik_numeric
from stiffmap.reference.kinematics import fk
from stiffmap.status import Status

# Universal Robots' published DH parameters (universal-robots.com, "DH parameters for
# calculations of kinematics and dynamics"), mm; alpha = 90, 0, 0, 90, -90, 0 degrees.
UR_DH = {
    "ur5": ([89.159, 0.0, 0.0, 109.15, 94.65, 82.3], [0.0, -425.0, -392.25, 0.0, 0.0, 0.0]),
    "ur10": ([127.3, 0.0, 0.0, 163.941, 115.7, 92.2], [0.0, -612.0, -572.3, 0.0, 0.0, 0.0]),
}


def ur(model: str, alpha3: float = 0.0) -> Robot:
    d, a = UR_DH[model]
    return Robot(
        name=model if alpha3 == 0.0 else f"{model} (numeric)",
        d=d,
        a=a,
        alpha=[np.pi / 2, 0.0, alpha3, np.pi / 2, -np.pi / 2, 0.0],
        theta_offset=np.zeros(6),
        tool=np.eye(4),
        joint_limits=np.tile([-2 * np.pi, 2 * np.pi], (6, 1)),
        joint_stiffness=np.full(6, 1e6),
        controller_sign=np.ones(6),
        controller_offset=np.zeros(6),
        home=np.radians([0.0, -90.0, 90.0, -90.0, -90.0, 0.0]),
    )


def bent() -> Robot:
    """The test suite's non-ortho-parallel arm (tests/conftest.py)."""
    return Robot(
        name="bent",
        d=[400.0, 30.0, 0.0, 500.0, 20.0, 100.0],
        a=[100.0, 500.0, 80.0, 10.0, 0.0, 0.0],
        alpha=np.radians([90.0, 5.0, 90.0, -90.0, 90.0, 0.0]),
        theta_offset=np.zeros(6),
        tool=np.eye(4),
        joint_limits=np.tile([-np.pi, np.pi], (6, 1)),
        joint_stiffness=np.full(6, 1e8),
        controller_sign=np.ones(6),
        controller_offset=np.zeros(6),
        home=np.array([0.0, 1.0, 0.0, 0.0, 1.0, 0.0]),
    )


def median_time(func: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        func()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def poses(robot: Robot, n: int, seed: int = 0) -> np.ndarray:
    lo, hi = robot.joint_limits.T
    return fk(robot, np.random.default_rng(seed).uniform(lo, hi, (n, 6)))


def small_study(robot: Robot, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper-small study's path, positions (scaled) and angles."""
    path = zigzag(length=100.0, width=100.0, height=30.0, layer=10.0, track_width=20.0, overlap=0.3)
    x, y, z = np.arange(-400.0, 401.0, 200.0), [1300.0, 1500.0, 1700.0], [900.0, 1100.0, 1300.0]
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    pos = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1) * scale
    return np.array(path.turning_points), pos, np.radians(np.arange(0.0, 360.0, 60.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    kr6, irb = Robot.preset("kuka-kr6-r700-sixx"), Robot.preset("abb-irb2400")
    ur5, ur10, ur5n, arm = ur("ur5"), ur("ur10"), ur("ur5", alpha3=2e-3), bent()
    assert kr6.opw is not None and ur5.offset_wrist is not None and not ur5n.closed_form

    print(f"IK throughput, poses/s (median of {args.repeats})")
    rates = {}
    for label, robot, n in (("OPW kernel (KR 6 R700)", kr6, 10**5),
                            ("offset-wrist kernel (UR5)", ur5, 10**5)):  # fmt: skip
        T = poses(robot, n)
        ik_compiled(robot, T[:10])  # compile
        res = ik_compiled(robot, T)
        rates[label] = n / median_time(lambda r=robot, T=T: ik_compiled(r, T), args.repeats)
        print(f"  {label:34s} {rates[label]:12.3g}   solved {res.ok.mean():.4f}")
    for label, robot, n in (("numeric IK (UR5, alpha3 + 2e-3)", ur5n, 10**4),
                            ("numeric IK (bent arm)", arm, 10**4)):  # fmt: skip
        T = poses(robot, n)
        res = ik_numeric(robot, T)
        rates[label] = n / median_time(lambda r=robot, T=T: ik_numeric(r, T), args.repeats)
        print(f"  {label:34s} {rates[label]:12.3g}   solved {res.ok.mean():.4f}")
    opw = rates["OPW kernel (KR 6 R700)"]
    for label, rate in rates.items():
        print(f"  {label:34s} {opw / rate:10.3g}× the OPW kernel's time")

    nachi = Robot.preset("nachi-sc300f-02")
    print(f"\nPaper-small study scaled to reach (270 placements, median of {args.repeats})")
    times = {}
    for robot in (kr6, ur5, ur5n, irb, ur10):
        pts, pos, ang = small_study(robot, robot.reach / nachi.reach)
        evaluate_placements(robot, pts, pos[:1], ang[:1])  # compile
        res = evaluate_placements(robot, pts, pos, ang)
        times[robot.name] = median_time(
            lambda r=robot, p=pts, q=pos, a=ang: evaluate_placements(r, p, q, a),
            args.repeats,
        )
        solved = int(np.sum(res.status == Status.OK))
        print(f"  {robot.name:22s} {times[robot.name]:9.4f} s   all points OK: {solved}/270")
    for ur_name, opw_name in (("ur5", kr6.name), ("ur5 (numeric)", kr6.name), ("ur10", irb.name)):
        ratio = times[ur_name] / times[opw_name]
        print(f"  {ur_name} / {opw_name}: {ratio:.3g}× (target ≤ 10×)")


if __name__ == "__main__":
    main()
