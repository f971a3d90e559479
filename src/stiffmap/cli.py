"""The ``stiffmap`` command line: ``study``, ``optimise``, ``evaluate``, ``compensate``,
``identify``, ``warmup``, ``robots``, ``robot show``.

A user mistake exits with status 2 and one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import gc
import io
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import NoReturn, TextIO

import numpy as np
import pandas as pd
from tqdm import tqdm

from stiffmap.compensate import compensate
from stiffmap.distributed import connect
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.engine.kinematics import fk
from stiffmap.engine.warmup import warm_up
from stiffmap.errors import InputError, StiffmapError
from stiffmap.identification import (
    IdentifiabilityWarning,
    identify,
    measurements_csv,
    plan_experiment,
    read_measurements,
    simulate_measurements,
)
from stiffmap.limits import (
    MAX_EVALUATIONS,
    POSES_PER_SECOND,
    WORKERS_PER_CORE,
    estimated_seconds,
    max_workers,
)
from stiffmap.model.dh import modified_dh_lines
from stiffmap.model.robot import STIFFNESS_UNITS, Robot, presets
from stiffmap.model.ros import looks_like_xml, xacro_environment
from stiffmap.model.rotations import rpy_from_matrix
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.optimise import optimise_study
from stiffmap.paths.partframe import describe
from stiffmap.paths.placement import Placement, place_points, tcp_poses
from stiffmap.paths.processload import read_point_loads
from stiffmap.reference.ik import ik_path
from stiffmap.report import Inputs, atomic_write, input_files, output_folder, write_outputs
from stiffmap.report.compensation import (
    compensation_page,
    compensation_section,
    summary,
    write_compensation,
)
from stiffmap.report.figures import robot_figure
from stiffmap.report.files import slug
from stiffmap.report.html import report_html
from stiffmap.report.identification import write_identification
from stiffmap.report.recommend import summary_lines
from stiffmap.report.tables import csv_text, quantity
from stiffmap.status import status_labels
from stiffmap.study import default_study_text, load_study, paper_study, run_study
from stiffmap.study.toolaxis import tool_rotation
from stiffmap.validate import display_name
from stiffmap.version import __version__

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stiffmap",
        description="Cartesian stiffness maps of industrial robots along toolpaths: "
        "where, and turned how, to place a part.",
    )
    parser.add_argument("--version", action="version", version=f"stiffmap {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "study",
        help="run a study file (default: the paper's study) and write its outputs",
        description="Evaluate every placement of a study file and write results.csv, table.md, "
        "figures and report.html. Without FILE, runs the built-in paper study.",
    )
    p.add_argument("file", nargs="?", type=Path, help="study file (TOML)")
    p.add_argument("--out", type=Path, default=Path("stiffmap-out"), help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty --out")
    p.add_argument(
        "--print-default", action="store_true", help="print the built-in study file and exit"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster, e.g. tcp://host:8786 (overrides the study file's "
        "evaluation.scheduler); needs stiffmap[dask]",
    )
    where.add_argument(
        "--workers", type=int, metavar="N", help="run on a local Dask cluster of N workers"
    )
    p.add_argument("--yes", action="store_true", help=_YES_HELP)
    p.set_defaults(run=_cmd_study)

    p = sub.add_parser(
        "optimise",
        aliases=["optimize"],
        help="find the best placement within bounds (after the study's grid) and write it",
        description="Run the study's grid, then search each study's position, turn about the "
        "vertical (and tool angle) continuously, from the grid's best placements (a compass "
        "search, or differential evolution with [optimise] method); writes the study's "
        "outputs, optimum.json and convergence.png.",
    )
    p.add_argument("file", nargs="?", type=Path, help="study file (default: the paper's)")
    p.add_argument("--out", type=Path, default=Path("stiffmap-out"), help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty --out")
    p.add_argument(
        "--study", action="append", metavar="NAME", help="optimise this [[study]] only (repeat)"
    )
    p.add_argument("--yes", action="store_true", help=_YES_HELP)
    p.set_defaults(run=_cmd_optimise, scheduler=None, workers=None)

    p = sub.add_parser(
        "evaluate",
        help="one path at one placement: a table of every turning point",
        description="Solve and score one placement of a study's path, point by point.",
    )
    p.add_argument("file", nargs="?", type=Path, help="study file (default: the paper's)")
    p.add_argument("--study", help="which [[study]] of the file (default: the first)")
    p.add_argument(
        "--at", nargs=3, type=float, metavar=("X", "Y", "Z"), required=True, help="position, mm"
    )
    p.add_argument("--angle", type=float, default=0.0, help="rotation about z, degrees")
    p.add_argument(
        "--tool-angle",
        type=float,
        default=0.0,
        help="turn of the tool about its axis at every point, degrees (default 0: the fixed "
        "orientation; the study's [tool_axis] search is not run here)",
    )
    p.add_argument("--csv", type=Path, help="also write the table to this CSV file")
    p.set_defaults(run=_cmd_evaluate)

    p = sub.add_parser(
        "compensate",
        help="mirror-compensate a study's path for the predicted deflection",
        description="At the best placement of a study (or --at/--angle), solve the commanded "
        "pose of every path point whose loaded pose is the nominal one; write the compensated "
        "path (and G-code), the joint trajectory, the per-point table, a figure and report.html.",
    )
    p.add_argument("file", nargs="?", type=Path, help="study file (default: the paper's)")
    p.add_argument("--out", type=Path, default=Path("stiffmap-out"), help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty --out")
    p.add_argument("--study", help="which [[study]] of the file (default: the first)")
    p.add_argument("--at", nargs=3, type=float, metavar=("X", "Y", "Z"), help="position, mm")
    p.add_argument("--angle", type=float, help="rotation about z, degrees (with --at)")
    p.add_argument("--tool-angle", type=float, help="tool turn about its axis, degrees "
                   "(default: the study's choice at the best placement, else 0)")  # fmt: skip
    p.set_defaults(run=_cmd_compensate)

    p = sub.add_parser(
        "identify",
        help="identify joint stiffness from deflection measurements; plan or simulate tests",
        description="stiffmap identify ROBOT MEASUREMENTS.csv --out DIR: identify the joint "
        "stiffness (robot.toml, identification.json/.png/.html). --plan ROBOT: choose the tests "
        "(plan.csv). --simulate ROBOT PLAN.csv: predicted measurements plus noise "
        "(measurements.csv). See docs/identify.md.",
    )
    p.add_argument("robot", help="preset name, robot file (TOML) or URDF file (.urdf)")
    p.add_argument("file", nargs="?", type=Path, help="measurement CSV (or, with --simulate, plan)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--plan", action="store_true", help="plan an experiment")
    mode.add_argument("--simulate", action="store_true", help="simulate measurements of a plan")
    p.add_argument("--out", type=Path, default=Path("stiffmap-identify"), help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty --out")
    p.add_argument("--geometric", action="store_true", help="include the load's geometric "
                   "stiffness (by iteration)")  # fmt: skip
    p.add_argument("--tests", type=int, default=60, help="--plan: number of tests")
    p.add_argument("--force-N", type=float, default=2000.0, help="--plan: test force, N")
    p.add_argument("--lever-mm", type=float, default=0.0,
                   help="--plan: lever on the tool for the force, mm (default 0)")  # fmt: skip
    p.add_argument("--noise-mm", type=float, help="--plan/--simulate: translation noise, mm")
    p.add_argument("--noise-rad", type=float,
                   help="--plan/--simulate: rotation noise, rad (rotations are measured only "
                   "if given)")  # fmt: skip
    p.add_argument("--region", nargs=6, type=float, metavar=("X0", "X1", "Y0", "Y1", "Z0", "Z1"),
                   help="--plan: TCP box in the base frame, mm (default z >= 0)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="--plan/--simulate: random seed")
    p.add_argument("--nonlinear", action="store_true",
                   help="--simulate: FK(q + dq) - FK(q) instead of the linear model")  # fmt: skip
    p.add_argument("--base-link", help="URDF: the chain's first link (default: the root)")
    p.add_argument("--tip-link", help="URDF: the chain's last link (default: the only end)")
    p.add_argument("--stiffness-file", type=Path, help="URDF: joint stiffness side file (TOML)")
    p.set_defaults(run=_cmd_identify)

    p = sub.add_parser(
        "warmup",
        help="compile the kernels now (make install runs it), so a first study does not wait",
        description="Compile the compiled kernels, or load them from Numba's cache, and say "
        "how long each took.",
    )
    p.set_defaults(run=_cmd_warmup)

    p = sub.add_parser("robots", help="list the robot presets with their sources")
    p.set_defaults(run=_cmd_robots)

    p = sub.add_parser("robot", help="robot commands")
    rsub = p.add_subparsers(dest="robot_command", metavar="ROBOT_COMMAND", required=True)
    show = rsub.add_parser("show", help="print a robot's parameters and draw it at home")
    show.add_argument(
        "name", help="preset name, robot file (TOML), or URDF or xacro file (any extension)"
    )
    show.add_argument(
        "--out",
        "--png",
        help="where to draw the robot: a .png file, or a folder, created if missing (any name "
        "not ending in .png, or ending in /; default: the current folder; the drawing is named "
        "after the file or preset, e.g. irb2400.png)",
    )
    show.add_argument("--base-link", help="URDF: the chain's first link (default: the root)")
    show.add_argument(
        "--tip-link", help="URDF: the chain's last link (default: tool0, else the only end)"
    )
    show.add_argument("--stiffness-file", type=Path, help="URDF: joint stiffness side file (TOML)")
    show.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="xacro: the value of an <xacro:arg> (repeat)",
    )
    show.add_argument(
        "--packages",
        action="append",
        default=[],
        type=Path,
        metavar="DIR",
        help="xacro: a folder searched for the ROS packages of $(find pkg) (repeat)",
    )
    show.add_argument(
        "--xacro-env",
        action="append",
        default=[],
        metavar="NAME",
        help="xacro: an environment variable $(env NAME)/$(optenv NAME) may read (repeat)",
    )
    show.set_defaults(run=_cmd_robot_show)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised wherever the run is and handled like Ctrl-C (exit status 143)."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated


def _interrupted(exc: KeyboardInterrupt) -> int:
    return 143 if isinstance(exc, _Terminated) else 130


def _os_error(exc: OSError) -> str:
    """One line for an OS error: the file(s) it names and what went wrong."""
    names = [display_name(os.fsdecode(f)) for f in (exc.filename, exc.filename2) if f is not None]
    problem = exc.strerror or " ".join(str(exc).split()) or type(exc).__name__
    return ": ".join([" -> ".join(names), problem] if names else [problem])


def _quiet_stdout() -> None:
    # What is left in stdout's buffer is dropped, so that exiting does not try again.
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


class _Stdout:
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
            _quiet_stdout()
            raise OSError(exc.errno, exc.strerror, "standard output") from exc

    def write(self, text: str) -> int | None:
        return self._named(self.stream.write, text)

    def flush(self) -> None:
        self._named(self.stream.flush)


def command() -> NoReturn:
    """The ``stiffmap`` console script: :func:`main`, then exit with its code.

    Python's cyclic garbage collector is off while a command computes (:func:`gc.disable`):
    its passes over a heap holding Numba, pandas and matplotlib cost 0.4 s of the built-in
    study's 3 s, while the cycles left by the computation are few (the compiler's): 2 MB more
    at the peak of optimising a part of 10⁵ points. It is turned back on where cycles would
    pile up (:func:`_collect_from_here`): before the outputs are drawn, each figure being a
    cycle of a few MB, and before a cluster run, whose client lives as long as the cluster
    works. The heap is frozen before exit (:func:`gc.freeze`), so the interpreter's last
    collection skips it too.
    """
    gc.disable()
    code = main()
    gc.freeze()
    sys.exit(code)


def _collect_from_here() -> None:
    """With the collector off (the console script, :func:`command`): keep what exists to the
    end of the process (:func:`gc.freeze`, so later collections skip it) and collect what
    follows. Otherwise nothing."""
    if not gc.isenabled():
        gc.freeze()
        gc.enable()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stiffmap`` command (returns its exit code)."""
    parser = _parser()
    args = parser.parse_args(argv)
    for stream in (sys.stdout, sys.stderr):  # an ASCII-only terminal, a file name not UTF-8
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
    stdout = sys.stdout
    sys.stdout = _Stdout(stdout)  # type: ignore[assignment]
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
        return _interrupted(exc)
    except BrokenPipeError:  # the reader went away (``stiffmap robots | head``): stop quietly
        _quiet_stdout()
        return 141
    except OSError as exc:  # permission, a full disk, a name too long, a loop of links, ...
        if args.debug:
            raise
        print(f"stiffmap: error: {_os_error(exc)}", file=sys.stderr)
        return 2
    finally:
        sys.stdout = stdout
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _load(file: Path | None):

    return paper_study() if file is None else load_study(file)


