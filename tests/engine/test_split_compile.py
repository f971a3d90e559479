"""A pipeline stripe's first compile on two processes (``engine.split_compile``): the child's
half of the helpers is loaded from the cache, no helper of the halves is compiled twice, results
do not change, and without the child (one core, a failed child, a warm cache) everything is as
before."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from stiffmap.engine import split_compile

TESTS = Path(__file__).resolve().parents[1]

# In a fresh process on the cache given: each call of the config (an entry point and its
# keywords) against the NumPy reference, and how each helper of the two halves was obtained.
PROBE = """
import json, os, sys
cfg = json.loads(sys.argv[1])
if cfg.get("one_core"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
sys.path.insert(0, cfg["tests"])
import numpy as np
from offset_wrist_arms import ur
from stiffmap.engine import split_compile
from stiffmap.engine.evaluate import evaluate_pairs, evaluate_placements, evaluate_poses
from stiffmap.engine.kernels import drivers, indices
from stiffmap.model.robot import Robot
from stiffmap.paths.placement import TOOL_DOWN
from stiffmap.reference.kinematics import fk
from stiffmap.reference.loads import ToolLoad
from stiffmap.reference.pipeline import (
    evaluate_placements_reference, evaluate_poses_reference)

if cfg.get("fail_child"):
    split_compile.CHILD = "raise SystemExit(3)"
started = []
real_start = split_compile._start_child

def start(switches):
    started.append(switches)
    return real_start(switches)

split_compile._start_child = start
if cfg["robot"] == "ur5":
    robot, positions = ur("ur5"), np.array([[350.0, 250.0, 100.0], [300.0, 250.0, 120.0]])
elif cfg["robot"] == "nachi-1571":  # near-ideal: every 90° twist written 1.571 rad (polish ON)
    nachi = Robot.preset("nachi-sc300f-02")
    keys = ("name", "d", "a", "theta_offset", "tool", "joint_limits", "joint_stiffness",
            "controller_sign", "controller_offset", "home")
    alpha = np.where(np.isclose(abs(nachi.alpha), np.pi / 2), np.sign(nachi.alpha) * 1.571,
                     nachi.alpha)
    robot = Robot(alpha=alpha, **{k: getattr(nachi, k) for k in keys})
    assert robot.ideal is not None
    positions = np.array([[0.0, 1500.0, 1000.0], [100.0, 1400.0, 900.0]])
else:
    robot = Robot.preset(cfg["robot"])
    positions = np.array([[0.0, 1500.0, 1000.0], [100.0, 1400.0, 900.0]])
points = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [50.0, 40.0, 0.0]])
angles = np.array([0.0, 0.5])

def close(a, b):
    return bool(np.allclose(a, b, rtol=1e-9, equal_nan=True))

report = []
for fn, kw in cfg["calls"]:
    before = len(started)
    if kw.pop("load", False):
        kw["load"] = ToolLoad(mass_kg=50.0)
    if fn == "poses":
        rng = np.random.default_rng(0)
        lo, hi = robot.joint_limits.T
        T = fk(robot, rng.uniform(0.8 * lo, 0.8 * hi, (40, 6)))
        value, status = evaluate_poses(robot, T, **kw)
        want_value, want_status = evaluate_poses_reference(robot, T, **kw)
    elif fn == "pairs":
        got = evaluate_pairs(robot, points, positions, angles, np.repeat(TOOL_DOWN[None], 2, 0),
                             per_point=True, **kw)
        want = evaluate_placements_reference(robot, points, positions, angles, per_point=True,
                                             **kw)
        value, status = got.point_value, got.point_status
        pair = ([0, 1], [0, 1])  # placement g is position g at angle g
        want_value, want_status = want.point_value[pair], want.point_status[pair]
    else:
        got = evaluate_placements(robot, points, positions, angles, per_point=True, **kw)
        want = evaluate_placements_reference(robot, points, positions, angles, per_point=True,
                                             **kw)
        value, status = got.point_value, got.point_status
        want_value, want_status = want.point_value, want.point_status
    call = {
        "started": len(started) - before,
        "same_status": bool(np.array_equal(status, want_status)),
        "ok": int((np.asarray(status) == 0).sum()),
        "close": close(value, want_value),
        "value_at overloads": len(indices.value_at.overloads),
        "stripes compiled": sum(sum(d.stats.cache_misses.values())
                                for d in drivers.PIPELINE_STRIPES),
        "stripes": sum(len(d.overloads) for d in drivers.PIPELINE_STRIPES),
    }
    if len(started) > before:
        index, solve = drivers.helper_signatures(*started[-1])
        for half, helpers in (("here", index), ("child", solve)):
            for n, (dispatcher, types) in enumerate(helpers):
                # One entry per signature; the overloads are those of every listed signature.
                listed = sum(d is dispatcher for d, _ in helpers)
                call[f"{half} {dispatcher.__name__} {n}"] = [
                    dispatcher.stats.cache_hits.get(types, 0),
                    dispatcher.stats.cache_misses.get(types, 0),
                    len(dispatcher.overloads) - listed + 1,
                ]
    report.append(call)
