"""The documentation site builds with mkdocs --strict and shows every public name.

The build (``make docs``, here into a temporary folder) fails on any warning: a dead link of
README.md or docs/*.md, a docstring role naming no object (``docs/griffe_roles.py``), a name of
``stiffmap.__all__`` missing from the API page or shown there without a docstring
(``docs/site_hooks.py``). The tests below check the built site independently: the objects
inventory lists every public name, and its page shows the name's own docstring.
"""

from __future__ import annotations

import html
import inspect
import os
import re
import shutil
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

import stiffmap

ROOT = Path(__file__).resolve().parents[2]
SITE_SOURCES = ("mkdocs.yml", "README.md", "docs", "benchmarks/README.md", "src")
"""What the build reads, copied for the build of a broken tree."""


def build(root: Path, site: Path) -> subprocess.CompletedProcess[str]:
    """``mkdocs build --strict`` of the repository (or a copy) at ``root`` into ``site``."""
    path = os.pathsep.join([str(root / "src"), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "PYTHONPATH": path}
    command = [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)]
    return subprocess.run(command, cwd=root, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The repository's site, built once for this module."""
    folder = tmp_path_factory.mktemp("site")
    done = build(ROOT, folder)
    assert done.returncode == 0, done.stdout + done.stderr
    return folder


def inventory(site: Path) -> dict[str, str]:
    """The objects inventory (``objects.inv``, Sphinx format 2): name → page URL#anchor."""
    data = (site / "objects.inv").read_bytes()
    header = data.split(b"\n", 4)
    assert header[0] == b"# Sphinx inventory version 2", header[0]
    entries = {}
    for line in zlib.decompress(header[4]).decode().splitlines():
        name, _domain, _priority, uri, *_ = line.split(" ")
        entries[name] = uri.replace("$", name)
    return entries


def shown_as(name: str) -> set[str]:
    """The anchors under which the public ``name`` may be shown: ``stiffmap.NAME``, or its
    module's path where a submodule of that name hides it."""
    module = getattr(getattr(stiffmap, name), "__module__", None)
    return {f"stiffmap.{name}"} | ({f"{module}.{name}"} if isinstance(module, str) else set())


def text_of(fragment: str) -> str:
    """The text of an HTML fragment, its tags dropped."""
    return html.unescape(re.sub(r"<[^>]+>", " ", fragment))


def words(text: str) -> list[str]:
    """The words of a text, without its punctuation and markup."""
    return re.findall(r"\w+", text)


@pytest.mark.timeout(300)
def test_every_public_name_is_in_the_inventory(site: Path) -> None:
    entries = inventory(site)
    missing = [n for n in stiffmap.__all__ if not shown_as(n) & entries.keys()]
    assert missing == []
    anchors = {a for n in stiffmap.__all__ for a in shown_as(n) & entries.keys()}
    assert {entries[a].split("#")[0] for a in anchors} == {"docs/api/"}
    assert (site / "index.html").is_file() and (site / "docs/robots/index.html").is_file()


@pytest.mark.timeout(300)
def test_the_pages_find_their_styles_and_scripts(site: Path) -> None:
    for page in (site / "index.html", site / "docs/api/index.html"):
        text = page.read_text(encoding="utf-8")
        found = re.findall(r'<(?:link rel="stylesheet" href|script src)="([^"]+)"', text)
        local = [u for u in found if "://" not in u]
        assert any("stylesheets/main" in u for u in local), page
        assert [u for u in local if not (page.parent / u).is_file()] == [], page


@pytest.mark.timeout(300)
def test_each_public_callable_shows_its_own_docstring(site: Path) -> None:
    page = (site / "docs/api/index.html").read_text(encoding="utf-8")
    checked = 0
    for name in stiffmap.__all__:
        value = getattr(stiffmap, name)
        if not (inspect.isclass(value) or inspect.isfunction(value)):
            continue
        anchor = next(a for a in sorted(shown_as(name)) if f'id="{a}"' in page)
        start = page.index("</h", page.index(f'id="{anchor}"'))  # after the heading
        end = page.find('class="doc doc-heading"', start)
        shown = words(text_of(page[start : end if end > 0 else len(page)]))
        first = words(re.sub(r":\w+:", "", inspect.getdoc(value).split("\n\n")[0]))[:6]
        assert " ".join(first) in " ".join(shown), (name, first)
        checked += 1
    assert checked >= 30


@pytest.mark.timeout(300)
def test_a_lost_docstring_or_a_dead_reference_fails_the_build(tmp_path: Path) -> None:
    for part in SITE_SOURCES:
        source, copy = ROOT / part, tmp_path / part
        copy.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nb*"))
        else:
            shutil.copy(source, copy)
    toolpath = tmp_path / "src/stiffmap/paths/toolpath.py"
    text = toolpath.read_text(encoding="utf-8")
    lost = re.sub(r'(def zigzag\([^)]*\)[^:]*:\n)\s+"""(?:.|\n)*?"""\n', r"\1", text, count=1)
    assert lost != text
    dead = lost.replace('"""', '"""See :func:`stiffmap.no_such_function`. ', 1)
    toolpath.write_text(dead, encoding="utf-8")
    done = build(tmp_path, tmp_path / "site")
    out = done.stdout + done.stderr
    assert done.returncode != 0
    assert "docs/api/index.md: stiffmap.zigzag has no docstring" in out
    assert ":func:`stiffmap.no_such_function` names no object of the package" in out