def _cmd_study(args: argparse.Namespace) -> int:

    if args.print_default:
        sys.stdout.write(default_study_text())
        return 0
    return _run(args, _load(args.file), optimise=None)


def _cmd_optimise(args: argparse.Namespace) -> int:
    study = _load(args.file)
    names = [c.name for c in study.cases]
    for name in args.study or []:
        if name not in names:
            raise InputError(study.source, "study", f"no study named {name!r}; have {names}")
    return _run(args, study, optimise=args.study or names)


def _run(args: argparse.Namespace, study, optimise: list[str] | None) -> int:
    """Evaluate ``study`` (and optimise the named cases), then write every output."""

    total = study.n_evaluations * len(study.robots)
    _check_size(study, total, args.workers, args.yes)
    for case in study.cases:  # where each file's path lies, before any time is spent
        if case.extent is not None:
            for line in describe(
                case.name, case.extent, case.positions, case.angles_deg, case.cube
            ):
                print(f"stiffmap: {line}")
    written: list[Path] = []
    counted = [0]  # a bar without a terminal is disabled and does not count

    def progress(n: int) -> None:
        counted[0] += n
        bar.update(n)

    # The folder is checked and locked before any time is spent evaluating.
    with output_folder(args.out, force=args.force, inputs=input_files(study)) as out:
        bar = tqdm(total=total, unit="pose", unit_scale=True, desc="evaluating", disable=None)
        scheduler = args.scheduler
        if scheduler is None and args.workers is None:
            scheduler = study.scheduler
        cluster = scheduler is not None or args.workers is not None
        if cluster and study.tool_axis.mode == "point":
            print("stiffmap: note: tool_axis mode 'point' is evaluated here, not on the "
                  "cluster", file=sys.stderr)  # fmt: skip
        try:
            with bar:
                if cluster:
                    _collect_from_here()  # a client for as long as the cluster works
                    with connect(scheduler, args.workers) as client:
                        result = run_study(study, progress=progress, client=client)
                else:
                    result = run_study(study, progress=progress)
            if optimise:
                result = replace(result, optima=_optimise(study, result, optimise))
            _collect_from_here()  # the figures
            write_outputs(result, out, on_written=written.append)
        except KeyboardInterrupt as exc:
            done = (
                f"after {counted[0]:,} of {total:,} pose evaluations; nothing was written"
                if not written
                else f"while writing: {', '.join(p.name for p in written)} written, the rest not"
            )
            print(f"stiffmap: interrupted {done} (no file is half-written)", file=sys.stderr)
            return _interrupted(exc)
    _print_summary(result)
    print(f"wrote {len(written)} files to {out}/ (open {out / 'report.html'})")
    return 0


