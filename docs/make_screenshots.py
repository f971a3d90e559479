"""Draw the README's screenshots again: the built-in study's report.html, the identification
report of docs/identify-example.csv, and the compensation cell of KUKA's KR 10 R1100 sixx drawn
from its visual meshes, in headless Chromium.

The KUKA meshes are not in this repository: give the folder that holds ROS-Industrial's
``kuka_experimental`` checkout (its ``kuka_kr10_support/meshes``; BSD-licensed), e.g.

    .venv/bin/python docs/make_screenshots.py --kuka ~/src/kuka_experimental

Writes docs/report.png, docs/identification.png and docs/cell-kuka-kr10.png.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from stiffmap.compensate import compensate
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.paths.placement import Placement
from stiffmap.paths.toolpath import zigzag
from stiffmap.reference.loads import ToolLoad
from stiffmap.report.compensation import compensation_page, compensation_section

DOCS = Path(__file__).resolve().parent
VENDOR = DOCS.parent / "tests" / "data" / "vendor"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--no-first-run", "--disable-quic", "--hide-scrollbars",
         "--virtual-time-budget=20000"]  # fmt: skip
KR10_STIFFNESS = [1e6, 1e6, 5e5, 1e5, 1e5, 5e4]  # N·m/rad, the tests' placeholder values


def screenshot(page: Path, png: Path, size: tuple[int, int], work: Path) -> None:
    """``page`` rendered into ``png`` at a ``size`` window (px)."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        sys.exit("make_screenshots.py: chromium is not installed")
    subprocess.run(
        [chromium, *FLAGS, f"--user-data-dir={work / 'profile'}",
         f"--window-size={size[0]},{size[1]}", f"--screenshot={png}", page.as_uri()],
        check=True, capture_output=True,
    )  # fmt: skip
    print(f"wrote {png}")


def stiffmap(*args: str, cwd: Path) -> None:
    exe = Path(sys.executable).parent / "stiffmap"
    subprocess.run([str(exe), *args], check=True, cwd=cwd, capture_output=True)


def kuka_cell(kuka: Path, work: Path) -> Path:
    """The compensation page of the KR 10 with kuka_experimental's visual meshes."""
    ws = work / "ws"
    shutil.copytree(VENDOR / "kuka_kr10_support", ws / "kuka_kr10_support")
    visual = Path("kuka_kr10_support/meshes/kr10r1100sixx/visual")
    shutil.copytree(kuka / visual, ws / visual)
    robot = robot_from_urdf(ws / "kuka_kr10_support/urdf/kr10r1100sixx.xacro",
                            packages=[ws, VENDOR], stiffness=KR10_STIFFNESS)  # fmt: skip
    path = zigzag(200.0, 200.0, 40.0, 20.0, 30.0, 0.3)
    comp = compensate(robot, path, Placement(np.array([650.0, -100.0, 200.0]), 0.0),
                      ToolLoad(mass_kg=8.0))  # fmt: skip
    page = work / "cell.html"
    section = compensation_section(comp, robot, "KUKA KR 10 R1100 sixx, 8 kg tool")
    page.write_text(compensation_page(section, "KR 10 cell"))
    return page


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kuka", type=Path, required=True, help="kuka_experimental checkout")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        stiffmap("study", "--out", "study", cwd=work)
        screenshot(work / "study" / "report.html", DOCS / "report.png", (1200, 1500), work)
        shutil.copy(DOCS / "identify-example.csv", work)
        stiffmap("identify", "nachi-sc300f-02", "identify-example.csv", "--out", "identified",
                 cwd=work)  # fmt: skip
        screenshot(work / "identified" / "identification.html", DOCS / "identification.png",
                   (1200, 800), work)  # fmt: skip
        screenshot(kuka_cell(args.kuka.expanduser(), work), DOCS / "cell-kuka-kr10.png",
                   (1200, 1250), work)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
