"""The launch's pause of the cyclic garbage collector: restored as it was, across threads."""

from __future__ import annotations

import gc
import threading

import pytest

from stiffmap.engine.launch import collector_paused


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
