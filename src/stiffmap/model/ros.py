"""Robot descriptions as ROS publishes them: xacro files and package search paths.

A ROS-Industrial support package ships its robots as xacro macros (``urdf/*.xacro``) that
include each other by ``$(find some_package)/...`` and name meshes by ``package://...``.
:func:`expand_xacro` turns such a file into URDF text with the ``xacro`` package, resolving
``$(find pkg)`` and ``package://pkg/`` in includes against a search path given by the user
(:func:`find_packages`), never against a ROS installation. Meshes are neither needed nor
loaded, so the ``package://`` names of meshes are left as they are.

A robot file never runs code. The ``xacro`` package evaluates ``${...}`` and ``$(eval ...)``
with Python's ``eval``; here its macro, property, block, conditional and include logic is
kept (it is what ROS users' files are written against, and the vendor-file tests compare
with its own output), while every hook through which it would evaluate, open a file or read
the environment is replaced, under :data:`_LOCK`, for the duration of one expansion:

- ``xacro.eval_text`` (every ``${}``/``$()`` of attributes, text and property values) by
  :func:`_eval_text`: ``${...}`` through :func:`stiffmap.model.xacro_eval.evaluate`, each
  result and the sum of all results bounded;
- ``xacro.safe_eval`` (its only other callers: lazy properties and YAML units) by the same
  evaluator, and ``substitution_args._eval`` (``$(eval ...)``) too;
- ``xacro.eval_extension`` (``$(...)``): ``$(arg)``, ``$(find)`` (only the packages found
  below ``packages``), ``$(dirname)`` as xacro; ``$(env X)``/``$(optenv X [default])`` only
  for variables allowed by :func:`xacro_environment` (else refused / the default); ``$(cwd)``
  refused; ``substitution_args._env``/``_optenv`` refuse whatever reaches them;
- ``xacro.parse`` (the robot file and every include): only files below the robot file's
  folder or a ``packages`` folder, opened by :func:`~stiffmap.limits.read_regular` (no FIFO,
  the byte cap), all reads within :data:`~stiffmap.limits.MAX_XACRO_READ_BYTES`, includes
  nested at most :data:`~stiffmap.limits.MAX_XACRO_INCLUDE_DEPTH` deep;
- ``xacro.load_yaml`` is never reachable (the evaluator exposes none of xacro's symbol
  table); ``xacro.load_yaml`` in an expression is :func:`_load_yaml`, with the same checks;
- ``xacro.handle_macro_call``, ``xacro.eval_all`` and ``xacro.replace_node`` are counted
  (calls, nesting, elements, insertions), and include patterns are globbed only below an
  allowed folder (``xacro.glob``).

The audit of xacro 2.2.0 behind this list: its ``eval(`` calls are in ``safe_eval`` and
``substitution_args._eval``; its ``open(`` calls in ``load_yaml``, ``parse`` and
``open_output`` (only its command line writes); ``_eval_dict``/``_global_symbols`` are read
only by those evaluators; ``os.environ`` only by ``_eval_env``/``_eval_optenv``. Writing
the expansion anew would have meant re-deriving xacro's scoping rules (lazy properties,
``scope="parent"``, namespaced includes, block parameters) and diverging from what ROS does.

Whether a file is URDF, xacro or neither is decided by its content (:func:`xml_kind`), the
way xacro decides: by the ``xacro:`` prefix. Errors are one-line
:class:`~stiffmap.errors.InputError` naming the file (and the line of a refused expression
where it can be found).
"""

from __future__ import annotations

import contextvars
import glob
import os
import re
import threading
import xml.dom.minidom
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xacro
import xacro.substitution_args as xacro_args
import yaml
from lxml import etree

