"""``stiffmap optimise``: the study's grid, then a continuous search of the best placement
within bounds."""

from __future__ import annotations

import argparse
from pathlib import Path

from stiffmap.cli.study import YES_HELP, run_and_write, study_or_paper
from stiffmap.errors import InputError

__all__ = ["arguments"]


def arguments(p: argparse.ArgumentParser) -> None:
    """The parser block of ``stiffmap optimise``."""
    p.description = (
        "Run the study's grid, then search each study's position, turn about the "
        "vertical (and tool angle) continuously, from the grid's best placements (a compass "
        "search, or differential evolution with [optimise] method); writes the study's "
        "outputs, optimum.json and convergence.png."
    )
    p.add_argument("file", nargs="?", type=Path, help="study file (default: the paper's)")
    p.add_argument("--out", type=Path, default=Path("stiffmap-out"), help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty --out")
    p.add_argument(
        "--study", action="append", metavar="NAME", help="optimise this [[study]] only (repeat)"
    )
    p.add_argument("--yes", action="store_true", help=YES_HELP)
    p.set_defaults(run=_cmd_optimise, scheduler=None, workers=None)


def _cmd_optimise(args: argparse.Namespace) -> int:
    study = study_or_paper(args.file)
    names = [c.name for c in study.cases]
    for name in args.study or []:
        if name not in names:
            raise InputError(study.source, "study", f"no study named {name!r}; have {names}")
    return run_and_write(args, study, optimise=args.study or names)
