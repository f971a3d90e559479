"""Writing outputs into a folder: the lock, atomic writes, the manifest, and every file in order.

Every command that writes an output folder (``study``, ``optimise``, ``compensate``,
``identify`` in each mode) holds it with :func:`output_folder` and writes through
:meth:`OutputFolder.write`: atomically (a temporary name in the same folder, then a rename),
so an interrupted run never leaves a half-written file; no link is followed and every file
lands directly in the output folder, under a name of the command's table
(:data:`~stiffmap.report.files.OUTPUT_NAMES`) derived from a slug of the names
(:mod:`stiffmap.report.files`). A manifest lists what stiffmap wrote, and ``--force``
removes those files only: never a user's file, never an input of the run.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import secrets
import stat
import tomllib
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from stiffmap.errors import InputError, StiffmapError
from stiffmap.optimise import optimum_json
from stiffmap.report import figures, html, tables
from stiffmap.report.files import (
    LOCK_NAME,
    MANIFEST_NAME,
    OUTPUT_NAMES,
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
    "Content",
    "Inputs",
    "OutputFolder",
    "WriteError",
    "atomic_write",
    "input_files",
    "output_folder",
    "save_study",
    "write_outputs",
]

Content = bytes | str | Iterable[bytes]
"""What an output holds: text, bytes, or pieces of bytes for a long one."""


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
    (:func:`stiffmap.report.files.write_file`); ``inside``, the folder it must land in.
    For a single file outside an output folder (``evaluate --csv``, ``robot show``)."""
    return write_file(Path(path), _encode(data), inside=inside)


class Inputs:
    """The files a run reads, told apart by resolved path and by (device, inode)."""

    def __init__(self, paths: Iterable[str | os.PathLike[str]] = ()) -> None:
        self.paths: set[str] = set()
        self.ids: set[tuple[int, int]] = set()
        for p in paths:
            try:
                info = os.stat(p)
            except (OSError, ValueError):
                continue
            self.paths.add(os.path.realpath(p))
            self.ids.add((info.st_dev, info.st_ino))

    def holds(self, path: Path) -> bool:
        """Whether the entry ``path`` (not followed if a link) is, or resolves to, an input."""
        try:
            info = os.lstat(path)
        except FileNotFoundError:
            return False
        return (info.st_dev, info.st_ino) in self.ids or os.path.realpath(path) in self.paths


def input_files(study: Study) -> list[Path]:
    """The files a study was read from that exist: the study file, its path, G-code and
    point-load files, and every file its text names (robot, URDF and stiffness files),
    relative names taken from the study file's folder."""
    names: list[object] = [study.source]
    for case in study.cases:
        names += [case.path.source, case.gcode, case.point_loads]
    base = Path(study.source).parent if os.path.isfile(study.source) else None
    if base is not None:
        try:
            doc = tomllib.loads(study.text)
        except (tomllib.TOMLDecodeError, RecursionError):  # pragma: no cover - parsed before
            doc = {}
        names += [base / s for s in _strings(doc)]
    found: dict[str, Path] = {}
    for n in names:
        if isinstance(n, str | Path) and str(n) and os.path.isfile(n):
            found.setdefault(os.path.realpath(n), Path(n))
    return list(found.values())