from stiffmap.errors import InputError
from stiffmap.limits import (
    MAX_TEXT_BYTES,
    MAX_XACRO_ELEMENTS,
    MAX_XACRO_INCLUDE_DEPTH,
    MAX_XACRO_MACRO_CALLS,
    MAX_XACRO_MACRO_DEPTH,
    MAX_XACRO_OUTPUT_BYTES,
    MAX_XACRO_READ_BYTES,
    MAX_XACRO_VALUE_SIZE,
    open_regular,
    read_regular,
)
from stiffmap.model.xacro_eval import Budget, Scope, XacroRefusal, evaluate, size_of
from stiffmap.validate import display_name

__all__ = [
    "XACRO_PREFIX",
    "expand_xacro",
    "find_packages",
    "looks_like_xacro",
    "looks_like_xml",
    "xacro_environment",
    "xml_kind",
]

XACRO_PREFIX = "xacro"
"""The prefix that makes an element xacro's: xacro 2.2.0 tests ``tagName == 'xacro:...'`` and
``tagName.startswith('xacro:')`` (``eval_all``, ``handle_macro_call``) and drops ``xacro:*``
attributes, whatever namespace URI the prefix is bound to."""

_PACKAGE_URI = re.compile(r"^package://([^/]+)/?(.*)$")
_RAW_XACRO = re.compile(rb"<\s*xacro:|\sxacro:[\w.-]+\s*=|xmlns:xacro\s*=")
_LOCK = threading.Lock()  # xacro keeps its state in module globals
_INSERT_STEPS = 200  # budget steps of one node insertion besides its search of the siblings
_MAX_DEPTH = 6  # how deep below a search folder packages are looked for
_ENVIRONMENT: contextvars.ContextVar[frozenset[str]] = contextvars.ContextVar(
    "stiffmap_xacro_environment", default=frozenset()
)


def looks_like_xml(path: str | Path) -> bool:
    """True when ``path`` is a readable file whose first non-blank character is ``<``."""
    try:
        with open_regular(path, str(path), "robot", None) as f:
            head = f.read(512).lstrip(b"\xef\xbb\xbf \t\r\n")
    except (OSError, ValueError):  # InputError too: a FIFO or a device is no XML
        return False
    return head.startswith(b"<")


def looks_like_xacro(raw: bytes) -> bool:
    """True when the text of a file that is not namespace-well-formed XML still has xacro's
    prefix on an element or attribute (``<xacro:include ...>`` without ``xmlns:xacro``)."""
    return _RAW_XACRO.search(raw) is not None


def xml_kind(root: etree._Element) -> str:
    """``"xacro"`` when the document declares the ``xacro`` prefix or any element or
    attribute carries it (:data:`XACRO_PREFIX`, bound to whatever URI), else ``"urdf"``."""
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue  # comments, processing instructions
        if XACRO_PREFIX in element.nsmap or element.prefix == XACRO_PREFIX:
            return "xacro"
        if any(a.startswith("{") for a in element.attrib):
            prefixes = {uri: p for p, uri in element.nsmap.items()}
            for name in element.attrib:
                if name.startswith("{") and prefixes.get(name[1:].split("}")[0]) == XACRO_PREFIX:
                    return "xacro"
    return "urdf"


@contextmanager
def xacro_environment(names: Iterable[str]) -> Iterator[None]:
    """Allow ``$(env NAME)``/``$(optenv NAME)`` of the xacro files expanded in this block to
    read the environment variables ``names`` (all others are refused / their default)."""
    token = _ENVIRONMENT.set(frozenset(str(n) for n in names))
    try:
        yield
    finally:
        _ENVIRONMENT.reset(token)


def _package_name(folder: Path) -> str:
    """The ``<name>`` of a package's ``package.xml`` (the folder's name if it has none or it
    cannot be read; a FIFO or a file over the byte cap is an InputError)."""
    manifest = folder / "package.xml"
    try:
        raw = read_regular(manifest, display_name(manifest), "package.xml", MAX_TEXT_BYTES)
        name = etree.fromstring(raw).findtext("name")
    except (OSError, ValueError, etree.XMLSyntaxError) as exc:
        if isinstance(exc, InputError):
            raise
        name = None
    return (name or folder.name).strip()


