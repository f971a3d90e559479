"""Errors raised for user mistakes: one line that names the source, the place and the problem."""

from __future__ import annotations

import unicodedata
from os import PathLike

__all__ = ["InputError", "StiffmapError", "display_name"]


def display_name(path: str | PathLike[str]) -> str:
    """A file name for messages: as it is, or escaped if it holds control characters or line
    breaks (a message stays one line whatever the name)."""
    text = str(path)
    if any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in text):
        return repr(text)[1:-1]
    return text


class StiffmapError(Exception):
    """Base class of every error stiffmap raises on purpose (the CLI prints it as one line)."""


class InputError(StiffmapError, ValueError):
    """Bad input in a file, a field or an argument.

    Parameters
    ----------
    source
        Where the input came from: a file path, or a label such as ``"<study>"`` or ``"argument"``.
    location
        The field (``"dh[2].a"``), the line (``"line 12"``) or ``None`` for the whole source.
    problem
        What is wrong and what was expected, e.g. ``"expected a finite number, got 'abc'"``.
    """

    def __init__(self, source: str | PathLike[str], location: str | None, problem: str) -> None:
        self.source = str(source)
        self.location = location
        self.problem = problem
        where = f"{self.source}: {location}" if location else self.source
        super().__init__(f"{where}: {problem}")
