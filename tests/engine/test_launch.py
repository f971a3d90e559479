"""The launch's pause of the cyclic garbage collector: restored as it was, across threads."""

from __future__ import annotations

import gc
import threading

import numpy as np
import pytest
from numba import njit

from stiffmap.engine.launch import collector_paused, compiled, launch


@pytest.fixture
def collector_state():
    before = gc.isenabled()
    yield
    if before:
        gc.enable()
    else:
        gc.disable()


def test_paused_inside_and_restored_after(collector_state) -> None:
    gc.enable()
    with collector_paused():
        assert not gc.isenabled()
        with collector_paused():
            assert not gc.isenabled()
        assert not gc.isenabled()  # the outer user is still inside
    assert gc.isenabled()


def test_a_disabled_collector_stays_disabled(collector_state) -> None:
    gc.disable()
    with collector_paused():
        assert not gc.isenabled()
    assert not gc.isenabled()


def test_restored_when_an_error_leaves(collector_state) -> None:
    gc.enable()
    with pytest.raises(RuntimeError, match="kernel failed"), collector_paused():
        raise RuntimeError("kernel failed")
    assert gc.isenabled()


def test_overlapping_threads_restore_it_when_the_last_leaves(collector_state) -> None:
    gc.enable()
    inside = threading.Barrier(2)
    first_left = threading.Event()
    seen: list[bool] = []

    def first() -> None:
        with collector_paused():
            inside.wait()
        first_left.set()

    def second() -> None:
        with collector_paused():
            inside.wait()
            first_left.wait(timeout=10)
            seen.append(gc.isenabled())  # the first has left; this one is still inside

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=10)
    assert seen == [False]
    assert gc.isenabled()


def test_a_launch_compiles_once_for_its_argument_types() -> None:
    @njit(nogil=True)
    def stripe(x, out, first, step):
        for i in range(first, x.shape[0], step):
            out[i] = 2.0 * x[i]

    x = np.arange(5000.0)
    out = np.empty_like(x)
    launch(stripe, len(x), x, out)  # threads: stripes (0, 2) and (1, 2)
    np.testing.assert_array_equal(out, 2.0 * x)
    assert len(stripe.signatures) == 1
    compiled(stripe, (x, out, 0, 1))  # the same types: nothing new
    assert len(stripe.signatures) == 1
    compiled(stripe, (x.astype(np.float32), out, 0, 1))
    assert len(stripe.signatures) == 2