def find_packages(search: Sequence[str | Path]) -> dict[str, Path]:
    """The ROS packages below the folders of ``search``: name → folder.

    A package is a folder holding a ``package.xml`` (its ``<name>`` names it); it is looked
    for in each search folder itself and up to six levels below, as ``rospack`` crawls a
    workspace, without descending into a package. The first folder that provides a name wins.
    A search folder that does not exist is an InputError, and so is a ``package.xml`` that is
    not a regular file or is larger than :data:`~stiffmap.limits.MAX_TEXT_BYTES`.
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


@dataclass
class _Expansion:
    """The state and bounds of one expansion."""

    source: str
    roots: tuple[Path, ...]
    packages: Mapping[str, Path]
    environment: frozenset[str]
    budget: Budget = field(default_factory=Budget)
    missing: list[str] = field(default_factory=list)
    refusal: InputError | None = None
    read_bytes: int = 0
    produced: int = 0
    macro_calls: int = 0
    elements: int = 0
    texts: dict[str, str] = field(default_factory=dict)

    def refuse(self, problem: str, expression: str | None = None, file: str | None = None):
        """Record and return the one-line refusal (the file and line of ``expression``)."""
        file = file or self.current_file()
        location = None
        if expression is not None:
            location = self.line_of(file, expression)
            shown = " ".join(expression.split())
            shown = shown if len(shown) <= 80 else shown[:77] + "..."
            problem = f"{problem}: in the expression {shown!r}"
        if self.refusal is None:
            self.refusal = InputError(display_name(file), location, problem)
        return self.refusal

    def current_file(self) -> str:
        """The file whose text is evaluated now: the macro's file inside a macro body."""
        if xacro.macrostack:
            history = xacro.macrostack[-1].history
            if history and history[-1] and history[-1][-1]:
                return str(history[-1][-1])
        stack = xacro.filestack or []
        return str(stack[-1]) if stack and stack[-1] else self.source

    def line_of(self, file: str, expression: str) -> str | None:
        """``"line N"`` of the first line of ``file`` holding ``expression``, if any."""
        text = self.texts.get(file)
        if text is None:
            return None
        at = text.find(expression)
        return None if at < 0 else f"line {text.count(chr(10), 0, at) + 1}"

    def check_path(self, filename: str, what: str, file: str | None = None) -> Path:
        """The resolved path of ``filename`` when it lies below an allowed folder (else a
        refusal naming ``file``, default the file processed now)."""
        given = os.path.abspath(os.path.join(xacro.root_dir, filename))
        path = Path(os.path.realpath(given))
        if not any(path.is_relative_to(root) for root in self.roots):
            folders = ", ".join(display_name(r) for r in self.roots)
            leads = "" if str(path) == given else f" (it leads to {display_name(path)!r})"
            raise self.refuse(
                f"{what} {display_name(filename)!r}{leads} lies outside the robot file's folder "
                f"and the packages search path ({folders})",
                file=file,
            )
        return path

    def read(self, path: Path, what: str) -> bytes:
        """The bytes of an allowed regular file, counted against the total read cap."""
        try:
            raw = read_regular(path, display_name(path), what, MAX_TEXT_BYTES)
        except InputError as exc:
            if self.refusal is None:
                self.refusal = exc
            raise
        self.read_bytes += len(raw)
        if self.read_bytes > MAX_XACRO_READ_BYTES:
            raise self.refuse(
                f"the files of this expansion hold more than {MAX_XACRO_READ_BYTES:,} bytes "
                f"({MAX_XACRO_READ_BYTES >> 20} MiB, the limit)",
                file=str(path),
            )
        return raw

    def count_elements(self, n: int, file: str | None = None) -> None:
        """Count ``n`` XML elements read or processed against their cap."""
        self.elements += n
        if self.elements > MAX_XACRO_ELEMENTS:
            raise self.refuse(
                f"more than {MAX_XACRO_ELEMENTS:,} XML elements read or processed (the limit)",
                file=file,
            )

    def count_output(self, text: str) -> None:
        """Count ``text`` against the caps of one result and of all results."""
        if len(text) > MAX_XACRO_VALUE_SIZE:
            raise self.refuse(
                f"an attribute or text of {len(text):,} characters after expansion "
                f"(at most {MAX_XACRO_VALUE_SIZE:,})"
            )
        self.produced += len(text)
        if self.produced > MAX_XACRO_OUTPUT_BYTES:
            raise self.refuse(
                f"the expansion produces more than {MAX_XACRO_OUTPUT_BYTES:,} characters "
                f"({MAX_XACRO_OUTPUT_BYTES >> 20} MiB, the limit)"
            )


