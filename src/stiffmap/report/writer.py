"""Writing a study's outputs into a folder: the lock, atomic writes, and every file in order.

Every file is written atomically (a temporary name in the same folder, then a rename), so an
interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import fcntl
import io
import json
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from stiffmap.errors import InputError
from stiffmap.optimise import optimum_json
from stiffmap.report import figures, html, tables

if TYPE_CHECKING:
    from stiffmap.study.results import StudyResult

__all__ = ["LOCK_NAME", "atomic_write", "output_folder", "save_study", "write_outputs"]

LOCK_NAME = ".stiffmap.lock"
"""A hidden file in the output folder, locked while a run writes there."""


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


@contextmanager
def output_folder(out: Path, *, force: bool) -> Iterator[Path]:
    """Create ``out`` and hold it for one run.

    Another run writing into the same folder at the same time is refused (an advisory
    ``flock`` on :data:`LOCK_NAME`, released when the run ends, however it ends); a folder
    that already holds files is refused unless ``force``.
    """
    if out.exists() and not out.is_dir():
        raise InputError(out, None, "exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    with open(out / LOCK_NAME, "a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(
                out,
                None,
                "another stiffmap run is writing into this folder; wait or choose another",
            ) from None
        if not force and any(p.name != LOCK_NAME for p in out.iterdir()):
            raise InputError(out, None, "folder is not empty; pass --force to overwrite its files")
        yield out


def write_outputs(
    result: StudyResult, out: Path, on_written: Callable[[Path], None] | None = None
) -> list[Path]:
    """Write ``results.csv``, ``table.md``, ``points-<study>.csv`` (the best placement's
    points), the robot comparison (``comparison.csv``, ``comparison.md``, ``results-<robot>.csv``),
    ``optimum.json`` when optimised, the PNG figures and ``report.html`` into ``out``, a
    folder held by :func:`output_folder`. ``on_written`` is called after each file.

    Returns the paths written, in order.
    """
    written: list[Path] = []

    def put(name: str, data: bytes | str) -> None:
        written.append(atomic_write(out / name, data))
        if on_written is not None:
            on_written(written[-1])

    put("results.csv", tables.results_csv(result.table))
    put("table.md", tables.paper_table_markdown(result))
    for case in result.study.cases:
        if result.details.get(case.name) is not None:
            put(f"points-{case.name}.csv", tables.path_points_csv(result, case))
    for other in result.others:
        put(f"results-{other.study.robot.name}.csv", tables.results_csv(other.table))
    if result.others:
        put("comparison.csv", tables.results_csv(result.comparison()))
        put("comparison.md", tables.comparison_markdown(result))
    if result.optima:
        text = json.dumps(optimum_json(result.study, result.optima), indent=2, allow_nan=False)
        put("optimum.json", text + "\n")
    for name, fig in figures.all_figures(result):
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
        put(name, buffer.getvalue())
    put("report.html", html.report_html(result))
    return written


def save_study(result: StudyResult, out: str | Path, *, force: bool = False) -> list[Path]:
    """Write every output of ``result`` into the folder ``out`` (:func:`write_outputs`).

    A non-empty ``out`` is refused unless ``force``; so is a folder another run is writing.
    Returns the paths written, in order.
    """
    with output_folder(Path(out), force=force) as folder:
        return write_outputs(result, folder)
