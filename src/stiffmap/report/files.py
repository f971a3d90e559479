"""Output files that stay where they belong: names from slugs, no links followed, a manifest.

- :func:`slug` turns a study, case or robot name into a file-name part: the name itself when it
  is made of ``A-Z a-z 0-9 . _ -`` only (and does not start with a dot), otherwise its safe
  characters (at most :data:`SLUG_MAX`) and 8 hex digits of its SHA-256, so distinct names
  give distinct slugs and no name can climb out of a folder.
- :func:`write_file` writes through a temporary file made by :func:`tempfile.mkstemp` in the
  target's folder (``O_CREAT | O_EXCL | O_NOFOLLOW``, an unpredictable name starting with
  :data:`TEMP_PREFIX`) and a rename; a symbolic link, a folder or a device at the target is an
  error, never followed; with ``inside`` the target must lie directly in that folder.
- :class:`Manifest` (:data:`MANIFEST_NAME`, JSON of file name → SHA-256) lists what stiffmap
  wrote into an output folder, so that ``--force`` removes those files only, and only while
  they still hold what stiffmap wrote.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from stiffmap.errors import InputError

__all__ = [
    "LOCK_NAME",
    "MANIFEST_NAME",
    "OUTPUT_NAME",
    "SLUG_MAX",
    "TEMP_PREFIX",
    "Manifest",
    "digest",
    "is_own_temporary",
    "open_lock",
    "slug",
    "write_file",
]

LOCK_NAME = ".stiffmap.lock"
"""A hidden file in the output folder, locked while a run writes there."""
MANIFEST_NAME = ".stiffmap-manifest.json"
"""A hidden file in the output folder: the files stiffmap wrote there, with their SHA-256."""
TEMP_PREFIX = ".stiffmap-tmp-"
"""Every temporary file stiffmap makes starts with this; a killed run's are removed later."""
SLUG_MAX = 80
"""Characters of a name kept in its slug, at most (then 8 hex digits of its hash)."""
OUTPUT_NAME = re.compile(
    r"(results\.csv|table\.md|comparison\.(csv|md|png)|optimum\.json|convergence\.png"
    r"|report\.html|(points|results|map|spread|orientation|path|deflection|tool-angles)-.+"
    r"\.(csv|png))"
)
"""Every name an output of ``stiffmap study`` or ``optimise`` can have (a full match)."""

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")
_TEMP_NAME_MAX = 100


def slug(name: str) -> str:
    """A file-name part for ``name`` (see the module doc): never empty, never ``.``/``..``,
    no separator, at most ``SLUG_MAX + 9`` characters."""
    kept = _UNSAFE.sub("_", name).lstrip(".")[:SLUG_MAX]
    if kept == name:
        return name
    hashed = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{kept}-{hashed}" if kept else hashed


def digest(raw: bytes) -> str:
    """SHA-256 of ``raw``, hex."""
    return hashlib.sha256(raw).hexdigest()


def is_own_temporary(name: str) -> bool:
    """Whether ``name`` is one of stiffmap's temporary files (left by a killed run)."""
    return name.startswith(TEMP_PREFIX) and name.endswith(".tmp")


def _refuse_special(path: Path) -> bool:
    """Raise for a link, folder or device at ``path``; whether a regular file is there."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return False
    if stat.S_ISLNK(info.st_mode):
        raise InputError(path, None, "is a symbolic link; stiffmap does not write through links")
    if stat.S_ISDIR(info.st_mode):
        raise InputError(path, None, "is a folder, expected a file name to write")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(path, None, "is not a regular file (a device, FIFO or socket)")
    return True


def write_file(
    path: Path,
    raw: bytes | Iterable[bytes],
    *,
    inside: Path | None = None,
    on_digest: Callable[[str], None] | None = None,
) -> Path:
    """Write ``raw`` (bytes, or pieces of them) to ``path`` atomically, never through a link
    (see the module doc).

    ``inside``: the folder ``path`` must lie in, directly (checked on the resolved paths).
    ``on_digest`` is called with the SHA-256 (hex) of what was written, before the rename.
    Returns ``path``.
    """
    path = Path(path)
    if inside is not None:
        same = os.path.realpath(path.parent) == os.path.realpath(inside)
        if not same or path.name in ("", ".", "..") or os.sep in path.name:
            raise InputError(path, None, f"would be written outside {inside}; refused")
    _refuse_special(path)
    prefix = f"{TEMP_PREFIX}{path.name[:_TEMP_NAME_MAX]}."
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as handle:
            os.fchmod(fd, 0o666 & ~_umask())  # what open() would give, not mkstemp's 0600
            sha = hashlib.sha256()
            for piece in [raw] if isinstance(raw, bytes) else raw:
                handle.write(piece)
                sha.update(piece)
            handle.flush()
            os.fsync(handle.fileno())
        if on_digest is not None:
            on_digest(sha.hexdigest())
        os.replace(tmp, path)
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)
    return path


def open_lock(folder: Path) -> int:
    """Open (creating it if needed) the lock file of ``folder``, never through a link.

    Returns the descriptor; the caller locks and closes it.
    """
    path = folder / LOCK_NAME
    flags = os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        fd = os.open(path, flags | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        _refuse_special(path)
        fd = os.open(path, flags)
    if not stat.S_ISREG(os.fstat(fd).st_mode):  # pragma: no cover - replaced in between
        os.close(fd)
        raise InputError(path, None, "is not a regular file")
    return fd


class Manifest:
    """The files stiffmap wrote into ``folder``: name → SHA-256, kept in :data:`MANIFEST_NAME`."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / MANIFEST_NAME
        self.files: dict[str, str] = {}
        if not _refuse_special(self.path):
            return
        fd = os.open(self.path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
        with os.fdopen(fd, "rb") as handle:
            raw = handle.read(1 << 20)
        try:
            files = json.loads(raw)
            ok = isinstance(files, dict) and all(isinstance(v, str) for v in files.values())
        except ValueError:
            ok = False
        if not ok:
            raise InputError(self.path, None, "is not a stiffmap manifest; remove it")
        self.files = {k: v for k, v in files.items() if k == _plain_name(k)}

    def owns(self, name: str) -> bool:
        """Whether ``name`` in the folder is a regular file holding what stiffmap wrote."""
        path = self.folder / name
        if name not in self.files or not _is_regular(path):
            return False
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
        with os.fdopen(fd, "rb") as handle:
            return digest(handle.read()) == self.files[name]

    def add(self, name: str, raw: bytes) -> None:
        """Record ``name`` (just written with ``raw``) and rewrite the manifest."""
        self.record(name, digest(raw))

    def record(self, name: str, sha256: str) -> None:
        """Record ``name``, written with content of SHA-256 ``sha256`` (hex), and rewrite the
        manifest."""
        self.files[name] = sha256
        self.save()

    def remove(self, name: str) -> None:
        """Delete the file ``name`` and forget it."""
        os.unlink(self.folder / name)
        del self.files[name]

    def save(self) -> None:
        """Write the manifest (an empty one is removed)."""
        if self.files:
            text = json.dumps(dict(sorted(self.files.items())), indent=1) + "\n"
            write_file(self.path, text.encode(), inside=self.folder)
        elif os.path.lexists(self.path):
            os.unlink(self.path)


def _plain_name(name: str) -> str:
    """``name`` when it is a plain file name in a folder (no separator, not hidden), else ``""``."""
    ok = bool(name) and not name.startswith(".") and os.sep not in name and "\0" not in name
    return name if ok else ""


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except FileNotFoundError:
        return False