_STATE: _Expansion | None = None  # the expansion under way (set and read under _LOCK)


def _state() -> _Expansion:
    assert _STATE is not None, "xacro hooks called outside an expansion"
    return _STATE


def _table_lookup(symbols: Any, name: str) -> Any:
    """The property ``name`` of xacro's scope ``symbols`` and its parents, never reaching
    xacro's own global symbols (Python's builtins); ``KeyError`` when undefined."""
    table = symbols
    while isinstance(table, xacro.Table):
        if dict.__contains__(table, name):
            value = table._resolve_(name)
            if isinstance(value, xacro.NameSpace):
                return Scope(name, lambda k, ns=value: _table_lookup(ns, k))
            return value
        table = table.parent
    raise KeyError(name)


def _functions() -> dict[str, Any]:
    """The ``xacro.`` helpers of expressions."""

    def fatal(*args: Any) -> str:
        raise _state().refuse("xacro.fatal: " + " ".join(map(str, args)))

    def arg(name: str) -> str:
        return xacro.substitution_args_context["arg"][name]

    def dotify(value: Any) -> Any:
        return value

    def tokenize(s: str, sep: str = ",; ", skip_empty: bool = True) -> list[str]:
        return xacro.tokenize(str(s), str(sep), bool(skip_empty))

    def quiet(*args: Any, **kwargs: Any) -> str:
        return ""

    return {"load_yaml": _load_yaml, "arg": arg, "fatal": fatal, "dotify": dotify,
            "tokenize": tokenize, "message": quiet, "warning": quiet, "error": quiet,
            "print_location": quiet}  # fmt: skip


class _UnitsLoader(yaml.SafeLoader):
    """YAML's safe loader with xacro's unit tags (``!degrees 90``), evaluated by our own
    evaluator; registered on this class only."""


def _unit_constructor(factor: float) -> Any:
    def construct(loader: yaml.SafeLoader, node: yaml.Node) -> float:
        text = str(loader.construct_scalar(node))  # type: ignore[arg-type]
        try:
            return float(evaluate(text, _no_names, {}, _state().budget)) * factor
        except (XacroRefusal, TypeError, ValueError) as exc:
            raise _state().refuse(f"a YAML unit value {text!r}: {exc}") from None

    return construct


def _no_names(name: str) -> Any:
    raise KeyError(name)


for _unit in xacro.ConstructUnits:
    _UnitsLoader.add_constructor(
        _unit.value.tag, _unit_constructor(_unit.value.conversion_constant)
    )


def _load_yaml(filename: Any) -> Any:
    """``xacro.load_yaml``: a YAML file below an allowed folder, within the caps."""
    state = _state()
    spec = xacro.abs_filename_spec(str(filename))
    path = state.check_path(spec, "the YAML file")
    raw = state.read(path, "YAML")
    xacro.filestack.append(str(path))
    try:
        data = yaml.load(raw, Loader=_UnitsLoader)  # a subclass of the safe loader
    except yaml.YAMLError as exc:
        raise state.refuse(f"not YAML: {' '.join(str(exc).split())}", file=str(path)) from None
    finally:
        xacro.filestack.pop()
    if size_of(data, state.budget) > MAX_XACRO_VALUE_SIZE:
        raise state.refuse(
            f"the YAML data hold more than {MAX_XACRO_VALUE_SIZE:,} items (the limit)",
            file=str(path),
        )
    return data


