"""Study files, the paper's built-in study, and the evaluation of every placement.

A study file (TOML) names a robot, an IK branch, a load, the index and its aggregation over the
turning points, and one or more ``[[study]]`` tables, each a path, its placements and the
rotation angles. See ``stiffmap study --print-default`` for an annotated example.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from stiffmap._validate import Fields, load_toml
from stiffmap.errors import InputError
from stiffmap.evaluate import AGGREGATES, evaluate_placements
from stiffmap.ik import branch_mask
from stiffmap.loads import ToolLoad
from stiffmap.paths import Toolpath, zigzag
from stiffmap.placement import TOOL_DOWN, workspace_grid
from stiffmap.readers import read_gcode, read_points_csv
from stiffmap.robot import Robot
from stiffmap.status import Status, status_labels
from stiffmap.stiffness import INDICES

__all__ = [
    "INDEX_INFO",
    "Case",
    "CaseDetail",
    "Study",
    "StudyResult",
    "default_study_text",
    "load_study",
    "paper_study",
    "run_study",
]


@dataclass(frozen=True)
class IndexInfo:
    """How to read an index: its unit, and whether a larger value means a stiffer robot."""

    label: str
    unit: str
    larger_is_better: bool


_LABELS = {
    "paper": "E (paper)",
    "displacement": "largest deflection per newton",
    "min_stiffness": "smallest translational stiffness",
}
#: The indices a study can use: those the compiled engine evaluates.
INDEX_INFO = {
    name: IndexInfo(_LABELS[name], INDICES[name].unit, INDICES[name].larger_is_better)
    for name in _LABELS
} | {"deflection": IndexInfo("TCP deflection under the load", "mm", False)}
#: Placements per call of the engine, so the progress bar moves on large studies.
CHUNK_PLACEMENTS = 4096


@dataclass(frozen=True, eq=False)
class Case:
    """One study of a file: a path, its placements and its rotation angles.

    Attributes
    ----------
    name
        Label, e.g. ``"paper-small"``.
    path
        The toolpath (local frame, mm); it is evaluated at its turning points.
    positions
        ``(P, 3)`` positions of the path's local origin in the base frame, mm; row ``m`` is
        position index ``m + 1``.
    angles_deg
        ``(A,)`` rotations about the vertical axis, degrees, counter-clockwise from +x.
    cube
        Edge of the grid's test cubes, mm (``None`` for a list of positions).
    """

    name: str
    path: Toolpath
    positions: np.ndarray
    angles_deg: np.ndarray
    cube: float | None = None


@dataclass(frozen=True, eq=False)
class Study:
    """A validated study: what to evaluate and how."""

    robot: Robot
    branch: str | None
    index: str
    aggregate: str
    secondary_index: str | None
    load: ToolLoad | None
    geometric: bool
    cases: tuple[Case, ...]
    source: str = "<built-in>"
    text: str = ""
    scheduler: str | None = None

    @property
    def info(self) -> IndexInfo:
        return INDEX_INFO[self.index]


def default_study_text() -> str:
    """The built-in study (the paper's two studies) as an annotated TOML file."""
    return (resources.files("stiffmap") / "studies" / "paper.toml").read_text(encoding="utf-8")


def paper_study() -> Study:
    """The paper's study: the small path on the 45-cube grid and the large path, six angles."""
    return parse_study(default_study_text(), source="<built-in paper study>", base=None)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every error names the file, the key and the expectation."""
    path = Path(path)
    load_toml(path, "study")  # existence, encoding and syntax errors, with the file's name
    text = path.read_text(encoding="utf-8-sig")  # a byte-order mark is not part of the TOML
    return parse_study(text, source=str(path), base=path.parent)


def parse_study(text: str, *, source: str, base: Path | None) -> Study:
    """Validate the text of a study file; relative file names are taken from ``base``."""
    import tomllib

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, None, f"not valid TOML: {exc}") from None
    top = Fields(data, source)
    top.reject_unknown({"robot", "evaluation", "load", "study"})

    robot_tbl = top.subtable("robot", required=True)
    assert robot_tbl is not None
    robot, branch = parse_robot_table(robot_tbl, base)

    ev = top.subtable("evaluation") or Fields({}, source, "evaluation")
    ev.reject_unknown({"index", "aggregate", "secondary_index", "scheduler"})
    index = ev.string("index", "paper", choices=INDEX_INFO)
    aggregate = ev.string("aggregate", "sum", choices=AGGREGATES)
    secondary = ev.string("secondary_index", "displacement", choices=[*INDEX_INFO, "none"])
    scheduler = ev.string("scheduler") if ev.has("scheduler") else None

    load = None
    geometric = False
    load_tbl = top.subtable("load")
    if load_tbl is not None:
        load_tbl.reject_unknown({"mass_kg", "cog", "process_force", "process_moment", "geometric"})
        load = ToolLoad(
            mass_kg=load_tbl.number("mass_kg", 0.0, nonnegative=True),
            cog=tuple(load_tbl.numbers("cog", [0.0, 0.0, 0.0], length=3)),
            process_force=tuple(load_tbl.numbers("process_force", [0.0, 0.0, 0.0], length=3)),
            process_moment=tuple(load_tbl.numbers("process_moment", [0.0, 0.0, 0.0], length=3)),
        )
        geometric = load_tbl.boolean("geometric", False)
    for name, where in ((index, "index"), (secondary, "secondary_index")):
        if name == "deflection" and load is None:
            raise ev.error(where, "the 'deflection' index needs a [load] table")

    cases = tuple(_parse_case(t, base) for t in top.tables("study", required=True))
    if not cases:
        raise top.error("study", "expected at least one [[study]] table")
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise top.error("study", f"study names must be unique, got {names}")
    return Study(
        robot=robot,
        branch=branch,
        index=index,
        aggregate=aggregate,
        secondary_index=None if secondary == "none" else secondary,
        load=load,
        geometric=geometric,
        cases=cases,
        source=source,
        text=text,
        scheduler=scheduler,
    )


def parse_robot_table(tbl: Fields, base: Path | None) -> tuple[Robot, str | None]:
    """The robot of a ``[robot]`` table and its IK branch (``None``: nearest the previous
    point, for robots without the closed form); file names are taken from ``base``."""
    tbl.reject_unknown({"preset", "file", "branch"})
    if tbl.has("preset") == tbl.has("file"):
        raise tbl.error("preset", "expected exactly one of 'preset' or 'file'")
    if tbl.has("preset"):
        name = tbl.string("preset")
        try:
            robot = Robot.preset(name)
        except InputError:
            raise tbl.error("preset", f"unknown preset {name!r}") from None
    else:
        robot = Robot.from_file(_resolve(tbl.string("file"), base))
    branch: str | None = "front-up" if robot.closed_form else None
    if tbl.has("branch"):
        branch = tbl.string("branch")
        if not robot.closed_form:
            raise tbl.error(
                "branch",
                f"robot {robot.name!r} has no closed-form IK, so branches cannot be chosen; "
                "leave 'branch' out (each point starts from the previous solution)",
            )
        try:
            branch_mask(branch)
        except InputError as exc:
            raise tbl.error("branch", exc.problem) from None
    return robot, branch


def _resolve(name: str, base: Path | None) -> Path:
    path = Path(name)
    return path if path.is_absolute() or base is None else base / path


def _parse_case(tbl: Fields, base: Path | None) -> Case:
    tbl.reject_unknown({"name", "angles", "path", "placements"})
    name = tbl.string("name", required=True)
    angles = np.array(tbl.numbers("angles", [0.0]))
    path_tbl = tbl.subtable("path", required=True)
    assert path_tbl is not None
    kind = path_tbl.string("kind", required=True, choices=("zigzag", "gcode", "csv"))
    if kind == "zigzag":
        keys = ("length", "width", "height", "layer", "track_width", "overlap")
        path_tbl.reject_unknown({"kind", *keys})
        params = {k: path_tbl.number(k, required=True) for k in keys}
        path = zigzag(**params, source=f"{tbl.source}: {path_tbl.prefix}")
    elif kind == "gcode":
        path_tbl.reject_unknown({"kind", "file", "chord_tol"})
        file = _resolve(path_tbl.string("file", required=True), base)
        path = read_gcode(file, chord_tol=path_tbl.number("chord_tol", 0.01, positive=True))
    else:
        path_tbl.reject_unknown({"kind", "file"})
        path = read_points_csv(_resolve(path_tbl.string("file", required=True), base))

    pl = tbl.subtable("placements", required=True)
    assert pl is not None
    pkind = pl.string("kind", required=True, choices=("grid", "list"))
    if pkind == "grid":
        pl.reject_unknown({"kind", "x", "y", "z", "cube"})
        ranges = [tuple(pl.numbers(axis, required=True, length=2)) for axis in "xyz"]
        cube = pl.number("cube", required=True, positive=True)
        try:
            positions = workspace_grid(*ranges, cube, source=tbl.source)
        except InputError as exc:  # name the study file's key, not the function's argument
            key = {"x_range": "x", "y_range": "y", "z_range": "z"}.get(exc.location or "", "cube")
            raise pl.error(key, exc.problem) from None
    else:
        pl.reject_unknown({"kind", "positions"})
        raw = pl._get("positions", None, True)
        if not isinstance(raw, list) or not raw:
            raise pl.error("positions", "expected a non-empty list of [x, y, z] positions")
        holder = Fields({f"positions[{i}]": v for i, v in enumerate(raw)}, tbl.source, pl.prefix)
        positions = np.array([holder.numbers(f"positions[{i}]", length=3) for i in range(len(raw))])
        cube = None
    return Case(name=name, path=path, positions=positions, angles_deg=angles, cube=cube)


# ---------------------------------------------------------------------------- evaluation
@dataclass(frozen=True, eq=False)
class CaseDetail:
    """Per-point values of one case at its best and worst placements (for the figures)."""

    best_row: int
    worst_row: int
    best_values: np.ndarray
    worst_values: np.ndarray
    best_status: np.ndarray
    worst_status: np.ndarray


@dataclass(eq=False)
class StudyResult:
    """What :func:`run_study` found.

    Attributes
    ----------
    study
        The study that was run.
    table
        One row per (study, position, angle): see the README for the columns.
    details
        Per case name: per-point values at the best and worst placement.
    seconds
        Wall time of the evaluation.
    """

    study: Study
    table: pd.DataFrame
    details: dict[str, CaseDetail] = field(default_factory=dict)
    seconds: float = 0.0

    def best(self) -> pd.DataFrame:
        """The best reachable placement of each study (largest value when larger is stiffer)."""
        ok = self.table[self.table["reachable"]]
        order = not self.study.info.larger_is_better
        best = ok.sort_values("value", ascending=order, kind="stable").groupby("study").head(1)
        names = [c.name for c in self.study.cases]
        return best.sort_values("study", key=lambda s: s.map(names.index)).reset_index(drop=True)

    def save(self, out: str | Path, *, force: bool = False) -> list[Path]:
        """Write every output into ``out``; see :func:`stiffmap.report.write_outputs`.

        A non-empty ``out`` is refused unless ``force``; so is a folder another run is writing.
        """
        from stiffmap.report import output_folder, write_outputs

        with output_folder(Path(out), force=force) as folder:
            return write_outputs(self, folder)


def run_study(
    study: Study, progress: Callable[[int], None] | None = None, *, client: object = None
) -> StudyResult:
    """Evaluate every placement of every case of ``study``.

    ``progress`` is called with the number of pose evaluations done since its last call. With
    a Dask ``client`` (see :func:`stiffmap.distributed.connect`) the placements are evaluated
    on its cluster, with results identical to the local run.
    """
    start = time.perf_counter()
    frames = []
    details = {}
    for case in study.cases:
        points = case.path.turning_points
        angles = np.radians(case.angles_deg)
        main = _evaluate_chunked(study, case, study.index, study.aggregate, progress, client)
        second = None
        if study.secondary_index is not None:
            secondary_agg = "min" if INDEX_INFO[study.secondary_index].larger_is_better else "max"
            second = _evaluate_chunked(
                study, case, study.secondary_index, secondary_agg, None, client
            )
        frame = _case_table(study, case, main, second)
        frames.append(frame)
        details[case.name] = _case_detail(study, case, frame, points, angles)
    table = pd.concat(frames, ignore_index=True)
    return StudyResult(
        study=study, table=table, details=details, seconds=time.perf_counter() - start
    )


def _evaluate_chunked(
    study: Study,
    case: Case,
    index: str,
    aggregate: str,
    progress: Callable[[int], None] | None,
    client: object = None,
) -> dict[str, np.ndarray]:
    if client is not None:
        from stiffmap.distributed import evaluate_case

        return evaluate_case(client, study, case, index, aggregate, progress)
    points = case.path.turning_points
    angles = np.radians(case.angles_deg)
    parts: dict[str, list[np.ndarray]] = {}
    for lo in range(0, len(case.positions), CHUNK_PLACEMENTS):
        chunk = case.positions[lo : lo + CHUNK_PLACEMENTS]
        res = evaluate_placements(
            study.robot,
            points,
            chunk,
            angles,
            index=index,
            branch=study.branch,
            load=study.load,
            rotation=TOOL_DOWN,
            aggregate=aggregate,
            geometric=study.geometric,
        )
        for name in ("value", "worst", "status", "n_failed", "first_failed"):
            parts.setdefault(name, []).append(np.asarray(getattr(res, name)))
        if progress is not None:
            progress(len(chunk) * len(angles) * len(points))
    return {k: np.concatenate(v, axis=0) for k, v in parts.items()}


def _case_table(
    study: Study, case: Case, main: dict[str, np.ndarray], second: dict[str, np.ndarray] | None
) -> pd.DataFrame:
    n_pos, n_ang = len(case.positions), len(case.angles_deg)
    pos_idx = np.repeat(np.arange(1, n_pos + 1), n_ang)
    xyz = np.repeat(case.positions, n_ang, axis=0)
    status = main["status"].reshape(-1)
    reachable = status == Status.OK
    value = np.where(reachable, main["value"].reshape(-1), np.nan)
    frame = pd.DataFrame(
        {
            "study": case.name,
            "position": pos_idx,
            "x": xyz[:, 0],
            "y": xyz[:, 1],
            "z": xyz[:, 2],
            "angle_deg": np.tile(case.angles_deg, n_pos),
            "value": value,
        }
    )
    # Rank 0 is the lowest value within the study and angle group (the paper's Table 2).
    frame["rank"] = (
        frame.groupby("angle_deg")["value"].rank(method="first", ascending=True) - 1
    ).astype("Int64")
    largest = np.nanmax(value) if reachable.any() else np.nan
    frame["normalized"] = value / largest
    frame["reachable"] = reachable
    frame["status"] = status_labels(status)
    frame["n_points"] = case.path.n_turning
    frame["n_failed"] = main["n_failed"].reshape(-1)
    first = main["first_failed"].reshape(-1)
    frame["first_failed"] = pd.array(np.where(first >= 0, first + 1, 0), dtype="Int64")
    frame.loc[first < 0, "first_failed"] = pd.NA
    frame["worst"] = np.where(reachable, main["worst"].reshape(-1), np.nan)
    if second is not None and study.secondary_index is not None:
        info = INDEX_INFO[study.secondary_index]
        column = f"{study.secondary_index}_{info.unit.replace('/', '_per_')}"
        ok2 = second["status"].reshape(-1) == Status.OK
        frame[column] = np.where(ok2 & reachable, second["value"].reshape(-1), np.nan)
    return frame


def _case_detail(
    study: Study,
    case: Case,
    frame: pd.DataFrame,
    points: np.ndarray,
    angles: np.ndarray,
) -> CaseDetail | None:
    ok = frame[frame["reachable"]]
    if ok.empty:
        return None
    values = ok["value"].to_numpy()
    best_row = int(
        ok.index[np.argmax(values) if study.info.larger_is_better else np.argmin(values)]
    )
    worst_row = int(
        ok.index[np.argmin(values) if study.info.larger_is_better else np.argmax(values)]
    )
    rows = frame.loc[[best_row, worst_row]]
    out = []
    for _, row in rows.iterrows():
        res = evaluate_placements(
            study.robot,
            points,
            np.array([[row["x"], row["y"], row["z"]]]),
            np.radians([row["angle_deg"]]),
            index=study.index,
            branch=study.branch,
            load=study.load,
            rotation=TOOL_DOWN,
            aggregate=study.aggregate,
            per_point=True,
            geometric=study.geometric,
        )
        out.append((res.point_value[0, 0], res.point_status[0, 0]))
    return CaseDetail(best_row, worst_row, out[0][0], out[1][0], out[0][1], out[1][1])
