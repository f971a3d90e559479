"""How the Python side calls the kernels: the packed robot (cached per robot), contiguous
inputs, chunks that bound temporary memory, and serial or parallel launch.

A parallel launch runs the kernel's stripes on threads (the stripes release the GIL), as many
as :func:`numba.get_num_threads` allows: Numba then compiles each kernel once, and no
``parallel=True`` variant (a first ``stiffmap study`` with an empty cache took 19.3 s of CPU
with those, 14.9 s without; ``benchmarks/bench_study.py``).

Python's cyclic garbage collector is paused while a kernel compiles (:func:`compiled`): Numba's
compiler allocates so many objects that the collector's passes over a process's whole heap
(pandas, matplotlib and SciPy loaded) took about a tenth of the compile."""

from __future__ import annotations

import gc
import threading
import weakref
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from functools import cache
from typing import TYPE_CHECKING

import numba
import numpy as np

from stiffmap.engine.kernels.layout import pack_robot
from stiffmap.engine.split_compile import compile_stripe
from stiffmap.validate import real_array

if TYPE_CHECKING:
    from numba.core.dispatcher import Dispatcher
    from numpy.typing import ArrayLike, NDArray

    from stiffmap.model.robot import Robot

__all__ = [
    "CHUNK_POSES",
    "PARALLEL_MIN",
    "as_poses",
    "as_q",
    "chunks",
    "collector_paused",
    "compiled",
    "kernel_array",
    "launch",
]

CHUNK_POSES = 1 << 16
"""Poses per kernel call: bounds the temporary copies of non-contiguous inputs (8 MB)."""

PARALLEL_MIN = 2048
"""Below this many pose evaluations per call a kernel runs on the calling thread: starting the
worker threads costs more than it saves (and much more on a busy machine)."""

_PACKED: weakref.WeakKeyDictionary[Robot, NDArray[np.float64]] = weakref.WeakKeyDictionary()


def packed(robot: Robot) -> NDArray[np.float64]:
    """The robot packed for the kernels (:func:`~.kernels.layout.pack_robot`), cached per
    (immutable) robot."""
    p = _PACKED.get(robot)
    if p is None:
        p = pack_robot(robot)
        _PACKED[robot] = p
    return p


def as_q(q: ArrayLike) -> NDArray[np.float64]:
    """Joint vectors ``(..., 6)`` as floats, or a ValueError naming the shape."""
    q = real_array(q, "q")
    if q.shape[-1:] != (6,):
        raise ValueError(f"q must have shape (..., 6), got {q.shape}")
    return q


def as_poses(T: ArrayLike) -> NDArray[np.float64]:
    """Poses ``(..., 4, 4)`` as floats, or a ValueError naming the shape."""
    T = real_array(T, "T")
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"T must have shape (..., 4, 4), got {T.shape}")
    return T


def kernel_array(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a C-contiguous, writable float64 array (a copy only when needed), so that every
    call meets the kernels' one compiled signature."""
    if a.flags.c_contiguous and a.flags.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


def chunks(n: int, size: int) -> range:
    """Start indices of chunks of ``size`` in ``range(n)``."""
    return range(0, n, size)


def launch(stripe: Dispatcher, work: int, *args: object) -> None:
    """Run a kernel's stripe function ``stripe(*args, first, step)`` serially (its one stripe
    ``(0, 1)``) or, from :data:`PARALLEL_MIN` pose evaluations of ``work``, as
    :func:`numba.get_num_threads` interleaved stripes ``(t, threads)`` on as many threads.
    The stripe is compiled for the arguments' types first (:func:`compiled`)."""
    threads = numba.get_num_threads() if work >= PARALLEL_MIN else 1
    compiled(stripe, (*args, 0, threads))
    if threads <= 1:
        stripe(*args, 0, 1)
        return
    pending = [_pool().submit(stripe, *args, t, threads) for t in range(1, threads)]
    try:
        stripe(*args, 0, threads)
    finally:
        for f in pending:
            f.result()


def compiled(stripe: Dispatcher, args: tuple[object, ...]) -> None:
    """Compile ``stripe`` for the types of ``args`` (or load it from the cache) unless it has
    them already: on the calling thread (a pipeline stripe's helpers on two processes,
    :mod:`~.split_compile`), with the cyclic garbage collector paused for the compile only
    (:func:`collector_paused`)."""
    signature = tuple(stripe.typeof_pyval(a) for a in args)
    if signature not in stripe.overloads:
        with collector_paused():
            compile_stripe(stripe, signature)


_PAUSE_LOCK = threading.Lock()
_PAUSE = {"depth": 0, "was_enabled": False}


@contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector disabled inside, and restored as it was when the last
    of any concurrent users (threads) leaves."""
    with _PAUSE_LOCK:
        if _PAUSE["depth"] == 0:
            _PAUSE["was_enabled"] = gc.isenabled()
            gc.disable()
        _PAUSE["depth"] += 1
    try:
        yield
    finally:
        with _PAUSE_LOCK:
            _PAUSE["depth"] -= 1
            if _PAUSE["depth"] == 0 and _PAUSE["was_enabled"]:
                gc.enable()


@cache
def _pool() -> ThreadPoolExecutor:
    """The worker threads of parallel launches (the calling thread runs stripe 0)."""
    workers = max(1, numba.config.NUMBA_NUM_THREADS - 1)
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="stiffmap-kernel")
