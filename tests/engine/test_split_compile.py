"""A pipeline stripe's first compile on two processes (``engine.split_compile``): the child's
half of the helpers is loaded from the cache, nothing is compiled twice, results do not change,
and without the child (one core, a failed child, a warm cache) everything is as before."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from stiffmap.engine import split_compile

TESTS = Path(__file__).resolve().parents[1]

# In a fresh process on the cache given: evaluate_placements for each call of the config,
# against the NumPy reference, and how each helper of the two halves was obtained.
PROBE = """
import json, os, sys
cfg = json.loads(sys.argv[1])
if cfg.get("one_core"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
sys.path.insert(0, cfg["tests"])
import numpy as np
from offset_wrist_arms import ur
from stiffmap.engine import split_compile
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.engine.kernels import drivers
from stiffmap.model.robot import Robot
from stiffmap.reference.pipeline import evaluate_placements_reference

if cfg.get("fail_child"):
    split_compile._CHILD = "raise SystemExit(3)"
started = []
real_start = split_compile._start_child

def start(switches):
    started.append(switches)
    return real_start(switches)

split_compile._start_child = start
if cfg["robot"] == "ur5":
    robot, positions = ur("ur5"), np.array([[350.0, 250.0, 100.0]])
else:
    robot, positions = Robot.preset(cfg["robot"]), np.array([[0.0, 1500.0, 1000.0]])
points = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [50.0, 40.0, 0.0]])
angles = [0.0, 1.0]
report = []
for kw in cfg["calls"]:
    before = len(started)
    got = evaluate_placements(robot, points, positions, angles, per_point=True, **kw)
    want = evaluate_placements_reference(robot, points, positions, angles, per_point=True, **kw)
    call = {
        "started": len(started) - before,
        "same_status": bool(np.array_equal(got.point_status, want.point_status)),
        "ok": int((got.point_status == 0).sum()),
        "close": bool(np.allclose(got.point_value, want.point_value, rtol=1e-9,
                                  equal_nan=True)),
        "stripe_compiled": sum(drivers.placements_stripe.stats.cache_misses.values()),
        "stripe_loaded": len(drivers.placements_stripe.overloads),
    }
    if len(started) > before:
        index, solve = drivers.helper_signatures(*started[-1])
        for half, helpers in (("here", index), ("child", solve)):
            for dispatcher, types in helpers:
                call[f"{half} {dispatcher.__name__}"] = [
                    dispatcher.stats.cache_hits.get(types, 0),
                    dispatcher.stats.cache_misses.get(types, 0),
                    len(dispatcher.overloads),
                ]
    report.append(call)
print(json.dumps(report))
"""


def probe(cache: Path, robot: str, calls: list[dict], **cfg: object) -> list[dict]:
    config = dict(cfg, robot=robot, calls=calls, tests=str(TESTS))
    run = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(config)],
        env=dict(os.environ, NUMBA_CACHE_DIR=str(cache)),
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.splitlines()[-1])


def assert_split(call: dict) -> None:
    """The child compiled its half (loaded here from the cache, one overload each); this
    process compiled the other half (one overload each); the results are the reference's."""
    assert call["started"] == 1
    child = {k: v for k, v in call.items() if k.startswith("child ")}
    here = {k: v for k, v in call.items() if k.startswith("here ")}
    assert child and here
    assert all(v == [1, 0, 1] for v in child.values()), child
    assert all(v == [0, 1, 1] for v in here.values()), here
    assert call["stripe_compiled"] >= 1
    assert call["same_status"] and call["close"] and call["ok"] > 0


needs_two_cores = pytest.mark.skipif(
    len(os.sched_getaffinity(0)) < 2, reason="the split needs two cores"
)


@needs_two_cores
def test_a_first_compile_splits_and_a_warm_cache_does_not(tmp_path: Path) -> None:
    cache = tmp_path / "numba"
    # The built-in study's stripe (the shortcut selection), then every branch (nearest).
    first, anybranch = probe(cache, "nachi-sc300f-02", [{}, {"branch": None}])
    assert_split(first)
    assert_split(anybranch)
    assert "child choose_any" in first and "child choose" in anybranch
    (warm,) = probe(cache, "nachi-sc300f-02", [{}])
    assert warm["started"] == 0
    assert warm["stripe_compiled"] == 0 and warm["stripe_loaded"] == 1  # from the cache
    assert warm["same_status"] and warm["close"]


@needs_two_cores
def test_the_offset_wrist_family_splits_too(tmp_path: Path) -> None:
    (call,) = probe(tmp_path / "numba", "ur5", [{}])
    assert_split(call)


@needs_two_cores
def test_a_failed_child_leaves_the_compile_to_this_process(tmp_path: Path) -> None:
    (call,) = probe(tmp_path / "numba", "nachi-sc300f-02", [{}], fail_child=True)
    assert call["started"] == 1
    helpers = {k: v for k, v in call.items() if k.startswith(("here ", "child "))}
    assert all(v == [0, 1, 1] for v in helpers.values()), helpers  # all compiled here
    assert call["same_status"] and call["close"]


def test_one_core_compiles_in_this_process_alone(tmp_path: Path) -> None:
    (call,) = probe(tmp_path / "numba", "nachi-sc300f-02", [{}], one_core=True)
    assert call["started"] == 0
    assert call["same_status"] and call["close"]


def test_the_child_refuses_bad_switches(capsys: pytest.CaptureFixture[str]) -> None:
    assert split_compile.main(["on", "maybe", "off"]) == 2
    assert "expected three words on|off, got ['on', 'maybe', 'off']" in capsys.readouterr().err
    assert split_compile.main(["on"]) == 2


class _Interrupted:
    """A helper whose compile is interrupted (Ctrl-C)."""

    __name__ = "interrupted"

    def compile(self, types: object) -> None:
        raise KeyboardInterrupt


def sleeping_child() -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])


def test_an_interrupt_stops_the_child_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    from stiffmap.engine.kernels import drivers

    children = []

    def start(switches: object) -> subprocess.Popen[bytes]:
        children.append(sleeping_child())
        return children[-1]

    monkeypatch.setattr(split_compile, "_cores", lambda: 2)
    monkeypatch.setattr(split_compile, "_load_cached", lambda stripe, signature: False)
    monkeypatch.setattr(split_compile, "_start_child", start)
    monkeypatch.setattr(split_compile, "helper_signatures", lambda *s: ([(_Interrupted(), ())], []))
    signature = (None,) * 2 + (split_compile.nt.none,) * 3
    with pytest.raises(KeyboardInterrupt):
        split_compile.compile_stripe(drivers.placements_stripe, signature)
    (child,) = children
    assert child.poll() is not None  # stopped, not waited for


def test_a_child_past_its_time_is_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(split_compile, "CHILD_TIMEOUT", 0.2)
    child = sleeping_child()
    split_compile._finish(child)
    assert child.poll() is not None
