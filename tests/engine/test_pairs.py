"""`evaluate_pairs`: a list of placements, each with its own position, angle and tool
orientation, equals the one-placement calls and the NumPy reference; the threaded launch
equals the serial one."""

from __future__ import annotations

import numpy as np
import pytest

from stiffmap.engine import launch as launch_module
from stiffmap.engine.evaluate import evaluate_pairs, evaluate_placements
from stiffmap.errors import InputError
from stiffmap.model.robot import Robot
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference.pipeline import evaluate_placements_reference
from stiffmap.study.toolaxis import tool_rotation

FIELDS = ("value", "worst", "status", "n_failed", "first_failed")


def _placements(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions around the Nachi's reach (some out of it), angles, tool orientations."""
    rng = np.random.default_rng(seed)
    pos = np.c_[rng.uniform(-600, 600, n), rng.uniform(900, 2400, n), rng.uniform(300, 1600, n)]
    angles = rng.uniform(-np.pi, np.pi, n)
    rotations = np.stack([tool_rotation(t) for t in rng.uniform(-1.5, 1.5, n)])
    pos[0], pos[-1] = (0.0, 1500.0, 1000.0), (0.0, 5000.0, 0.0)  # one in reach, one far out
    return pos, angles, rotations


def _points() -> np.ndarray:
    path = zigzag(100.0, 100.0, 30.0, layer=10.0, track_width=20.0, overlap=0.3)
    return np.array(path.turning_points)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b, equal_nan=np.issubdtype(a.dtype, np.floating)))


@pytest.mark.parametrize("n", [5, 80])  # serial, and above PARALLEL_MIN pose evaluations
def test_pairs_equal_one_placement_calls(nachi: Robot, n: int) -> None:
    pts = _points()
    pos, ang, rot = _placements(n, seed=3)
    res = evaluate_pairs(nachi, pts, pos, ang, rot, per_point=True, index="displacement")
    assert n * len(pts) >= launch_module.PARALLEL_MIN or n == 5
    statuses = set()
    for s in range(n):
        one = evaluate_placements(nachi, pts, pos[s : s + 1], ang[s : s + 1], rotation=rot[s],
                                  per_point=True, index="displacement")  # fmt: skip
        for k in FIELDS:
            assert _same(getattr(res, k)[s], getattr(one, k)[0, 0]), (k, s)
        assert _same(res.point_value[s], one.point_value[0, 0])
        assert _same(res.point_status[s], one.point_status[0, 0])
        statuses.add(int(res.n_failed[s] > 0))
    assert statuses == {0, 1}  # both feasible and failing placements were compared


def test_pairs_match_the_numpy_reference(nachi: Robot) -> None:
    pts = _points()[:12]
    pos, ang, rot = _placements(6, seed=4)
    res = evaluate_pairs(nachi, pts, pos, ang, rot, aggregate="max")
    for s in range(6):
        ref = evaluate_placements_reference(
            nachi, pts, pos[s : s + 1], ang[s : s + 1], rotation=rot[s], aggregate="max"
        )
        assert res.status[s] == ref.status[0, 0] and res.n_failed[s] == ref.n_failed[0, 0]
        np.testing.assert_allclose(res.value[s], ref.value[0, 0], rtol=1e-9, equal_nan=True)


def test_pairs_of_a_robot_without_the_closed_form(bent: Robot) -> None:
    pts = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [50.0, 50.0, 0.0]])
    pos = np.array([[600.0, 0.0, 500.0], [500.0, 200.0, 600.0]])
    ang = np.array([0.0, 0.7])
    rot = np.stack([tool_rotation(0.0), tool_rotation(0.4)])
    res = evaluate_pairs(bent, pts, pos, ang, rot, branch=None)
    for s in range(2):
        ref = evaluate_placements_reference(
            bent, pts, pos[s : s + 1], ang[s : s + 1], rotation=rot[s], branch=None
        )
        assert res.status[s] == ref.status[0, 0]
        np.testing.assert_allclose(res.value[s], ref.value[0, 0], rtol=1e-9, equal_nan=True)


def test_threaded_launch_equals_the_serial_one(nachi: Robot, monkeypatch) -> None:
    pts = _points()
    pos, ang, rot = _placements(60, seed=5)
    threaded = evaluate_pairs(nachi, pts, pos, ang, rot)
    monkeypatch.setattr(launch_module, "PARALLEL_MIN", 10**12)
    serial = evaluate_pairs(nachi, pts, pos, ang, rot)
    for k in FIELDS:
        assert _same(getattr(threaded, k), getattr(serial, k)), k


def test_bad_pairs(nachi: Robot) -> None:
    pts = _points()
    pos, ang, rot = _placements(3, seed=6)
    with pytest.raises(InputError, match=r"expected shapes \(S, 3\), \(S,\), \(S, 3, 3\)"):
        evaluate_pairs(nachi, pts, pos, ang[:2], rot)
    bad = rot.copy()
    bad[1] *= 2.0
    with pytest.raises(InputError, match="rotations: expected rotation matrices"):
        evaluate_pairs(nachi, pts, pos, ang, bad)
    with pytest.raises(InputError, match="angles"):
        evaluate_pairs(nachi, pts, pos, np.array([0.0, np.nan, 1.0]), rot)
