"""The ``stiffmap`` command line: ``study``, ``optimise``, ``evaluate``, ``warmup``, ``robots``,
``robot show``.

A user mistake exits with status 2 and one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from stiffmap.distributed import connect
from stiffmap.engine.evaluate import evaluate_placements
from stiffmap.engine.kinematics import fk
from stiffmap.engine.warmup import warm_up
from stiffmap.errors import InputError, StiffmapError
from stiffmap.model.robot import STIFFNESS_UNITS, Robot, presets
from stiffmap.model.rotations import rpy_from_matrix
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.optimise import optimise_study
from stiffmap.paths.placement import place_points, tcp_poses
from stiffmap.reference.ik import ik_path
from stiffmap.report import atomic_write, output_folder, write_outputs
from stiffmap.report.figures import robot_figure
from stiffmap.status import status_labels
from stiffmap.study import default_study_text, load_study, paper_study, run_study
from stiffmap.study.toolaxis import tool_rotation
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
    show.add_argument("name", help="preset name, robot file (TOML) or URDF file (.urdf)")
    show.add_argument("--png", type=Path, help="where to draw the robot (default NAME.png)")
    show.add_argument("--base-link", help="URDF: the chain's first link (default: the root)")
    show.add_argument("--tip-link", help="URDF: the chain's last link (default: the only end)")
    show.add_argument("--stiffness-file", type=Path, help="URDF: joint stiffness side file (TOML)")
    show.set_defaults(run=_cmd_robot_show)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stiffmap`` command."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except StiffmapError as exc:
        if args.debug:
            raise
        print(f"stiffmap: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("stiffmap: interrupted (no output file is half-written)", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (``stiffmap robots | head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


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
    written: list[Path] = []
    # The folder is checked and locked before any time is spent evaluating.
    with output_folder(args.out, force=args.force) as out:
        bar = tqdm(total=total, unit="pose", unit_scale=True, desc="evaluating", disable=None)
        scheduler = args.scheduler or (None if args.workers else study.scheduler)
        if (scheduler or args.workers) and study.tool_axis.mode == "point":
            print("stiffmap: note: tool_axis mode 'point' is evaluated here, not on the "
                  "cluster", file=sys.stderr)  # fmt: skip
        try:
            with bar:
                if scheduler or args.workers:
                    with connect(scheduler, args.workers) as client:
                        result = run_study(study, progress=bar.update, client=client)
                else:
                    result = run_study(study, progress=bar.update)
            if optimise:
                result = replace(result, optima=_optimise(study, result, optimise))
            write_outputs(result, out, on_written=written.append)
        except KeyboardInterrupt:
            done = (
                f"after {bar.n:,} of {total:,} pose evaluations; nothing was written"
                if not written
                else f"while writing: {', '.join(p.name for p in written)} written, the rest not"
            )
            print(f"stiffmap: interrupted {done} (no file is half-written)", file=sys.stderr)
            return 130
    _print_summary(result)
    print(f"wrote {len(written)} files to {out}/ (open {out / 'report.html'})")
    return 0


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


def _print_summary(result) -> None:
    info = result.study.info
    table = result.table
    print(
        f"{result.study.robot.name}: {info.label} [{info.unit}], "
        f"{result.study.aggregate} over turning points, "
        f"{'larger' if info.larger_is_better else 'smaller'} is stiffer"
    )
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
            f"{r['z']:g}) mm, angle {r['angle_deg']:g} deg, value {r['value']:.6g}"
            + (f"; {n_bad} of {len(rows)} placements not reachable" if n_bad else "")
        )
        wide = rows.pivot(index="position", columns="angle_deg", values="value")
        across_angles = ((wide.max(axis=1) - wide.min(axis=1)) / wide.min(axis=1) * 100).max()
        msg = f"    spread across angles: up to {across_angles:.2f}%"
        if len(wide) > 1:
            across_pos = ((wide.max(axis=0) - wide.min(axis=0)) / wide.min(axis=0) * 100).mean()
            msg += f"; across positions: {across_pos:.1f}%"
        print(msg)
    if result.others:
        for _, r in result.comparison().iterrows():
            print(f"  {r['robot']}, {r['study']}: best value {r['value']:.6g} "
                  f"({r['relative']:.1%} of the best robot's)")  # fmt: skip
    info = result.study.info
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
              f"{p.value:.6g} ({relative:+.2%} over the grid's best)")  # fmt: skip
    print(f"evaluated in {result.seconds:.2f} s")


def _cmd_evaluate(args: argparse.Namespace) -> int:

    study = _load(args.file)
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
        atomic_write(args.csv, table.to_csv(index=False, lineterminator="\n"))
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

    is_urdf = Path(args.name).suffix.lower() == ".urdf"
    urdf_only = {"--base-link": args.base_link, "--tip-link": args.tip_link,
                 "--stiffness-file": args.stiffness_file}  # fmt: skip
    if not is_urdf and any(v is not None for v in urdf_only.values()):
        flag = next(k for k, v in urdf_only.items() if v is not None)
        raise InputError("argument", flag, "only for a URDF file (NAME ending in .urdf)")
    stiffness_given = not is_urdf or args.stiffness_file is not None
    if is_urdf:
        # Without a stiffness file the geometry is shown and the stiffness left blank.
        robot = robot_from_urdf(
            args.name, args.base_link, args.tip_link,
            stiffness_file=args.stiffness_file,
            stiffness=None if stiffness_given else [1.0] * 6,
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
    print("closed-form IK: " + ("yes (ortho-parallel with a spherical wrist)" if problem is None
          else f"no, numeric IK ({problem})"))  # fmt: skip
    xyz = np.round(robot.base[:3, 3], 6) + 0.0
    rpy = np.round(np.degrees(rpy_from_matrix(robot.base[:3, :3])), 6) + 0.0
    print(f"base (world -> DH frame 0): xyz {xyz.tolist()} mm, rpy {rpy.tolist()} deg")
    print(" joint      d [mm]      a [mm]  alpha [deg]  offset [deg]  sign"
          "   range [deg, controller]   stiffness [N·m/rad]")  # fmt: skip
    lo, hi = np.sort(
        np.degrees(robot.controller_sign[:, None] * robot.joint_limits
                   + robot.controller_offset[:, None]), axis=1).T  # fmt: skip
    for i in range(6):
        k = (
            f"{robot.joint_stiffness[i] / STIFFNESS_UNITS['N*m/rad']:14.4g}"
            if stiffness_given
            else "     not given"
        )
        print(
            f"{i + 1:6d} {robot.d[i]:11.1f} {robot.a[i]:11.1f} {np.degrees(robot.alpha[i]):12.1f}"
            f" {np.degrees(robot.theta_offset[i]):13.1f} {robot.controller_sign[i]:+5.0f}"
            f"   {lo[i]:8.1f} … {hi[i]:7.1f}   {k}"
        )
    if stiffness_given:
        print(f"joint stiffness source: {robot.stiffness_source or 'not stated'}")
    else:
        print("joint stiffness: not given (--stiffness-file); needed to evaluate stiffness")
    tcp = fk(robot, robot.home)
    print(f"tool (flange → TCP) translation: {(np.round(robot.tool[:3, 3], 6) + 0.0).tolist()} mm")
    print(f"home (controller deg): {np.round(robot.controller_from_joints(robot.home), 3).tolist()}"
          f"; TCP at {np.round(tcp[:3, 3], 3).tolist()} mm")  # fmt: skip

    png = args.png or Path(f"{robot.name}.png")
    fig = robot_figure(robot, robot.home)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    atomic_write(png, buffer.getvalue())
    print(f"drew {png}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
