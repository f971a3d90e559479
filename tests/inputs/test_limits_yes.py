"""``--yes`` lets a study past the evaluation cap: refused without it, run and written with it.

The cap is made small (the study's own ``[evaluation] max_evaluations``, or the default cap
patched), so that a tiny study of 2 placements × 2 angles × 48 turning points is over it.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

import stiffmap.study.parse
from stiffmap.cli import main
from stiffmap.study import load_study

from conftest import zigzag_study

HEAD = '[robot]\npreset = "nachi-sc300f-02"\n'


def _refused_then_run(path: Path, cap: int, tmp_path: Path, capsys) -> None:
    total = load_study(path).n_evaluations
    assert total == 2 * 2 * 48 > cap
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"stiffmap: error: {path}: {total:,} pose evaluations (about ")
    assert err.endswith(f"more than the limit of {cap:,}: pass --yes or raise "
                        "[evaluation] max_evaluations to run it\n")  # fmt: skip
    assert not out.exists()
    assert main(["study", str(path), "--out", str(out), "--yes"]) == 0
    assert "error" not in capsys.readouterr().err
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 4 and table["reachable"].all()
    assert (out / "report.html").stat().st_size > 0


def test_yes_runs_past_the_study_s_own_cap(tmp_path: Path, capsys) -> None:
    path = tmp_path / "small.toml"
    path.write_text(zigzag_study(head=HEAD + "[evaluation]\nmax_evaluations = 100\n"))
    assert load_study(path).max_evaluations == 100
    _refused_then_run(path, 100, tmp_path, capsys)


def test_yes_runs_past_the_default_cap(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(stiffmap.study.parse, "MAX_EVALUATIONS", 50)
    path = tmp_path / "small.toml"
    path.write_text(zigzag_study(head=HEAD))
    assert load_study(path).max_evaluations == 50
    _refused_then_run(path, 50, tmp_path, capsys)
