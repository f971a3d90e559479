"""The docstrings' examples (``>>>``) run as doctests, and show what they print.

Every module of the package whose source has an example is imported and run with
:func:`doctest.testmod` (a module without one is not imported: no compile, no heavy import).
The count of examples run guards against examples that silently stop being collected.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
MIN_EXAMPLES = 20
"""At least this many examples run (21 when this was written)."""


def modules_with_examples() -> list[str]:
    """The dotted names of the package's modules whose source holds a ``>>>`` line."""
    found = []
    for path in sorted((SRC / "stiffmap").rglob("*.py")):
        if any(line.lstrip().startswith(">>>") for line in path.read_text("utf-8").splitlines()):
            parts = path.relative_to(SRC).with_suffix("").parts
            found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


@pytest.mark.timeout(300)
def test_docstring_examples_run() -> None:
    names = modules_with_examples()
    assert "stiffmap.reference.stiffness" in names and "stiffmap.paths.toolpath" in names
    flags = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
    failed = attempted = 0
    for name in names:
        result = doctest.testmod(importlib.import_module(name), optionflags=flags, report=False)
        assert result.attempted > 0, f"{name}: its >>> lines are in no docstring"
        failed += result.failed
        attempted += result.attempted
    assert failed == 0, f"{failed} of {attempted} examples failed (doctest's report above)"
    assert attempted >= MIN_EXAMPLES
