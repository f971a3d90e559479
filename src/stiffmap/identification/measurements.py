"""Deflection measurement CSV files: one loaded test per row, for joint-stiffness identification.

The file has a header line naming its columns, in any order (names case-insensitive, spaces
around names and values ignored, blank lines skipped):

* ``j1_deg … j6_deg``: the pose, controller joint values in degrees (required);
* ``fx_N, fy_N, fz_N``: the force applied to the robot at the TCP, base frame, N (required);
  ``mx_Nmm, my_Nmm, mz_Nmm``: the moment, N·mm (optional, the three together);
* ``dx_mm, dy_mm, dz_mm``: the measured TCP displacement from unloaded to loaded, base frame,
  mm (required in a measurement file, absent from a plan); ``rx_rad, ry_rad, rz_rad``: the
  measured rotation of the TCP frame as a rotation vector in the base frame, rad (optional);
* ``sigma_mm``, ``sigma_rad``: standard deviations of the measured translations and rotations
  (optional; ``sigma_rad`` only with rotations).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from stiffmap.errors import InputError
from stiffmap.limits import MAX_TEXT_BYTES, open_input
from stiffmap.paths.pointcsv import is_number, numeric_rows, shown, text_lines
from stiffmap.validate import display_name

__all__ = ["Measurements", "measurements_csv", "read_measurements", "write_measurements"]

JOINTS = tuple(f"j{i}_deg" for i in range(1, 7))
FORCE = ("fx_N", "fy_N", "fz_N")
MOMENT = ("mx_Nmm", "my_Nmm", "mz_Nmm")
TRANSLATION = ("dx_mm", "dy_mm", "dz_mm")
ROTATION = ("rx_rad", "ry_rad", "rz_rad")
SIGMA = ("sigma_mm", "sigma_rad")
_ALL = JOINTS + FORCE + MOMENT + TRANSLATION + ROTATION + SIGMA
_BY_LOWER = {name.lower(): name for name in _ALL}
_GROUPS = {"moment": MOMENT, "rotation": ROTATION}
MAX_JOINT_DEG = 1e4
"""Largest accepted |controller joint value|, degrees."""
MAX_WRENCH = 1e12
"""Largest accepted |force| (N) or |moment| (N·mm)."""
MAX_DISPLACEMENT = 1e6
"""Largest accepted |displacement| (mm) or |rotation| (rad)."""
MIN_SIGMA = 1e-12
"""Smallest accepted standard deviation, mm or rad: a smaller one is no instrument's (a
femtometre), and its weight ``1/σ`` overflows the least-squares products."""


@dataclass(frozen=True, eq=False)
class Measurements:
    """Loaded tests of a robot: poses, wrenches and (for measurements, not plans) displacements.

    Attributes
    ----------
    joints_deg
        ``(n, 6)`` controller joint values, degrees.
    wrench
        ``(n, 6)`` wrench applied to the robot at the TCP, base frame: force N, moment N·mm
        (zero moment when the file has none).
    displacement
        ``(n, 6)`` measured TCP displacement, base frame: translation mm, rotation vector rad;
        the rotation columns are NaN when not measured; ``None`` for a plan.
    sigma_mm, sigma_rad
        ``(n,)`` standard deviations of the translations (mm) and rotations (rad), or ``None``.
    has_moments, has_rotations
        Whether the file gives the moment and the rotation columns (in a plan: whether
        rotations are to be measured, i.e. it has ``sigma_rad``).
    lines
        ``(n,)`` line number of each test in its file (1-based; 0 when not read from a file).
    source
        The file's name, for messages and provenance.
    """

    joints_deg: NDArray[np.float64]
    wrench: NDArray[np.float64]
    displacement: NDArray[np.float64] | None = None
    sigma_mm: NDArray[np.float64] | None = None
    sigma_rad: NDArray[np.float64] | None = None
    has_moments: bool = False
    has_rotations: bool = False
    lines: NDArray[np.int64] | None = None
    source: str = "<measurements>"

    @property
    def n_tests(self) -> int:
        """Number of tests (rows)."""
        return len(self.joints_deg)

    @property
    def line_numbers(self) -> NDArray[np.int64]:
        """``(n,)`` file line of each test (1-based), or the row number when not from a file."""
        if self.lines is None:
            return np.arange(1, self.n_tests + 1)
        return self.lines


def read_measurements(path: str | PathLike[str], *, displacements: bool = True) -> Measurements:
    """Read a measurement file (``displacements=True``) or an experiment plan (``False``).

    Parameters
    ----------
    path
        The CSV file (format in the module docstring and ``docs/identify.md``).
    displacements
        Whether the displacement columns are required (a measurement file) or forbidden
        (a plan, as ``stiffmap identify --plan`` writes it).

    Returns
    -------
    Measurements
        Every row of the file; see :class:`Measurements` for shapes and units.

    Raises
    ------
    InputError
        One line naming the file, the line and the column: a missing, unknown or repeated
        column, an incomplete group (mx/my/mz, rx/ry/rz), a value that is not a finite number
        within range, a standard deviation that is not positive, a row of the wrong length,
        no data row, a file that is not UTF-8 text.
    """
    source = display_name(path)
    handle = open_input(path, source, "measurement CSV", MAX_TEXT_BYTES)
    with handle:
        reader = csv.reader(text_lines(handle, source, "measurement CSV"), strict=True)
        try:
            columns = _read_header(reader, source, displacements)
            rows, lines = _read_rows(reader, columns, source)
        except csv.Error as exc:
            raise InputError(source, f"line {reader.line_num}", f"not a CSV line: {exc}") from None
    if not rows:
        raise InputError(source, None, "no data rows after the header")
    table = np.array(rows, dtype=float)

    def cols(names: tuple[str, ...]) -> NDArray[np.float64]:
        return table[:, [columns.index(n) for n in names]]

    has_moments = MOMENT[0] in columns
    # In a plan, a sigma_rad column says that rotations are to be measured.
    has_rotations = (ROTATION[0] if displacements else SIGMA[1]) in columns
    n = len(table)
    wrench = np.hstack([cols(FORCE), cols(MOMENT) if has_moments else np.zeros((n, 3))])
    displacement = None
    if displacements:
        rot = cols(ROTATION) if has_rotations else np.full((n, 3), np.nan)
        displacement = np.hstack([cols(TRANSLATION), rot])
    return Measurements(
        joints_deg=cols(JOINTS),
        wrench=wrench,
        displacement=displacement,
        sigma_mm=cols(SIGMA[:1])[:, 0] if SIGMA[0] in columns else None,
        sigma_rad=cols(SIGMA[1:])[:, 0] if SIGMA[1] in columns else None,
        has_moments=has_moments,
        has_rotations=has_rotations,
        lines=np.array(lines, dtype=np.int64),
        source=source,
    )


def _read_header(reader: Iterator[list[str]], source: str, displacements: bool) -> list[str]:
    """Canonical column names of the header line, checked."""
    header = next(reader, None)
    while header is not None and not any(cell.strip() for cell in header):
        header = next(reader, None)
    kind = "measurement" if displacements else "plan"
    expected = (
        "expected a header naming the columns j1_deg..j6_deg, fx_N,fy_N,fz_N"
        + (", dx_mm,dy_mm,dz_mm" if displacements else "")
        + " (see docs/identify.md)"
    )
    if header is None:
        raise InputError(source, None, f"the file is empty: {expected}")
    where = f"line {reader.line_num}"
    if all(is_number(cell) for cell in header):
        raise InputError(source, where, f"no header: {expected}, got {shown(','.join(header))}")
    names: list[str] = []
    for position, cell in enumerate(header, 1):
        name = _BY_LOWER.get(cell.strip().lower())
        if name is None:
            raise InputError(
                source, where, f"unknown column {shown(cell.strip())} (column {position}): "
                f"{expected}"
            )  # fmt: skip
        if name in names:
            raise InputError(source, where, f"column {name!r} is named twice")
        names.append(name)
    needed = JOINTS + FORCE + (TRANSLATION if displacements else ())
    missing = [name for name in needed if name not in names]
    if missing:
        raise InputError(source, where, f"missing column {', '.join(missing)}: {expected}")
    if not displacements:
        given = [name for name in TRANSLATION + ROTATION if name in names]
        if given:
            raise InputError(
                source, where, f"a {kind} has no displacement columns, got {', '.join(given)}"
            )
    for group, members in _GROUPS.items():
        present = [name for name in members if name in names]
        if present and len(present) != 3:
            raise InputError(
                source, where, f"the {group} columns {', '.join(members)} must be given together"
            )
    if SIGMA[1] in names and ROTATION[0] not in names and displacements:
        raise InputError(source, where, "column 'sigma_rad' needs the rotation columns rx_rad..")
    return names


def _limit(name: str) -> tuple[float, bool]:
    """Largest |value| of a column and whether it must be positive."""
    if name in JOINTS:
        return MAX_JOINT_DEG, False
    if name in FORCE + MOMENT:
        return MAX_WRENCH, False
    return MAX_DISPLACEMENT, name in SIGMA


def _read_rows(
    reader: Iterator[list[str]], columns: list[str], source: str
) -> tuple[list[list[float]], list[int]]:
    """Values of every data row, checked, and each row's line number."""
    rows: list[list[float]] = []
    lines: list[int] = []
    bounds = [(limit, positive, f"{limit:g}") for limit, positive in map(_limit, columns)]
    sigmas = [i for i, name in enumerate(columns) if name in SIGMA]
    for numbers in numeric_rows(reader, columns, bounds, source):
        for i in sigmas:
            if numbers[i] < MIN_SIGMA:
                raise InputError(
                    source,
                    f"line {reader.line_num}, column {columns[i]}",
                    f"expected a standard deviation ≥ {MIN_SIGMA:g}, got {numbers[i]:g}",
                )
        rows.append(numbers)
        lines.append(reader.line_num)
    return rows, lines


