"""Limits on what stiffmap reads and runs, and the opening of input files within them.

Every input file is opened without blocking and refused in one line unless it is a regular
file (a FIFO, a device such as ``/dev/zero``, a socket would otherwise block or never end), and
refused when it is larger than its kind's byte cap. The caps are far above any real file of
the kind; ``docs/reliability.md`` lists them with the run limits below.
"""

from __future__ import annotations

import errno
import os
import stat
from os import PathLike
from typing import BinaryIO

from stiffmap.errors import InputError

__all__ = [
    "MAX_EVALUATIONS",
    "MAX_MESH_BYTES",
    "MAX_STREAM_BYTES",
    "MAX_TEXT_BYTES",
    "MAX_XACRO_ELEMENTS",
    "MAX_XACRO_INCLUDE_DEPTH",
    "MAX_XACRO_INT_BITS",
    "MAX_XACRO_MACRO_CALLS",
    "MAX_XACRO_MACRO_DEPTH",
    "MAX_XACRO_OUTPUT_BYTES",
    "MAX_XACRO_READ_BYTES",
    "MAX_XACRO_VALUE_SIZE",
    "MAX_XACRO_WORK",
    "POSES_PER_SECOND",
    "RANGES",
    "WORKERS_PER_CORE",
    "estimated_seconds",
    "max_workers",
    "open_input",
    "open_regular",
    "range_problem",
    "read_regular",
]

MAX_TEXT_BYTES = 16 << 20
"""Largest robot, study, joint-stiffness or URDF/xacro file, bytes (16 MiB): read whole."""
MAX_XACRO_READ_BYTES = 32 << 20
"""Most bytes of all the files one xacro expansion reads (the robot file, its includes, YAML
files and the package.xml files of the packages search), 32 MiB; each file also within
:data:`MAX_TEXT_BYTES`."""
MAX_XACRO_OUTPUT_BYTES = 16 << 20
"""Largest expanded xacro document and most bytes of evaluated text (attributes, text) one
expansion produces, 16 MiB: the URDF it yields is read whole like a URDF file."""
MAX_XACRO_VALUE_SIZE = 1 << 20
"""Most characters of one xacro expression, attribute or text result, and most items of a list,
tuple, dict or ``range`` an expression builds (1,048,576): below lxml's 10 MB attribute limit."""
MAX_XACRO_INT_BITS = 4096
"""Most bits of an integer a xacro expression computes (``10 ** 10 ** 8`` is refused at once)."""
MAX_XACRO_WORK = 5_000_000
"""Most steps of one xacro expansion (syntax nodes evaluated, items built or measured, nodes
inserted and the siblings searched for them): about a second (UR5e's description takes
390,000)."""
MAX_XACRO_MACRO_CALLS = 100_000
"""Most xacro macro calls in one expansion (a real arm makes tens)."""
MAX_XACRO_MACRO_DEPTH = 100
"""Deepest nesting of xacro macro calls (a macro calling itself stops here)."""
MAX_XACRO_ELEMENTS = 100_000
"""Most XML elements one xacro expansion reads (counted by their ``<``, before they are
parsed) plus those it processes: about 8 s and 120 MB of xacro's DOM (a real arm: hundreds)."""
MAX_XACRO_INCLUDE_DEPTH = 50
"""Deepest nesting of xacro includes (a file including itself stops here)."""
MAX_MESH_BYTES = 64 << 20
"""Largest visual mesh file the cell view reads, bytes (64 MiB; a vendor link's STL: 1–10 MB)."""
MAX_STREAM_BYTES = 1 << 30
"""Largest G-code or points CSV file, bytes (1 GiB): read line by line."""
MAX_EVALUATIONS = 1_000_000_000
"""Most pose evaluations (placements × angles × turning points × tool angles × robots) a study
runs without ``--yes`` or ``[evaluation] max_evaluations``: about half an hour at
:data:`POSES_PER_SECOND`."""
POSES_PER_SECOND = 630_000.0
"""Pose evaluations per second for estimates: the README's run of 1,000,000 placements × 48
turning points (48 million evaluations in 75.7 s on 2 cores)."""
WORKERS_PER_CORE = 4
"""Most local Dask workers per core of the machine without ``--yes``."""

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def open_regular(
    path: str | PathLike[str], source: str, what: str, max_bytes: int | None
) -> BinaryIO:
    """Open ``path`` for binary reading if it is a regular file of at most ``max_bytes``
    (``None``: any size); else an :class:`~stiffmap.errors.InputError` naming ``source``.

    The open never blocks (a FIFO without a writer is refused, not waited for). ``OSError``
    (missing, unreadable) and ``ValueError`` (a NUL in the name) of the open pass through for
    the caller's own message, and so does ``IsADirectoryError`` for a directory.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):  # the caller's message for an OSError
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
        if not stat.S_ISREG(info.st_mode):
            kind = next((k for test, k in _KINDS if test(info.st_mode)), "not a file")
            raise InputError(source, None, f"{kind}, not a regular file: expected a {what} file")
        if max_bytes is not None and info.st_size > max_bytes:
            raise InputError(
                source,
                None,
                f"{info.st_size:,} bytes: expected a {what} file of at most "
                f"{max_bytes:,} bytes ({_mib(max_bytes)})",
            )
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def open_input(path: str | PathLike[str], source: str, what: str, max_bytes: int) -> BinaryIO:
    """:func:`open_regular` for a reader of user files: a file that cannot be opened (missing,
    unreadable, a directory, a NUL in its name) is an :class:`~stiffmap.errors.InputError`
    naming ``source`` too."""
    try:
        return open_regular(path, source, what, max_bytes)
    except InputError:  # not a regular file, or too large
        raise
    except OSError as exc:
        raise InputError(source, None, f"cannot open the file: {exc.strerror or exc}") from None
    except ValueError:  # a NUL character in the name
        raise InputError(source, None, "cannot open the file: its name holds a NUL") from None


def read_regular(path: str | PathLike[str], source: str, what: str, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (see :func:`open_regular`); a file
    that grows past the cap while it is read is refused the same way."""
    with open_regular(path, source, what, max_bytes) as handle:
        raw = handle.read(max_bytes + 1)
    if len(raw) > max_bytes:
        raise InputError(
            source,
            None,
            f"more than {max_bytes:,} bytes: expected a {what} file of at most "
            f"{max_bytes:,} bytes ({_mib(max_bytes)})",
        )
    return raw


