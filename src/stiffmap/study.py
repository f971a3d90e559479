"""Study files, the paper's built-in study, and the evaluation of every placement.

A study file (TOML) names a robot, an IK branch, a load, the index and its aggregation over the
turning points, and one or more ``[[study]]`` tables, each a path, its placements and the
rotation angles. See ``stiffmap study --print-default`` for an annotated example.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from stiffmap._validate import Fields, kind_of, load_toml
from stiffmap.errors import InputError
from stiffmap.evaluate import AGGREGATES, evaluate_placements
from stiffmap.ik import branch_mask
from stiffmap.loads import ToolLoad
from stiffmap.paths import Toolpath, zigzag
from stiffmap.placement import workspace_grid
from stiffmap.readers import read_gcode, read_points_csv
from stiffmap.robot import Robot
from stiffmap.status import Status, status_labels
from stiffmap.stiffness import INDICES
from stiffmap.toolaxis import MODES as TOOL_AXIS_MODES
from stiffmap.toolaxis import (
    ToolAxis,
    choose_per_placement,
    choose_per_point,
    fold_points,
    tool_rotation,
)

if TYPE_CHECKING:
    from stiffmap.optimise import Optimum

__all__ = [
    "INDEX_INFO",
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
#: Per-point values held at once in the per-point tool-axis mode (placements × angles ×
#: points × tool angles): 4·10⁶ values, 32 MB.
POINT_MODE_BUDGET = 4_000_000
#: The ``(P, A)`` arrays of the engine, in order (as :data:`stiffmap.distributed.FIELDS`).
FIELDS = ("value", "worst", "status", "n_failed", "first_failed")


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
    bounds: Bounds = field(default_factory=lambda: Bounds(None, None, None))


@dataclass(frozen=True)
class Bounds:
    """Where ``stiffmap optimise`` may put a case's path: ``(lower, upper)`` pairs, mm for
    ``x``, ``y``, ``z`` (base frame) and degrees for the ``angle`` about the vertical;
    ``None``: the listed positions' extent widened by the optimiser's ``margin``."""

    x: tuple[float, float] | None
    y: tuple[float, float] | None
    z: tuple[float, float] | None
    angle: tuple[float, float] = (-180.0, 180.0)


@dataclass(frozen=True)
class OptimiserSettings:
    """Settings of :func:`stiffmap.optimise.optimise_case` (SciPy's differential evolution).

    Attributes
    ----------
    maxiter, popsize, tol, seed
        As :func:`scipy.optimize.differential_evolution` (``popsize`` per variable).
    margin
        For a list of positions, without bounds in ``[study.optimise]``: how far beyond the
        positions' extent the search goes, mm.
    """

    maxiter: int = 150
    popsize: int = 15
    tol: float = 1e-7
    seed: int = 0
    margin: float = 200.0


@dataclass(frozen=True, eq=False)
class RobotChoice:
    """A robot of the study and its IK branch (``None``: nearest the previous point)."""

    robot: Robot
    branch: str | None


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
    tool_axis: ToolAxis = field(default_factory=ToolAxis)
    others: tuple[RobotChoice, ...] = ()
    optimiser: OptimiserSettings = field(default_factory=OptimiserSettings)

    @property
    def info(self) -> IndexInfo:
        return INDEX_INFO[self.index]

    @property
    def robots(self) -> tuple[RobotChoice, ...]:
        """Every robot of the study, the main one (``robot``, ``branch``) first."""
        return (RobotChoice(self.robot, self.branch), *self.others)

    @property
    def n_evaluations(self) -> int:
        """Pose evaluations of the main index per robot: positions × angles × points × tool
        angles, summed over the cases (what the progress bar counts)."""
        per_tool = sum(len(c.positions) * len(c.angles_deg) * c.path.n_turning for c in self.cases)
        return per_tool * len(self.tool_axis.angles_deg)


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
    top.reject_unknown({"robot", "robots", "evaluation", "load", "tool_axis", "optimise", "study"})

    choices = _parse_robots(top, base)
    robot, branch = choices[0].robot, choices[0].branch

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

    tool_axis = _parse_tool_axis(top.subtable("tool_axis"))
    optimiser = _parse_optimiser(top.subtable("optimise"))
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
        tool_axis=tool_axis,
        others=choices[1:],
        optimiser=optimiser,
    )


def _parse_robots(top: Fields, base: Path | None) -> tuple[RobotChoice, ...]:
    """The ``[robot]`` table, or the ``robots = [...]`` list of a robot comparison (preset
    names, or inline tables with the keys of ``[robot]``)."""
    if not top.has("robots"):
        top.subtable("robot", required=True)  # missing: the error of a required table
    elif top.has("robot"):
        raise top.error("robot", "expected exactly one of a [robot] table or a 'robots' list")
    if top.has("robot"):
        tbl = top.subtable("robot")
        assert tbl is not None
        return (RobotChoice(*parse_robot_table(tbl, base)),)
    raw = top._get("robots", None, True)
    if not isinstance(raw, list) or not raw:
        raise top.error("robots", "expected a non-empty list of preset names or robot tables")
    out = []
    for i, item in enumerate(raw):
        where = f"robots[{i}]"
        if not isinstance(item, str | dict):
            problem = f"expected a preset name or a robot table, got {kind_of(item)}"
            raise InputError(top.source, where, problem)
        tbl = Fields({"preset": item} if isinstance(item, str) else item, top.source, where)
        out.append(RobotChoice(*parse_robot_table(tbl, base)))
    names = [c.robot.name for c in out]
    if len(set(names)) != len(names):
        raise top.error("robots", f"robot names must be unique, got {names}")
    return tuple(out)


def _parse_tool_axis(tbl: Fields | None) -> ToolAxis:
    if tbl is None:
        return ToolAxis()
    tbl.reject_unknown({"mode", "range", "step", "max_change"})
    mode = tbl.string("mode", "none", choices=TOOL_AXIS_MODES)
    lower, upper = tbl.numbers("range", [-180.0, 180.0], length=2)
    step = tbl.number("step", 10.0, positive=True)
    max_change = tbl.number("max_change", 10.0, nonnegative=True)
    try:  # ToolAxis checks how the values go together
        return ToolAxis(mode=mode, lower=lower, upper=upper, step=step, max_change=max_change)
    except InputError as exc:  # name the file's key
        raise tbl.error(exc.location or "mode", exc.problem) from None


def _parse_optimiser(tbl: Fields | None) -> OptimiserSettings:
    if tbl is None:
        return OptimiserSettings()
    tbl.reject_unknown({"maxiter", "popsize", "tol", "seed", "margin"})
    default = OptimiserSettings()
    sizes = {}
    for key, low, high in (("maxiter", 1, 100_000), ("popsize", 5, 1000)):
        sizes[key] = tbl.integer(key, getattr(default, key), minimum=low)
        if sizes[key] > high:
            raise tbl.error(key, f"expected an integer <= {high}, got {sizes[key]}")
    return OptimiserSettings(
        maxiter=sizes["maxiter"],
        popsize=sizes["popsize"],
        tol=tbl.number("tol", default.tol, positive=True),
        seed=tbl.integer("seed", default.seed),
        margin=tbl.number("margin", default.margin, nonnegative=True),
    )


def _parse_bounds(tbl: Fields | None, grid: list[tuple[float, float]] | None) -> Bounds:
    """``[study.optimise]`` bounds; a missing ``x``, ``y`` or ``z`` is the grid's extent, or
    ``None`` for a list of positions (the optimiser then takes the positions' box widened by
    its ``margin``)."""
    tbl = tbl or Fields({}, "", "")
    tbl.reject_unknown({"x", "y", "z", "angle"})
    pairs: dict[str, tuple[float, float] | None] = {}
    for k, key in enumerate("xyz"):
        if tbl.has(key):
            pairs[key] = tuple(tbl.numbers(key, length=2))
        else:
            pairs[key] = None if grid is None else tuple(grid[k])
    pairs["angle"] = tuple(tbl.numbers("angle", [-180.0, 180.0], length=2))
    for key, pair in pairs.items():
        if pair is not None and not pair[0] <= pair[1]:
            problem = f"expected [lower, upper] with lower <= upper, got [{pair[0]:g}, {pair[1]:g}]"
            raise tbl.error(key, problem)
    return Bounds(**pairs)


def parse_robot_table(tbl: Fields, base: Path | None) -> tuple[Robot, str | None]:
    """The robot of a ``[robot]`` table and its IK branch (``None``: nearest the previous
    point, for robots without the closed form); file names are taken from ``base``.

    A URDF robot: ``urdf = "arm.urdf"``, optional ``base_link``, ``tip_link``, ``tool`` (a
    table: ``xyz`` mm, ``zyx`` degrees, after ``tip_link``) and ``home`` (URDF joint values,
    degrees), and its joint stiffness as ``stiffness_file`` or ``stiffness`` (N*m/rad: six
    numbers in chain order, or a table by joint name).
    """
    from stiffmap.robot import rotation_zyx

    urdf_keys = {"base_link", "tip_link", "stiffness", "stiffness_file", "tool", "home"}
    tbl.reject_unknown({"preset", "file", "urdf", "branch", *urdf_keys})
    given = [k for k in ("preset", "file", "urdf") if tbl.has(k)]
    if len(given) != 1:
        raise tbl.error("preset", "expected exactly one of 'preset', 'file' or 'urdf'")
    if not tbl.has("urdf"):
        extra = next((k for k in sorted(urdf_keys) if tbl.has(k)), None)
        if extra is not None:
            raise tbl.error(extra, "only for a URDF robot (urdf = ...)")
    if tbl.has("preset"):
        name = tbl.string("preset")
        try:
            robot = Robot.preset(name)
        except InputError:
            raise tbl.error("preset", f"unknown preset {name!r}") from None
    elif tbl.has("file"):
        robot = Robot.from_file(_resolve(tbl.string("file"), base))
    else:
        if tbl.has("stiffness") == tbl.has("stiffness_file"):
            raise tbl.error(
                "stiffness",
                "missing: a URDF robot needs its joint stiffness, as 'stiffness' (N*m/rad, six "
                "numbers or a table by joint name) or 'stiffness_file'"
                if not tbl.has("stiffness")
                else "expected one of 'stiffness' or 'stiffness_file', not both",
            )
        values = tbl.table.get("stiffness")
        if values is not None and not isinstance(values, list | dict):
            raise tbl.error("stiffness", "expected six numbers or a table by joint name")
        tool = None
        tool_tbl = tbl.subtable("tool")
        if tool_tbl is not None:
            tool_tbl.reject_unknown({"xyz", "zyx"})
            tool = np.eye(4)
            tool[:3, 3] = tool_tbl.numbers("xyz", [0.0, 0.0, 0.0], length=3)
            tool[:3, :3] = rotation_zyx(np.radians(tool_tbl.numbers("zyx", [0.0] * 3, length=3)))
        home = np.radians(tbl.numbers("home", length=6)) if tbl.has("home") else None
        stiffness_file = tbl.string("stiffness_file") if tbl.has("stiffness_file") else None
        try:
            robot = Robot.from_urdf(
                _resolve(tbl.string("urdf"), base),
                tbl.string("base_link") if tbl.has("base_link") else None,
                tbl.string("tip_link") if tbl.has("tip_link") else None,
                stiffness=values,
                stiffness_file=None if stiffness_file is None else _resolve(stiffness_file, base),
                tool=tool,
                home=home,
            )
        except InputError as exc:
            if exc.source != "argument":
                raise
            raise tbl.error(exc.location or "urdf", exc.problem) from None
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
    tbl.reject_unknown({"name", "angles", "path", "placements", "optimise"})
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
        grid: list[tuple[float, float]] | None = ranges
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
        grid = None
    bounds = _parse_bounds(tbl.subtable("optimise"), grid)
    return Case(
        name=name, path=path, positions=positions, angles_deg=angles, cube=cube, bounds=bounds
    )


# ---------------------------------------------------------------------------- evaluation
@dataclass(frozen=True, eq=False)
class CaseDetail:
    """Per-point values of one case at its best and worst placements (for the figures).

    ``best_tool_angles`` ``(N,)`` are the tool angles (degrees) chosen at the best placement's
    points; ``best_deflection`` ``(N,)`` the TCP deflection there, mm, when the study has a
    load (else ``None``).
    """

    best_row: int
    worst_row: int
    best_values: np.ndarray
    worst_values: np.ndarray
    best_status: np.ndarray
    worst_status: np.ndarray
    best_tool_angles: np.ndarray
    best_deflection: np.ndarray | None = None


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
    others
        A robot comparison's other robots, one result each (their own ``others`` empty).
    optima
        What ``stiffmap optimise`` found per case (:class:`stiffmap.optimise.Optimum`), if run.
    """

    study: Study
    table: pd.DataFrame
    details: dict[str, CaseDetail] = field(default_factory=dict)
    seconds: float = 0.0
    others: tuple[StudyResult, ...] = ()
    optima: tuple[Optimum, ...] = ()

    @property
    def all(self) -> tuple[StudyResult, ...]:
        """This result and the other robots', the main robot first."""
        return (self, *self.others)

    def comparison(self) -> pd.DataFrame:
        """One row per (robot, study): the best placement, its value and the share of
        reachable placements; ``relative`` is the value over the best robot's (a larger-is-
        better index) or the best robot's over the value (a smaller-is-better one)."""
        rows = []
        for res in self.all:
            best = res.best().set_index("study")
            for case in self.study.cases:
                t = res.table[res.table["study"] == case.name]
                row = {"robot": res.study.robot.name, "study": case.name}
                if case.name in best.index:
                    b = best.loc[case.name]
                    row |= {k: b[k] for k in ("position", "x", "y", "z", "angle_deg", "value")}
                else:
                    row |= {k: np.nan for k in ("position", "x", "y", "z", "angle_deg", "value")}
                row["reachable_share"] = float(t["reachable"].mean())
                rows.append(row)
        table = pd.DataFrame(rows)
        top = table.groupby("study")["value"].transform(
            "max" if self.study.info.larger_is_better else "min"
        )
        ratio = table["value"] / top if self.study.info.larger_is_better else top / table["value"]
        table["relative"] = ratio
        return table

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
    """Evaluate every placement of every case of ``study``, for each of its robots.

    ``progress`` is called with the number of pose evaluations of the main index done since
    its last call. With a Dask ``client`` (see :func:`stiffmap.distributed.connect`) the
    placements are evaluated on its cluster, with results identical to the local run (the
    per-point tool-axis mode runs locally). A robot comparison (``robots = [...]``) gives the
    main robot's result with the others' in :attr:`StudyResult.others`.
    """
    start = time.perf_counter()
    results = []
    for choice in study.robots:
        single = replace(study, robot=choice.robot, branch=choice.branch, others=())
        frames = []
        details = {}
        offset = 0
        for case in study.cases:
            angles = np.radians(case.angles_deg)
            main, second = evaluate_case(single, case, case.positions, angles, progress, client)
            frame = _case_table(single, case, main, second)
            # Rows keep their place in the whole table, which CaseDetail's rows index.
            frame.index = pd.RangeIndex(offset, offset + len(frame))
            offset += len(frame)
            frames.append(frame)
            details[case.name] = _case_detail(single, case, frame)
        table = pd.concat(frames, ignore_index=True)
        results.append(StudyResult(study=single, table=table, details=details))
    first = results[0]
    return StudyResult(
        study=study,
        table=first.table,
        details=first.details,
        seconds=time.perf_counter() - start,
        others=tuple(results[1:]),
    )


def _secondary_aggregate(index: str) -> str:
    """The secondary index is reported at its worst point."""
    return "min" if INDEX_INFO[index].larger_is_better else "max"


def evaluate_case(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    progress: Callable[[int], None] | None = None,
    client: object = None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """The main and the secondary index of ``case`` at placements ``positions (P, 3)`` (mm) ×
    ``angles (A,)`` (radians), in the study's tool-axis mode.

    Returns dicts of ``(P, A)`` arrays ``value``, ``worst``, ``status``, ``n_failed``,
    ``first_failed``; the main one also ``tool_angle_min`` and ``tool_angle_max`` (degrees,
    equal unless the mode is ``"point"``). The secondary is ``None`` when the study has none.
    """
    mode = study.tool_axis.mode
    if mode == "point":
        return _evaluate_per_point(study, case, positions, angles, progress)
    gammas = np.radians(study.tool_axis.angles_deg)
    mains = [
        _evaluate_chunked(
            study, case, positions, angles, study.index, study.aggregate, progress, client, g
        )
        for g in gammas
    ]
    pick = choose_per_placement(
        np.stack([m["value"] for m in mains]),
        np.stack([m["n_failed"] for m in mains]),
        study.info.larger_is_better,
    )
    main = _take(mains, pick)
    main["tool_angle_min"] = main["tool_angle_max"] = study.tool_axis.angles_deg[pick]
    second = None
    if study.secondary_index is not None:
        second = _secondary_at(study, case, positions, angles, pick, gammas, client)
    return main, second


def _secondary_at(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    pick: np.ndarray,
    gammas: np.ndarray,
    client: object,
) -> dict[str, np.ndarray]:
    """The secondary index at the tool angle ``gammas[pick]`` of each placement ``(P, A)``:
    per candidate, only the positions where it was picked are evaluated."""
    index = study.secondary_index
    assert index is not None
    agg = _secondary_aggregate(index)
    if len(positions) == 0:
        return _evaluate_chunked(study, case, positions, angles, index, agg, None, client)
    out: dict[str, np.ndarray] = {}
    for g in np.unique(pick):
        rows = np.flatnonzero((pick == g).any(axis=1))
        part = _evaluate_chunked(
            study, case, positions[rows], angles, index, agg, None, client, gammas[g]
        )
        here = pick[rows] == g
        for name, values in part.items():
            _put(out.setdefault(name, np.empty(pick.shape, dtype=values.dtype)), rows, here, values)
    return out


def _put(full: np.ndarray, rows: np.ndarray, here: np.ndarray, part: np.ndarray) -> None:
    """``full[rows][here] = part[here]``: the candidate's results where it was chosen (through
    a copy of the rows, which fancy indexing makes)."""
    block = full[rows]
    block[here] = part[here]
    full[rows] = block


def _take(candidates: list[dict[str, np.ndarray]], pick: np.ndarray) -> dict[str, np.ndarray]:
    """Per placement, the arrays of the candidate ``pick (P, A)`` chose."""
    return {
        name: np.take_along_axis(np.stack([c[name] for c in candidates]), pick[None], 0)[0]
        for name in candidates[0]
    }


def engine_options(
    study: Study, index: str, aggregate: str = "sum", tool_angle: float = 0.0
) -> dict[str, object]:
    """Keyword arguments of :func:`stiffmap.evaluate.evaluate_placements` for ``index`` in
    ``study``, with the tool turned by ``tool_angle`` (radians) about its axis."""
    return dict(
        index=index,
        branch=study.branch,
        load=study.load,
        rotation=tool_rotation(tool_angle),
        aggregate=aggregate,
        geometric=study.geometric,
    )


def _evaluate_chunked(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    index: str,
    aggregate: str,
    progress: Callable[[int], None] | None,
    client: object = None,
    tool_angle: float = 0.0,
) -> dict[str, np.ndarray]:
    """One index at every placement with one tool angle (radians): ``(P, A)`` arrays."""
    options = engine_options(study, index, aggregate, tool_angle)
    points = case.path.turning_points
    if client is not None:
        from stiffmap.distributed import evaluate_placements_distributed

        return evaluate_placements_distributed(
            client, study.robot, points, positions, angles, progress=progress, **options
        )
    parts: dict[str, list[np.ndarray]] = {}
    for lo in range(0, len(positions), CHUNK_PLACEMENTS):
        chunk = positions[lo : lo + CHUNK_PLACEMENTS]
        res = evaluate_placements(study.robot, points, chunk, angles, **options)
        for name in FIELDS:
            parts.setdefault(name, []).append(np.asarray(getattr(res, name)))
        if progress is not None:
            progress(len(chunk) * len(angles) * len(points))
    if not parts:
        return {name: np.zeros((0, len(angles))) for name in FIELDS}
    return {k: np.concatenate(v, axis=0) for k, v in parts.items()}


def point_values(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    index: str,
    progress: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point values and statuses ``(P, A, N, G)`` of ``index`` at every placement and
    every candidate tool angle of the study."""
    values, status = [], []
    points = case.path.turning_points
    for g in np.radians(study.tool_axis.angles_deg):
        options = engine_options(study, index, tool_angle=g)
        res = evaluate_placements(study.robot, points, positions, angles, per_point=True, **options)
        values.append(res.point_value)
        status.append(res.point_status)
        if progress is not None:
            progress(len(positions) * len(angles) * len(points))
    return np.stack(values, axis=-1), np.stack(status, axis=-1)


def values_at(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    index: str,
    choice: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point values and statuses ``(P, A, N)`` of ``index`` at the chosen candidates
    ``choice (P, A, N)``: per candidate, only the positions that use it are evaluated."""
    value = np.full(choice.shape, np.nan)
    status = np.zeros(choice.shape, dtype=np.int8)
    points = case.path.turning_points
    gammas = np.radians(study.tool_axis.angles_deg)
    for g in np.unique(choice):
        rows = np.flatnonzero((choice == g).any(axis=(1, 2)))
        options = engine_options(study, index, tool_angle=gammas[g])
        res = evaluate_placements(
            study.robot, points, positions[rows], angles, per_point=True, **options
        )
        here = choice[rows] == g
        _put(value, rows, here, res.point_value)
        _put(status, rows, here, res.point_status)
    return value, status


def choose_tool_angles(
    study: Study, case: Case, positions: np.ndarray, angles: np.ndarray, progress=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mode ``"point"``: the chosen candidate index per point ``(P, A, N)``, with the main
    index's per-point values and statuses at the choice ``(P, A, N)``."""
    values, status = point_values(study, case, positions, angles, study.index, progress)
    P, A, N, G = values.shape
    choice = choose_per_point(
        values.reshape(P * A, N, G),
        status.reshape(P * A, N, G),
        aggregate=study.aggregate,
        larger_is_better=study.info.larger_is_better,
        max_steps=study.tool_axis.max_steps,
        circular=study.tool_axis.full_turn,
    ).reshape(P, A, N)
    pick = choice[..., None]
    return (
        choice,
        np.take_along_axis(values, pick, -1)[..., 0],
        np.take_along_axis(status, pick, -1)[..., 0],
    )


def _evaluate_per_point(
    study: Study,
    case: Case,
    positions: np.ndarray,
    angles: np.ndarray,
    progress: Callable[[int], None] | None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """:func:`evaluate_case` in mode ``"point"``, a block of positions at a time (the per-point
    arrays of every candidate are held for one block)."""
    n_tool = len(study.tool_axis.angles_deg)
    per_position = max(1, len(angles) * case.path.n_turning * n_tool)
    block = max(1, POINT_MODE_BUDGET // per_position)
    mains, seconds = [], []
    larger = study.info.larger_is_better
    for lo in range(0, len(positions), block):
        pos = positions[lo : lo + block]
        choice, value, status = choose_tool_angles(study, case, pos, angles, progress)
        main = fold_points(value, status, study.aggregate, larger)
        chosen_deg = study.tool_axis.chosen_deg(choice)
        main["tool_angle_min"] = chosen_deg.min(axis=-1, initial=np.inf)
        main["tool_angle_max"] = chosen_deg.max(axis=-1, initial=-np.inf)
        mains.append(main)
        if study.secondary_index is not None:
            sec = study.secondary_index
            v2, s2 = values_at(study, case, pos, angles, sec, choice)
            agg = _secondary_aggregate(sec)
            seconds.append(fold_points(v2, s2, agg, INDEX_INFO[sec].larger_is_better))

    def join(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
        return {k: np.concatenate([p[k] for p in parts], axis=0) for k in parts[0]}

    return join(mains), (join(seconds) if seconds else None)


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
    if study.tool_axis.mode == "placement":
        frame["tool_angle_deg"] = main["tool_angle_min"].reshape(-1)
    elif study.tool_axis.mode == "point":
        frame["tool_angle_min_deg"] = main["tool_angle_min"].reshape(-1)
        frame["tool_angle_max_deg"] = main["tool_angle_max"].reshape(-1)
    if second is not None and study.secondary_index is not None:
        info = INDEX_INFO[study.secondary_index]
        column = f"{study.secondary_index}_{info.unit.replace('/', '_per_')}"
        ok2 = second["status"].reshape(-1) == Status.OK
        frame[column] = np.where(ok2 & reachable, second["value"].reshape(-1), np.nan)
    return frame


def _case_detail(study: Study, case: Case, frame: pd.DataFrame) -> CaseDetail | None:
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
    extra = ("deflection",) if study.load is not None and study.index != "deflection" else ()
    best, best_tools = placement_points(study, case, frame.loc[best_row], extra)
    worst, _ = placement_points(study, case, frame.loc[worst_row])
    return CaseDetail(
        best_row,
        worst_row,
        best_values=best[study.index][0],
        worst_values=worst[study.index][0],
        best_status=best[study.index][1],
        worst_status=worst[study.index][1],
        best_tool_angles=best_tools,
        best_deflection=best["deflection"][0] if study.load is not None else None,
    )


def placement_points(
    study: Study, case: Case, row: pd.Series, extra: tuple[str, ...] = ()
) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """Per-point results of one placement, a row of the results table: ``{index: (values,
    statuses)}`` ``(N,)`` each for the study's index and the ``extra`` ones, all at the tool
    angles the study's index chose there, and those angles (degrees) ``(N,)``."""
    position = np.array([[row["x"], row["y"], row["z"]]])
    angle = np.radians([row["angle_deg"]])
    out = {}
    if study.tool_axis.mode == "point":
        choice, value, status = choose_tool_angles(study, case, position, angle)
        out[study.index] = value[0, 0], status[0, 0]
        for index in extra:
            v, s = values_at(study, case, position, angle, index, choice)
            out[index] = v[0, 0], s[0, 0]
        return out, study.tool_axis.chosen_deg(choice[0, 0])
    tool_deg = float(row["tool_angle_deg"]) if study.tool_axis.mode == "placement" else 0.0
    for index in (study.index, *extra):
        options = engine_options(study, index, tool_angle=np.radians(tool_deg))
        res = evaluate_placements(
            study.robot, case.path.turning_points, position, angle, per_point=True, **options
        )
        out[index] = res.point_value[0, 0], res.point_status[0, 0]
    return out, np.full(case.path.n_turning, tool_deg)