_YES_HELP = (
    f"run beyond the limits: more than {MAX_EVALUATIONS:,} pose evaluations (or the study's "
    f"evaluation.max_evaluations), more than {WORKERS_PER_CORE} workers per core"
)


def _check_size(study, total: int, workers: int | None, yes: bool) -> None:
    """Refuse (without ``--yes``) more workers than :func:`~stiffmap.limits.max_workers` and
    more pose evaluations than the study's limit; print the estimated time of a long run."""
    seconds = estimated_seconds(total)
    if workers is not None and workers > max_workers() and not yes:
        raise InputError("argument", "--workers", f"expected at most {max_workers()} "
                         f"({WORKERS_PER_CORE} per core), got {workers}; pass --yes to start "
                         "more")  # fmt: skip
    if total > study.max_evaluations and not yes:
        raise InputError(study.source, None, f"{total:,} pose evaluations (about "
                         f"{_duration(seconds)}), more than the limit of "
                         f"{study.max_evaluations:,}: pass --yes or raise "
                         "[evaluation] max_evaluations to run it")  # fmt: skip
    if seconds >= 60.0:
        print(f"stiffmap: {total:,} pose evaluations, about {_duration(seconds)} "
              f"(at {POSES_PER_SECOND:,.0f} per second)", file=sys.stderr)  # fmt: skip


