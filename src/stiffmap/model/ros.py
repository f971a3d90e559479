"""Robot descriptions as ROS publishes them: xacro files and package search paths.

A ROS-Industrial support package ships its robots as xacro macros (``urdf/*.xacro``) that
include each other by ``$(find some_package)/...`` and name meshes by ``package://...``.
:func:`expand_xacro` turns such a file into URDF text with the ``xacro`` package, resolving
``$(find pkg)`` and ``package://pkg/`` in includes against a search path given by the user
(:func:`find_packages`), never against a ROS installation. Meshes are neither needed nor
loaded, so the ``package://`` names of meshes are left as they are.

Whether a file is URDF, xacro or neither is decided by its content (:func:`xml_kind`), not by
its name. Errors are one-line :class:`~stiffmap.errors.InputError` naming the file.
"""

from __future__ import annotations

import os
import re
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import xacro
import xacro.substitution_args as xacro_args
from lxml import etree

from stiffmap.errors import InputError
from stiffmap.limits import open_regular
from stiffmap.validate import display_name

__all__ = ["XACRO_NAMESPACES", "expand_xacro", "find_packages", "looks_like_xml", "xml_kind"]

XACRO_NAMESPACES = ("http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro")
"""The namespace URIs that mark an XML file as xacro."""

_PACKAGE_URI = re.compile(r"^package://([^/]+)/?(.*)$")
_LOCK = threading.Lock()  # xacro keeps its state in module globals
_MAX_DEPTH = 6  # how deep below a search folder packages are looked for


def looks_like_xml(path: str | Path) -> bool:
    """True when ``path`` is a readable file whose first non-blank character is ``<``."""
    try:
        with open_regular(path, str(path), "robot", None) as f:
            head = f.read(512).lstrip(b"\xef\xbb\xbf \t\r\n")
    except (OSError, ValueError):  # InputError too: a FIFO or a device is no XML
        return False
    return head.startswith(b"<")


def xml_kind(root: etree._Element) -> str:
    """``"xacro"`` when any element or attribute of the document is in a xacro namespace
    (or one is declared), else ``"urdf"``."""
    if any(uri in XACRO_NAMESPACES for uri in root.nsmap.values()):
        return "xacro"
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue  # comments, processing instructions
        names = [element.tag, *element.attrib]
        if any(n.startswith("{") and n[1:].split("}")[0] in XACRO_NAMESPACES for n in names):
            return "xacro"
    return "urdf"


def _package_name(folder: Path) -> str:
    """The ``<name>`` of a package's ``package.xml`` (the folder's name if it has none)."""
    try:
        name = etree.parse(str(folder / "package.xml")).getroot().findtext("name")
    except (OSError, etree.XMLSyntaxError):
        name = None
    return (name or folder.name).strip()


def find_packages(search: Sequence[str | Path]) -> dict[str, Path]:
    """The ROS packages below the folders of ``search``: name → folder.

    A package is a folder holding a ``package.xml`` (its ``<name>`` names it); it is looked
    for in each search folder itself and up to six levels below, as ``rospack`` crawls a
    workspace, without descending into a package. The first folder that provides a name wins.
    A search folder that does not exist is an InputError.
    """
    found: dict[str, Path] = {}
    for entry in search:
        top = Path(entry)
        if not top.is_dir():
            raise InputError(display_name(top), None, "no such folder (a packages search path)")
        for folder, dirs, files in os.walk(top):
            here = Path(folder)
            if "package.xml" in files:
                found.setdefault(_package_name(here), here.resolve())
                dirs[:] = []
            elif len(here.relative_to(top).parts) >= _MAX_DEPTH:
                dirs[:] = []
            else:
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
    return found


class _MissingPackage(LookupError):
    pass


@contextmanager
def _resolving(packages: Mapping[str, Path], missing: list[str]) -> Iterator[None]:
    """Point xacro's ``$(find pkg)`` and include file names at ``packages`` while expanding."""

    def find(pkg: str) -> str:
        if pkg not in packages:
            missing.append(pkg)
            raise _MissingPackage(pkg)
        return str(packages[pkg])

    def abs_filename(spec: str) -> str:
        match = _PACKAGE_URI.match(spec)
        if match:
            spec = os.path.join(find(match.group(1)), match.group(2))
        return original_abs(spec)

    original_find, original_abs = xacro_args._eval_find, xacro.abs_filename_spec
    original_dict_find = xacro_args._eval_dict["find"]
    xacro_args._eval_find = find
    xacro_args._eval_dict["find"] = find
    xacro.abs_filename_spec = abs_filename
    try:
        yield
    finally:
        xacro_args._eval_find = original_find
        xacro_args._eval_dict["find"] = original_dict_find
        xacro.abs_filename_spec = original_abs


def _problem(exc: BaseException) -> str:
    """One line from a xacro error message."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def expand_xacro(
    path: str | Path,
    args: Mapping[str, str] | None = None,
    packages: Sequence[str | Path] = (),
) -> str:
    """The URDF text of the xacro file ``path``.

    Parameters
    ----------
    path
        The xacro file (any extension).
    args
        Values of the file's ``<xacro:arg>`` arguments, name → text (``$(arg name)``).
    packages
        Folders searched for the ROS packages that ``$(find pkg)`` and ``package://pkg/``
        includes name (see :func:`find_packages`).

    A package not found, an argument without value or default, or any other xacro failure is
    an InputError naming the file (``packages`` or ``xacro_args`` for the first two).
    """
    path = Path(path)
    source = display_name(path)
    found = find_packages(packages)
    mappings = {str(k): str(v) for k, v in (args or {}).items()}
    missing: list[str] = []
    with _LOCK, _resolving(found, missing):
        try:
            doc = xacro.process_file(str(path), mappings=mappings, verbosity=0)
            text = doc.toxml()
        except xacro_args.ArgException as exc:
            name = _problem(exc)
            raise InputError(
                source, "xacro_args", f"no value for the xacro argument {name!r} "
                f"(the file uses $(arg {name}) and gives no default)"
            ) from None  # fmt: skip
        except Exception as exc:  # xacro raises bare and wrapped exceptions of many kinds
            if missing:
                where = ", ".join(display_name(p) for p in packages) or "none given"
                raise InputError(
                    source, "packages", f"no ROS package {missing[0]!r} in the packages search "
                    f"path ({where}); add the folder that holds it"
                ) from None  # fmt: skip
            cause = getattr(exc, "exc", None)
            if isinstance(cause, xacro_args.ArgException):
                name = _problem(cause)
                raise InputError(
                    source, "xacro_args", f"no value for the xacro argument {name!r} "
                    f"(the file uses $(arg {name}) and gives no default)"
                ) from None  # fmt: skip
            raise InputError(source, None, f"cannot expand as xacro: {_problem(exc)}") from None
        finally:
            xacro.init_stacks(None)
    return text
