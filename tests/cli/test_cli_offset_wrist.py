"""`robot show` names the closed-form family of an offset-wrist arm."""

from __future__ import annotations

from pathlib import Path

import pytest

from offset_wrist_arms import ur
from stiffmap.cli import main


def test_robot_show_names_the_offset_wrist_family(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "ur5.toml"
    ur("ur5").to_file(path)
    assert main(["robot", "show", str(path), "--png", str(tmp_path / "u.png")]) == 0
    out = capsys.readouterr().out
    assert "closed-form IK: yes (offset wrist, axes 2-4 parallel)" in out
    assert "ortho-parallel" not in out
