"""The compiled engine: Numba kernels (:mod:`stiffmap.engine.kernels`), kinematics and IK
(:mod:`stiffmap.engine.kinematics`) and the batched evaluation (:mod:`stiffmap.engine.evaluate`),
each tested against its NumPy twin in :mod:`stiffmap.reference`."""

from stiffmap.engine.evaluate import evaluate_placements, evaluate_poses
from stiffmap.engine.kinematics import fk, ik, jacobian

__all__ = ["evaluate_placements", "evaluate_poses", "fk", "ik", "jacobian"]
