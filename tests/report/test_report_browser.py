"""report.html in a real browser: headless Chromium loads it offline, draws the 3-D map, logs
no console error, and every figure's text fits (:mod:`plotly_text`)."""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import pytest
from plotly_text import figures_of, problems, with_probe

from stiffmap.model.robot import Robot
from stiffmap.optimise import optimise_study
from stiffmap.report import save_study
from stiffmap.study import OptimiserSettings, RobotChoice, paper_study, run_study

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


def render(page: Path, profile: Path, *flags: str) -> tuple[str, list[str]]:
    """The DOM headless Chromium built from ``page`` (scripts removed) and its console errors;
    ``flags`` are more Chromium switches (``--window-size=W,H``; the default window is 800 px
    wide)."""
    proc = subprocess.run(
        [CHROMIUM, *FLAGS, *flags, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = re.sub(r"<script[^>]*>.*?</script>", "", proc.stdout, flags=re.DOTALL)
    console_errors = [
        line for line in proc.stderr.splitlines()
        if re.search(r":(ERROR|FATAL):CONSOLE", line) or "Uncaught" in line
    ]  # fmt: skip
    return dom, console_errors


def test_report_opens_offline_and_draws_the_3d_map(tmp_path: Path) -> None:
    out = tmp_path / "out"
    save_study(run_study(paper_study()), out)
    html = (out / "report.html").read_text()
    # Nothing is fetched: no script, style sheet or image comes from a URL.
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?(https?:)?//", html)
    dom, console_errors = render(with_probe(out / "report.html", tmp_path / "probe.html"),
                                 tmp_path / "profile")  # fmt: skip
    # Plotly rendered: a WebGL scene for the 3-D map and SVG for the orientation charts.
    assert dom.count('class="gl-container"') >= 1
    assert dom.count('class="main-svg"') >= 3
    assert "WebGL is not supported" not in dom
    assert console_errors == []
    drawn = figures_of(dom)
    assert len(drawn) == 5  # the map; per study, the orientation and the deflection charts
    assert sum(len(f["scenes"]) for f in drawn) == 1  # the map's scene, its edges checked
    assert problems(drawn) == []


def test_report_of_a_comparison_with_optimum_and_deflection(tmp_path: Path) -> None:
    """The sections beyond the paper draw too: deflection along the path, the robot
    comparison, the optimisation's convergence."""
    study = paper_study()
    study = replace(
        study,
        cases=study.cases[:1],
        others=(RobotChoice(Robot.preset("abb-irb2400"), "front-up"),),
        optimiser=OptimiserSettings(maxiter=5),
    )
    result = run_study(study)
    result = replace(result, optima=optimise_study(study, result))
    out = tmp_path / "out"
    save_study(result, out)
    # A wide window here, the default 800 px one above: the text fits at both widths.
    dom, console_errors = render(with_probe(out / "report.html", tmp_path / "probe.html"),
                                 tmp_path / "profile", "--window-size=1280,1000")  # fmt: skip
    for title in ("TCP deflection under the load", "Best placement per robot",
                  "Placement optimisation: best value per generation"):  # fmt: skip
        assert title in dom
    assert console_errors == []
    drawn = figures_of(dom)
    assert min(f["box"][2] - f["box"][0] for f in drawn) > 1000  # drawn wide
    assert problems(drawn) == []
