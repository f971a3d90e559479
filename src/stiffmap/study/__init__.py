"""Study files and their evaluation: the spec (what a file says), parsing, running, results."""

from stiffmap.study.parse import default_study_text, load_study, paper_study, parse_study
from stiffmap.study.results import CaseDetail, StudyResult
from stiffmap.study.run import run_study
from stiffmap.study.spec import Bounds, Case, OptimiserSettings, RobotChoice, Study

__all__ = [
    "Bounds",
    "Case",
    "CaseDetail",
    "OptimiserSettings",
    "RobotChoice",
    "Study",
    "StudyResult",
    "default_study_text",
    "load_study",
    "paper_study",
    "parse_study",
    "run_study",
]
