"""Detection of the offset-wrist family from DH rows."""

from __future__ import annotations

import numpy as np

from offset_wrist_arms import UR_DH, ur
from stiffmap.model.offset_wrist import offset_wrist_geometry
from stiffmap.model.robot import Robot


def test_ur5_rows_give_the_family_parameters() -> None:
    d, a = (np.array(v) for v in UR_DH["ur5"])
    g = offset_wrist_geometry(d, a, np.radians([90.0, 0.0, 0.0, 90.0, -90.0, 0.0]))
    assert g is not None
    assert (g.s1, g.s4, g.s5) == (1.0, 1.0, -1.0)
    assert g.b == d[1] + d[2] + d[3] == 109.15
    assert (g.a2, g.a3, g.d5, g.d6) == (-425.0, -392.25, 94.65, 82.3)
    np.testing.assert_allclose(g.c6, np.eye(4), atol=1e-15)  # a6 = 0, α6 = 0


def test_robot_takes_one_family_at_most(nachi: Robot) -> None:
    assert nachi.opw is not None and nachi.offset_wrist is None
    assert nachi.closed_form_family == "ortho-parallel with a spherical wrist"
    robot = ur("ur5")
    assert robot.opw is None and robot.offset_wrist is not None and robot.closed_form
    assert robot.closed_form_family == "offset wrist, axes 2-4 parallel"
    # A twist of α2 by 1e-9 rad leaves the exact test but is near-ideal (polished closed form);
    # a twist of 0.01 rad or a wrist offset a5 of 5 mm leaves the family: numeric IK.
    near = ur("ur5", alpha=[np.pi / 2, 1e-9, 0.0, np.pi / 2, -np.pi / 2, 0.0])
    assert near.ideal is not None and near.ideal.family == "offset_wrist" and near.closed_form
    for other in (
        ur("ur5", alpha=[np.pi / 2, 0.01, 0.0, np.pi / 2, -np.pi / 2, 0.0]),
        ur("ur5", a=[0.0, -425.0, -392.25, 0.0, 5.0, 0.0]),
    ):
        assert other.offset_wrist is None and not other.closed_form and other.ideal is None
        assert other.closed_form_family is None
