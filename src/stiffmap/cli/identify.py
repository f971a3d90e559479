"""``stiffmap identify``: joint stiffness from deflection measurements; plan or simulate
tests."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from stiffmap.errors import InputError
from stiffmap.identification import (
    IdentifiabilityWarning,
    identify,
    measurements_csv,
    plan_experiment,
    read_measurements,
    simulate_measurements,
)
from stiffmap.model.robot import Robot, presets
from stiffmap.model.urdf import robot_from_urdf
from stiffmap.report import output_folder
from stiffmap.report.identification import write_identification

__all__ = ["arguments"]


def arguments(p: argparse.ArgumentParser) -> None:
    """The parser block of ``stiffmap identify``."""
    p.description = (
        "stiffmap identify ROBOT MEASUREMENTS.csv --out DIR: identify the joint "
        "stiffness (robot.toml, identification.json/.png/.html). --plan ROBOT: choose the tests "
        "(plan.csv). --simulate ROBOT PLAN.csv: predicted measurements plus noise "
        "(measurements.csv). See docs/identify.md."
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
