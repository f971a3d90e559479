"""``stiffmap warmup``: compile the kernels now, or load them from Numba's cache."""

from __future__ import annotations

import argparse

from stiffmap.engine.warmup import warm_up

__all__ = ["arguments"]


def arguments(p: argparse.ArgumentParser) -> None:
    """The parser block of ``stiffmap warmup``."""
    p.description = (
        "Compile the compiled kernels, or load them from Numba's cache, and say how long each took."
    )
    p.set_defaults(run=_cmd_warmup)


def _cmd_warmup(args: argparse.Namespace) -> int:
    times = warm_up()
    for name, seconds in times:
        print(f"  {name}: {seconds:.2f} s")
    print(f"kernels ready in {sum(t for _, t in times):.1f} s")
    return 0
