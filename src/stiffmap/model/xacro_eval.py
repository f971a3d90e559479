"""The expressions of xacro files, evaluated without Python's ``eval``.

xacro writes ``${...}`` and ``$(eval ...)`` in Python syntax and evaluates them with Python's
``eval``; a robot file downloaded from anywhere could then run code. :func:`evaluate` parses
the expression with :func:`ast.parse` and walks a whitelist of the syntax robot descriptions
use, computing every result itself:

- literals (numbers, strings, ``True``/``False``/``None``, lists, tuples, dicts), arithmetic
  (``+ - * / // % **``, unary ``+ - not ~``), comparisons (chained too), ``and``/``or``,
  conditional expressions, indexing and slicing of strings, lists, tuples and dicts;
- names: properties and macro arguments (through the caller's ``lookup``), ``pi``, ``e``,
  ``inf``, ``nan``, ``tau``, the functions of :mod:`math` (bare or as ``math.name``) but for
  ``factorial``, ``comb``, ``perm`` and ``prod``, and the helpers that only compute:
  ``abs all any bool dict divmod enumerate float int len list map max min ord range reversed
  round sorted str sum tuple zip`` (bare or as ``python.name``);
- attribute access only on a namespace (``math.``, ``python.``, ``xacro.``, a namespaced
  include's properties) or to read a key of a dict (the dotted access xacro gives the dicts of
  ``load_yaml``);
- calls only of those functions and of the ``xacro.`` helpers the caller provides
  (``functions``: ``load_yaml``, ``arg``, ``fatal``, ...).

Anything else (lambdas, comprehensions, f-strings, ``%``-formatting of strings, method calls,
dunder names, ``type``/``vars``/``getattr``) is refused with :class:`XacroRefusal` naming the
construct. Every result is bounded before it is built: strings and containers hold at most
:data:`~stiffmap.limits.MAX_XACRO_VALUE_SIZE` characters/items (``'x' * 4e9`` is refused before
the product is formed), integers at most :data:`~stiffmap.limits.MAX_XACRO_INT_BITS` bits
(``10 ** 10 ** 8`` is refused at once), ``range`` and repetition by the same size cap, and all
the evaluations of one expansion share a budget of steps (:class:`Budget`).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from typing import Any

from stiffmap.limits import MAX_XACRO_INT_BITS, MAX_XACRO_VALUE_SIZE, MAX_XACRO_WORK

__all__ = ["Budget", "Scope", "XacroRefusal", "evaluate", "size_of"]


class XacroRefusal(Exception):
    """An expression outside the supported subset or past a bound; ``str()`` is the problem."""


class Budget:
    """Steps left for all the evaluations of one expansion (each AST node visited, each item
    of a result built or measured costs one step)."""

    def __init__(self, steps: int = MAX_XACRO_WORK) -> None:
        self.left = steps

    def charge(self, steps: int) -> None:
        """Spend ``steps``; past the budget, a :class:`XacroRefusal`."""
        self.left -= steps
        if self.left < 0:
            raise XacroRefusal(
                f"the expansion needs more than {MAX_XACRO_WORK:,} steps (evaluations and "
                "insertions; the limit)"
            )


class Scope:
    """A namespace whose members are read by attribute (``ns.name``): ``math``, ``python``,
    ``xacro`` or a namespaced include's properties (``get`` raises ``KeyError``)."""

    def __init__(self, name: str, get: Callable[[str], Any]) -> None:
        self.name = name
        self.get = get


_DATA = (bool, int, float, str, list, tuple, dict, type(None))
_MATH_EXCLUDED = {"factorial", "comb", "perm", "prod"}
_MATH = {k: v for k, v in vars(math).items() if not k.startswith("_") and k not in _MATH_EXCLUDED}


def size_of(value: Any, budget: Budget | None = None, cap: int = MAX_XACRO_VALUE_SIZE) -> int:
    """Characters of strings plus items of containers in ``value`` (nested, shared parts
    counted each time they occur); stops counting once past ``cap``."""
    total = 0
    stack = [value]
    while stack and total <= cap:
        item = stack.pop()
        if isinstance(item, str):
            total += len(item)
        elif isinstance(item, (list, tuple)):
            total += len(item) + 1
            stack.extend(item)
        elif isinstance(item, dict):
            total += len(item) + 1
            stack.extend(item.keys())
            stack.extend(item.values())
        else:
            total += 1
    if budget is not None:
        budget.charge(min(total, cap))
    return total