def _duration(seconds: float) -> str:
    """``"42 s"``, ``"17 min"``, ``"3.5 h"`` or ``"12 days"``."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 172800:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def _optimise(study, result, names: list[str]):
    """:func:`stiffmap.optimise.optimise_study` with a progress bar per study."""

    bars: dict[str, tqdm] = {}

    def on_generation(name: str, generation: int, value: float) -> None:
        if name not in bars:
            for bar in bars.values():
                bar.close()
            bars[name] = tqdm(total=study.optimiser.maxiter, unit="gen",
                              desc=f"optimising {name}", disable=None)  # fmt: skip
        bars[name].update(1)
        bars[name].set_postfix(best=f"{value:.6g}", refresh=False)

    try:
        return optimise_study(study, result, cases=names, on_generation=on_generation)
    finally:
        for bar in bars.values():
            bar.close()


def _percent(value: float, decimals: int) -> str:
    """A spread in percent, ``"12.34%"``; over 1,000 % as the ratio of the largest value to the
    smallest, ``"×61,629"``."""
    if value > 1000.0:
        return f"×{1.0 + value / 100.0:,.0f}"
    return f"{value:.{decimals}f}%"


def _print_summary(result) -> None:
    info = result.study.info
    table = result.table
    print(
        f"{result.study.robot.name}: {info.label} [{info.unit}], "
        f"{result.study.aggregate} over turning points, "
        f"{'larger' if info.larger_is_better else 'smaller'} is stiffer"
    )
    print("\n".join(summary_lines(result)))
    best = result.best()
    for case in result.study.cases:
        rows = table[table["study"] == case.name]
        n_bad = int((~rows["reachable"]).sum())
        row = best[best["study"] == case.name]
        if row.empty:
            print(f"  {case.name}: no reachable placement ({n_bad} of {len(rows)} failed)")
            continue
        r = row.iloc[0]
        print(
            f"  {case.name}: best position {r['position']} at ({r['x']:g}, {r['y']:g}, "
            f"{r['z']:g}) mm, angle {r['angle_deg']:g} deg, value "
            f"{quantity(r['value'], info.unit)}"
            + (f"; {n_bad} of {len(rows)} placements not reachable" if n_bad else "")
        )
        wide = rows.pivot(index="position", columns="angle_deg", values="value")
        across_angles = ((wide.max(axis=1) - wide.min(axis=1)) / wide.min(axis=1) * 100).max()
        msg = f"    spread across angles: up to {_percent(across_angles, 2)}"
        if len(wide) > 1:
            across_pos = ((wide.max(axis=0) - wide.min(axis=0)) / wide.min(axis=0) * 100).mean()
            msg += f"; across positions: {_percent(across_pos, 1)}"
        print(msg)
        for line in result.warnings(case):
            print(f"    warning: {line}")
    if result.others:
        for _, r in result.comparison().iterrows():
            print(f"  {r['robot']}, {r['study']}: best value {quantity(r['value'], info.unit)} "
                  f"({r['relative']:.1%} of the best robot's)")  # fmt: skip
    for opt in result.optima:
        p = opt.optimum
        relative = opt.improvement(info.larger_is_better)[1]
        who = f"{opt.case} ({opt.robot})" if result.others else opt.case
        if not p.feasible:
            print(f"  {who}: no feasible placement within the bounds; the least bad has "
                  f"{p.n_failed} of {len(p.tool_angles_deg)} points {p.status}")  # fmt: skip
            continue
        print(f"  {who}: optimum at ({p.x:.2f}, {p.y:.2f}, {p.z:.2f}) mm, angle "
              f"{p.angle_deg:.3f} deg, tool angle {p.tool_angle_deg:.3f} deg, value "
              f"{quantity(p.value, info.unit)} ({relative:+.2%} over the grid's best)")  # fmt: skip
    print(f"evaluated in {result.seconds:.2f} s")


def _cmd_evaluate(args: argparse.Namespace) -> int:
    study = _load(args.file)
    if args.csv and Inputs(input_files(study)).holds(args.csv):
        raise InputError(args.csv, None, "is an input of this run; refusing to overwrite it")
    names = [c.name for c in study.cases]
    if args.study is None:
        case = study.cases[0]
    elif args.study in names:
        case = study.cases[names.index(args.study)]
    else:
        raise InputError("--study", None, f"expected one of {', '.join(names)}, got {args.study!r}")
    position = np.array(args.at)
    angle = np.radians(args.angle)
    rotation = tool_rotation(np.radians(args.tool_angle))
    res = evaluate_placements(
        study.robot, case.path.turning_points, position[None], np.array([angle]),
        index=study.index, branch=study.branch, load=study.load, rotation=rotation,
        aggregate=study.aggregate, per_point=True, geometric=study.geometric,
        near_singular_cond=study.near_singular_cond,
    )  # fmt: skip
    base = place_points(case.path.turning_points, position, angle)
    q = ik_path(study.robot, tcp_poses(base, rotation), branch=study.branch).q
    ctrl = study.robot.controller_from_joints(q)
    table = pd.DataFrame(
        {"point": np.arange(1, len(base) + 1), "x": base[:, 0], "y": base[:, 1], "z": base[:, 2]}
    )
    for j in range(6):
        table[f"j{j + 1}_deg"] = ctrl[:, j]
    table["status"] = status_labels(res.point_status[0, 0])
    table["value"] = res.point_value[0, 0]
    with pd.option_context("display.max_rows", None, "display.width", 160):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    print(
        f"{case.name} at ({position[0]:g}, {position[1]:g}, {position[2]:g}) mm, "
        f"{args.angle:g} deg, tool angle {args.tool_angle:g} deg: "
        f"{study.aggregate} = {res.value[0, 0]:.6g} "
        f"({study.info.label} [{study.info.unit}]), status {status_labels(res.status)[0, 0]}"
    )
    if args.csv:
        atomic_write(args.csv, csv_text(table))
    return 0


def _cmd_compensate(args: argparse.Namespace) -> int:
    study = _load(args.file)
    names = [c.name for c in study.cases]
    if args.study is not None and args.study not in names:
        raise InputError("--study", None, f"expected one of {', '.join(names)}, got {args.study!r}")
    case = study.cases[names.index(args.study) if args.study else 0]
    if args.angle is not None and args.at is None:
        raise InputError("--angle", None, "needs --at X Y Z")
    inputs = input_files(study)
    with output_folder(args.out, force=args.force, inputs=inputs, command="compensate") as out:
        result = None
        tool_deg = args.tool_angle
        if args.at is None:
            result = run_study(replace(study, cases=(case,)))
            best = result.best()
            if best.empty:
                raise InputError(study.source, case.name, "no reachable placement to compensate")
            row = best.iloc[0]
            placement = Placement.from_degrees([row["x"], row["y"], row["z"]], row["angle_deg"])
            if tool_deg is None and "tool_angle_deg" in row:
                tool_deg = float(row["tool_angle_deg"])
        else:
            placement = Placement.from_degrees(args.at, args.angle or 0.0)
        point_loads = (None if case.point_loads is None
                       else read_point_loads(case.point_loads, len(case.path.points)))  # fmt: skip
        comp = compensate(
            study.robot, case.path, placement, study.load, path_load=case.process,
            point_loads=point_loads, branch=study.branch,
            tool_angle=np.radians(tool_deg or 0.0), geometric=study.geometric,
        )  # fmt: skip
        written, arc = write_compensation(
            comp, study.robot, case.name, out, case.gcode, extent=case.extent
        )
        note = ("G-code: moves keep their lines, only coordinates change; arcs stay arcs, their "
                f"ends corrected (correction differs by up to {arc:.2g} mm along an arc)."
                if arc is not None else "")  # fmt: skip
        section = compensation_section(comp, study.robot, case.name, note)
        page = (report_html(result, section) if result is not None
                else compensation_page(section, f"stiffmap compensation: {case.name}"))  # fmt: skip
        written.append(out.write("report.html", page))
    s = summary(comp)
    p = placement
    print(f"{case.name} at ({p.position[0]:g}, {p.position[1]:g}, {p.position[2]:g}) mm, angle "
          f"{np.degrees(p.angle):g} deg: {s['points']} points")  # fmt: skip
    print(f"  deflection before: max {s['max_before_mm']:.4g} mm, RMS {s['rms_before_mm']:.4g} mm")
    print(f"  residual after (model): max {s['max_after_mm']:.2g} mm; linearisation error "
          f"(FK of the deflected joints): max {s['max_nonlinear_mm']:.2g} mm")  # fmt: skip
    print(f"  points not compensable: {s['not_compensable']}"
          + (" (their G-code and CSV rows keep the nominal path / are empty)"
             if s["not_compensable"] else ""))  # fmt: skip
    if note:
        print(f"  {note}")
    print(f"wrote {len(written)} files to {out}/")
    return 0


def _identify_robot(args: argparse.Namespace) -> Robot:
    if Path(args.robot).suffix.lower() in (".urdf", ".xacro"):
        # Without a stiffness file the prior is a stated placeholder.
        return robot_from_urdf(
            args.robot, args.base_link, args.tip_link, stiffness_file=args.stiffness_file,
            stiffness=None if args.stiffness_file else [1.0e6] * 6,
        )  # fmt: skip
    if args.robot in presets():
        return Robot.preset(args.robot)
    return Robot.from_file(args.robot)


def _cmd_identify(args: argparse.Namespace) -> int:
    robot = _identify_robot(args)
    if args.plan and args.file is not None:
        raise InputError("argument", str(args.file), "--plan takes the robot only")
    if not args.plan and args.file is None:
        raise InputError("argument", None, "expected a CSV file after the robot")
    if (args.plan or args.simulate) and args.noise_mm is None:
        raise InputError("argument", "--noise-mm", "expected the translation noise, mm")
    mode = "identify --plan" if args.plan else "identify --simulate" if args.simulate else ""
    inputs = [p for p in (args.robot, args.file, args.stiffness_file) if p is not None]
    with (
        warnings.catch_warnings(record=True) as caught,
        output_folder(args.out, force=args.force, inputs=inputs, command=mode or "identify") as out,
    ):
        warnings.simplefilter("always", IdentifiabilityWarning)
        if args.plan:
            plan = plan_experiment(
                robot, args.tests, args.force_N, args.noise_mm, noise_rad=args.noise_rad,
                lever_mm=args.lever_mm, region=args.region, seed=args.seed,
            )  # fmt: skip
            out.write("plan.csv", measurements_csv(plan.tests))
        elif args.simulate:
            tests = read_measurements(args.file, displacements=False)
            sim = simulate_measurements(
                robot, tests, args.noise_mm, noise_rad=args.noise_rad, seed=args.seed,
                nonlinear=args.nonlinear,
            )  # fmt: skip
            out.write("measurements.csv", measurements_csv(sim))
        else:
            result = identify(robot, read_measurements(args.file), geometric=args.geometric)
            written = write_identification(result, robot, out)
    for w in caught:
        print(f"stiffmap: warning: {w.message}", file=sys.stderr)
    if args.plan:
        print(f"{plan.criterion}; {plan.tests.n_tests} tests from {plan.n_candidate_poses} "
              f"candidate poses x loads")  # fmt: skip
        print(" joint   predicted std. error [N·m/rad]   relative   random poses   relative")
        for i in range(6):
            a, b = plan.predicted_std_error[i], plan.random_std_error[i]
            k = robot.joint_stiffness[i]
            print(f"{i + 1:6d}   {a / 1000:30.4g}   {a / k:8.2%}   {b / 1000:12.4g}   "
                  f"{b / k:8.2%}")  # fmt: skip
        print(f"wrote {out / 'plan.csv'}")
        return 0
    if args.simulate:
        print(f"simulated {sim.n_tests} tests with noise {args.noise_mm:g} mm"
              + (f", {0.0 if sim.sigma_rad is None else sim.sigma_rad[0]:g} rad"
                 if sim.has_rotations else "")
              + f" (seed {args.seed}); wrote {out / 'measurements.csv'}")  # fmt: skip
        return 0
    print(f"{robot.name}: {result.n_tests} tests from {result.source}")
    print(" joint   k [N·m/rad]   std. error   95 % interval            identifiable")
    for i in range(6):
        lo, hi = result.ci95[i] / 1000
        print(f"{i + 1:6d}   {result.stiffness[i] / 1000:11.4g}   "
              f"{result.std_error[i] / 1000:10.3g}   {lo:10.4g} … {hi:<10.4g}   "
              f"{'yes' if result.identifiable[i] else 'NO'}")  # fmt: skip
    print(f"RMS residual {result.rms_residual_mm:.3g} mm, leave-one-out {result.loo_rms_mm:.3g} mm")
    print(f"wrote {', '.join(p.name for p in written)} to {out}/")
    return 0


def _cmd_warmup(args: argparse.Namespace) -> int:
    times = warm_up()
    for name, seconds in times:
        print(f"  {name}: {seconds:.2f} s")
    print(f"kernels ready in {sum(t for _, t in times):.1f} s")
    return 0


def _cmd_robots(args: argparse.Namespace) -> int:

    for name in presets():
        robot = Robot.preset(name)
        print(f"{name}: {robot.description}")
        print(f"    reach {robot.reach:.0f} mm; source: {robot.source}")
        print(f"    joint stiffness: {robot.stiffness_source or 'not stated'}")
        if robot.notes:
            print(f"    notes: {robot.notes}")
    return 0


def _cmd_robot_show(args: argparse.Namespace) -> int:

    is_urdf = args.name not in presets() and looks_like_xml(args.name)
    urdf_only = {"--base-link": args.base_link, "--tip-link": args.tip_link,
                 "--stiffness-file": args.stiffness_file, "--xacro-arg": args.xacro_arg or None,
                 "--packages": args.packages or None,
                 "--xacro-env": args.xacro_env or None}  # fmt: skip
    if not is_urdf and any(v is not None for v in urdf_only.values()):
        flag = next(k for k, v in urdf_only.items() if v is not None)
        raise InputError("argument", flag, "only for a URDF or xacro file (NAME is not XML)")
    xacro_args = {}
    for item in args.xacro_arg:
        key, eq, value = item.partition("=")
        if not (eq and key):
            raise InputError("argument", "--xacro-arg", f"expected NAME=VALUE, got {item!r}")
        xacro_args[key] = value
    stiffness_given = not is_urdf or args.stiffness_file is not None
    if is_urdf:
        # Without a stiffness file the geometry is shown and the stiffness left blank.
        with xacro_environment(args.xacro_env):
            robot = robot_from_urdf(
                args.name, args.base_link, args.tip_link,
                stiffness_file=args.stiffness_file,
                stiffness=None if stiffness_given else [1.0] * 6,
                xacro_args=xacro_args, packages=args.packages,
            )  # fmt: skip
    elif args.name in presets():
        robot = Robot.preset(args.name)
    else:
        robot = Robot.from_file(args.name)
    print(f"{robot.name}: {robot.description}")
    print(f"source: {robot.source}")
    if robot.notes:
        print(f"notes: {robot.notes}")
    if robot.chain is not None:
        print(f"chain: URDF joints {', '.join(robot.chain.joint_names)}, converted to DH rows")
    else:
        print("chain: DH rows")
    problem = robot.closed_form_problem
    print("closed-form IK: " + (f"yes ({robot.closed_form_family})" if problem is None
          else f"no, numeric IK ({problem})"))  # fmt: skip
    if robot.ideal_note is not None:
        print(f"  {robot.ideal_note}")
    xyz = np.round(robot.base[:3, 3], 6) + 0.0
    rpy = np.round(np.degrees(rpy_from_matrix(robot.base[:3, :3])), 6) + 0.0
    print(f"base (world -> DH frame 0): xyz {xyz.tolist()} mm, rpy {rpy.tolist()} deg")
    print(" joint      d [mm]      a [mm]  alpha [deg]  offset [deg]  sign"
          "   range [deg, controller]   stiffness [N·m/rad]")  # fmt: skip
    lo, hi = np.degrees(robot.controller_limits).T
    span = [
        "continuous" if c else f"{a:8.1f} … {b:7.1f}"
        for c, a, b in zip(robot.continuous, lo, hi, strict=True)
    ]
    for i in range(6):
        k = (
            f"{robot.joint_stiffness[i] / STIFFNESS_UNITS['N*m/rad']:14.4g}"
            if stiffness_given
            else "     not given"
        )
        print(
            f"{i + 1:6d} {robot.d[i]:11.1f} {robot.a[i]:11.1f} {np.degrees(robot.alpha[i]):12.1f}"
            f" {np.degrees(robot.theta_offset[i]):13.1f} {robot.controller_sign[i]:+5.0f}"
            f"   {span[i]:>18}   {k}"
        )
    print("\n".join(modified_dh_lines(robot.d, robot.a, robot.alpha, robot.theta_offset)))
    if stiffness_given:
        print(f"joint stiffness source: {robot.stiffness_source or 'not stated'}")
    else:
        print("joint stiffness: not given (--stiffness-file); needed to evaluate stiffness")
    tcp = fk(robot, robot.home)
    tool_xyz = (np.round(robot.tool[:3, 3], 6) + 0.0).tolist()
    tool_rpy = (np.round(np.degrees(rpy_from_matrix(robot.tool[:3, :3])), 6) + 0.0).tolist()
    print(f"tool (DH frame 6 → TCP): xyz {tool_xyz} mm, rpy {tool_rpy} deg; rotation rows "
          f"{(np.round(robot.tool[:3, :3], 9) + 0.0).tolist()}")  # fmt: skip
    print(f"home (controller deg): {np.round(robot.controller_from_joints(robot.home), 3).tolist()}"
          f"; TCP at {np.round(tcp[:3, 3], 3).tolist()} mm")  # fmt: skip

    png, folder = _drawing_path(args.out, f"{slug(_drawing_stem(args.name))}.png")
    if Inputs([args.name, *([args.stiffness_file] if args.stiffness_file else [])]).holds(png):
        raise InputError(png, None, "is an input of this run; refusing to overwrite it")
    fig = robot_figure(robot, robot.home)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    atomic_write(png, buffer.getvalue(), inside=folder)
    print(f"drew {png}")
    return 0


def _drawing_path(out: str | None, name: str) -> tuple[Path, Path | None]:
    """Where ``robot show`` draws: ``out`` itself when it names a ``.png`` file, else the file
    ``name`` (a slug of the robot file's name, never of the robot's name) in the folder
    ``out`` (the current folder when ``None``; created if missing). Returns the path and the
    folder it must land in (``None`` for a named file)."""
    if out is not None and out.lower().endswith(".png") and not os.path.isdir(out):
        return Path(out), None
    folder = Path("." if out is None else out)
    if os.path.lexists(folder) and not folder.is_dir():
        raise InputError(folder, None, "exists and is not a folder (a drawing is a .png file)")
    return folder / name, folder


def _drawing_stem(name: str) -> str:
    """The file name (without folders and robot-file extensions) of a preset or file name."""
    stem = Path(name).name
    while Path(stem).suffix.lower() in (".xacro", ".urdf", ".xml", ".toml"):
        stem = Path(stem).stem
    return stem or "robot"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
