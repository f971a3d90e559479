"""What report.html embeds is capped: a long study file text is cut with a note."""

from __future__ import annotations

import html
from pathlib import Path

import pytest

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
