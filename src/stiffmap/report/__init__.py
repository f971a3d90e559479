"""Outputs of a study: the results table, the paper-style table, figures and an HTML report.

Every file is written atomically (a temporary name in the same folder, then a rename), so an
interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING

from stiffmap.errors import InputError

if TYPE_CHECKING:
    from stiffmap.study import StudyResult

__all__ = ["atomic_write", "write_outputs"]


def atomic_write(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def prepare_folder(out: Path, *, force: bool) -> None:
    """Create ``out``; refuse a non-empty folder unless ``force``."""
    if out.exists() and not out.is_dir():
        raise InputError(out, None, "exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise InputError(out, None, "folder is not empty; pass --force to overwrite its files")
    out.mkdir(parents=True, exist_ok=True)


def write_outputs(result: StudyResult, out: Path, *, force: bool = False) -> list[Path]:
    """Write ``results.csv``, ``table.md``, the PNG figures and ``report.html`` into ``out``.

    Returns the paths written, in order.
    """
    from stiffmap.report import figures, html, tables

    prepare_folder(out, force=force)
    written = [
        atomic_write(out / "results.csv", tables.results_csv(result.table)),
        atomic_write(out / "table.md", tables.paper_table_markdown(result)),
    ]
    for name, fig in figures.all_figures(result):
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
        written.append(atomic_write(out / name, buffer.getvalue()))
    written.append(atomic_write(out / "report.html", html.report_html(result)))
    return written
