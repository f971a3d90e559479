"""The drivers' compile-time switches: a run compiles only the code its study uses."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from stiffmap.engine.kernels import layout
from stiffmap.model.robot import Robot

# In a fresh process with an empty cache: which helpers did a call compile? With one Numba
# thread, so that the whole compile happens in that process (engine.split_compile).
PROBE = """
import json, sys
import numpy as np
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.engine.kernels import ik, indices, linalg, offset_wrist
from stiffmap.model.robot import Robot
from stiffmap.reference.loads import ToolLoad

robot = Robot.preset("nachi-sc300f-02")
kw = json.loads(sys.argv[1])
if kw.pop("load", False):
    kw["load"] = ToolLoad(mass_kg=10.0)
points = [[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]]
evaluate_placements(robot, points, [[0.0, 1500.0, 1000.0]], [0.0], **kw)
helpers = {
    "offset_wrist_solutions": offset_wrist.offset_wrist_solutions,
    "loaded_value": indices.loaded_value,
    "inverse6": linalg.inverse6,
    "choose": ik.choose,
    "choose_any": ik.choose_any,
    "inverse_spherical": linalg.inverse_spherical,
}
print(json.dumps({name: len(f.signatures) for name, f in helpers.items()}))
"""


def compiled(tmp_path, **kw) -> dict[str, int]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), NUMBA_NUM_THREADS="1")
    run = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(kw)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(run.stdout.splitlines()[-1])


def test_the_default_study_compiles_neither_the_other_family_nor_the_load_stiffness(
    tmp_path,
) -> None:
    got = compiled(tmp_path)
    assert got == {
        "offset_wrist_solutions": 0,
        "loaded_value": 0,
        "inverse6": 0,
        "choose": 0,
        "choose_any": 1,
        "inverse_spherical": 1,
    }


def test_switches_on_compile_their_code(tmp_path) -> None:
    # Every branch allowed: the selection nearest the reference; the load stiffness on.
    got = compiled(tmp_path, branch=None, load=True, geometric=True)
    assert got["choose"] == 1
    assert got["loaded_value"] == 1
    assert got["offset_wrist_solutions"] == 0


def test_switches_follow_the_robot_and_the_call() -> None:
    nachi = Robot.preset("nachi-sc300f-02")
    assert layout.switches(nachi, geometric=False, fast=True) == (
        layout.OFF,
        layout.OFF,
        layout.OFF,
        layout.OFF,
    )
    assert layout.switches(nachi, geometric=True, fast=False) == (
        layout.OFF,
        layout.ON,
        layout.ON,
        layout.OFF,
    )
    assert layout.OFF is None and layout.ON is not None
    assert np.isfinite(layout.pack_robot(nachi)).all()
