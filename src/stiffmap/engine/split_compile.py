"""A first compile of the pose pipeline on two processes.

Numba compiles on one thread, and most of a pipeline stripe's first compile goes to its per-pose
helpers, in two halves of about equal compile time (``kernels.drivers.helper_signatures``: the
index; the IK, the selection and the frames). When a stripe of
:data:`~.kernels.drivers.PIPELINE_STRIPES` is neither compiled nor in Numba's cache, both halves
still need compiling, and the process may use two cores and two Numba threads, a child process
(:data:`CHILD`) compiles the second half into the cache while this one compiles the first; the
stripe's own compile then loads the child's helpers from the cache. On the project's 2-core
machine that takes the compile of a first ``stiffmap study`` from about 6.5 s to 4.2 s
(``benchmarks/README.md``). ``NUMBA_NUM_THREADS=1`` (a Dask worker's setting) turns the
split off. Callees shared by both halves (small linear-algebra helpers) compile in both.

Nothing depends on the split: if the child cannot start, fails, or writes to another cache, or
the split itself fails, this process compiles what is missing, as it would without it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import numba
from numba.core import types as nt
from numba.core.compiler_lock import global_compiler_lock

from stiffmap.engine.kernels.drivers import PIPELINE_STRIPES, helper_signatures

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numba.core.dispatcher import Dispatcher

__all__ = ["CHILD", "CHILD_TIMEOUT", "compile_stripe", "main"]

CHILD_TIMEOUT = 120.0
"""Seconds this process waits for the child before going on without it (and stopping it)."""

#: The child's program: ``python -P -c CHILD <stiffmap package folder> <four switches>``. It
#: imports this process's stiffmap source without the package's top level (which loads the
#: public API, pandas and matplotlib among it: 0.6 s), and runs with the cyclic collector off.
CHILD = """
import gc, sys, types
gc.disable()
package = types.ModuleType("stiffmap")
package.__path__ = [sys.argv[1]]
sys.modules["stiffmap"] = package
from stiffmap.engine.split_compile import main
raise SystemExit(main(sys.argv[2:]))
"""

_SWITCH_WORDS = {None: "off", True: "on"}
_SPLITTING = threading.Lock()  # one split at a time; other threads compile as before


def compile_stripe(stripe: Dispatcher, signature: tuple[nt.Type, ...]) -> None:
    """Compile ``stripe`` for the argument types ``signature`` (or load it from the cache),
    with the helpers of a pipeline stripe compiled on two processes when that can help."""
    if stripe in PIPELINE_STRIPES and _cores() > 1 and numba.config.NUMBA_NUM_THREADS > 1:
        if _SPLITTING.acquire(blocking=False):
            try:
                _split(stripe, signature)
            except Exception:  # a speed-up only: the compile below does it all
                pass
            finally:
                _SPLITTING.release()
    stripe.compile(signature)


def _split(stripe: Dispatcher, signature: tuple[nt.Type, ...]) -> None:
    """The two halves of the helpers of ``stripe``, on two processes, unless the stripe is in
    the cache (it is loaded then) or one half has nothing left to compile."""
    if _load(stripe, signature):
        return
    switches = tuple(None if t == nt.none else True for t in signature[2:6])
    here, there = (
        [(d, types) for d, types in half if not _load(d, types)]
        for half in helper_signatures(*switches)
    )
    if not here or not there:
        return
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


def _cores() -> int:
    """CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _load(dispatcher: Dispatcher, types: tuple[nt.Type, ...]) -> bool:
    """Whether ``dispatcher`` has ``types`` compiled, loading them from Numba's on-disk cache
    when it holds them (the steps of ``Dispatcher.compile`` on a cache hit)."""
    with global_compiler_lock:
        if tuple(types) in dispatcher.overloads:
            return True
        cres = dispatcher._cache.load_overload(types, dispatcher.targetctx)
        if cres is None:
            return False
        dispatcher.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
        dispatcher.add_overload(cres)
        return True


def _start_child(switches: tuple[bool | None, ...]) -> subprocess.Popen[bytes] | None:
    """The child compiling the second half for ``switches`` into this process's Numba cache;
    ``None`` if it cannot start."""
    if not sys.executable:
        return None
    env = dict(os.environ)
    if numba.config.CACHE_DIR:
        env["NUMBA_CACHE_DIR"] = numba.config.CACHE_DIR
    package = str(Path(__file__).parents[1])  # the stiffmap folder this process imported
    words = [_SWITCH_WORDS[s] for s in switches]
    try:
        return subprocess.Popen(
            [sys.executable, "-P", "-c", CHILD, package, *words],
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
    """End ``child`` if it is still running: asked first, then killed."""
    if child.poll() is not None:
        return
    child.terminate()
    try:
        child.wait(timeout=1.0)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()


def main(argv: Sequence[str]) -> int:
    """The child: compile the second half of the helpers for the switches ``argv`` (four
    words, ``on`` or ``off``: ``offset_wrist``, ``geometric``, ``nearest``, ``polish``) into
    the cache."""
    words = list(argv)
    by_word = {w: s for s, w in _SWITCH_WORDS.items()}
    if len(words) != 4 or any(w not in by_word for w in words):
        print(f"split_compile: expected four words on|off, got {words}", file=sys.stderr)
        return 2
    _, there = helper_signatures(*(by_word[w] for w in words))
    for dispatcher, types in there:
        dispatcher.compile(types)
    return 0
