"""A first compile of the pose pipeline on two processes.

Numba compiles on one thread, and most of a pipeline stripe's first compile goes to its per-pose
helpers, in two halves of about equal compile time (``kernels.drivers.helper_signatures``: the
index with its condition rule; the IK, the selection and the frames). When a stripe of
:data:`~.kernels.drivers.PIPELINE_STRIPES` is neither compiled nor in Numba's cache and the
process may use two cores, a child process (:func:`main`) compiles the second half into the
cache while this one compiles the first; the stripe's own compile then loads the child's
helpers from the cache. On the project's 2-core machine that takes the compile of a first
``stiffmap study`` from about 6.3 s to 4.6 s (``benchmarks/bench_study.py``).

Nothing depends on the child: if it cannot start, fails, or writes to another cache, this
process compiles what is missing itself, as it would without the split.
"""

from __future__ import annotations

import gc
import os
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numba
from numba.core import types as nt
from numba.core.compiler_lock import global_compiler_lock

from stiffmap.engine.kernels.drivers import PIPELINE_STRIPES, helper_signatures

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numba.core.dispatcher import Dispatcher

__all__ = ["CHILD_TIMEOUT", "compile_stripe", "main"]

CHILD_TIMEOUT = 600.0
"""Seconds this process waits for the child before going on without it (and stopping it)."""

_SWITCH_WORDS = {None: "off", True: "on"}

# The child's program. It imports the engine alone: the package's top level, which loads the
# whole public API (pandas and matplotlib among it: 0.6 s), is replaced by a bare package
# object.
_CHILD = """
import importlib.util, sys, types
package = types.ModuleType("stiffmap")
package.__path__ = list(importlib.util.find_spec("stiffmap").submodule_search_locations)
sys.modules["stiffmap"] = package
from stiffmap.engine.split_compile import main
raise SystemExit(main())
"""


def compile_stripe(stripe: Dispatcher, signature: tuple[nt.Type, ...]) -> None:
    """Compile ``stripe`` for the argument types ``signature`` (or load it from the cache),
    with the helpers of a pipeline stripe compiled on two processes when that can help."""
    if stripe in PIPELINE_STRIPES and _cores() > 1 and not _load_cached(stripe, signature):
        switches = tuple(None if t == nt.none else True for t in signature[2:5])
        here, _ = helper_signatures(*switches)
        child = _start_child(switches)
        try:
            for dispatcher, types in here:
                dispatcher.compile(types)
        except BaseException:  # an error or an interrupt: the child's work is not wanted
            if child is not None:
                _stop(child)
            raise
        if child is not None:
            _finish(child)
    stripe.compile(signature)


def _cores() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _load_cached(stripe: Dispatcher, signature: tuple[nt.Type, ...]) -> bool:
    """Load ``stripe`` for ``signature`` from Numba's on-disk cache, as ``Dispatcher.compile``
    does first; ``False`` when the cache does not hold it."""
    with global_compiler_lock:
        cres = stripe._cache.load_overload(signature, stripe.targetctx)
        if cres is None:
            return False
        stripe.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
        stripe.add_overload(cres)
        return True


def _start_child(switches: tuple[bool | None, ...]) -> subprocess.Popen[bytes] | None:
    """The child compiling the second half for ``switches``, on this process's stiffmap
    source and Numba cache; ``None`` if it cannot start."""
    env = dict(os.environ)
    source = str(Path(__file__).resolve().parents[2])  # the folder holding this stiffmap
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [source, env.get("PYTHONPATH")]))
    if numba.config.CACHE_DIR:
        env["NUMBA_CACHE_DIR"] = numba.config.CACHE_DIR
    words = [_SWITCH_WORDS[s] for s in switches]
    command = [sys.executable, "-c", _CHILD, *words]
    try:
        return subprocess.Popen(
            command,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        return None


def _finish(child: subprocess.Popen[bytes]) -> None:
    """Wait for ``child`` up to :data:`CHILD_TIMEOUT`; stop it if it is still running then, or
    if this process is interrupted while waiting."""
    try:
        child.wait(timeout=CHILD_TIMEOUT)
    except subprocess.TimeoutExpired:
        pass
    finally:
        _stop(child)


def _stop(child: subprocess.Popen[bytes]) -> None:
    """End ``child`` if it is still running."""
    if child.poll() is None:
        child.kill()
        child.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """The child: compile the second half of the helpers for the switches ``argv`` (three
    words, ``on`` or ``off``: ``offset_wrist``, ``geometric``, ``nearest``) into the cache."""
    words = list(sys.argv[1:] if argv is None else argv)
    by_word = {w: s for s, w in _SWITCH_WORDS.items()}
    if len(words) != 3 or any(w not in by_word for w in words):
        print(f"split_compile: expected three words on|off, got {words}", file=sys.stderr)
        return 2
    gc.disable()  # a short process whose objects all live to its end
    _, there = helper_signatures(*(by_word[w] for w in words))
    for dispatcher, types in there:
        dispatcher.compile(types)
    return 0
