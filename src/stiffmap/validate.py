"""Validation helpers for TOML-based files: every failure is an InputError naming file and field."""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stiffmap.errors import InputError, display_name
from stiffmap.limits import MAX_TEXT_BYTES, read_regular

__all__ = [
    "DECIMAL_SYNTAX",
    "Fields",
    "decimal",
    "display_name",
    "load_toml",
    "read_toml_text",
    "real_array",
]


_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:nan|inf)",
                      re.ASCII | re.IGNORECASE)  # fmt: skip
DECIMAL_SYNTAX = "a plain decimal number such as 1000, -2.5 or 1.5e3"
"""The documented number syntax of CSV and URDF values, for messages."""


def decimal(text: str) -> float:
    """The number of ``text`` (spaces around it ignored) in the documented syntax of CSV and
    URDF values: a plain decimal (``nan`` and ``inf`` read as such, for the caller's
    finiteness check); a ``ValueError`` for anything else, among it what Python's ``float``
    also takes (``1_000``, ``infinity``, non-ASCII digits such as ``١``)."""
    text = text.strip()
    if _DECIMAL.fullmatch(text) is None:
        raise ValueError(f"not a plain decimal number: {text!r}")
    return float(text)


_NOT_REAL = {
    "c": "complex numbers (the imaginary part would be dropped)",
    "b": "booleans",
    "O": "Python objects (None or values that are not numbers among them)",
    "U": "strings",
    "S": "bytes",
    "V": "structured or raw data",
    "M": "dates",
    "m": "time spans",
}


def real_array(value: Any, name: str, source: str = "argument") -> NDArray[np.float64]:
    """``value`` as a float64 array (no copy when it is one): real numbers of any shape, as
    NumPy reads nested sequences; ``None``, complex, boolean, object (a ``None`` or a
    string inside a list), string and ragged input are an InputError naming ``name``."""
    if value is None:
        raise InputError(source, name, "expected real numbers, got None")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:  # ragged nesting, a failing __array__
        raise InputError(
            source, name, f"expected an array of real numbers, got {type(value).__name__} "
            f"({_one_line(str(exc))})"
        ) from None  # fmt: skip
    if arr.dtype.kind not in "fiu":
        raise InputError(
            source, name, f"expected real numbers, got {_NOT_REAL.get(arr.dtype.kind, arr.dtype)}"
        )
    return arr.astype(np.float64, copy=False)


def load_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Read a TOML file; a missing, binary or malformed file raises InputError."""
    name = display_name(path)
    text = read_toml_text(path, what)
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(name, None, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(name, None, "not valid TOML: arrays or tables nested too deeply") from None
    except ValueError as exc:  # Python refuses integers of more than 4300 digits
        why = "an integer of more than 4300 digits" if "digits" in str(exc) else str(exc)
        raise InputError(name, None, f"not valid TOML: {_one_line(why)}") from None
    _refuse_radix_integers(text, name)
    return table


_RADIX = re.compile(r"([=\[,]\s*)0([xob])")
_RADIX_NAMES = {"x": "hexadecimal", "o": "octal", "b": "binary"}
_AT_LINE = re.compile(r"at line (\d+)")


def _refuse_radix_integers(text: str, name: str) -> None:
    """An InputError for the first hexadecimal, octal or binary integer value of the (valid)
    TOML ``text``: TOML takes them, stiffmap's files are documented in decimals (a ``0x10``
    for a length is a slip, not 16 mm). Underscores between digits (``1_000``) are TOML's
    decimal syntax and stay.

    Every ``0x``/``0o``/``0b`` after ``=``, ``[`` or ``,`` is made invalid (``@x``) and the
    text parsed again: inside a string or a comment the change is harmless, as a value it is
    the parser's first error, at its line."""
    if "0x" not in text and "0o" not in text and "0b" not in text:
        return
    try:
        tomllib.loads(_RADIX.sub(r"\1@\2", text))
    except tomllib.TOMLDecodeError as exc:
        at = _AT_LINE.search(str(exc))
        line = int(at.group(1)) if at else 0
        on_line = (m for m in _RADIX.finditer(text) if text.count("\n", 0, m.start(2)) + 1 == line)
        match = next(on_line, None)
        kind = _RADIX_NAMES[match.group(2)] if match else "hexadecimal, octal or binary"
        raise InputError(
            name, f"line {line}" if line else None,
            f"a {kind} integer: expected a decimal number (0x, 0o and 0b are not read)",
        ) from None  # fmt: skip


def read_toml_text(path: str | Path, what: str) -> str:
    """The text of a TOML file (a UTF-8 byte-order mark removed); a missing, irregular (FIFO,
    device), oversized (:data:`~stiffmap.limits.MAX_TEXT_BYTES`), binary or non-UTF-8 file
    raises InputError."""
    path = Path(path)
    name = display_name(path)
    if not path.exists():
        raise InputError(name, None, f"no such {what} file")
    if path.is_dir():
        raise InputError(name, None, f"is a directory, expected a {what} file")
    try:
        raw = read_regular(path, name, what, MAX_TEXT_BYTES)
    except OSError as exc:
        raise InputError(
            name, None, f"cannot read the {what} file: {exc.strerror or exc}"
        ) from None
    for bom, encoding in _UTF16_32_BOMS:
        if raw.startswith(bom):
            raise InputError(name, None, f"{encoding} text (byte-order mark), expected UTF-8 TOML")
    if b"\x00" in raw:
        raise InputError(name, None, f"binary data (NUL bytes), expected a TOML {what} file")
    try:
        return raw.decode("utf-8-sig")  # a UTF-8 byte-order mark is read past
    except UnicodeDecodeError as exc:
        raise InputError(name, None, f"not UTF-8 text (byte {exc.start}), expected TOML") from None


_UTF16_32_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32"),
    (b"\x00\x00\xfe\xff", "UTF-32"),
    (b"\xff\xfe", "UTF-16"),
    (b"\xfe\xff", "UTF-16"),
)
_MAX_SHOWN = 60
"""Longest text of a value shown in a message."""


