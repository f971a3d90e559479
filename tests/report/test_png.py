"""``figures.png_bytes``: one draw cropped like matplotlib's ``bbox_inches="tight"``."""

from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from stiffmap.report.figures import PNG_DPI, png_bytes


def chart() -> Figure:
    fig = Figure(figsize=(6.0, 3.0))
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [1, 4, 2], label="a line")
    ax.set_xlabel("x [mm]")
    ax.set_title("a title")
    ax.legend()
    return fig


def tight(fig: Figure) -> Image.Image:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=PNG_DPI, bbox_inches="tight", pad_inches=0.1)
    return Image.open(io.BytesIO(buffer.getvalue()))


def ink(image: Image.Image) -> tuple[int, int]:
    """Width and height of the non-white content."""
    a = np.asarray(image.convert("L")) < 250
    rows, cols = np.flatnonzero(a.any(axis=1)), np.flatnonzero(a.any(axis=0))
    return cols[-1] - cols[0] + 1, rows[-1] - rows[0] + 1


def test_cropped_like_the_tight_bounding_box() -> None:
    ours = Image.open(io.BytesIO(png_bytes(chart())))
    theirs = tight(chart())
    assert abs(ours.width - theirs.width) <= 3 and abs(ours.height - theirs.height) <= 3
    assert all(abs(a - b) <= 2 for a, b in zip(ink(ours), ink(theirs), strict=True))
    assert ours.width < 6.0 * PNG_DPI  # cropped, not the whole canvas
    assert round(ours.info["dpi"][0]) == PNG_DPI
    assert "Software" not in ours.info


def test_content_outside_the_canvas_enlarges_it() -> None:
    fig = chart()
    fig.text(1.2, 0.5, "beyond the right edge")
    image = Image.open(io.BytesIO(png_bytes(fig)))
    assert image.width > 6.0 * PNG_DPI
    assert image.width == tight(fig).width
