"""stiffmap: Cartesian stiffness maps of industrial robots along toolpaths.

Where, and turned how, should a part be placed in a robot's workspace? See the README for the
method (Wang et al. 2016), the conventions and the command line, and ``docs/architecture.md``
for the layers. This page lists what a user needs; the rest lives in the subpackages:
:mod:`stiffmap.model` (robots), :mod:`stiffmap.stiffness` (the paper's equations: compliance,
Cartesian stiffness, indices, deflection, SI units), :mod:`stiffmap.reference` (NumPy
algorithms: kinematics, IK, stiffness, loads), :mod:`stiffmap.engine` (compiled),
:mod:`stiffmap.paths` (toolpaths and placements), :mod:`stiffmap.study`,
:mod:`stiffmap.optimise`, :mod:`stiffmap.report`, :mod:`stiffmap.identification` (joint
stiffness from measurements).

``import stiffmap`` loads none of them: each public name is imported from its module on first
use (PEP 562), so the command line and a script that needs one function start at once.
"""

from __future__ import annotations

import sys
from importlib import import_module
from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the same names as _MODULES, for type checkers and editors
    from stiffmap.compensate import Compensation, compensate
    from stiffmap.engine.evaluate import evaluate_placements, evaluate_poses
    from stiffmap.engine.kinematics import fk, ik, jacobian
    from stiffmap.errors import InputError, StiffmapError
    from stiffmap.identification import identify, plan_experiment, read_measurements
    from stiffmap.indices import INDICES
    from stiffmap.model.chain import KinematicChain
    from stiffmap.model.robot import Robot, presets
    from stiffmap.model.urdf import robot_from_urdf
    from stiffmap.optimise import Optimum, optimise_study
    from stiffmap.paths import read_gcode, read_points_csv, write_points_csv
    from stiffmap.paths.placement import TOOL_DOWN, Placement, workspace_grid
    from stiffmap.paths.toolpath import Toolpath, turning_points, zigzag
    from stiffmap.reference.ik import BRANCHES, IKResult
    from stiffmap.reference.loads import ToolLoad
    from stiffmap.report import save_study
    from stiffmap.status import Status
    from stiffmap.stiffness import (
        cartesian_stiffness,
        compliance,
        deflection,
        directional_stiffness,
        paper_index,
        to_si,
    )
    from stiffmap.study import Study, StudyResult, load_study, paper_study, run_study
    from stiffmap.study.toolaxis import ToolAxis
    from stiffmap.version import __version__

# Each module and the public names it gives the package.
_MODULES: dict[str, tuple[str, ...]] = {
    "stiffmap.compensate": ("Compensation", "compensate"),
    "stiffmap.engine.evaluate": ("evaluate_placements", "evaluate_poses"),
    "stiffmap.engine.kinematics": ("fk", "ik", "jacobian"),
    "stiffmap.errors": ("InputError", "StiffmapError"),
    "stiffmap.identification": ("identify", "plan_experiment", "read_measurements"),
    "stiffmap.indices": ("INDICES",),
    "stiffmap.model.chain": ("KinematicChain",),
    "stiffmap.model.robot": ("Robot", "presets"),
    "stiffmap.model.urdf": ("robot_from_urdf",),
    "stiffmap.optimise": ("Optimum", "optimise_study"),
    "stiffmap.paths": ("read_gcode", "read_points_csv", "write_points_csv"),
    "stiffmap.paths.placement": ("TOOL_DOWN", "Placement", "workspace_grid"),
    "stiffmap.paths.toolpath": ("Toolpath", "turning_points", "zigzag"),
    "stiffmap.reference.ik": ("BRANCHES", "IKResult"),
    "stiffmap.reference.loads": ("ToolLoad",),
    "stiffmap.report": ("save_study",),
    "stiffmap.status": ("Status",),
    "stiffmap.stiffness": (
        "cartesian_stiffness",
        "compliance",
        "deflection",
        "directional_stiffness",
        "paper_index",
        "to_si",
    ),
    "stiffmap.study": ("Study", "StudyResult", "load_study", "paper_study", "run_study"),
    "stiffmap.study.toolaxis": ("ToolAxis",),
    "stiffmap.version": ("__version__",),
}
_MODULE_OF = {name: module for module, names in _MODULES.items() for name in names}
# The subpackages and modules reachable as attributes (``stiffmap.reference.stiffness``) without
# an import of their own, as when this file imported them all.
_SUBMODULES = frozenset(
    ("distributed", "engine", "errors", "identification", "indices", "limits", "model",
     "optimise", "paths", "reference", "report", "status", "stiffness", "study", "validate",
     "version")
)  # fmt: skip

__all__ = [
    "BRANCHES",
    "INDICES",
    "TOOL_DOWN",
    "Compensation",
    "IKResult",
    "InputError",
    "KinematicChain",
    "Optimum",
    "Placement",
    "Robot",
    "Status",
    "StiffmapError",
    "Study",
    "StudyResult",
    "ToolAxis",
    "ToolLoad",
    "Toolpath",
    "__version__",
    "cartesian_stiffness",
    "compensate",
    "compliance",
    "deflection",
    "directional_stiffness",
    "evaluate_placements",
    "evaluate_poses",
    "fk",
    "identify",
    "ik",
    "jacobian",
    "load_study",
    "optimise_study",
    "paper_index",
    "paper_study",
    "plan_experiment",
    "presets",
    "read_gcode",
    "read_measurements",
    "read_points_csv",
    "robot_from_urdf",
    "run_study",
    "save_study",
    "to_si",
    "turning_points",
    "workspace_grid",
    "write_points_csv",
    "zigzag",
]


def __getattr__(name: str) -> Any:
    """A public name or a subpackage, imported on first use and kept (PEP 562)."""
    module = _MODULE_OF.get(name)
    if module is not None:
        value = getattr(import_module(module), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return import_module(f"stiffmap.{name}")  # the import sets the attribute itself
    raise AttributeError(f"module 'stiffmap' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public names and the subpackages (what tab completion offers)."""
    return sorted(set(__all__) | _SUBMODULES)


class _Package(ModuleType):
    """The package's module: the import system binds each submodule as an attribute of its
    package; where a public name is also a submodule's (``compensate``), the public name wins,
    as it did when this file imported everything."""

    def __setattr__(self, name: str, value: object) -> None:
        if not (name in _MODULE_OF and isinstance(value, ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
