"""Writing a study's outputs into a folder: the lock, atomic writes, and every file in order.

Every file is written atomically (a temporary name in the same folder, then a rename), so an
interrupted run never leaves a half-written file; no link is followed and every file lands
directly in the output folder, under a name derived from a slug of the study's names
(:mod:`stiffmap.report.files`). A manifest lists what stiffmap wrote, and ``--force`` removes
those files only: never a user's file, never an input of the run.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from stiffmap.errors import InputError, StiffmapError
from stiffmap.optimise import optimum_json
from stiffmap.report import figures, html, tables
from stiffmap.report.files import (
    LOCK_NAME,
    MANIFEST_NAME,
    OUTPUT_NAME,
    Manifest,
    is_own_temporary,
    open_lock,
    slug,
    write_file,
)

if TYPE_CHECKING:
    from stiffmap.study.results import StudyResult
    from stiffmap.study.spec import Study

__all__ = [
    "LOCK_NAME",
    "WriteError",
    "atomic_write",
    "input_files",
    "output_folder",
    "save_study",
    "write_outputs",
]


class WriteError(StiffmapError):
    """An output could not be written (a full disk, say): which files were, which were not."""

    def __init__(self, path: Path, exc: OSError, written: list[str], missing: list[str]) -> None:
        self.written = written
        self.missing = missing
        problem = os.strerror(exc.errno) if exc.errno else str(exc)
        super().__init__(
            f"{path}: {problem}; written: {', '.join(written) or 'none'}; "
            f"not written: {', '.join(missing)}"
        )


def _encode(data: bytes | str) -> bytes:
    # A file name with a byte that is not UTF-8 arrives as a surrogate: written escaped.
    return data.encode("utf-8", "backslashreplace") if isinstance(data, str) else data


def atomic_write(path: Path, data: bytes | str, *, inside: Path | None = None) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename, never through a link
    (:func:`stiffmap.report.files.write_file`); ``inside``, the folder it must land in."""
    return write_file(Path(path), _encode(data), inside=inside)


def input_files(study: Study) -> list[Path]:
    """The files a study was read from that exist: the study file and its path files."""
    names = [study.source, *(c.path.source for c in study.cases)]
    return [Path(n) for n in names if isinstance(n, str) and os.path.isfile(n)]


def _check_out(out: Path) -> None:
    if os.path.islink(out) and not out.exists():
        try:
            out.stat()
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise InputError(out, None, "is a symbolic link in a loop") from None
        raise InputError(out, None, "is a symbolic link to nothing (dangling)")
    if out.exists() and not out.is_dir():
        raise InputError(out, None, "exists and is not a folder")


@contextmanager
def output_folder(out: Path, *, force: bool, inputs: Iterable[Path] = ()) -> Iterator[Path]:
    """Create ``out`` and hold it for one run.

    Another run writing into the same folder at the same time is refused (an advisory
    ``flock`` on :data:`LOCK_NAME`, released when the run ends, however it ends); a folder
    that already holds files is refused unless ``force``, which removes the files stiffmap
    wrote there (its manifest) and refuses a file of an output's name that stiffmap did not
    write or that is one of ``inputs``. Temporary files of a killed run are removed.
    """
    out = Path(out)
    _check_out(out)
    out.mkdir(parents=True, exist_ok=True)
    fd = open_lock(out)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(
                out,
                None,
                "another stiffmap run is writing into this folder; wait or choose another",
            ) from None
        manifest = Manifest(out)
        for name in os.listdir(out):
            if is_own_temporary(name) and os.path.isfile(out / name):
                os.unlink(out / name)
        names = sorted(set(os.listdir(out)) - {LOCK_NAME, MANIFEST_NAME})
        if names and not force:
            raise InputError(out, None, "folder is not empty; pass --force to overwrite its files")
        if force:
            _clear(out, manifest, names, inputs)
        yield out
    finally:
        os.close(fd)


