"""Bounded outputs: report.html cuts a long study text with a note; the points CSV is
written in pieces; path figures draw at most a limit of points."""

from __future__ import annotations

import hashlib
import html
import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stiffmap.report import save_study, tables
from stiffmap.report.figures import along_path
from stiffmap.report.files import MANIFEST_NAME, slug
from stiffmap.report.html import MAX_EMBEDDED_CHARS, report_html
from stiffmap.study import load_study, run_study

from conftest import zigzag_study


def _result_of(path: Path, text: str):
    path.write_text(text)
    return run_study(load_study(path))


def test_a_long_study_text_is_cut_with_a_note(tmp_path: Path) -> None:
    # A tiny study (2 placements) whose file is long: 200,000 characters of comments.
    comment = "".join(f"# comment line {k:06d} <&>\n" for k in range(8000))
    text = zigzag_study() + comment + "# the last line\n"
    assert len(text) > 2 * MAX_EMBEDDED_CHARS
    result = _result_of(tmp_path / "long.toml", text)
    assert result.study.text == text
    page = report_html(result)
    assert (
        f"<p class='warn'>The study file has {len(text):,} characters; the first "
        f"{MAX_EMBEDDED_CHARS:,} are shown.</p>"
    ) in page
    assert f"<pre>{html.escape(text[:MAX_EMBEDDED_CHARS])}</pre>" in page
    assert "the last line" not in page
    assert html.escape(text[MAX_EMBEDDED_CHARS : MAX_EMBEDDED_CHARS + 30]) not in page
    # The page stays far smaller than the text it was given beyond the cap.
    short = report_html(_result_of(tmp_path / "short.toml", zigzag_study()))
    assert len(page) - len(short) < 1.5 * MAX_EMBEDDED_CHARS


@pytest.mark.parametrize("extra", [0, 1])
def test_a_text_at_the_cap_is_shown_whole(tmp_path: Path, extra: int) -> None:
    head = zigzag_study()
    filler = MAX_EMBEDDED_CHARS - len(head) - 2 + extra  # "#" ... "\n"
    text = head + "#" + "x" * filler + "\n"
    assert len(text) == MAX_EMBEDDED_CHARS + extra
    page = report_html(_result_of(tmp_path / "edge.toml", text))
    cut = "are shown.</p>" in page
    assert cut == (extra == 1)
    assert (f"<pre>{html.escape(text)}</pre>" in page) == (extra == 0)


def test_the_points_csv_in_pieces_is_the_whole_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = _result_of(tmp_path / "s.toml", zigzag_study())
    case = result.study.cases[0]
    detail = result.details[case.name]
    row = result.table.loc[detail.best_row]
    # Independently: the whole table at once, placed by hand (Rz(angle) about the vertical).
    c, s = np.cos(np.radians(row["angle_deg"])), np.sin(np.radians(row["angle_deg"]))
    local = case.path.turning_points
    whole = pd.DataFrame(
        {
            "point": np.arange(1, len(local) + 1),
            "x": row["x"] + c * local[:, 0] - s * local[:, 1],
            "y": row["y"] + s * local[:, 0] + c * local[:, 1],
            "z": row["z"] + local[:, 2],
            "tool_angle_deg": detail.best_tool_angles,
            "value": detail.best_values,
            "status": "ok",
        }
    )
    expected = pd.read_csv(io.StringIO(whole.to_csv(index=False)))
    monkeypatch.setattr(tables, "POINTS_CSV_ROWS", 7)  # 48 points: 7 pieces
    pieces = list(tables.path_points_csv_chunks(result, case))
    assert len(pieces) == 7 and pieces[0].startswith(b"point,x,y,z,")
    assert sum(p.startswith(b"point,") for p in pieces) == 1
    got = pd.read_csv(io.BytesIO(b"".join(pieces)))
    pd.testing.assert_frame_equal(got, expected, rtol=1e-12, atol=1e-9)
    # Written through the writer: the same bytes, and the manifest holds their digest.
    out = tmp_path / "out"
    written = save_study(result, out)
    name = f"points-{slug(case.name)}.csv"
    assert out / name in written
    raw = (out / name).read_bytes()
    assert raw == b"".join(pieces)
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["files"][name]["sha256"] == hashlib.sha256(raw).hexdigest()


@pytest.mark.parametrize(
    ("n", "limit", "k"), [(5, 10, 1), (10, 10, 1), (11, 10, 2), (10**7, 20_000, 500)]
)
def test_along_path_draws_at_most_the_limit(n: int, limit: int, k: int) -> None:
    values = np.arange(n, dtype=float) * 2.0
    numbers, drawn, step = along_path(values, limit)
    assert step == k and len(drawn) <= limit and len(numbers) == len(drawn)
    assert numbers[0] == 1 and numbers[-1] > n - k
    np.testing.assert_array_equal(drawn, 2.0 * (numbers - 1))  # point numbers are 1-based
