"""The near-singular threshold on the arms at hand: docs/reliability.md's table.

For each arm, the paper's small zigzag path (100 × 100 × 30 mm, 48 turning points), tool down,
on a grid scaled to the arm's reach R (x −0.4R … 0.4R in 5 steps, y 0.3R … 0.7R in 3, z 0.1R …
0.6R in 3; angles 0 … 300° by 60°), branch front-up, the paper's index summed; the presets
with their own (placeholder) joint stiffness, URDF arms with 1e5, 1e5, 5e4, 2e4, 2e4, 1e4
N·m/rad (placeholders). It ranks the placements without the
threshold (near_singular_cond = 1e6) and with the default (100), and prints, for the best
placement of each, the largest scaled condition number of its points (NumPy reference) and its
largest point value over the path's median.

    PYTHONPATH=src python docs/near_singular_arms.py [VENDOR_URDF ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.model.robot import Robot, presets
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import TOOL_DOWN, place_points, tcp_poses
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference import stiffness
from stiffmap.reference.ik import ik_path
from stiffmap.reference.kinematics import jacobian
from stiffmap.status import Status

K_NM = [1e5, 1e5, 5e4, 2e4, 2e4, 1e4]
PATH = zigzag(100.0, 100.0, 30.0, 10.0, 20.0, 0.3).turning_points
ANGLES = np.radians(np.arange(0.0, 360.0, 60.0))
BRANCH = "front-up"


def grid(reach: float) -> np.ndarray:
    x, y, z = np.meshgrid(
        np.linspace(-0.4, 0.4, 5), np.linspace(0.3, 0.7, 3), np.linspace(0.1, 0.6, 3), indexing="ij"
    )
    return reach * np.stack([x.ravel(), y.ravel(), z.ravel()], axis=-1)


def best_point_facts(robot: Robot, position: np.ndarray, angle: float) -> tuple[float, float]:
    """Largest scaled condition number of the placement's points (reference IK and Jacobian)
    and its largest point value over the median."""
    base = place_points(PATH, position, angle)
    q = ik_path(robot, tcp_poses(base[None], TOOL_DOWN), branch=BRANCH).q[0]
    cond = float(stiffness.condition_number(jacobian(robot, q)).max())
    res = evaluate_placements(
        robot, PATH, position[None], np.array([angle]), branch=BRANCH, per_point=True,
        near_singular_cond=stiffness.SINGULAR_COND,
    )  # fmt: skip
    v = res.point_value[0, 0]
    return cond, float(v.max() / np.median(v))


def row(name: str, robot: Robot) -> str:
    positions = grid(robot.reach)
    off = evaluate_placements(
        robot, PATH, positions, ANGLES, branch=BRANCH, near_singular_cond=stiffness.SINGULAR_COND
    )
    on = evaluate_placements(robot, PATH, positions, ANGLES, branch=BRANCH)
    ranked_off = off.status == Status.OK
    near = on.status == Status.NEAR_SINGULAR
    cells = [name, f"{ranked_off.sum()}", f"{near.sum()}"]
    for res in (off, on):
        if not np.any(res.status == Status.OK):
            cells += ["–", "–"]
            continue
        p, a = np.unravel_index(np.nanargmax(np.where(res.status == Status.OK, res.value, np.nan)),
                                res.value.shape)  # fmt: skip
        cond, ratio = best_point_facts(robot, positions[p], ANGLES[a])
        cells += [f"{cond:.3g}", f"{ratio:.3g}"]
    return "| " + " | ".join(cells) + " |"


def main(urdfs: list[str]) -> None:
    print("| arm | placements ok without the threshold | of them near singular at 100 | "
          "best without: largest cond | its max / median | best at 100: largest cond | "
          "its max / median |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name in presets():
        print(row(name, Robot.preset(name)), flush=True)
    for path in urdfs:
        print(row(Path(path).name.split(".")[0], robot_from_urdf(path, stiffness=K_NM)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
