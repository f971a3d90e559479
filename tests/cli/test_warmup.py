"""`stiffmap warmup` makes the first call of every compiled entry point."""

from __future__ import annotations

from stiffmap.cli import main
from stiffmap.engine.kernels import drivers, ik, kinematics, numeric


def test_warmup_compiles_every_kernel_a_command_uses(capsys) -> None:
    assert main(["warmup"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0].strip() for line in out[:-1]] == [
        "evaluate_placements (study)",
        "evaluate_placements (study, any branch)",
        "evaluate_placements (study, load stiffness)",
        "evaluate_pairs (optimise)",
        "fk",
        "jacobian",
        "ik",
        "evaluate_poses",
        "evaluate_placements (study, numeric IK)",
        "ik (numeric)",
    ]
    assert out[-1].startswith("kernels ready in ")
    for kernel in (
        drivers.placements_stripe,
        drivers.pairs_stripe,
        drivers.evaluate_stripe,
        kinematics.fk_stripe,
        kinematics.jacobian_stripe,
        ik.ik_stripe,
        numeric.numeric_path_stripe,
        numeric.numeric_ik_stripe,
    ):
        assert kernel.signatures, kernel.py_func.__name__