def _safe_eval(expr: str, symbols: Any, locals: Any = None) -> Any:
    """xacro's ``safe_eval`` replaced: our evaluator over the properties in scope."""
    state = _state()
    try:
        return evaluate(expr, lambda n: _table_lookup(symbols, n), _functions(), state.budget)
    except XacroRefusal as exc:
        raise state.refuse(str(exc), expr) from None


def _eval_text(text: str, symbols: Any) -> Any:
    """xacro's ``eval_text`` with every result bounded: ``${...}`` by our evaluator, ``$()``
    by :func:`_eval_extension`; one part is returned as it is (typed), several are joined."""
    state = _state()
    if len(text) > MAX_XACRO_VALUE_SIZE:
        raise state.refuse(
            f"an attribute or text of {len(text):,} characters (at most {MAX_XACRO_VALUE_SIZE:,})"
        )
    results: list[Any] = []
    size = 0
    lex = xacro.QuickLexer(xacro.LEXER)
    lex.lex(text)
    while lex.peek():
        kind = lex.peek()[0]
        token = lex.next()[1]
        if kind == lex.EXPR:
            part = xacro.safe_eval(_eval_text(token[2:-1], symbols), symbols)
        elif kind == lex.EXTENSION:
            part = xacro.eval_extension(f"$({_eval_text(token[2:-1], symbols)})")
        elif kind == lex.DOLLAR_DOLLAR_BRACE:
            part = token[1:]
        else:
            part = token
        size += size_of(part, None, MAX_XACRO_VALUE_SIZE + 1)
        if size > MAX_XACRO_VALUE_SIZE:
            raise state.refuse(
                f"an attribute or text of more than {MAX_XACRO_VALUE_SIZE:,} characters after "
                "expansion (the limit)"
            )
        results.append(part)
    if len(results) == 1:
        result = results[0]
    else:
        result = "".join(map(str, results))
    state.count_output(result if isinstance(result, str) else "x")
    return result


def _eval_in_args(text: str) -> str:
    """``$(eval ...)``: our evaluator over the xacro arguments (not the properties)."""
    state = _state()
    context = xacro.substitution_args_context
    args = context.get("arg", {})

    def lookup(name: str) -> Any:
        if name in ("true", "false"):
            return name == "true"
        if name in functions:  # as xacro: its functions before the arguments
            return functions[name]
        if name in args:
            return xacro_args.convert_value(args[name], "auto")
        raise KeyError(name)

    def arg(name: str) -> Any:
        if name not in args:
            raise xacro_args.ArgException(name)
        return xacro_args.convert_value(args[name], "auto")

    def find(pkg: str) -> str:
        return xacro_args._eval_find(pkg)

    def env(name: str) -> str:
        return _environment_value(name, None, f"$(eval env({name!r}))")

    def optenv(name: str, default: str = "") -> str:
        return _environment_value(name, default, f"$(eval optenv({name!r}))")

    functions = {"arg": arg, "find": find, "env": env, "optenv": optenv}
    try:
        value = evaluate(text, lookup, functions, state.budget)
    except XacroRefusal as exc:
        raise state.refuse(str(exc), text) from None
    if isinstance(value, Scope) or callable(value):
        raise state.refuse("a function or namespace used as a value", text)
    result = str(value)
    state.count_output(result)
    return result