def _one_line(text: str) -> str:
    """``text`` with control characters (line breaks among them) made visible, and shortened."""
    if not text.isprintable():
        text = repr(text)[1:-1]
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


class Fields:
    """Typed access to one table of a parsed file, with errors naming ``source`` and the key path.

    Parameters
    ----------
    table
        The parsed TOML table.
    source
        The file (or label) the table came from.
    prefix
        The key path of ``table`` inside the file, e.g. ``"joint[2]"``; empty for the top level.
    """

    def __init__(self, table: Any, source: str | Path, prefix: str = "") -> None:
        self.source = str(source)
        self.prefix = prefix
        if not isinstance(table, Mapping):
            raise InputError(self.source, prefix or None, f"expected a table, got {kind_of(table)}")
        self.table = table

    def key(self, name: str) -> str:
        """The dotted path of ``name`` inside the file."""
        if not name.isprintable() or not name:  # a quoted key: show it quoted, on one line
            name = '"' + _one_line(name).replace('"', '\\"') + '"'
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, problem: str) -> InputError:
        return InputError(self.source, self.key(name), problem)

    def has(self, name: str) -> bool:
        return name in self.table

    def raw(self, name: str, default: Any, required: bool) -> Any:
        """The value of ``name`` as the file gives it (unchecked), ``default`` when absent;
        missing and ``required`` is an error naming the key."""
        if name not in self.table:
            if required:
                raise self.error(name, "missing (required)")
            return default
        return self.table[name]

    def reject_unknown(self, allowed: Iterable[str]) -> None:
        """Fail on a key that is not in ``allowed`` (catches typos such as ``stifness``)."""
        allowed = set(allowed)
        for name in self.table:
            if name not in allowed:
                raise self.error(name, f"unknown key; expected one of {', '.join(sorted(allowed))}")

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        required: bool = False,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> float:
        value = self.raw(name, default, required)
        return check_number(value, self, name, positive=positive, nonnegative=nonnegative)

    def integer(
        self, name: str, default: int | None = None, *, required: bool = False, minimum: int = 0
    ) -> int:
        value = self.raw(name, default, required)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {kind_of(value)}")
        if value < minimum:
            raise self.error(name, f"expected an integer >= {minimum}, got {value}")
        return value

    def string(
        self,
        name: str,
        default: str | None = None,
        *,
        required: bool = False,
        choices: Iterable[str] | None = None,
    ) -> str:
        value = self.raw(name, default, required)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {kind_of(value)}")
        if choices is not None:
            choices = list(choices)
            if value not in choices:
                raise self.error(
                    name, f"expected one of {', '.join(choices)}, got {_quoted(value)}"
                )
        return value

    def boolean(self, name: str, default: bool | None = None, *, required: bool = False) -> bool:
        value = self.raw(name, default, required)
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, got {kind_of(value)}")
        return value

    def numbers(
        self,
        name: str,
        default: list[float] | None = None,
        *,
        required: bool = False,
        length: int | None = None,
        min_length: int = 1,
        positive: bool = False,
    ) -> list[float]:
        value = self.raw(name, default, required)
        if not isinstance(value, list):
            raise self.error(name, f"expected a list of numbers, got {kind_of(value)}")
        if length is not None and len(value) != length:
            raise self.error(name, f"expected {length} numbers, got {len(value)}")
        if len(value) < min_length:
            raise self.error(name, f"expected at least {min_length} numbers, got {len(value)}")
        return [
            check_number(v, self, f"{name}[{i}]", positive=positive) for i, v in enumerate(value)
        ]

    def subtable(self, name: str, *, required: bool = False) -> Fields | None:
        value = self.raw(name, None, required)
        if value is None:
            return None
        return Fields(value, self.source, self.key(name))

    def tables(self, name: str, *, required: bool = False) -> list[Fields]:
        value = self.raw(name, [], required)
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            raise self.error(
                name, f"expected an array of tables ([[{name}]]), got {kind_of(value)}"
            )
        return [Fields(v, self.source, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]


def check_number(
    value: Any, fields: Fields, name: str, *, positive: bool = False, nonnegative: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fields.error(name, f"expected a number, got {kind_of(value)}")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the float range
        raise fields.error(name, "expected a finite number, got an integer beyond 1e308") from None
    if not math.isfinite(value):
        raise fields.error(name, f"expected a finite number, got {value}")
    if positive and value <= 0:
        raise fields.error(name, f"expected a positive number, got {value:g}")
    if nonnegative and value < 0:
        raise fields.error(name, f"expected a number >= 0, got {value:g}")
    return value


def _quoted(text: str) -> str:
    """``repr(text)``, shortened."""
    return repr(text) if len(text) <= _MAX_SHOWN else repr(text[:_MAX_SHOWN]) + "..."


def kind_of(value: Any) -> str:
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({_quoted(value)})"
    if isinstance(value, int | float):
        return f"a number ({_one_line(str(value))})"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__
