"""The compensation report's 3-D cell scene in headless Chromium: offline, drawn, no errors."""

from __future__ import annotations

import re
from pathlib import Path

from test_report_browser import pytestmark, render  # noqa: F401  (skip without chromium)

from stiffmap.cli import main


def test_cell_scene_opens_offline(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert main(["compensate", "--out", str(out), "--at", "0", "1500", "1000"]) == 0
    html = (out / "report.html").read_text()
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?(https?:)?//", html)
    dom, errors = render(out / "report.html", tmp_path / "profile")
    assert dom.count('class="gl-container"') >= 1  # the cell scene (WebGL)
    assert "robot at path point" in dom  # the slider's label
    assert errors == []
