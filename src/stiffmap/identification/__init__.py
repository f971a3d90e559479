"""Elastostatic identification of joint stiffness from deflection measurements, experiment
planning and simulated measurements (plan → measure → identify; see ``docs/identify.md``).

* :mod:`~stiffmap.identification.measurements`: the measurement (and plan) CSV format;
* :mod:`~stiffmap.identification.model`: the linear model ``δ = J · diag(Jᵀ w) · c``;
* :mod:`~stiffmap.identification.estimate`: :func:`identify` and :func:`identified_robot`;
* :mod:`~stiffmap.identification.plan`: :func:`plan_experiment` (A-optimal design);
* :mod:`~stiffmap.identification.simulate`: :func:`simulate_measurements`.

Its outputs (robot file, identification.json/.png/.html) are written by
:mod:`stiffmap.report.identification`.
"""

from stiffmap.identification.estimate import Identification, identified_robot, identify
from stiffmap.identification.measurements import (
    Measurements,
    measurements_csv,
    read_measurements,
    write_measurements,
)
from stiffmap.identification.model import AXES, IdentifiabilityWarning
from stiffmap.identification.plan import Plan, plan_experiment
from stiffmap.identification.simulate import simulate_measurements

__all__ = [
    "AXES",
    "IdentifiabilityWarning",
    "Identification",
    "Measurements",
    "Plan",
    "identified_robot",
    "identify",
    "measurements_csv",
    "plan_experiment",
    "read_measurements",
    "simulate_measurements",
    "write_measurements",
]