def measurements_csv(data: Measurements) -> str:
    """Tests as the text of a CSV file that :func:`read_measurements` reads back.

    The columns are the joints, the force, the moment when ``data.has_moments``, the
    displacement when ``data.displacement`` is given (rotations when ``data.has_rotations``)
    and the standard deviations given. Values are written in the shortest form that reads back
    to the same float; every cell is a number.
    """
    header = list(JOINTS + FORCE)
    parts = [data.joints_deg, data.wrench[:, :3]]
    if data.has_moments:
        header += MOMENT
        parts.append(data.wrench[:, 3:])
    if data.displacement is not None:
        header += TRANSLATION
        parts.append(data.displacement[:, :3])
        if data.has_rotations:
            header += ROTATION
            parts.append(data.displacement[:, 3:])
    for name, sigma in zip(SIGMA, (data.sigma_mm, data.sigma_rad), strict=True):
        if sigma is not None:
            header.append(name)
            parts.append(np.asarray(sigma, dtype=float)[:, None])
    table = np.hstack(parts)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(table.tolist())
    return text.getvalue()


def write_measurements(path: str | PathLike[str], data: Measurements) -> None:
    """Write tests as a CSV file (:func:`measurements_csv`) that :func:`read_measurements`
    reads back."""
    try:
        with open(path, "w", encoding="utf-8", newline="") as handle:
            handle.write(measurements_csv(data))
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the file: {exc.strerror or exc}") from None