def _environment_value(name: str, default: str | None, written: str) -> str:
    """The environment variable ``name`` when allowed, else its default or a refusal."""
    state = _state()
    if name in state.environment:
        if name in os.environ:
            return os.environ[name]
        if default is None:
            raise state.refuse(f"{written}: the environment variable {name!r} is not set")
    if default is not None:
        return default
    raise state.refuse(
        f"{written} reads the environment variable {name!r}, which is not allowed (list it in "
        "the study's [robot] xacro_env or pass --xacro-env)",
        written,
    )


def _eval_extension(s: str) -> Any:
    """xacro's ``eval_extension`` replaced: ``$(eval)``, ``$(env)``, ``$(optenv)`` and
    ``$(cwd)`` here, ``$(arg)``, ``$(find)`` and ``$(dirname)`` by xacro (its ``find``
    pointed at the packages found)."""
    inner = s[2:-1]
    words = inner.split()
    if inner.startswith("eval "):
        return _eval_in_args(inner[5:])
    if words and words[0] == "cwd":
        raise _state().refuse("$(cwd) is not supported (the result would depend on the "
                              "working folder)", s)  # fmt: skip
    if words and words[0] in ("env", "optenv"):
        if len(words) < 2 or (words[0] == "env" and len(words) != 2):
            raise _state().refuse(f"$({words[0]} ...) needs one variable name", s)
        default = " ".join(words[2:]) if words[0] == "optenv" else None
        return _environment_value(words[1], default, s)
    return _original["eval_extension"](s)


class _ConfinedGlob:
    """xacro's ``glob`` module for include patterns (``filename="parts/*.xacro"``): a pattern
    is expanded only when the folder before its first wildcard lies below an allowed folder
    (each match is then checked again when it is read)."""

    @staticmethod
    def glob(pattern: str) -> list[str]:
        fixed = re.split(r"[*?[]", pattern, maxsplit=1)[0]
        _state().check_path(os.path.dirname(fixed) or ".", "the include pattern's folder")
        return glob.glob(pattern)


def _refused_substitution(resolved: str, a: str, args: Any, context: Any) -> str:
    raise _state().refuse(f"$({a}) is not allowed")


def _parse(inp: Any, filename: str | None = None) -> Any:
    """xacro's ``parse`` replaced: a file below an allowed folder, read within the caps."""
    if inp is not None:
        return _original["parse"](inp, filename)
    state = _state()
    if len(xacro.filestack or []) > MAX_XACRO_INCLUDE_DEPTH:
        raise state.refuse(f"includes nested more than {MAX_XACRO_INCLUDE_DEPTH} deep")
    stack = xacro.filestack or []
    including = str(stack[-2]) if len(stack) > 1 and stack[-2] else state.source
    path = state.check_path(str(filename), "the included file", including)
    try:
        raw = state.read(path, "xacro")
    except OSError as exc:
        xacro.filestack.pop()  # as xacro does: the error is the including file's
        raise xacro.XacroException(f"{exc.strerror}: {filename}", exc=exc) from None
    state.texts.setdefault(str(filename), raw.decode("utf-8", "replace"))
    state.count_elements(raw.count(b"<"), str(path))  # before the DOM of them is built
    doc = xml.dom.minidom.parseString(raw)
    _drop_comments(doc)
    return doc


def _drop_comments(node: Any) -> None:
    """Remove the comments of a parsed file (they are never part of the URDF read here, and
    a macro body's comments would otherwise be copied at every call unbounded)."""
    stack = [node]
    while stack:
        current = stack.pop()
        kept = [c for c in current.childNodes if c.nodeType != c.COMMENT_NODE]
        if len(kept) < len(current.childNodes):  # relinked in one pass, not one removal each
            for child in current.childNodes:
                if child.nodeType == child.COMMENT_NODE:
                    child.parentNode = child.previousSibling = child.nextSibling = None
            for before, after in zip([None, *kept], [*kept, None], strict=True):
                if before is not None:
                    before.nextSibling = after
                if after is not None:
                    after.previousSibling = before
            current.childNodes[:] = kept
        stack.extend(c for c in kept if c.hasChildNodes())