def _mib(n: int) -> str:
    return f"{n / (1 << 30):g} GiB" if n >= 1 << 30 else f"{n / (1 << 20):g} MiB"


def max_workers() -> int:
    """Most local Dask workers started without ``--yes``: :data:`WORKERS_PER_CORE` per core."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def estimated_seconds(n_evaluations: int) -> float:
    """Estimated seconds of ``n_evaluations`` pose evaluations on this kind of machine."""
    return n_evaluations / POSES_PER_SECOND


#: Physical ranges of the model's inputs, refused outside at parse time: ``(low, high, unit)``
#: of the absolute value, in the units of the messages. Real arms lie far inside them; beyond
#: them the products of the model overflow or lose all precision.
RANGES = {
    "length": (0.0, 1e5, "mm"),  # DH d and a, tool and base offsets, a load's centre: 100 m
    "angle": (0.0, 360.0, "deg"),  # DH alpha and theta offset, tool and base rotations
    "limit": (0.0, 720.0, "deg"),  # joint limits, home and controller offsets: two turns
    "stiffness": (1.0, 1e10, "N·m/rad"),  # joint stiffness
    "mass": (0.0, 1e5, "kg"),  # a tool load's mass
    "force": (0.0, 1e7, "N"),  # a process force
    "moment": (0.0, 1e10, "N·mm"),  # a process moment
}


def range_problem(kind: str, value: float) -> str | None:
    """``None`` when ``|value|`` (in the unit of ``RANGES[kind]``) lies in its range, else the
    problem for a message, naming the range."""
    low, high, unit = RANGES[kind]
    if low <= abs(value) <= high:
        return None
    span = f"[{low:g}, {high:g}]" if low > 0 else f"[-{high:g}, {high:g}]"
    if kind in ("stiffness", "mass"):
        span = f"[{low:g}, {high:g}]"
    article = "an" if kind[0] in "aeiou" else "a"
    return f"expected {article} {kind} within {span} {unit}, got {value:g} {unit}"
