"""stiffmap: Cartesian stiffness maps of industrial robots along toolpaths.

Where, and turned how, should a part be placed in a robot's workspace? See the README for the
method (Wang et al. 2016), the conventions and the command line, and ``docs/architecture.md``
for the layers. This page lists what a user needs; the rest lives in the subpackages:
:mod:`stiffmap.model` (robots), :mod:`stiffmap.reference` (NumPy algorithms: kinematics, IK,
stiffness, loads), :mod:`stiffmap.engine` (compiled), :mod:`stiffmap.paths` (toolpaths and
placements), :mod:`stiffmap.study`, :mod:`stiffmap.optimise`, :mod:`stiffmap.report`,
:mod:`stiffmap.identification` (joint stiffness from measurements).
"""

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
from stiffmap.study import Study, StudyResult, load_study, paper_study, run_study
from stiffmap.study.toolaxis import ToolAxis
from stiffmap.version import __version__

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
    "compensate",
    "evaluate_placements",
    "evaluate_poses",
    "fk",
    "identify",
    "ik",
    "jacobian",
    "load_study",
    "optimise_study",
    "paper_study",
    "plan_experiment",
    "presets",
    "read_gcode",
    "read_measurements",
    "read_points_csv",
    "robot_from_urdf",
    "run_study",
    "save_study",
    "turning_points",
    "workspace_grid",
    "write_points_csv",
    "zigzag",
]