def _handle_macro_call(node: Any, macros: Any, symbols: Any) -> Any:
    """xacro's ``handle_macro_call``, counted (calls) and bounded (nesting)."""
    is_call = node.tagName == "xacro:call" or node.tagName.startswith("xacro:")
    if is_call:
        state = _state()
        state.macro_calls += 1
        if state.macro_calls > MAX_XACRO_MACRO_CALLS:
            raise state.refuse(
                f"more than {MAX_XACRO_MACRO_CALLS:,} macro calls (the limit; a macro that "
                "calls itself or doubles?)"
            )
        if len(xacro.macrostack or []) >= MAX_XACRO_MACRO_DEPTH:
            raise state.refuse(f"macro calls nested more than {MAX_XACRO_MACRO_DEPTH} deep "
                               "(the limit; a macro that calls itself?)")  # fmt: skip
    return _original["handle_macro_call"](node, macros, symbols)


def _eval_all(node: Any, macros: Any, symbols: Any) -> Any:
    """xacro's ``eval_all``, counting the elements processed and the CDATA copied."""
    state = _state()
    state.count_elements(1)
    for child in node.childNodes:
        if child.nodeType == child.CDATA_SECTION_NODE:
            state.count_output(child.data)
    return _original["eval_all"](node, macros, symbols)


def _replace_node(node: Any, by: Any, content_only: bool = False) -> None:
    """xacro's ``replace_node``, charging the budget for the sibling lists it searches (minidom
    finds each insertion point and each moved node by a linear search: a file that expands
    into many siblings is stopped before the expansion turns quadratic)."""
    pieces = 1 if by is None else len(by) if isinstance(by, list) else 1
    if content_only and by is not None:
        pieces = sum(len(b.childNodes) for b in (by if isinstance(by, list) else [by]))
    pieces = max(1, pieces)  # each searches the siblings, which grow by the pieces inserted
    _state().budget.charge(pieces * (len(node.parentNode.childNodes) + pieces + _INSERT_STEPS))
    _original["replace_node"](node, by, content_only)


_original: dict[str, Any] = {
    "replace_node": xacro.replace_node,
    "eval_extension": xacro.eval_extension,
    "parse": xacro.parse,
    "handle_macro_call": xacro.handle_macro_call,
    "eval_all": xacro.eval_all,
}


@contextmanager
def _guarded(state: _Expansion) -> Iterator[None]:
    """Replace xacro's hooks (see the module docstring) while expanding ``state``."""
    global _STATE

    def find(pkg: str) -> str:
        if pkg not in state.packages:
            state.missing.append(pkg)
            raise _MissingPackage(pkg)
        return str(state.packages[pkg])

    def abs_filename(spec: str) -> str:
        match = _PACKAGE_URI.match(spec)
        if match:
            spec = os.path.join(find(match.group(1)), match.group(2))
        return original_abs(spec)

    def refused_eval(s: str, context: Any) -> str:
        raise state.refuse("$(eval) reached xacro's own evaluator")

    original_abs = xacro.abs_filename_spec
    patches: list[tuple[Any, str, Any]] = [
        (xacro_args, "_eval_find", find),
        (xacro_args, "_eval", refused_eval),
        (xacro_args, "_env", _refused_substitution),
        (xacro_args, "_optenv", _refused_substitution),
        (xacro, "abs_filename_spec", abs_filename),
        (xacro, "safe_eval", _safe_eval),
        (xacro, "eval_text", _eval_text),
        (xacro, "eval_extension", _eval_extension),
        (xacro, "parse", _parse),
        (xacro, "handle_macro_call", _handle_macro_call),
        (xacro, "eval_all", _eval_all),
        (xacro, "load_yaml", _load_yaml),
        (xacro, "replace_node", _replace_node),
        (xacro, "glob", _ConfinedGlob),
    ]
    saved = [(module, name, getattr(module, name)) for module, name, _ in patches]
    saved_dict = {k: xacro_args._eval_dict[k] for k in ("find", "env", "optenv")}
    for module, name, value in patches:
        setattr(module, name, value)
    xacro_args._eval_dict.update(find=find, env=refused_eval, optenv=refused_eval)
    _STATE = state
    try:
        yield
    finally:
        _STATE = None
        for module, name, value in saved:
            setattr(module, name, value)
        xacro_args._eval_dict.update(saved_dict)


