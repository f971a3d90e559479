"""Arms of the offset-wrist family for the tests: UR5, UR10 and random members."""

from __future__ import annotations

import numpy as np

from stiffmap.model.robot import Robot

# Universal Robots' published DH parameters ("DH parameters for calculations of kinematics
# and dynamics", universal-robots.com support article), mm; alpha = 90, 0, 0, 90, -90, 0 deg.
UR_DH = {
    "ur5": ([89.159, 0.0, 0.0, 109.15, 94.65, 82.3], [0.0, -425.0, -392.25, 0.0, 0.0, 0.0]),
    "ur10": ([127.3, 0.0, 0.0, 163.941, 115.7, 92.2], [0.0, -612.0, -572.3, 0.0, 0.0, 0.0]),
}


def ur(model: str, **kw: object) -> Robot:
    """A UR arm from its published DH rows (joints ±360°); ``kw`` overrides Robot fields."""
    d, a = UR_DH[model]
    args = dict(
        name=model,
        d=d,
        a=a,
        alpha=np.radians([90.0, 0.0, 0.0, 90.0, -90.0, 0.0]),
        theta_offset=np.zeros(6),
        tool=np.eye(4),
        joint_limits=np.tile([-2 * np.pi, 2 * np.pi], (6, 1)),
        joint_stiffness=np.full(6, 1e6),
        controller_sign=np.ones(6),
        controller_offset=np.zeros(6),
        home=np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0]),
    )
    args.update(kw)
    return Robot(**args)


def odd_offset_wrist(seed: int) -> Robot:
    """A random member of the family: every free DH value set, both signs of each twist."""
    rng = np.random.default_rng(seed)
    sg = rng.choice([-1.0, 1.0], 3)
    tool = np.eye(4)
    tool[:3, 3] = rng.uniform(-100, 100, 3)
    return ur(
        "ur5",
        name=f"odd{seed}",
        d=rng.uniform(-200, 200, 6),
        a=[
            rng.uniform(-100, 100),
            rng.choice([-1, 1]) * rng.uniform(200, 600),
            rng.choice([-1, 1]) * rng.uniform(200, 600),
            rng.uniform(-50, 50),
            0.0,
            rng.uniform(-50, 50),
        ],
        alpha=[
            sg[0] * np.pi / 2,
            0.0,
            0.0,
            sg[1] * np.pi / 2,
            sg[2] * np.pi / 2,
            rng.uniform(-3, 3),
        ],
        theta_offset=rng.uniform(-3, 3, 6),
        tool=tool,
    )


ROBOTS = [ur("ur5"), ur("ur10"), *(odd_offset_wrist(s) for s in range(4))]