print(json.dumps(report))
"""


def probe(cache: Path, robot: str, calls: list[tuple[str, dict]], **cfg: object) -> list[dict]:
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


def _names(call: dict) -> set[str]:
    """The probe's helpers as ``"here NAME"`` / ``"child NAME"``."""
    return {" ".join(k.split()[:2]) for k in call if k.startswith(("here ", "child "))}


def assert_split(call: dict) -> None:
    """The child compiled its half (loaded here from the cache: no miss, one overload each);
    this process compiled the other half, then the stripe; the results are the reference's."""
    assert call["started"] == 1
    child = {k: v for k, v in call.items() if k.startswith("child ")}
    here = {k: v for k, v in call.items() if k.startswith("here ")}
    assert child and here
    assert all(v == [1, 0, 1] for v in child.values()), child
    assert all(v == [0, 1, 1] for v in here.values()), here
    assert call["stripes compiled"] >= 1
    assert call["same_status"] and call["close"] and call["ok"] > 0


two_cores = split_compile._cores() >= 2 and numba.config.NUMBA_NUM_THREADS >= 2
needs_two_cores = pytest.mark.skipif(not two_cores, reason="the split needs two cores")


@needs_two_cores
def test_a_first_compile_splits_and_a_warm_cache_does_not(tmp_path: Path) -> None:
    cache = tmp_path / "numba"
    # The built-in study's stripe (the shortcut selection), then every branch (nearest): the
    # index half is compiled already, so the second compiles its new helpers here alone.
    first, anybranch = probe(
        cache, "nachi-sc300f-02", [("placements", {}), ("placements", {"branch": None})]
    )
    assert_split(first)
    assert "child choose_any" in _names(first) and "child choose" not in _names(first)
    assert anybranch["started"] == 0 and anybranch["value_at overloads"] == 1
    assert anybranch["same_status"] and anybranch["close"]
    (warm,) = probe(cache, "nachi-sc300f-02", [("placements", {})])
    assert warm["started"] == 0
    assert warm["stripes compiled"] == 0 and warm["stripes"] == 1  # loaded from the cache


@needs_two_cores
@pytest.mark.parametrize(
    ("robot", "entry", "kw", "selections"),
    [
        ("ur5", "placements", {}, set()),  # the offset-wrist family
        # evaluate_stripe, every branch (both selections), geometric stiffness on
        ("nachi-sc300f-02", "poses", {"index": "deflection", "load": True, "geometric": True},
         {"choose", "choose_any"}),
        ("nachi-sc300f-02", "pairs", {}, set()),  # the optimiser's stripe
        ("nachi-1571", "placements", {}, {"polish_selected", "choose"}),  # near-ideal: polish
    ],
)  # fmt: skip
def test_each_pipeline_stripe_splits(
    tmp_path: Path, robot: str, entry: str, kw: dict, selections: set[str]
) -> None:
    (call,) = probe(tmp_path / "numba", robot, [(entry, kw)])
    assert_split(call)
    assert all(f"child {name}" in _names(call) for name in selections)


@needs_two_cores
def test_a_failed_child_leaves_the_compile_to_this_process(tmp_path: Path) -> None:
    (call,) = probe(tmp_path / "numba", "nachi-sc300f-02", [("placements", {})], fail_child=True)
    assert call["started"] == 1
    helpers = {k: v for k, v in call.items() if k.startswith(("here ", "child "))}
    assert all(v == [0, 1, 1] for v in helpers.values()), helpers  # all compiled here
    assert call["same_status"] and call["close"]


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs CPU affinity")
def test_one_core_compiles_in_this_process_alone(tmp_path: Path) -> None:
    (call,) = probe(tmp_path / "numba", "nachi-sc300f-02", [("placements", {})], one_core=True)
    assert call["started"] == 0
    assert call["same_status"] and call["close"]


def test_the_child_refuses_bad_switches(capsys: pytest.CaptureFixture[str]) -> None:
    assert split_compile.main(["on", "maybe", "off", "off"]) == 2
    assert "expected four words on|off, got ['on', 'maybe', 'off', 'off']" in (
        capsys.readouterr().err
    )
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
    monkeypatch.setattr(split_compile.numba.config, "NUMBA_NUM_THREADS", 2)
    monkeypatch.setattr(split_compile, "_load", lambda dispatcher, types: False)
    monkeypatch.setattr(split_compile, "_start_child", start)
    halves = ([(_Interrupted(), ())], [(_Interrupted(), ())])
    monkeypatch.setattr(split_compile, "helper_signatures", lambda *switches: halves)
    signature = (None,) * 2 + (split_compile.nt.none,) * 3
    try:
        with pytest.raises(KeyboardInterrupt):
            split_compile.compile_stripe(drivers.placements_stripe, signature)
        (child,) = children
        assert child.poll() is not None  # stopped, not waited for
    finally:
        for child in children:
            child.kill()


def test_a_child_past_its_time_is_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(split_compile, "CHILD_TIMEOUT", 0.2)
    child = sleeping_child()
    try:
        split_compile._finish(child)
        assert child.poll() is not None
    finally:
        child.kill()
