"""``stiffmap compensate``: mirror compensation of a study's path for the predicted
deflection."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from stiffmap.cli.study import study_or_paper
from stiffmap.compensate import compensate
from stiffmap.errors import InputError
from stiffmap.paths.placement import Placement
from stiffmap.paths.processload import read_point_loads
from stiffmap.report import input_files, output_folder
from stiffmap.report.compensation import (
    compensation_page,
    compensation_section,
    summary,
    write_compensation,
)
from stiffmap.report.html import report_html
from stiffmap.study import run_study

__all__ = ["arguments"]


def arguments(p: argparse.ArgumentParser) -> None:
    """The parser block of ``stiffmap compensate``."""
    p.description = (
        "At the best placement of a study (or --at/--angle), solve the commanded "
        "pose of every path point whose loaded pose is the nominal one; write the compensated "
        "path (and G-code), the joint trajectory, the per-point table, a figure and report.html."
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


def _cmd_compensate(args: argparse.Namespace) -> int:
    study = study_or_paper(args.file)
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
    print(f"  residual after: max {s['max_after_mm']:.2g} mm (joint-spring model), "
          f"{s['max_linear_mm']:.2g} mm (first-order prediction)")  # fmt: skip
    print(f"  points not compensable: {s['not_compensable']}"
          + (" (their G-code and CSV rows keep the nominal path / are empty)"
             if s["not_compensable"] else ""))  # fmt: skip
    if note:
        print(f"  {note}")
    print(f"wrote {len(written)} files to {out}/")
    return 0