def _strings(value: object) -> Iterator[str]:
    """Every string in a parsed TOML document."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)


@dataclass
class OutputFolder:
    """An output folder held by one run (:func:`output_folder`): where it is, the command
    whose names it may write (:data:`~stiffmap.report.files.OUTPUT_NAMES`), the run's random
    id, the manifest and the run's inputs. ``folder / name`` is the path of an output."""

    path: Path
    command: str
    run: str
    manifest: Manifest
    inputs: Inputs = field(default_factory=Inputs)

    def __fspath__(self) -> str:
        return os.fspath(self.path)

    def __str__(self) -> str:
        return str(self.path)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def write(self, name: str, data: Content) -> Path:
        """Write the output ``name`` (a name of this command's table) atomically and record
        it in the manifest. A file already there that this folder's runs did not write, or
        that is an input of this run, is refused (``InputError``)."""
        if not OUTPUT_NAMES[self.command].fullmatch(name):
            raise ValueError(f"{name!r} is not an output name of {self.command!r}")
        path = self.path / name
        if os.path.lexists(path):
            if self.inputs.holds(path):
                raise InputError(path, None, "is an input of this run; refusing to overwrite it")
            if not self.manifest.owns(name):
                raise InputError(
                    path, None, "was not written by stiffmap; refusing to overwrite it"
                )
        raw = _encode(data) if isinstance(data, bytes | str) else data
        record = partial(self.manifest.record, name, run=self.run, command=self.command)
        return write_file(path, raw, inside=self.path, on_written=record)

    def write_all(
        self,
        plan: list[tuple[str, Callable[[], Content]]],
        on_written: Callable[[Path], None] | None = None,
    ) -> list[Path]:
        """Write every ``(name, make)`` of ``plan`` in order, each made only when its turn
        comes; ``on_written`` is called after each file. A failed write (a full disk) raises
        :class:`WriteError` naming what was and was not written. Returns the paths."""
        written: list[Path] = []
        for k, (name, make) in enumerate(plan):
            try:
                path = self.write(name, make())
            except OSError as exc:
                done = [p.name for p in written]
                raise WriteError(self / name, exc, done, [n for n, _ in plan[k:]]) from exc
            written.append(path)
            if on_written is not None:
                on_written(path)
        return written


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
def output_folder(
    out: Path,
    *,
    force: bool,
    inputs: Iterable[str | os.PathLike[str]] = (),
    command: str = "study",
) -> Iterator[OutputFolder]:
    """Create ``out`` and hold it for one run of ``command`` (a key of
    :data:`~stiffmap.report.files.OUTPUT_NAMES`).

    Another run writing into the same folder at the same time is refused (an advisory
    ``flock`` on :data:`LOCK_NAME`, released when the run ends, however it ends); a folder
    that already holds files is refused unless ``force``, which removes the files stiffmap
    wrote there (its manifest) except ``inputs``, and refuses a file of one of the command's
    output names that stiffmap did not write or that is an input. Other files stay. Nothing
    is removed unless nothing is refused. Temporary files of a killed run are removed.
    """
    if command not in OUTPUT_NAMES:
        raise ValueError(f"unknown command {command!r}")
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
            if is_own_temporary(name) and stat.S_ISREG(os.lstat(out / name).st_mode):
                os.unlink(out / name)
        names = sorted(set(os.listdir(out)) - {LOCK_NAME, MANIFEST_NAME})
        if names and not force:
            raise InputError(out, None, "folder is not empty; pass --force to overwrite its files")
        held = Inputs(inputs)
        _clear(out, manifest, names, held, command)
        yield OutputFolder(out, command, secrets.token_hex(16), manifest, held)
    finally:
        os.close(fd)


def _clear(out: Path, manifest: Manifest, names: list[str], inputs: Inputs, command: str) -> None:
    """Remove what stiffmap wrote in ``out`` but the inputs; first refuse any file of one of
    ``command``'s output names that stiffmap did not write or that is an input."""
    mine = OUTPUT_NAMES[command]
    removable = []
    for name in names:
        is_input = inputs.holds(out / name)
        if not is_input and manifest.owns(name):
            removable.append(name)
        elif mine.fullmatch(name):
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
    for name in removable:
        manifest.remove(name)
    manifest.forget_missing()
    manifest.save()


def _optimum(result: StudyResult) -> str:
    text = json.dumps(optimum_json(result.study, result.optima), indent=2, allow_nan=False)
    return text + "\n"


def _plan(result: StudyResult) -> list[tuple[str, Callable[[], Content]]]:
    """Every output of ``result``: its file name and how to make it (its content, or pieces of
    it for a long one), in order."""
    plan: list[tuple[str, Callable[[], Content]]] = [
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
    result: StudyResult, out: OutputFolder, on_written: Callable[[Path], None] | None = None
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
    return out.write_all(_plan(result), on_written)


def save_study(result: StudyResult, out: str | Path, *, force: bool = False) -> list[Path]:
    """Write every output of ``result`` into the folder ``out`` (:func:`write_outputs`).

    A non-empty ``out`` is refused unless ``force``; so is a folder another run is writing.
    Returns the paths written, in order.
    """
    inputs = input_files(result.study)
    with output_folder(Path(out), force=force, inputs=inputs) as folder:
        return write_outputs(result, folder)
