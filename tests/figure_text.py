"""Text that fits: every drawn text of a matplotlib figure inside the canvas, uncut by its clip
box, and no two overlapping.

:func:`drawn_texts` draws the figure once and records each :class:`matplotlib.text.Text` that
is really drawn (titles, axis labels, tick labels, legends, annotations, colour bars, the 3-D
axes' labels): tick labels of ticks outside the view are not drawn, so they are not counted.
:func:`assert_text_fits` is the check every figure-writing test can call;
:func:`capture_figures` collects the figures a command writes, as they go to PNG.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import matplotlib.text
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from stiffmap.report import compensation, figures, identification

TOUCH_PX = 1.0
"""Boxes may touch: an overlap of up to this many pixels either way is allowed."""


@dataclass(frozen=True)
class DrawnText:
    """One drawn text: its string, its box on the canvas (pixels) and its clip box (or None)."""

    text: str
    box: Bbox
    clip: Bbox | None


def drawn_texts(fig: Figure) -> tuple[list[DrawnText], Bbox]:
    """Every non-empty text drawn in ``fig`` (one Agg draw) and the canvas box, in pixels."""
    canvas = FigureCanvasAgg(fig)
    drawn: list[DrawnText] = []
    original = matplotlib.text.Text.draw

    def record(self: matplotlib.text.Text, renderer) -> None:
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append(DrawnText(self.get_text(), self.get_window_extent(renderer),
                                   _clip(self)))  # fmt: skip

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(matplotlib.text.Text, "draw", record)
        canvas.draw()
    return drawn, fig.bbox.frozen()


def _clip(text: matplotlib.text.Text) -> Bbox | None:
    """The box a text is clipped to when drawn (its clip box and clip path's extent, both when
    set), in pixels; None if it is not clipped."""
    if not text.get_clip_on():
        return None
    boxes = [] if text.clipbox is None else [text.clipbox.frozen()]
    path = text.get_clip_path()
    if path is not None:
        boxes.append(path.get_fully_transformed_path().get_extents())
    return Bbox.intersection(*boxes) if len(boxes) == 2 else (boxes[0] if boxes else None)


def _inside(inner: Bbox, outer: Bbox) -> bool:
    return (inner.x0 >= outer.x0 - TOUCH_PX and inner.y0 >= outer.y0 - TOUCH_PX
            and inner.x1 <= outer.x1 + TOUCH_PX and inner.y1 <= outer.y1 + TOUCH_PX)  # fmt: skip


def _overlap(a: Bbox, b: Bbox) -> bool:
    width = min(a.x1, b.x1) - max(a.x0, b.x0)
    height = min(a.y1, b.y1) - max(a.y0, b.y0)
    return width > TOUCH_PX and height > TOUCH_PX


def text_problems(fig: Figure) -> list[str]:
    """What does not fit in ``fig``: texts outside the canvas or cut by their clip box, and
    pairs of overlapping texts (one line each; empty when everything fits)."""
    texts, canvas = drawn_texts(fig)
    problems = []
    for t in texts:
        if not _inside(t.box, canvas):
            problems.append(f"{t.text!r} {_px(t.box)} is outside the canvas {_px(canvas)}")
        elif t.clip is not None and not _inside(t.box, t.clip):
            problems.append(f"{t.text!r} {_px(t.box)} is cut by its clip box {_px(t.clip)}")
    for i, a in enumerate(texts):
        for b in texts[i + 1 :]:
            if _overlap(a.box, b.box):
                problems.append(f"{a.text!r} {_px(a.box)} overlaps {b.text!r} {_px(b.box)}")
    return problems


def _px(box: Bbox) -> str:
    return f"[{box.x0:.0f}, {box.y0:.0f}, {box.x1:.0f}, {box.y1:.0f}]"


def title_of(fig: Figure) -> str:
    """A name for ``fig`` in a message: its suptitle, else its first axes' title."""
    if fig.get_suptitle():
        return fig.get_suptitle()
    return next((ax.get_title() for ax in fig.axes if ax.get_title()), "a figure")


def assert_text_fits(fig: Figure, name: str = "") -> None:
    """No text of ``fig`` outside its canvas, cut, or overlapping another."""
    problems = text_problems(fig)
    assert not problems, f"{name or title_of(fig)}:\n  " + "\n  ".join(problems)


@contextlib.contextmanager
def capture_figures() -> Iterator[list[Figure]]:
    """The figures every stiffmap writer turns into PNG within the block, in order."""
    captured: list[Figure] = []
    original = figures.png_bytes

    def keep(fig: Figure) -> bytes:
        captured.append(fig)
        return original(fig)

    with pytest.MonkeyPatch.context() as patch:
        for module in (figures, compensation, identification):
            patch.setattr(module, "png_bytes", keep)
        yield captured
