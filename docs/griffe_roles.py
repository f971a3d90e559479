"""A griffe extension of the documentation site: the docstrings' Sphinx roles as links.

The docstrings name other objects the Sphinx way (:func:`stiffmap.reference.kinematics.fk`,
:class:`Robot`, ``~`` for the last part only). Each becomes a cross-reference, a link where the
object is on the site and code text where it is not (another package's objects are code
text); a role naming no object of this package (a misspelt or removed name) is a warning,
which fails the strict build.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|mod|class|meth|attr|data|obj|exc):`(?P<target>[^`]+)`")
"""A Sphinx cross-reference role, ``:func:`name```."""


def _resolve(obj: griffe.Object, name: str, collection: griffe.ModulesCollection) -> str | None:
    """The full path of ``name`` as written in ``obj``'s docstring, or None: absolute, else
    relative to the object and its parents (the class, the module), as Sphinx looks it up."""
    scopes: list[griffe.Object] = []
    current: griffe.Object | None = obj
    while current is not None:
        scopes.append(current)
        current = current.parent
    candidates = [name, *(f"{scope.path}.{name}" for scope in scopes)]
    for path in candidates:
        try:
            found = collection.get_member(path)
        except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            continue
        return found.path
    return None


def _foreign(name: str) -> bool:
    """Whether ``name`` is another package's (``scipy.optimize.minimize``, ``gc.freeze``)."""
    return "." in name and name.split(".", 1)[0] != "stiffmap"


class SphinxRoles(griffe.Extension):
    """Rewrites the roles of every docstring of a loaded package (see the module)."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Rewrite every docstring of ``pkg`` and its members, once it is loaded."""
        stack: list[griffe.Object] = [pkg]
        while stack:
            obj = stack.pop()
            stack.extend(m for m in obj.members.values() if not m.is_alias)
            if obj.docstring is not None:
                obj.docstring.value = ROLE.sub(
                    lambda match, obj=obj: self._link(obj, match, loader), obj.docstring.value
                )

    @staticmethod
    def _link(obj: griffe.Object, match: re.Match[str], loader: griffe.GriffeLoader) -> str:
        written = "".join(match["target"].split())  # a name broken over two lines
        short = written.startswith("~")
        name = written.lstrip("~.").removesuffix("()")
        shown = name.rsplit(".", 1)[-1] if short else name
        path = _resolve(obj, name, loader.modules_collection)
        if path is None and not _foreign(name):
            where = f"{obj.relative_filepath}:{obj.docstring.lineno}"
            griffe.logger.warning(f"{where}: {match[0]} names no object of the package")
        if path is None:
            return f"`{shown}`"
        return f'<autoref identifier="{path}" optional><code>{shown}</code></autoref>'
