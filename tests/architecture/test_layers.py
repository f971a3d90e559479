"""The package's architecture: one-way layers, no import circles, no imports of the package
hidden in functions (third-party ones may be: that is how the heavy ones wait until they are
needed), a reference that imports nothing compiled, a public API that fits on a page."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import grimp
import numpy as np
import pytest

import stiffmap
from stiffmap.cli import COMMANDS
from stiffmap.reference import pipeline

SRC = Path(stiffmap.__file__).parent


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    return grimp.build_graph("stiffmap", include_external_packages=True, cache_dir=None)


def test_no_import_closes_a_circle(graph: grimp.ImportGraph) -> None:
    # For every direct import a -> b, b must not reach a again (the root package, which
    # re-exports the public API, is not imported by any module of the package).
    circles = []
    for module in sorted(m for m in graph.modules if m.startswith("stiffmap")):
        for imported in graph.find_modules_directly_imported_by(module):
            if not imported.startswith("stiffmap"):
                continue
            back = graph.find_shortest_chain(importer=imported, imported=module)
            if back is not None:
                circles.append((module, *back))
    assert circles == []


def test_no_module_imports_the_root_package(graph: grimp.ImportGraph) -> None:
    assert graph.find_modules_that_directly_import("stiffmap") == set()


def test_the_reference_imports_nothing_compiled(graph: grimp.ImportGraph) -> None:
    reference = {m for m in graph.modules if m.startswith("stiffmap.reference")}
    assert len(reference) >= 6
    for module in sorted(reference):
        for forbidden in ("stiffmap.engine", "numba"):
            chain = graph.find_shortest_chain(importer=module, imported=forbidden)
            assert chain is None, f"{module} reaches {forbidden}: {chain}"


# The two places that import the package by name inside a function, each from its table: the
# root's PEP 562 ``__getattr__`` (``_MODULES``: the public names) and the command line's parser
# (``COMMANDS``: the module of the command that runs). Both tables are checked below.
TABLE_IMPORTS = {"__init__.py": "__getattr__", "cli/__init__.py": "_parser"}


def _function_level_imports(path: Path, root: Path = SRC) -> list[str]:
    """``path:line function`` of every import of the package inside a function or method:
    ``import`` statements naming it and every ``import_module`` call (whose argument is read at
    run time, so it may name the package)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for inner in ast.walk(node):
            names = []
            if isinstance(inner, ast.ImportFrom) and inner.module:
                names = [inner.module]
            elif isinstance(inner, ast.Import):
                names = [a.name for a in inner.names]
            elif isinstance(inner, ast.Call):
                func = inner.func
                called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
                names = ["stiffmap"] if called in ("import_module", "__import__") else []
            if any(n == "stiffmap" or n.startswith("stiffmap.") for n in names):
                found.append(f"{path.relative_to(root).as_posix()}:{inner.lineno} {node.name}")
    return found


def test_no_import_of_the_package_inside_a_function() -> None:
    files = sorted(SRC.rglob("*.py"))
    assert len(files) > 30
    hits = [hit for f in files for hit in _function_level_imports(f)]
    tabled = [h for h in hits if TABLE_IMPORTS.get(h.split(":")[0]) == h.split()[-1]]
    assert [h for h in hits if h not in tabled] == []
    assert len(tabled) == 3  # the root's public names and subpackages, the CLI's commands


def test_the_ast_check_sees_a_hidden_import(tmp_path: Path) -> None:
    # The check itself: a function importing the package, either way, is found.
    module = tmp_path / "probe.py"
    code = "import numpy\n\n\ndef f():\n    import scipy\n"
    code += "    from stiffmap.engine import evaluate\n\n\n"
    code += "def g(name):\n    return importlib.import_module(name)\n"
    module.write_text(code, encoding="utf-8")
    assert _function_level_imports(module, tmp_path) == ["probe.py:6 f", "probe.py:10 g"]


def test_the_lazy_tables_name_real_modules() -> None:
    # The root's table: every public name is in its module, and the names type checkers see
    # (the TYPE_CHECKING imports) are the same.
    table = stiffmap._MODULES
    assert sorted(n for names in table.values() for n in names) == sorted(stiffmap.__all__)
    for module, names in table.items():
        for name in names:
            assert getattr(importlib.import_module(module), name) is getattr(stiffmap, name)
    tree = ast.parse((SRC / "__init__.py").read_text(encoding="utf-8"))
    (checking,) = [n for n in tree.body if isinstance(n, ast.If)]
    seen = {i.module: tuple(a.name for a in i.names) for i in checking.body}
    assert seen == table
    for name in stiffmap._SUBMODULES:
        assert importlib.import_module(f"stiffmap.{name}") is getattr(stiffmap, name)
    # The CLI's table: one module per command, and every module of stiffmap/cli a command's
    # (besides the package, ``python -m`` and the process helpers).
    modules = {cmd.module for cmd in COMMANDS.values()}
    files = {p.stem for p in (SRC / "cli").glob("*.py")} - {"__init__", "__main__", "process"}
    assert modules == files
    for cmd in COMMANDS.values():
        assert callable(importlib.import_module(f"stiffmap.cli.{cmd.module}").arguments)


def test_the_reference_pipeline_runs_with_the_engine_disabled(
    monkeypatch: pytest.MonkeyPatch, nachi
) -> None:
    # Every entry point of the engine raises: the reference (geometric stiffness included)
    # must not notice.
    from stiffmap.engine import evaluate, kinematics, launch

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the reference called the compiled engine")

    for module in (evaluate, kinematics, launch):
        for name in dir(module):
            if (
                callable(getattr(module, name))
                and getattr(module, name).__module__ == module.__name__
            ):
                monkeypatch.setattr(module, name, refuse)
    with pytest.raises(AssertionError, match="called the compiled engine"):
        stiffmap.engine.kinematics.fk(nachi, nachi.home)
    load = stiffmap.ToolLoad(mass_kg=50.0, cog=(0.0, 0.0, 80.0))
    points = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0]])
    res = pipeline.evaluate_placements_reference(
        nachi, points, [[0.0, 1500.0, 1000.0]], [0.0], index="deflection", load=load,
        geometric=True, per_point=True,
    )  # fmt: skip
    assert res.status[0, 0] == stiffmap.Status.OK
    assert np.all(np.isfinite(res.point_value)) and np.all(res.point_value > 0)


def test_the_public_api_fits_on_a_page() -> None:
    assert 25 <= len(stiffmap.__all__) <= 50
    assert sorted(stiffmap.__all__) == sorted(set(stiffmap.__all__))
    for name in stiffmap.__all__:
        value = getattr(stiffmap, name)
        assert value is not None, name
        if callable(value):
            assert (value.__doc__ or "").strip(), f"{name} has no docstring"


def test_no_private_name_is_imported_from_another_module() -> None:
    found = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("stiffmap"):
                private = [a.name for a in node.names if a.name.startswith("_")]
                private = [n for n in private if n != "__version__"]
                if private:
                    found.append(f"{path.relative_to(SRC)}:{node.lineno} {private}")
    assert found == []
