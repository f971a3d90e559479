"""Points CSV files: one continuous feed polyline, optionally with the tool axis per point.

The file has a header line naming its columns, in any order: ``x, y, z`` (mm), and optionally
``i, j, k``, the unit tool axis at each point. Names are case-insensitive; spaces around
names and values are ignored; blank lines are skipped.

Numbers are plain decimals (:func:`decimal`): digits with an optional sign, one ``.`` and an
exponent ``e``/``E``; Python's other float spellings (``1_000``, ``infinity``, non-ASCII
digits) are refused, as ``0x10`` is.
"""

from __future__ import annotations

import csv
import math
from array import array
from collections.abc import Iterator
from os import PathLike
from typing import BinaryIO

import numpy as np

from stiffmap.errors import InputError
from stiffmap.limits import MAX_STREAM_BYTES, open_input
from stiffmap.paths.toolpath import DEFAULT_THRESHOLD_DEG, MAX_COORDINATE_MM, Toolpath
from stiffmap.validate import DECIMAL_SYNTAX, decimal, display_name

__all__ = ["read_points_csv", "write_points_csv"]

_POINT = ("x", "y", "z")
_AXIS = ("i", "j", "k")
_UNIT_TOL = 1e-6
"""Largest allowed | |(i, j, k)| - 1 |."""
_WRITE_CHUNK = 1 << 14
_MAX_LINE = 1 << 20
"""Longest line, bytes: a longer one means the file is not a points CSV file."""
_UTF16_32_BOMS = (b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe\xff")


def read_points_csv(
    path: str | PathLike[str], *, threshold_deg: float = DEFAULT_THRESHOLD_DEG
) -> Toolpath:
    """Read a points CSV file as a one-run toolpath.

    Parameters
    ----------
    path : str or PathLike
        CSV file with a header ``x,y,z`` or ``x,y,z,i,j,k`` (any order).
    threshold_deg : float
        Turning threshold in degrees (see :func:`stiffmap.paths.toolpath.turning_points`).

    Returns
    -------
    Toolpath
        One run of the N points (mm), with ``tool_axis`` (N, 3) when the file has i, j, k.

    Raises
    ------
    InputError
        The file cannot be opened or is not text; the header is missing, lacks a column or
        names an unknown one; a value is not a finite number; a tool axis is not a unit vector;
        fewer than two distinct points. Errors name the line and the column.
    """
    source = display_name(path)
    handle = open_input(path, source, "points CSV", MAX_STREAM_BYTES)
    with handle:
        reader = csv.reader(text_lines(handle, source), strict=True)
        try:
            columns = _read_header(reader, source)
            values = _read_rows(reader, columns, source)
        except csv.Error as exc:
            raise InputError(source, f"line {reader.line_num}", f"not a CSV line: {exc}") from None
    table = np.frombuffer(values, dtype=np.float64).reshape(-1, len(columns))
    if len(table) == 0:
        raise InputError(source, None, "no data rows after the header")
    order = [columns.index(name) for name in _POINT]
    tool_axis = None
    if len(columns) == 6:
        tool_axis = table[:, [columns.index(name) for name in _AXIS]]
    return Toolpath.from_polyline(
        table[:, order], threshold_deg=threshold_deg, tool_axis=tool_axis, source=source
    )


def text_lines(handle: BinaryIO, source: str, what: str = "points CSV") -> Iterator[str]:
    """Lines of a binary file (a ``what`` file, for messages) as text, failing on the first
    line that is not UTF-8 text or is longer than 1 MiB."""
    number = 0
    while raw := handle.readline(_MAX_LINE + 1):
        number += 1
        if len(raw) > _MAX_LINE:
            raise InputError(
                source, f"line {number}", f"longer than {_MAX_LINE} bytes: not a {what} file"
            )
        if number == 1 and raw.startswith(_UTF16_32_BOMS):
            raise InputError(
                source, "line 1", "UTF-16 or UTF-32 text (byte-order mark), expected UTF-8"
            )
        if b"\0" in raw:
            raise InputError(source, f"line {number}", "not a text file: it holds NUL bytes")
        if b"\r" in raw.rstrip(b"\r\n"):
            raise InputError(
                source,
                f"line {number}",
                "a carriage return inside a line: expected LF or CRLF line ends",
            )
        try:
            yield raw.decode("utf-8-sig" if number == 1 else "utf-8")
        except UnicodeDecodeError:
            raise InputError(
                source, f"line {number}", "not a text file: bytes that are not UTF-8"
            ) from None


def _read_header(reader: Iterator[list[str]], source: str) -> list[str]:
    """Column names of the header line, checked."""
    header = next(reader, None)
    while header is not None and not any(cell.strip() for cell in header):
        header = next(reader, None)
    expected = "expected a header naming the columns x,y,z (and optionally i,j,k)"
    if header is None:
        raise InputError(source, None, f"the file is empty: {expected}")
    where = f"line {reader.line_num}"
    names = [cell.strip().lower() for cell in header]
    if all(is_number(name) for name in names):
        raise InputError(source, where, f"no header: {expected}, got {shown(','.join(header))}")
    for position, name in enumerate(names, 1):
        if name not in _POINT + _AXIS:
            raise InputError(
                source,
                where,
                f"unknown column {shown(header[position - 1])} (column {position}): {expected}",
            )
        if names.index(name) != position - 1:
            raise InputError(source, where, f"column {name!r} is named twice")
    missing = [name for name in _POINT if name not in names]
    axis = [name for name in _AXIS if name in names]
    if missing:
        raise InputError(source, where, f"missing column {', '.join(missing)}: {expected}")
    if axis and len(axis) != 3:
        raise InputError(source, where, "the tool-axis columns i, j, k must be given together")
    return names


def shown(text: str) -> str:
    """``repr(text)`` for a message, shortened."""
    return repr(text) if len(text) <= 40 else repr(text[:40]) + "..."


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a number (:func:`decimal`)."""
    try:
        decimal(text)
    except ValueError:
        return False
    return True


def not_decimal(text: str) -> str:
    """The problem of a CSV value that :func:`decimal` refuses, for a message."""
    try:
        float(text)
    except ValueError:
        return f"expected a finite number, got {shown(text.strip())}"
    return f"expected {DECIMAL_SYNTAX}, got {shown(text.strip())}"


def _read_rows(reader: Iterator[list[str]], columns: list[str], source: str) -> array:
    """Values of every data row, row after row, checked; flat, in header order."""
    values = array("d")
    axis = [columns.index(name) for name in _AXIS] if len(columns) == 6 else None
    bounds = [(MAX_COORDINATE_MM, False, "1e9 mm") if name in _POINT else (math.inf, False, "")
              for name in columns]  # fmt: skip
    for numbers in numeric_rows(reader, columns, bounds, source):
        if axis is not None:
            norm = math.hypot(*(numbers[c] for c in axis))  # no overflow, unlike squares
            if abs(norm - 1.0) > _UNIT_TOL:
                raise InputError(
                    source,
                    f"line {reader.line_num}, columns i,j,k",
                    f"expected a unit tool axis (length 1 within {_UNIT_TOL:g}), got length "
                    f"{norm:.9g}",
                )
        values.extend(numbers)
    return values


def numeric_rows(
    reader: Iterator[list[str]],
    columns: list[str],
    bounds: list[tuple[float, bool, str]],
    source: str,
) -> Iterator[list[float]]:
    """Each data row of the CSV ``reader`` as numbers in ``columns`` order, blank rows skipped;
    ``reader.line_num`` is the row's line while it is handled.

    ``bounds[i] = (limit, positive, shown)``: column ``i`` holds finite numbers with ``|value|
    ≤ limit``, and ``> 0`` when ``positive``; ``shown`` is the limit as the error prints it.
    A row of the wrong length or a value out of bounds is an :class:`InputError` naming
    ``source``, the line and the column.
    """
    width = len(columns)
    for row in reader:
        if len(row) != width:
            if not any(cell.strip() for cell in row):
                continue
            raise InputError(
                source,
                f"line {reader.line_num}",
                f"expected {width} values ({','.join(columns)}), got {len(row)}",
            )
        numbers = []
        for name, (limit, positive, bound), cell in zip(columns, bounds, row, strict=True):
            try:
                value = decimal(cell)
            except ValueError:
                raise InputError(
                    source, f"line {reader.line_num}, column {name}", not_decimal(cell)
                ) from None
            if not (math.isfinite(value) and abs(value) <= limit and (value > 0 or not positive)):
                what = (
                    "a finite number"
                    if not math.isfinite(value)
                    else f"a number > 0 and ≤ {bound}"
                    if positive
                    else f"a number within ±{bound}"
                )
                raise InputError(
                    source,
                    f"line {reader.line_num}, column {name}",
                    f"expected {what}, got {shown(cell.strip())}",
                )
            numbers.append(value)
        yield numbers


def write_points_csv(path: str | PathLike[str], toolpath: Toolpath) -> None:
    """Write a one-run toolpath as a points CSV file that :func:`read_points_csv` reads back.

    Values are written in the shortest form that reads back to the same float. The columns are
    ``x,y,z``, plus ``i,j,k`` when the toolpath has a tool axis.

    Parameters
    ----------
    path : str or PathLike
        File to write (overwritten).
    toolpath : Toolpath
        Path with one run; a points CSV cannot hold several.
    """
    if toolpath.n_runs != 1:
        raise InputError(
            "argument",
            "toolpath",
            f"a points CSV holds one continuous run, this toolpath has {toolpath.n_runs}",
        )
    table = toolpath.points
    header = list(_POINT)
    if toolpath.tool_axis is not None:
        table = np.hstack([table, toolpath.tool_axis])
        header += _AXIS
    try:
        with open(path, "w", encoding="utf-8", newline="") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(header)
            for begin in range(0, len(table), _WRITE_CHUNK):
                writer.writerows(table[begin : begin + _WRITE_CHUNK].tolist())
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the file: {exc.strerror or exc}") from None
