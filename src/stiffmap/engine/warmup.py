"""Compile the kernels ahead of a first run (``stiffmap warmup``; ``make install`` runs it).

Numba compiles a kernel on its first call and caches it on disk (``cache=True``); after that a
process loads it in milliseconds. :func:`warm_up` makes the first call of each compiled entry
point on a tiny input, so that a first ``stiffmap study`` or ``optimise`` does not wait on the
compiler.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from stiffmap.engine.evaluate import evaluate_pairs, evaluate_placements, evaluate_poses
from stiffmap.engine.kinematics import fk, ik, jacobian
from stiffmap.model.robot import Robot
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference.loads import ToolLoad

__all__ = ["warm_up"]


def warm_up() -> list[tuple[str, float]]:
    """Call every compiled entry point once (an arm with the closed form, the Nachi preset), the
    study's kernel also with every branch allowed and with the load's geometric stiffness (other
    specialisations of its switches, ``kernels.layout.switches``), and the study's and the IK's
    kernels of an arm without the closed form (the numeric IK: the Nachi with axis 3 tilted 5°);
    returns each one's name and wall time, seconds (the compile, or the cache's load)."""
    robot = Robot.preset("nachi-sc300f-02")
    tilted = replace(robot, alpha=robot.alpha + np.radians([0.0, 5.0, 0.0, 0.0, 0.0, 0.0]))
    q = robot.home[None, :]
    points = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]])
    position = np.array([[0.0, 1500.0, 1000.0]])
    times: list[tuple[str, float]] = []

    def timed(name: str, call: Callable[[], Any]) -> Any:
        start = time.perf_counter()
        out = call()
        times.append((name, time.perf_counter() - start))
        return out

    load = ToolLoad(mass_kg=1.0)
    study = partial(evaluate_placements, robot, points, position, [0.0])
    timed("evaluate_placements (study)", study)
    timed("evaluate_placements (study, any branch)", lambda: study(branch=None))
    timed("evaluate_placements (study, load stiffness)", lambda: study(load=load, geometric=True))
    timed("evaluate_pairs (optimise)",
          lambda: evaluate_pairs(robot, points, position, [0.0], TOOL_DOWN[None]))  # fmt: skip
    T = timed("fk", lambda: fk(robot, q))
    timed("jacobian", lambda: jacobian(robot, q))
    timed("ik", lambda: ik(robot, T))
    timed("evaluate_poses", lambda: evaluate_poses(robot, T, branch="front-up"))
    timed("evaluate_placements (study, numeric IK)",
          lambda: evaluate_placements(tilted, points, position, [0.0], branch=None))  # fmt: skip
    timed("ik (numeric)", lambda: ik(tilted, T))
    return times
