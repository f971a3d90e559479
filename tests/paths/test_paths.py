"""Zigzag generator, turning points of polylines, the Toolpath object."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from stiffmap.errors import InputError
from stiffmap.paths import toolpath as paths
from stiffmap.paths.toolpath import Toolpath, turning_points, zigzag

PAPER_SMALL = dict(length=100, width=100, height=30, layer=10, track_width=20, overlap=0.3)
PAPER_LARGE = dict(length=800, width=800, height=500, layer=10, track_width=20, overlap=0.3)


def naive_turning(points: np.ndarray, threshold_deg: float) -> tuple[list[int], list, list]:
    """Turning points of one polyline, vertex by vertex in plain Python (reference)."""
    keep = [0]
    for i in range(1, len(points)):
        if np.linalg.norm(points[i] - points[i - 1]) > 1e-9:
            keep.append(i)
    q = [points[i] for i in keep]
    out_i, out_b, out_a = [], [], []
    for k, idx in enumerate(keep):
        b = q[k] - q[k - 1] if k > 0 else q[1] - q[0]
        a = q[k + 1] - q[k] if k < len(q) - 1 else q[-1] - q[-2]
        b, a = b / np.linalg.norm(b), a / np.linalg.norm(a)
        angle = math.degrees(math.acos(max(-1.0, min(1.0, float(b @ a)))))
        if k == 0 or k == len(q) - 1 or angle > threshold_deg:
            out_i.append(idx)
            out_b.append(b)
            out_a.append(a)
    return out_i, out_b, out_a


# ----------------------------------------------------------------------------- zigzag
def test_paper_small_zigzag_counts_and_spacing() -> None:
    path = zigzag(**PAPER_SMALL)
    y = np.unique(np.round(path.points[:, 1], 9))
    z = np.unique(np.round(path.points[:, 2], 9))
    assert len(y) == 8
    np.testing.assert_allclose(np.diff(y), 14.0)
    np.testing.assert_allclose(z, [0.0, 10.0, 20.0])
    assert path.n_turning == 48
    assert path.n_runs == 1
    assert len(path.travel) == 0


def test_paper_large_zigzag_has_5800_turning_points() -> None:
    path = zigzag(**PAPER_LARGE)
    assert path.n_turning == 5800
    assert len(np.unique(np.round(path.points[:, 2], 9))) == 50
    assert len(np.unique(np.round(path.points[:, 1], 9))) == 58


def test_zigzag_local_origin_is_footprint_centre_at_first_layer() -> None:
    path = zigzag(**PAPER_SMALL)
    assert path.points[:, 0].min() == -50.0 and path.points[:, 0].max() == 50.0
    assert path.points[:, 1].min() == -50.0
    assert path.points[:, 1].max() == pytest.approx(-50.0 + 7 * 14.0)
    assert path.points[:, 2].min() == 0.0
    np.testing.assert_array_equal(path.points[0], [-50.0, -50.0, 0.0])


def test_zigzag_serpentine_continuity() -> None:
    path = zigzag(**PAPER_SMALL)
    pts = path.points
    step = np.diff(pts, axis=0)
    # consecutive points differ along exactly one axis
    assert np.all(np.count_nonzero(np.abs(step) > 1e-12, axis=1) == 1)
    # passes (x moves) alternate direction, and have the full length
    x_moves = step[np.abs(step[:, 0]) > 0, 0]
    assert len(x_moves) == 24
    np.testing.assert_allclose(np.abs(x_moves), 100.0)
    assert np.all(np.sign(x_moves[1:]) == -np.sign(x_moves[:-1]))
    # y steps are one spacing; z steps one layer, and only between layers
    np.testing.assert_allclose(np.abs(step[np.abs(step[:, 1]) > 0, 1]), 14.0)
    z_steps = np.flatnonzero(np.abs(step[:, 2]) > 0)
    np.testing.assert_allclose(step[z_steps, 2], 10.0)
    np.testing.assert_array_equal(z_steps, [15, 31])  # after the 16 points of each layer
    # each layer starts where the previous one ended, its passes in reverse order
    for end in z_steps:
        np.testing.assert_allclose(pts[end + 1, :2], pts[end, :2])
    layer0_rows = pts[0:16:2, 1]
    layer1_rows = pts[16:32:2, 1]
    np.testing.assert_allclose(layer1_rows, layer0_rows[::-1])


def test_zigzag_turning_points_are_every_pass_end_with_unit_directions() -> None:
    path = zigzag(**PAPER_SMALL)
    np.testing.assert_array_equal(path.turning_index, np.arange(48))
    np.testing.assert_array_equal(path.turning_points, path.points)
    for d in (path.direction_before, path.direction_after):
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    np.testing.assert_array_equal(path.direction_before[0], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(path.direction_after[0], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(path.direction_after[-1], path.direction_before[-1])
    np.testing.assert_array_equal(path.direction_after[:-1], path.direction_before[1:])
    np.testing.assert_array_equal(path.direction_after[15], [0.0, 0.0, 1.0])


@pytest.mark.parametrize("params", [PAPER_SMALL, PAPER_LARGE])
def test_zigzag_agrees_with_turning_points_of_its_polyline(params: dict) -> None:
    path = zigzag(**params)
    index, before, after = turning_points(path.points)
    np.testing.assert_array_equal(index, path.turning_index)
    np.testing.assert_allclose(before, path.direction_before, atol=1e-15)
    np.testing.assert_allclose(after, path.direction_after, atol=1e-15)


def test_zigzag_keeps_last_pass_despite_rounding() -> None:
    # 2.1 / 0.7 is not exactly 3 in floating point; y = 2.1 is still a pass
    path = zigzag(length=5, width=2.1, height=1, layer=1, track_width=1.0, overlap=0.3)
    np.testing.assert_allclose(np.unique(path.points[:, 1]) + 1.05, [0.0, 0.7, 1.4, 2.1])


@settings(max_examples=60, deadline=None)
@given(
    length=st.floats(1, 500),
    width=st.floats(1, 500),
    height=st.floats(0.5, 100),
    layer=st.floats(0.5, 20),
    track=st.floats(1, 40),
    overlap=st.floats(0, 0.9),
)
def test_zigzag_counts_match_a_loop(length, width, height, layer, track, overlap) -> None:
    assume(height / layer > 0.5 + 1e-6)  # at least one layer
    assume(abs(height / layer % 1 - 0.5) > 1e-6)  # not a half-way layer count
    spacing = track * (1 - overlap)
    assume(abs(width / spacing - round(width / spacing)) > 1e-6)  # not at a pass boundary
    n_pass, y = 0, 0.0
    while y <= width:
        n_pass += 1
        y = n_pass * spacing
    n_layer = int(height / layer + 0.5)
    path = zigzag(length, width, height, layer, track, overlap)
    assert path.n_turning == 2 * n_pass * n_layer
    assert np.all(np.abs(path.points[:, 1] + width / 2) <= width + 1e-9)


def test_zigzag_layers_round_to_nearest() -> None:
    assert zigzag(10, 10, 24, 10, 5, 0).n_turning == 2 * 3 * 2
    assert zigzag(10, 10, 26, 10, 5, 0).n_turning == 2 * 3 * 3


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("length", 0.0),
        ("width", -1.0),
        ("height", math.nan),
        ("layer", math.inf),
        ("track_width", 0),
        ("overlap", 1.0),
        ("overlap", -0.1),
        ("overlap", math.nan),
        ("length", "100"),
        ("width", True),
    ],
)
def test_zigzag_rejects_bad_parameters_naming_them(name: str, value: object) -> None:
    params = {**PAPER_SMALL, name: value}
    with pytest.raises(InputError, match=f"^study\\.toml: {name}: expected") as err:
        zigzag(**params, source="study.toml")
    assert err.value.location == name
    assert str(err.value).startswith(f"study.toml: {name}: expected")


def test_zigzag_rejects_less_than_half_a_layer() -> None:
    with pytest.raises(InputError, match="height: expected at least half a layer"):
        zigzag(10, 10, 4, 10, 5, 0)


# ------------------------------------------------------------------------ turning points
def test_turning_points_of_a_square_with_collinear_and_duplicate_points() -> None:
    pts = np.array(
        [[0, 0, 0], [5, 0, 0], [10, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [0, 10, 0]],
        float,
    )
    index, before, after = turning_points(pts)
    np.testing.assert_array_equal(index, [0, 2, 4, 5])  # (5,0) is collinear; dup at first index
    np.testing.assert_allclose(before, [[1, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0]])
    np.testing.assert_allclose(after, [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [-1, 0, 0]])


@pytest.mark.parametrize(("bend_deg", "threshold", "is_turn"), [(45, 30, True), (45, 60, False)])
def test_turning_threshold(bend_deg: float, threshold: float, is_turn: bool) -> None:
    t = math.radians(bend_deg)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1 + math.cos(t), math.sin(t), 0]])
    index, _, _ = turning_points(pts, threshold_deg=threshold)
    assert (1 in index) is is_turn


def test_turning_points_reversal_is_a_turn() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]], float)
    index, before, after = turning_points(pts)
    np.testing.assert_array_equal(index, [0, 1, 2])
    np.testing.assert_allclose(after[1], -before[1])


@pytest.mark.parametrize("chunk", [2, 3, 5, 8192])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_turning_points_match_naive_reference(chunk: int, data: st.DataObject) -> None:
    seed = data.draw(st.integers(0, 2**32 - 1))
    n = data.draw(st.integers(2, 40))
    rng = np.random.default_rng(seed)
    pts = rng.integers(-3, 4, size=(n, 3)).astype(float)  # small grid: repeats, collinear runs
    pts[rng.random(n) < 0.2] = pts[0]
    repeat = np.concatenate([[1], rng.integers(1, 3, size=n - 1)])
    pts = np.repeat(pts, repeat, axis=0)
    assume(np.any(np.linalg.norm(pts - pts[0], axis=1) > 1e-9))
    threshold = data.draw(st.sampled_from([1.0, 30.0, 89.0, 179.0]))
    old = paths._CHUNK
    paths._CHUNK = chunk
    try:
        index, before, after = turning_points(pts, threshold)
    finally:
        paths._CHUNK = old
    ref_i, ref_b, ref_a = naive_turning(pts, threshold)
    np.testing.assert_array_equal(index, ref_i)
    np.testing.assert_allclose(before, ref_b, atol=1e-12)
    np.testing.assert_allclose(after, ref_a, atol=1e-12)


@pytest.mark.parametrize("chunk", [2, 7, 8192])
def test_runs_are_judged_separately(chunk: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(paths, "_CHUNK", chunk)
    rng = np.random.default_rng(7)
    runs = [rng.normal(size=(m, 3)) for m in (2, 5, 3, 9)]
    runs[2][0] = runs[1][-1]  # a run starting where the previous one ended
    path = Toolpath.from_polyline(np.concatenate(runs), run_starts=[0, 2, 7, 10])
    offset, ref_i, ref_b, ref_a = 0, [], [], []
    for run in runs:
        i, b, a = naive_turning(run, 30.0)
        ref_i += [offset + k for k in i]
        ref_b += b
        ref_a += a
        offset += len(run)
    np.testing.assert_array_equal(path.turning_index, ref_i)
    np.testing.assert_allclose(path.direction_before, ref_b, atol=1e-12)
    np.testing.assert_allclose(path.direction_after, ref_a, atol=1e-12)
    assert set(path.run_starts) <= set(path.turning_index)
    assert set(path.run_starts[1:] - 1) <= set(path.turning_index)


@pytest.mark.parametrize(
    ("points", "match"),
    [
        (np.zeros((3, 3)), "does not move"),
        (np.zeros((1, 3)), "does not move"),
        (np.zeros((3, 2)), r"expected shape \(N, 3\)"),
        (np.array([[0, 0, 0], [np.nan, 0, 0]]), "finite"),
    ],
)
def test_turning_points_reject_bad_polylines(points: np.ndarray, match: str) -> None:
    with pytest.raises(InputError, match=match):
        turning_points(points)


@pytest.mark.parametrize("threshold", [-1.0, 180.0, math.nan, "30"])
def test_turning_points_reject_bad_threshold(threshold: object) -> None:
    with pytest.raises(InputError, match="threshold_deg"):
        turning_points(np.eye(3), threshold)


# ----------------------------------------------------------------------------- Toolpath
def test_toolpath_arrays_are_read_only_and_input_is_copied() -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    path = Toolpath.from_polyline(pts, source="demo")
    pts[0, 0] = 99.0
    assert path.points[0, 0] == 0.0
    assert path.source == "demo"
    for name in ("points", "run_starts", "turning_index", "turning_points", "travel"):
        array = getattr(path, name)
        assert not array.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0
    np.testing.assert_array_equal(path.turning_points, path.points[path.turning_index])
    with pytest.raises(AttributeError, match="cannot assign to field 'points'"):
        path.points = pts  # type: ignore[misc]


@pytest.mark.parametrize("starts", [[1], [0, 0], [0, 3], [0, 2, 1], []])
def test_toolpath_rejects_bad_run_starts(starts: list[int]) -> None:
    with pytest.raises(InputError, match="run_starts"):
        Toolpath.from_polyline(np.eye(3), run_starts=starts)
