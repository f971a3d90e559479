"""The cell draws links as closed solids: the prisms' surface checked by hand geometry."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from stiffmap.report.cell import LINK_SIDES, link_solids


def _volume(verts: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume by the divergence theorem (positive when the triangles face outwards)."""
    a, b, c = (verts[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def test_one_link_is_a_closed_prism_of_the_right_volume_and_radius() -> None:
    radius, length = 10.0, 100.0
    points = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, length], [0.0, 0.0, length]])
    verts, faces = link_solids(points, radius)
    assert faces.shape == (4 * LINK_SIDES, 3)  # the zero-length segment is left out
    directed = Counter(e for f in faces for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])))
    # Closed and consistently wound: every edge is crossed once each way.
    assert set(directed.values()) == {1}
    assert all((b, a) in directed for a, b in directed)
    rim = verts[np.abs(np.linalg.norm(verts[:, :2], axis=1) - radius) < 1e-9]
    assert len(rim) == 2 * LINK_SIDES
    polygon = 0.5 * LINK_SIDES * radius**2 * np.sin(2 * np.pi / LINK_SIDES)
    assert np.isclose(_volume(verts, faces), polygon * length, rtol=1e-12)  # facing outwards


def test_a_chain_tapers_and_every_prism_follows_its_segment() -> None:
    rng = np.random.default_rng(0)
    points = np.cumsum(rng.uniform(-300, 300, (8, 3)), axis=0)
    verts, faces = link_solids(points, 40.0)
    per = 2 * LINK_SIDES + 2
    assert len(verts) == 7 * per and len(faces) == 7 * 4 * LINK_SIDES
    radii = []
    for n, (a, b) in enumerate(itertools.pairwise(points)):
        block = verts[n * per : (n + 1) * per]
        axis = (b - a) / np.linalg.norm(b - a)
        rel = block[: 2 * LINK_SIDES] - np.repeat([a, b], LINK_SIDES, axis=0)
        np.testing.assert_allclose(rel @ axis, 0.0, atol=1e-9)  # rings perpendicular at a, b
        radii.append(np.linalg.norm(rel, axis=1))
        np.testing.assert_allclose(radii[-1], radii[-1][0], rtol=1e-12)
        np.testing.assert_allclose(block[-2:], [a, b])
    first = [r[0] for r in radii]
    assert first[0] == pytest.approx(40.0) and all(np.diff(first) < 0) and first[-1] > 20.0
