"""Errors raised for user mistakes: one line that names the source, the place and the problem."""

from __future__ import annotations

from os import PathLike

__all__ = ["InputError", "StiffmapError"]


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
