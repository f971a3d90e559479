"""The ``stiffmap`` command line: ``study``, ``optimise``, ``evaluate``, ``compensate``,
``identify``, ``warmup``, ``robots``, ``robot show``.

One module per command (:data:`COMMANDS`), each with its parser block (``arguments``) and its
``_cmd_*``. Only the module of the command that runs is imported, with the layers it needs:
``stiffmap --help`` and ``stiffmap --version`` load none of them.

A user mistake exits with status 2 and one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
import threading
from collections.abc import Sequence
from importlib import import_module
from typing import NamedTuple, NoReturn

from stiffmap.cli.process import Stdout, interrupted, on_sigterm, os_error, quiet_stdout
from stiffmap.errors import StiffmapError
from stiffmap.version import __version__

__all__ = ["COMMANDS", "Command", "command", "main"]


class Command(NamedTuple):
    """A command of the table: the module ``stiffmap.cli.<module>`` that defines it (its
    ``arguments(parser)`` fills the parser and sets ``run``), the line ``stiffmap --help``
    shows, and its other names."""

    module: str
    summary: str
    aliases: tuple[str, ...] = ()


COMMANDS: dict[str, Command] = {
    "study": Command(
        "study", "run a study file (default: the paper's study) and write its outputs"
    ),
    "optimise": Command(
        "optimise",
        "find the best placement within bounds (after the study's grid) and write it",
        ("optimize",),
    ),
    "evaluate": Command("evaluate", "one path at one placement: a table of every turning point"),
    "compensate": Command(
        "compensate", "mirror-compensate a study's path for the predicted deflection"
    ),
    "identify": Command(
        "identify",
        "identify joint stiffness from deflection measurements; plan or simulate tests",
    ),
    "warmup": Command(
        "warmup",
        "compile the kernels now (make install runs it), so a first study does not wait",
    ),
    "robots": Command("robots", "list the robot presets with their sources"),
    "robot": Command("robot", "robot commands"),
}
"""The commands in the order ``stiffmap --help`` lists them."""


def _chosen(argv: Sequence[str]) -> str | None:
    """The command word of ``argv``: its first word that is not an option (the program's own
    options take no value)."""
    return next((word for word in argv if not word.startswith("-")), None)


def _parser(argv: Sequence[str]) -> argparse.ArgumentParser:
    """The parser of ``argv``: every command named, the chosen one's arguments filled in."""
    parser = argparse.ArgumentParser(
        prog="stiffmap",
        description="Cartesian stiffness maps of industrial robots along toolpaths: "
        "where, and turned how, to place a part.",
    )
    parser.add_argument("--version", action="version", version=f"stiffmap {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    chosen = _chosen(argv)
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, aliases=list(cmd.aliases), help=cmd.summary)
        if chosen in (name, *cmd.aliases):
            import_module(f"stiffmap.cli.{cmd.module}").arguments(p)
    return parser


def command() -> NoReturn:
    """The ``stiffmap`` console script: :func:`main`, then exit with its code.

    Python's cyclic garbage collector is off while a command computes (:func:`gc.disable`):
    its passes over a heap holding Numba, pandas and matplotlib cost 0.4 s of the built-in
    study's 3 s, while the cycles left by the computation are few (the compiler's): 2 MB more
    at the peak of optimising a part of 10⁵ points. It is turned back on where cycles would
    pile up (:func:`stiffmap.cli.process.collect_from_here`): before the outputs are drawn,
    each figure being a cycle of a few MB, and before a cluster run, whose client lives as long
    as the cluster works. The heap is frozen before exit (:func:`gc.freeze`), so the
    interpreter's last collection skips it too.
    """
    gc.disable()
    code = main()
    gc.freeze()
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stiffmap`` command (returns its exit code)."""
    words = sys.argv[1:] if argv is None else list(argv)
    args = _parser(words).parse_args(words)
    for stream in (sys.stdout, sys.stderr):  # an ASCII-only terminal, a file name not UTF-8
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, on_sigterm) if in_main else None
    stdout = sys.stdout
    sys.stdout = Stdout(stdout)  # type: ignore[assignment]
    try:
        code = int(args.run(args) or 0)
        sys.stdout.flush()
        return code
    except StiffmapError as exc:
        if args.debug:
            raise
        print(f"stiffmap: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("stiffmap: interrupted (no output file is half-written)", file=sys.stderr)
        return interrupted(exc)
    except BrokenPipeError:  # the reader went away (``stiffmap robots | head``): stop quietly
        quiet_stdout()
        return 141
    except OSError as exc:  # permission, a full disk, a name too long, a loop of links, ...
        if args.debug:
            raise
        print(f"stiffmap: error: {os_error(exc)}", file=sys.stderr)
        return 2
    finally:
        sys.stdout = stdout
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
