"""The compensation report's 3-D cell scene in headless Chromium: offline, drawn, no errors,
its text and scene inside the figure (:mod:`plotly_text`)."""

from __future__ import annotations

import re
from pathlib import Path

from plotly_text import figures_of, problems, with_probe
from test_report_browser import pytestmark, render  # noqa: F401  (skip without chromium)

from stiffmap.cli import main


def test_cell_scene_opens_offline(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert main(["compensate", "--out", str(out), "--at", "0", "1500", "1000"]) == 0
    html = (out / "report.html").read_text()
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?(https?:)?//", html)
    dom, errors = render(with_probe(out / "report.html", tmp_path / "probe.html"),
                         tmp_path / "profile")  # fmt: skip
    assert dom.count('class="gl-container"') >= 1  # the cell scene (WebGL)
    assert "robot at path point" in dom  # the slider's label
    assert errors == []
    drawn = figures_of(dom)
    assert [len(f["scenes"]) for f in drawn] == [0, 1]  # the chart, then the cell's scene
    assert problems(drawn) == []
