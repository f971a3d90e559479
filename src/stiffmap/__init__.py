"""stiffmap: Cartesian stiffness maps of industrial robots along toolpaths.

Where, and turned how, should a part be placed in a robot's workspace? See the README for the
method (Wang et al. 2016), the conventions and the command line.
"""

from importlib.metadata import PackageNotFoundError, version

from stiffmap.chain import KinematicChain
from stiffmap.errors import InputError, StiffmapError
from stiffmap.evaluate import evaluate_placements, evaluate_poses
from stiffmap.frames import ControllerFrame, frame_from_matrix, placement_frame
from stiffmap.ik import BRANCHES, IKResult, ik_path
from stiffmap.loads import ToolLoad
from stiffmap.optimise import Optimum, optimise_study
from stiffmap.paths import Toolpath, turning_points, zigzag
from stiffmap.placement import TOOL_DOWN, place_points, tcp_poses, workspace_grid
from stiffmap.readers import read_gcode, read_points_csv, write_points_csv
from stiffmap.robot import Robot, presets
from stiffmap.status import Status
from stiffmap.stiffness import (
    INDICES,
    cartesian_stiffness,
    compliance,
    condition_number,
    deflection,
    directional_stiffness,
    displacement_index,
    geometric_stiffness,
    jacobian_derivative,
    joint_stiffness_matrix,
    joint_torques,
    min_translational_stiffness,
    paper_index,
    to_si,
)
from stiffmap.study import StudyResult, load_study, paper_study, run_study
from stiffmap.toolaxis import ToolAxis, tool_rotation

try:
    __version__ = version("stiffmap")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"

__all__ = [
    "BRANCHES",
    "INDICES",
    "TOOL_DOWN",
    "ControllerFrame",
    "IKResult",
    "InputError",
    "KinematicChain",
    "Optimum",
    "Robot",
    "Status",
    "StiffmapError",
    "StudyResult",
    "ToolAxis",
    "ToolLoad",
    "Toolpath",
    "__version__",
    "cartesian_stiffness",
    "compliance",
    "condition_number",
    "deflection",
    "directional_stiffness",
    "displacement_index",
    "evaluate_placements",
    "evaluate_poses",
    "frame_from_matrix",
    "geometric_stiffness",
    "ik_path",
    "jacobian_derivative",
    "joint_stiffness_matrix",
    "joint_torques",
    "load_study",
    "min_translational_stiffness",
    "optimise_study",
    "paper_index",
    "paper_study",
    "place_points",
    "placement_frame",
    "presets",
    "read_gcode",
    "read_points_csv",
    "run_study",
    "tcp_poses",
    "to_si",
    "tool_rotation",
    "turning_points",
    "workspace_grid",
    "write_points_csv",
    "zigzag",
]
