"""mkdocs hooks of the documentation site (``mkdocs.yml``): the repository's Markdown where it lies.

mkdocs reads its pages from ``docs/``; this hook gives each of them its repository path
(``docs/robots.md``) and adds README.md (the home page) and ``benchmarks/README.md`` beside
them, so that a link is written once, as it works on the repository, and the strict build
checks it. It also checks the API page: every name of ``stiffmap.__all__`` is there with a
docstring, or the build warns (and the strict build fails).
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

import stiffmap

log = logging.getLogger("mkdocs.hooks.stiffmap")

ROOT = Path(__file__).resolve().parents[1]
EXTRA = ("README.md", "benchmarks/README.md")
"""Files outside ``docs/`` that the site shows, by their repository paths."""
SKIP = (".py",)
"""Files of ``docs/`` that are not for the site (scripts: figures, these hooks)."""
API_PAGE = "docs/api/index.md"
"""The page that shows ``stiffmap.__all__``."""


def on_files(files: Files, config: MkDocsConfig) -> Files:
    """The site's files at their repository paths (``docs/`` prefixed), README.md and
    ``benchmarks/README.md`` added."""
    docs = Path(config.docs_dir).resolve()
    placed = [File.generated(config, p, abs_src_path=str(ROOT / p)) for p in EXTRA]
    for f in files:
        if f.abs_src_path is None or not Path(f.abs_src_path).resolve().is_relative_to(docs):
            placed.append(f)  # the theme's and the plugins' own files, where they were
        elif not f.src_uri.endswith(SKIP):
            placed.append(File.generated(config, f"docs/{f.src_uri}", abs_src_path=f.abs_src_path))
    return Files(placed)


def rendered_docstring(html: str, anchor: str) -> str | None:
    """The text of the docstring that mkdocstrings rendered for the object ``anchor``
    (``stiffmap.fk``) on a page's HTML: "" when it has none, None when it is not there."""
    heading = re.search(rf'<h\d id="{re.escape(anchor)}" class="doc doc-heading"', html)
    if heading is None:
        return None
    start = html.index('<div class="doc doc-contents', heading.end())
    start = html.index(">", start) + 1
    stop = min(
        (i for i in (html.find(m, start) for m in ('<div class="doc doc-children"',
                                                   '<span class="doc-section-title"',
                                                   '<div class="doc doc-object'))
         if i >= 0),
        default=len(html),
    )  # fmt: skip
    return " ".join(re.sub(r"<[^>]+>", " ", html[start:stop]).split())


def public_anchors(name: str) -> tuple[str, ...]:
    """Where the API page may show the public name ``name``: as ``stiffmap.NAME``, or from its
    module when a submodule of the same name hides it there (``stiffmap.compensate``)."""
    return (f"stiffmap.{name}", f"{stiffmap._MODULE_OF[name]}.{name}")


def on_page_content(html: str, page: Page, **kwargs: object) -> str:
    """Warn for each name of ``stiffmap.__all__`` missing from the API page or shown there
    without a docstring."""
    if page.file.src_uri == API_PAGE:
        for name in stiffmap.__all__:
            texts = [rendered_docstring(html, anchor) for anchor in public_anchors(name)]
            shown = [text for text in texts if text is not None]
            if not shown:
                log.warning(f"{API_PAGE}: stiffmap.{name} is not on the page")
            elif not any(shown):
                log.warning(f"{API_PAGE}: stiffmap.{name} has no docstring")
    return html
