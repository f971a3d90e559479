"""What every command shares with the process it runs in: signals, standard output, exit
codes and the cyclic garbage collector. Standard library only, so ``--help`` loads nothing
else."""

from __future__ import annotations

import gc
import os
import sys
from collections.abc import Callable
from typing import TextIO

from stiffmap.errors import display_name

__all__ = [
    "Stdout",
    "Terminated",
    "collect_from_here",
    "interrupted",
    "on_sigterm",
    "os_error",
    "quiet_stdout",
]


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised wherever the run is and handled like Ctrl-C (exit status 143)."""


def on_sigterm(signum: int, frame: object) -> None:
    """The SIGTERM handler while a command runs: raise :class:`Terminated`."""
    raise Terminated


def interrupted(exc: KeyboardInterrupt) -> int:
    """The exit status of an interrupted command: 143 after SIGTERM, 130 after Ctrl-C."""
    return 143 if isinstance(exc, Terminated) else 130


def os_error(exc: OSError) -> str:
    """One line for an OS error: the file(s) it names and what went wrong."""
    names = [display_name(os.fsdecode(f)) for f in (exc.filename, exc.filename2) if f is not None]
    problem = exc.strerror or " ".join(str(exc).split()) or type(exc).__name__
    return ": ".join([" -> ".join(names), problem] if names else [problem])


def quiet_stdout() -> None:
    """Point standard output at ``/dev/null``: what is left in its buffer is dropped, so that
    exiting does not try to write it again."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


class Stdout:
    """Standard output whose failures (``/dev/full``) name it; exiting after one stays quiet."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def __getattr__(self, name: str) -> object:
        return getattr(self.stream, name)

    def _named(self, call: Callable[..., int | None], *args: str) -> int | None:
        try:
            return call(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            quiet_stdout()
            raise OSError(exc.errno, exc.strerror, "standard output") from exc

    def write(self, text: str) -> int | None:
        return self._named(self.stream.write, text)

    def flush(self) -> None:
        self._named(self.stream.flush)


def collect_from_here() -> None:
    """With the collector off (the console script, :func:`stiffmap.cli.command`): keep what
    exists to the end of the process (:func:`gc.freeze`, so later collections skip it) and
    collect what follows. Otherwise nothing."""
    if not gc.isenabled():
        gc.freeze()
        gc.enable()
