"""``stiffmap robots``: the robot presets with their sources."""

from __future__ import annotations

import argparse

from stiffmap.model.robot import Robot, presets

__all__ = ["arguments"]


def arguments(p: argparse.ArgumentParser) -> None:
    """The parser block of ``stiffmap robots``."""
    p.description = (
        "List the robot presets (the names `stiffmap robot show`, `identify` and a study's "
        "[robot] preset take): each one's description, reach, the sources of its geometry and "
        "of its joint stiffness, and its notes."
    )
    p.set_defaults(run=_cmd_robots)


def _cmd_robots(args: argparse.Namespace) -> int:
    for name in presets():
        robot = Robot.preset(name)
        print(f"{name}: {robot.description}")
        print(f"    reach {robot.reach:.0f} mm; source: {robot.source}")
        print(f"    joint stiffness: {robot.stiffness_source or 'not stated'}")
        if robot.notes:
            print(f"    notes: {robot.notes}")
    return 0