def _problem(exc: BaseException) -> str:
    """One line from a xacro error message."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _argument_error(source: str, name: str) -> InputError:
    return InputError(
        source, "xacro_args", f"no value for the xacro argument {name!r} "
        f"(the file uses $(arg {name}) and gives no default)"
    )  # fmt: skip


def expand_xacro(
    path: str | Path,
    args: Mapping[str, str] | None = None,
    packages: Sequence[str | Path] = (),
) -> str:
    """The URDF text of the xacro file ``path``, expanded without running code.

    Parameters
    ----------
    path
        The xacro file (any extension).
    args
        Values of the file's ``<xacro:arg>`` arguments, name → text (``$(arg name)``).
    packages
        Folders searched for the ROS packages that ``$(find pkg)`` and ``package://pkg/``
        includes name (see :func:`find_packages`); includes and YAML files are read only
        below these folders and the robot file's own folder.

    ``$(env)``/``$(optenv)`` read only the variables allowed by :func:`xacro_environment`.
    A package not found, an argument without value or default, an expression outside the
    supported subset (:mod:`stiffmap.model.xacro_eval`), a file outside the allowed folders,
    a bound passed (``MAX_XACRO_*`` of :mod:`stiffmap.limits`) or any other xacro failure is
    an InputError naming the file (``packages`` or ``xacro_args`` for the first two).
    """
    path = Path(path)
    source = display_name(path)
    found = find_packages(packages)
    roots = [Path(os.path.realpath(path)).parent]
    roots += [Path(os.path.realpath(p)) for p in packages]
    roots += [Path(os.path.realpath(p)) for p in found.values()]
    state = _Expansion(source, tuple(dict.fromkeys(roots)), found, _ENVIRONMENT.get())
    mappings = {str(k): str(v) for k, v in (args or {}).items()}
    with _LOCK, _guarded(state):
        try:
            doc = xacro.process_file(str(path), mappings=mappings, verbosity=0)
            text = doc.toxml()
        except xacro_args.ArgException as exc:
            raise _argument_error(source, _problem(exc)) from None
        except Exception as exc:  # xacro raises bare and wrapped exceptions of many kinds
            if state.refusal is not None:
                raise state.refusal from None
            if state.missing:
                where = ", ".join(display_name(p) for p in packages) or "none given"
                raise InputError(
                    source, "packages", f"no ROS package {state.missing[0]!r} in the packages "
                    f"search path ({where}); add the folder that holds it"
                ) from None  # fmt: skip
            cause = getattr(exc, "exc", None)
            if isinstance(cause, xacro_args.ArgException):
                raise _argument_error(source, _problem(cause)) from None
            if isinstance(exc, RecursionError):
                raise InputError(
                    source, None, "cannot expand as xacro: nested too deeply"
                ) from None
            raise InputError(source, None, f"cannot expand as xacro: {_problem(exc)}") from None
        finally:
            xacro.init_stacks(None)
            xacro.substitution_args_context.clear()
        if state.refusal is not None:  # refused where xacro caught and went on
            raise state.refusal
    if len(text) > MAX_XACRO_OUTPUT_BYTES:
        raise InputError(
            source, None, f"the expanded document has {len(text):,} characters: at most "
            f"{MAX_XACRO_OUTPUT_BYTES:,} ({MAX_XACRO_OUTPUT_BYTES >> 20} MiB)"
        )  # fmt: skip
    return text
