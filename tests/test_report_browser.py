"""report.html in a real browser: headless Chromium loads it offline, draws the 3-D map, and
logs no console error."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from stiffmap.study import paper_study, run_study

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed (.ci/run installs it)"
)

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-quic", "--enable-logging=stderr", "--v=0",
    "--virtual-time-budget=20000",
]  # fmt: skip


def test_report_opens_offline_and_draws_the_3d_map(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_study(paper_study()).save(out)
    html = (out / "report.html").read_text()
    # Nothing is fetched: no script, style sheet or image comes from a URL.
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?(https?:)?//", html)
    proc = subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom",
         (out / "report.html").as_uri()],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = re.sub(r"<script[^>]*>.*?</script>", "", proc.stdout, flags=re.DOTALL)
    # Plotly rendered: a WebGL scene for the 3-D map and SVG for the orientation charts.
    assert dom.count('class="gl-container"') >= 1
    assert dom.count('class="main-svg"') >= 3
    assert "WebGL is not supported" not in dom
    console_errors = [
        line for line in proc.stderr.splitlines()
        if re.search(r":(ERROR|FATAL):CONSOLE", line) or "Uncaught" in line
    ]  # fmt: skip
    assert console_errors == []
