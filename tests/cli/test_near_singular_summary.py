"""A study whose best placement by the paper's index has a point near the wrist singularity
(θ5 = 0): flagged ``near singular`` by default, and warned of in the summary and the report;
with the threshold raised in the study file, ranked first with a warning naming the point."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import stiffmap
from stiffmap.cli import main
from stiffmap.reference.kinematics import fk

NACHI = stiffmap.Robot.preset("nachi-sc300f-02")
#: The tool-down TCP at θ5 = 0 (q = 90°, 45°, −45°, 0, 0, 90°), base frame, mm.
SINGULAR_TCP = fk(NACHI, np.radians([90.0, 45.0, -45.0, 0.0, 0.0, 90.0]))[:3, 3]
#: Four turning points; at angle 0 from position 1 the second is 1 mm from the singular TCP
#: (scaled condition number 5.3e3), the others 14 to 37; at angle 180 all are far from it.
PATH = "x,y,z\n0,0,0\n0,150,0\n0,150,100\n0,300,100\n"
POSITIONS = SINGULAR_TCP + np.array([[0.0, -149.0, 0.0], [0.0, 400.0, 0.0]])


def write_study(folder: Path, evaluation: str = "") -> Path:
    (folder / "path.csv").write_text(PATH)
    positions = ", ".join(f"[{x!r}, {y!r}, {z!r}]" for x, y, z in POSITIONS.tolist())
    study = folder / "near.toml"
    study.write_text(
        '[robot]\npreset = "nachi-sc300f-02"\nbranch = "front-up"\n'
        f'[evaluation]\nindex = "paper"\n{evaluation}\n'
        '[[study]]\nname = "near"\nangles = [0, 180]\n'
        '[study.path]\nkind = "csv"\nfile = "path.csv"\norigin = "file"\n'
        f'[study.placements]\nkind = "list"\npositions = [{positions}]\n'
    )
    return study


def run(tmp_path: Path, capsys: pytest.CaptureFixture[str], evaluation: str = ""):
    out = tmp_path / "out"
    assert main(["study", str(write_study(tmp_path, evaluation)), "--out", str(out)]) == 0
    return capsys.readouterr().out, out


def test_by_default_the_near_singular_placement_is_flagged_and_unranked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, out = run(tmp_path, capsys)
    table = pd.read_csv(out / "results.csv")
    first = table.iloc[0]  # position 1, angle 0: through the singularity's neighbourhood
    assert first["status"] == "near singular" and not first["reachable"]
    assert first["n_failed"] == 1 and first["first_failed"] == 2
    assert np.isnan(first["value"]) and np.isnan(first["rank"])
    assert table["status"].tolist()[1:] == ["ok"] * 3
    best = table[table["reachable"]].sort_values("value").iloc[-1]
    assert (best["position"], best["angle_deg"]) == (1, 180)
    assert (
        "    warning: 1 of 4 placements have a near-singular point (scaled condition number "
        "above 100): no value, no rank ([evaluation] near_singular_cond)"
    ) in text.splitlines()
    assert "dominated" not in text
    assert "placements have a near-singular point" in (out / "report.html").read_text()


def test_with_the_threshold_raised_the_best_placement_is_warned_of_naming_the_point(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, out = run(tmp_path, capsys, "near_singular_cond = 1e6")
    table = pd.read_csv(out / "results.csv")
    assert table["status"].tolist() == ["ok"] * 4
    best = table.sort_values("value").iloc[-1]
    assert (best["position"], best["angle_deg"]) == (1, 0)
    points = pd.read_csv(out / "points-near.csv")
    values = points["value"].to_numpy()
    ratio = values[1] / np.median(values)  # independent of the code under test
    assert ratio > 1e4
    x, y, z = SINGULAR_TCP + np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(points.loc[1, ["x", "y", "z"]].to_numpy(float), [x, y, z])
    warning = (
        f"    warning: the best placement's value is dominated by point 2 at ({x:.1f}, "
        f"{y:.1f}, {z:.1f}) mm (base frame): {values[1]:.6g}, ×{ratio:,.0f} the path's "
        "median; a singularity near it may decide the ranking"
    )
    assert warning in text.splitlines()
    assert "dominated by point 2" in (out / "report.html").read_text()
    # Position 1 spreads across its two angles by a factor of about 10,000: printed as a ratio.
    wide = table.pivot(index="position", columns="angle_deg", values="value")
    factor = float((wide.max(axis=1) / wide.min(axis=1)).max())
    assert factor > 1e3
    assert f"    spread across angles: up to ×{factor:,.0f}" in text


def test_a_bad_threshold_in_the_study_file_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    study = write_study(tmp_path, "near_singular_cond = 0.5")
    assert main(["study", str(study), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"stiffmap: error: {study}: evaluation.near_singular_cond: expected a condition number "
        "from 1 to 1e+06 (the singular threshold; 1e+06 turns the status off), got 0.5"
    )