def _check(value: Any, budget: Budget) -> Any:
    """``value`` when within the bounds, else a refusal."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        if value.bit_length() > MAX_XACRO_INT_BITS:
            raise XacroRefusal(f"an integer of more than {MAX_XACRO_INT_BITS} bits (the limit)")
        return value
    if isinstance(value, (float, type(None))):
        return value
    if not isinstance(value, _DATA):
        raise XacroRefusal(f"a result of type {type(value).__name__!r} (not data)")
    if size_of(value, budget) > MAX_XACRO_VALUE_SIZE:
        raise XacroRefusal(
            f"a result of more than {MAX_XACRO_VALUE_SIZE:,} characters or items (the limit)"
        )
    return value


def _repeat_size(seq: Any, count: Any) -> None:
    """Refuse ``seq * count`` when the product would pass the size cap."""
    if isinstance(count, bool) or not isinstance(count, int):
        return
    if isinstance(seq, (str, list, tuple)) and count > 0:
        if size_of(seq) * count > MAX_XACRO_VALUE_SIZE:
            raise XacroRefusal(
                f"a repetition of {size_of(seq):,} characters or items {count:,} times "
                f"(more than {MAX_XACRO_VALUE_SIZE:,}, the limit)"
            )


def _power(base: Any, exponent: Any) -> Any:
    if isinstance(base, int) and isinstance(exponent, int) and exponent > 0:
        if abs(base) > 1 and (abs(base).bit_length() - 1) * exponent > MAX_XACRO_INT_BITS:
            raise XacroRefusal(
                f"an integer power of more than {MAX_XACRO_INT_BITS} bits (the limit)"
            )
    return operator.pow(base, exponent)


def _mult(a: Any, b: Any) -> Any:
    _repeat_size(a, b)
    _repeat_size(b, a)
    return operator.mul(a, b)


def _mod(a: Any, b: Any) -> Any:
    if isinstance(a, str):
        raise XacroRefusal("'%' formatting of a string")
    return operator.mod(a, b)


def _lshift(a: Any, b: Any) -> Any:
    if isinstance(a, int) and isinstance(b, int) and a and b > 0:
        if a.bit_length() + b > MAX_XACRO_INT_BITS:
            raise XacroRefusal(f"an integer of more than {MAX_XACRO_INT_BITS} bits (the limit)")
    return operator.lshift(a, b)


_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: _mult,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: _mod,
    ast.Pow: _power,
    ast.LShift: _lshift,
    ast.RShift: operator.rshift,
    ast.BitAnd: operator.and_,
    ast.BitOr: operator.or_,
    ast.BitXor: operator.xor,
}
_UNARY: dict[type, Callable[[Any], Any]] = {
    ast.UAdd: operator.pos,
    ast.USub: operator.neg,
    ast.Not: operator.not_,
    ast.Invert: operator.invert,
}
_COMPARE: dict[type, Callable[[Any, Any], Any]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.In: lambda a, b: operator.contains(b, a),
    ast.NotIn: lambda a, b: not operator.contains(b, a),
    ast.Is: operator.is_,
    ast.IsNot: operator.is_not,
}


def _range(*args: Any) -> list[int]:
    r = range(*args)
    if len(r) > MAX_XACRO_VALUE_SIZE:
        raise XacroRefusal(f"a range of {len(r):,} items (more than {MAX_XACRO_VALUE_SIZE:,})")
    return list(r)


def _round(number: Any, ndigits: Any = None) -> Any:
    if ndigits is not None and isinstance(ndigits, int) and abs(ndigits) > 400:
        raise XacroRefusal(f"round() to {ndigits} digits")
    return round(number) if ndigits is None else round(number, ndigits)


def _listed(function: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        return list(function(*args, **kwargs))

    return wrapper


HELPERS: dict[str, Callable[..., Any]] = {
    "abs": abs,
    "all": all,
    "any": any,
    "bool": bool,
    "dict": dict,
    "divmod": divmod,
    "enumerate": _listed(enumerate),
    "float": float,
    "int": int,
    "len": len,
    "list": list,
    "map": _listed(map),
    "max": max,
    "min": min,
    "ord": ord,
    "range": _range,
    "reversed": _listed(reversed),
    "round": _round,
    "sorted": sorted,
    "str": str,
    "sum": sum,
    "tuple": tuple,
    "zip": _listed(zip),
}
"""The computing helpers of ``${...}``, by name (bare and as ``python.name``)."""

_CONSTANTS = {"True": True, "False": False, "None": None}
_ALLOWED = frozenset(id(f) for f in [*HELPERS.values(), *_MATH.values()] if callable(f))


def _refuse_node(node: ast.AST) -> XacroRefusal:
    names = {
        ast.Lambda: "a lambda",
        ast.ListComp: "a comprehension",
        ast.SetComp: "a comprehension",
        ast.DictComp: "a comprehension",
        ast.GeneratorExp: "a comprehension",
        ast.JoinedStr: "an f-string",
        ast.NamedExpr: "an assignment expression",
        ast.Starred: "a starred argument",
        ast.Set: "a set",
        ast.Await: "await",
        ast.Yield: "yield",
    }
    what = names.get(type(node), f"the construct {type(node).__name__!r}")
    return XacroRefusal(f"{what} is not supported (only arithmetic, comparisons, literals, "
                        f"names and the listed functions)")  # fmt: skip


class _Evaluator:
    def __init__(
        self,
        lookup: Callable[[str], Any],
        functions: Mapping[str, Callable[..., Any]],
        budget: Budget,
    ) -> None:
        self.lookup = lookup
        self.budget = budget
        self.allowed = _ALLOWED | {id(f) for f in functions.values()}
        self.xacro = Scope("xacro", lambda k: functions[k])
        self.math = Scope("math", lambda k: _MATH[k])
        self.python = Scope("python", lambda k: {**HELPERS, **_CONSTANTS}[k])

    def name(self, name: str) -> Any:
        if name.startswith("__"):
            raise XacroRefusal(f"the name {name!r} (double underscore)")
        if name in _CONSTANTS:
            return _CONSTANTS[name]
        try:
            return self.lookup(name)
        except KeyError:
            pass
        scopes = {"xacro": self.xacro, "math": self.math, "python": self.python}
        if name in scopes:
            return scopes[name]
        if name in _MATH:
            return _MATH[name]
        if name in HELPERS:
            return HELPERS[name]
        raise XacroRefusal(f"the name {name!r} is not defined")

    def run(self, node: ast.AST) -> Any:
        self.budget.charge(1)
        method = getattr(self, "do_" + type(node).__name__, None)
        if method is None:
            raise _refuse_node(node)
        return method(node)

    def value(self, node: ast.AST) -> Any:
        """A data value (not a function or a namespace)."""
        result = self.run(node)
        if isinstance(result, Scope) or callable(result):
            raise XacroRefusal("a function or namespace used as a value")
        return result

    def do_Expression(self, node: ast.Expression) -> Any:
        return _check(self.value(node.body), self.budget)

    def do_Constant(self, node: ast.Constant) -> Any:
        if isinstance(node.value, (bytes, complex)) or node.value is Ellipsis:
            raise XacroRefusal(f"the literal {node.value!r} (bytes, complex and ... are not)")
        return _check(node.value, self.budget)

    def do_Name(self, node: ast.Name) -> Any:
        return self.name(node.id)

    def do_List(self, node: ast.List) -> Any:
        return _check([self.value(e) for e in node.elts], self.budget)

    def do_Tuple(self, node: ast.Tuple) -> Any:
        return _check(tuple(self.value(e) for e in node.elts), self.budget)

    def do_Dict(self, node: ast.Dict) -> Any:
        if any(k is None for k in node.keys):
            raise XacroRefusal("'**' in a dict literal")
        keys = [self.value(k) for k in node.keys if k is not None]
        return _check(
            dict(zip(keys, [self.value(v) for v in node.values], strict=True)), self.budget
        )

    def do_BinOp(self, node: ast.BinOp) -> Any:
        function = _BINARY.get(type(node.op))
        if function is None:
            raise _refuse_node(node.op)
        return _check(function(self.value(node.left), self.value(node.right)), self.budget)

    def do_UnaryOp(self, node: ast.UnaryOp) -> Any:
        return _check(_UNARY[type(node.op)](self.value(node.operand)), self.budget)

    def do_BoolOp(self, node: ast.BoolOp) -> Any:
        result: Any = None
        for operand in node.values:
            result = self.value(operand)
            if isinstance(node.op, ast.And) and not result:
                return result
            if isinstance(node.op, ast.Or) and result:
                return result
        return result

    def do_Compare(self, node: ast.Compare) -> Any:
        left = self.value(node.left)
        for op, comparator in zip(node.ops, node.comparators, strict=True):
            right = self.value(comparator)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True

    def do_IfExp(self, node: ast.IfExp) -> Any:
        return self.value(node.body) if self.value(node.test) else self.value(node.orelse)

    def do_Subscript(self, node: ast.Subscript) -> Any:
        container = self.value(node.value)
        if isinstance(node.slice, ast.Slice):
            parts = (node.slice.lower, node.slice.upper, node.slice.step)
            key: Any = slice(*(None if p is None else self.value(p) for p in parts))
        else:
            key = self.value(node.slice)
        if not isinstance(container, (str, list, tuple, dict)):
            raise XacroRefusal(f"indexing a value of type {type(container).__name__!r}")
        return _check(container[key], self.budget)

    def do_Attribute(self, node: ast.Attribute) -> Any:
        if node.attr.startswith("_"):
            raise XacroRefusal(f"the attribute {node.attr!r} (underscore)")
        base = self.run(node.value)
        if isinstance(base, Scope):
            try:
                return base.get(node.attr)
            except KeyError:
                raise XacroRefusal(f"no {node.attr!r} in {base.name!r}") from None
        if isinstance(base, dict):
            if node.attr not in base:
                raise XacroRefusal(f"the dictionary has no key {node.attr!r}")
            return base[node.attr]
        raise XacroRefusal(
            f"attribute access {node.attr!r} on a value of type {type(base).__name__!r} "
            "(only on namespaces and dicts)"
        )

    def do_Call(self, node: ast.Call) -> Any:
        function = self.run(node.func)
        if not callable(function) or id(function) not in self.allowed:
            raise XacroRefusal("a call of something that is not one of the listed functions")
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise XacroRefusal("a starred argument")
        if any(k.arg is None for k in node.keywords):
            raise XacroRefusal("a '**' argument")
        args = []
        for i, a in enumerate(node.args):
            value = self.run(a)
            mapped = i == 0 and function is HELPERS["map"] and id(value) in self.allowed
            if not mapped and (isinstance(value, Scope) or callable(value)):
                raise XacroRefusal("a function or namespace used as a value")
            args.append(value)
        kwargs = {k.arg: self.value(k.value) for k in node.keywords if k.arg is not None}
        if any(isinstance(v, (list, tuple, dict, str)) for v in args):
            self.budget.charge(sum(min(size_of(v), MAX_XACRO_VALUE_SIZE) for v in args))
        try:
            result = function(*args, **kwargs)
        except XacroRefusal:
            raise
        except (ArithmeticError, ValueError, TypeError, KeyError, IndexError) as exc:
            raise XacroRefusal(f"{type(exc).__name__}: {exc}") from None
        return _check(result, self.budget)


def evaluate(
    text: str,
    lookup: Callable[[str], Any],
    functions: Mapping[str, Callable[..., Any]] | None = None,
    budget: Budget | None = None,
) -> Any:
    """The value of the Python-syntax expression ``text`` in the supported subset.

    Parameters
    ----------
    text
        The expression (the inside of ``${...}`` or ``$(eval ...)``).
    lookup
        Name → value of the properties and arguments in scope (``KeyError`` when undefined);
        it wins over the built-in names, as in xacro.
    functions
        The ``xacro.`` helpers, name → function (called with data arguments only).
    budget
        The steps shared by all evaluations of one expansion (a fresh one if omitted).

    Any construct outside the subset, an undefined name, a bound passed, or an arithmetic
    error (division by zero, ...) is a :class:`XacroRefusal` with a one-line problem.
    """
    if len(text) > MAX_XACRO_VALUE_SIZE:
        raise XacroRefusal(f"an expression of more than {MAX_XACRO_VALUE_SIZE:,} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise XacroRefusal(f"not an expression ({exc.msg})") from None
    except (MemoryError, RecursionError):
        raise XacroRefusal("an expression nested too deeply") from None
    evaluator = _Evaluator(lookup, functions or {}, budget or Budget())
    try:
        return evaluator.run(tree)
    except XacroRefusal:
        raise
    except RecursionError:
        raise XacroRefusal("an expression nested too deeply") from None
    except (ArithmeticError, ValueError, TypeError, KeyError, IndexError) as exc:
        problem = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise XacroRefusal(problem) from None