def _clear(out: Path, manifest: Manifest, names: list[str], inputs: Iterable[Path]) -> None:
    """Remove what stiffmap wrote in ``out``; refuse other files with an output's name."""
    ids = {(s.st_dev, s.st_ino) for s in map(os.stat, inputs)}
    for name in names:
        info = os.lstat(out / name)
        is_input = (info.st_dev, info.st_ino) in ids
        if manifest.owns(name) and not is_input:
            manifest.remove(name)
        elif OUTPUT_NAME.fullmatch(name):
            why = (
                "is an input of this run"
                if is_input
                else "was not written by stiffmap (or was changed since)"
            )
            raise InputError(
                out / name,
                None,
                f"{why} and has the name of an output; move it or choose another --out",
            )
    manifest.files = {k: v for k, v in manifest.files.items() if os.path.lexists(out / k)}
    manifest.save()


def _optimum(result: StudyResult) -> str:
    text = json.dumps(optimum_json(result.study, result.optima), indent=2, allow_nan=False)
    return text + "\n"


def _plan(result: StudyResult) -> list[tuple[str, Callable[[], bytes | str | Iterator[bytes]]]]:
    """Every output of ``result``: its file name and how to make it (its content, or pieces of
    it for a long one), in order."""
    plan: list[tuple[str, Callable[[], bytes | str | Iterator[bytes]]]] = [
        ("results.csv", partial(tables.results_csv, result.table)),
        ("table.md", partial(tables.paper_table_markdown, result)),
    ]
    for case in result.study.cases:
        if result.details.get(case.name) is not None:
            make = partial(tables.path_points_csv_chunks, result, case)
            plan.append((f"points-{slug(case.name)}.csv", make))
    for other in result.others:
        name = f"results-{slug(other.study.robot.name)}.csv"
        plan.append((name, partial(tables.results_csv, other.table)))
    if result.others:
        plan.append(("comparison.csv", lambda: tables.results_csv(result.comparison())))
        plan.append(("comparison.md", partial(tables.comparison_markdown, result)))
    if result.optima:
        plan.append(("optimum.json", partial(_optimum, result)))
    for name, build in figures.figure_plan(result):
        plan.append((name, lambda build=build: figures.png_bytes(build())))
    plan.append(("report.html", partial(html.report_html, result)))
    return plan


def write_outputs(
    result: StudyResult, out: Path, on_written: Callable[[Path], None] | None = None
) -> list[Path]:
    """Write ``results.csv``, ``table.md``, ``points-<study>.csv`` (the best placement's
    points), the robot comparison (``comparison.csv``, ``comparison.md``, ``results-<robot>.csv``),
    ``optimum.json`` when optimised, the PNG figures and ``report.html`` into ``out``, a
    folder held by :func:`output_folder`; ``<study>`` and ``<robot>`` are slugs of the names
    (:func:`stiffmap.report.files.slug`). ``on_written`` is called after each file.

    A file of an output's name that stiffmap did not write is refused (``InputError``); a
    failed write (a full disk) raises :class:`WriteError` naming what was and was not written.
    Returns the paths written, in order.
    """
    manifest = Manifest(out)
    plan = _plan(result)
    written: list[Path] = []
    for k, (name, make) in enumerate(plan):
        path = out / name
        if os.path.lexists(path) and not manifest.owns(name):
            raise InputError(path, None, "was not written by stiffmap; refusing to overwrite it")
        made = make()
        raw = _encode(made) if isinstance(made, bytes | str) else made
        try:
            write_file(path, raw, inside=out, on_digest=partial(manifest.record, name))
        except OSError as exc:
            done = [p.name for p in written]
            raise WriteError(path, exc, done, [n for n, _ in plan[k:]]) from exc
        written.append(path)
        if on_written is not None:
            on_written(path)
    return written


def save_study(result: StudyResult, out: str | Path, *, force: bool = False) -> list[Path]:
    """Write every output of ``result`` into the folder ``out`` (:func:`write_outputs`).

    A non-empty ``out`` is refused unless ``force``; so is a folder another run is writing.
    Returns the paths written, in order.
    """
    inputs = input_files(result.study)
    with output_folder(Path(out), force=force, inputs=inputs) as folder:
        return write_outputs(result, folder)
