"""The report states the decision: the recommendation read from report.html in headless
Chromium and checked against results.csv and optimum.json, one meaning for colour and rank
whatever the index, and numbers a person can read."""

from __future__ import annotations

import html as html_lib
import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from test_report_browser import CHROMIUM, render

from stiffmap.optimise import optimise_study
from stiffmap.report import html as report_page
from stiffmap.report import save_study
from stiffmap.report.figures import colour_scale, cube_map
from stiffmap.report.html import cube_map_figure
from stiffmap.report.recommend import recommendations, summary_lines
from stiffmap.report.tables import better_rank, paper_table, plural, quantity, sig, yes_no
from stiffmap.study import OptimiserSettings, load_study, paper_study, run_study

from conftest import zigzag_study

YELLOW = colormaps["viridis"](1.0)  # the better end of the colour scale
NUMBER = r"(-?[\d.]+(?:e[+-]\d+)?)"


def close(text: str, expected: float, digits: int = 4) -> bool:
    """``text`` is ``expected`` printed to ``digits`` significant digits (half a unit of the
    last digit, and a little for the rounding of ``expected`` itself)."""
    value = float(text)
    if expected == 0:
        return value == 0
    unit = 10 ** (math.floor(math.log10(abs(expected))) - digits + 1)
    return abs(value - expected) <= 0.5001 * unit


# ---------------------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    "value", [0.0030740085, 1e-300, 5.21531e11, -2.5e-7, 123456.0, 0.5, 1.0, 9.99951]
)
def test_sig_keeps_four_digits_and_never_reads_zero(value: float) -> None:
    text = sig(value)
    assert float(text) != 0.0 and text not in ("0", "0.0", "-0")
    assert close(text, value)
    assert len(re.sub(r"e.*|[-.]", "", text).lstrip("0")) <= 4


def test_missing_values_and_booleans_are_words_or_blanks() -> None:
    assert [sig(v) for v in (None, math.nan, pd.NA)] == ["", "", ""]
    assert sig(0.0) == "0"
    assert [yes_no(v) for v in (True, False, np.bool_(True), pd.NA)] == ["yes", "no", "yes", ""]
    assert quantity(0.00307, "mm/N") == "0.00307 mm/N"
    assert quantity(5.2e11, "mixed (N/mm + N + N·mm/rad)") == "5.2e+11 (mixed units)"
    assert quantity(math.nan, "mm") == ""
    assert plural(1, "position") == "1 position" and plural(45, "position") == "45 positions"
    assert plural(5800, "turning point") == "5,800 turning points"


# ---------------------------------------------------------------------------- displacement
DISPLACEMENT = zigzag_study(
    "disp",
    angles=(0.0, 90.0),
    x=(-400.0, 400.0),
    y=(1300.0, 1700.0),
    z=(900.0, 1100.0),
    cube=200.0,
    head='[robot]\npreset = "nachi-sc300f-02"\n[evaluation]\nindex = "displacement"\n'
    'aggregate = "mean"\n[load]\nmass_kg = 50.0\n',
)


@pytest.fixture(scope="module")
def displacement(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("disp")
    (folder / "study.toml").write_text(DISPLACEMENT)
    result = run_study(load_study(folder / "study.toml"))
    save_study(result, folder / "out")
    return result, folder / "out"


def test_a_smaller_is_better_study_reads_right_everywhere(displacement) -> None:
    result, out = displacement
    csv = pd.read_csv(out / "results.csv")
    assert (csv["value"] > 0).all() and (csv["value"] < 0.01).all()  # mm/N, about 0.003
    assert len(csv) == 16 and csv["reachable"].all()
    # table.md: every Value cell is the CSV's value to 4 significant digits, never 0.0.
    md = (out / "table.md").read_text()
    assert "smaller is better" in md and "best placement of an angle has rank 0" in md
    assert "| Position | 0° Value [mm/N] | 0° Rank | 90° Value [mm/N] | 90° Rank |" in md
    rows = [line.split("|")[1:-1] for line in md.splitlines() if re.match(r"\| \d", line)]
    assert len(rows) == 8
    for cells in rows:
        position = int(cells[0])
        for k, angle in enumerate((0.0, 90.0)):
            value, rank = cells[1 + 2 * k].strip(), cells[2 + 2 * k].strip()
            row = csv[(csv["position"] == position) & (csv["angle_deg"] == angle)].iloc[0]
            assert float(value) != 0.0 and close(value, row["value"]), (value, row["value"])
            assert int(rank) == row["rank"]  # the paper's Table 2 rank, unchanged
    # report.html: every value cell of its Table-2 layout is the CSV's value, never 0.0; the
    # best-placement table shows the best's value.
    page = (out / "report.html").read_text()
    table = page[page.index("<th rowspan='2'>position</th>") :]
    table = table[: table.index("</table>")]
    body = re.findall(r"<tr><td>(\d+)</td>((?:<td>[^<]*</td>)+)</tr>", table)
    assert len(body) == 8
    for position, row_cells in body:
        cells = re.findall(r"<td>([^<]*)</td>", row_cells)
        for k, angle in enumerate((0.0, 90.0)):
            row = csv[(csv["position"] == int(position)) & (csv["angle_deg"] == angle)].iloc[0]
            assert float(cells[2 * k]) != 0.0 and close(cells[2 * k], row["value"])
    assert "<td>0.0</td>" not in page and "<td>0.00</td>" not in page
    assert f"<td>{sig(csv['value'].min())}</td>" in page
    smallest = csv.loc[csv["value"].idxmin()]
    ranks = better_rank(result.table, larger_is_better=False)
    # Rank 1 is the smallest value (mirror-image positions tie exactly and share it).
    assert ranks.min() == 1
    assert (result.table.loc[ranks == 1, "value"] == smallest["value"]).all()
    assert ranks.loc[result.table["value"] > smallest["value"]].min() > 1
    assert result.best()["value"].iloc[0] == smallest["value"]
    wide = paper_table(result.table, "disp", rank=ranks)
    assert wide.loc[smallest["position"], (smallest["angle_deg"], "Rank")] == "1"
    value_cell = wide.loc[smallest["position"], (smallest["angle_deg"], "Value")]
    assert f"<td>{value_cell}</td><td>1</td>" in page
    # The largest value is the last rank.
    largest = csv.loc[csv["value"].idxmax()]
    assert wide.loc[largest["position"], (largest["angle_deg"], "Rank")] == "16"


def test_the_best_cube_is_yellow_and_marked(displacement) -> None:
    result, _ = displacement
    case = result.study.cases[0]
    rows = result.table
    best = rows.loc[rows["value"].idxmin()]
    # The PNG map: the colour bar runs worse → better and the star sits on the best cube.
    fig = cube_map(result, case, rows)
    FigureCanvasAgg(fig).draw()
    bar = fig.axes[-1]
    assert bar.get_xlabel().startswith("better →") and "[mm/N]" in bar.get_xlabel()
    labels = [t.get_text() for t in bar.get_xticklabels() if t.get_text()]
    values = [float(t) for t in labels]
    assert values == sorted(values, reverse=True)  # smaller values to the right: better →
    panels = [ax for ax in fig.axes[:-1] if "best" in ax.get_title()]
    assert len(panels) == 1 and panels[0].get_title().startswith(f"{best['angle_deg']:g}°")
    stars = [c for c in panels[0].collections if c.get_label() == "best placement"]
    assert len(stars) == 1
    xs, ys, zs = stars[0]._offsets3d
    assert (xs[0], ys[0], zs[0]) == (best["x"], best["y"], best["z"])
    # The colour of every cube: the best is at the yellow end, the worst at the other.
    scale = colour_scale(rows, larger_is_better=False)
    rgba = colormaps["viridis"](scale.norm(scale.goodness))
    k_best = rows.index.get_loc(best.name)
    np.testing.assert_allclose(rgba[k_best], YELLOW)
    k_worst = rows.index.get_loc(rows["value"].idxmax())
    np.testing.assert_allclose(rgba[k_worst], colormaps["viridis"](0.0))
    assert scale.value(1.0) == pytest.approx(best["value"])
    # The interactive map: intensity 1 (the top of Viridis, yellow) at the best cube's corners,
    # the colour bar labelled, the best marked and shown first.
    web = cube_map_figure(result, case, rows)
    meshes = [t for t in web.data if t.type == "mesh3d" and t.intensity is not None]
    top = [t for t in meshes if t.visible]
    assert len(top) == 1
    intensity = np.asarray(top[0].intensity)
    corners = np.column_stack([top[0].x, top[0].y, top[0].z])
    centre = best[["x", "y", "z"]].to_numpy(float)
    own = np.abs(corners - centre).max(axis=1) < 0.5 * result.study.cases[0].cube
    assert own.sum() == 8 and intensity.max() == pytest.approx(1.0)
    np.testing.assert_allclose(intensity[own], 1.0)
    assert intensity[~own].min() < 1.0
    assert top[0].colorscale[-1][1].lower() == "#fde725"  # Viridis' yellow
    assert top[0].colorbar.title.text.startswith("better →")
    (marker,) = [t for t in web.data if t.name == "best placement"]
    assert marker.visible and (marker.x[0], marker.y[0]) == (best["x"], best["y"])


# ---------------------------------------------------------------------------- recommendation
HEAD = (
    r"{name}: put the part's origin at \({n}, {n}, {n}\) mm in the robot's base frame, "
    r"turned {n}° about the vertical \(position (\d+) of (\d+)\)"
)
HEAD_OPTIMISED = (
    r"On the grid, the best placement is position (?P<p>\d+) of (?P<n>\d+), at "
    r"\((?P<x>{n}), (?P<y>{n}), (?P<z>{n})\) mm, turned (?P<a>{n})°"
)
BODY = (
    r": by E \(paper\), sum over ([\d,]+) turning points, it scores {n} \(mixed units\), {n} % "
    r"above the median placement \({n}\) and {n} % above the worst \({n}\); ([\d,]+) of "
    r"([\d,]+) placements are reachable\. Under the load, the predicted TCP deflection at this "
    r"placement is at most {n} mm, at turning point ([\d,]+) of ([\d,]+) \(\({n}, {n}, {n}\) mm in "
    r"the base frame\)\."
)
OPTIMUM = (
    r"{name}: put the part's origin at \({n}, {n}, {n}\) mm in the robot's base frame, turned "
    r"{n}° about the vertical \(the optimum found by stiffmap optimise\): E \(paper\) {n} "
    r"\(mixed units\), {n} % better than the grid's best \({n}\)\. "
)


def check_grid(text: str, name: str, csv: pd.DataFrame, points: pd.DataFrame) -> None:
    """The grid sentences of ``name`` (after the optimum's, if any) against results.csv and
    points-NAME.csv."""
    if text.startswith(f"{name}: put") and "On the grid" not in text:
        head = re.match(HEAD.format(name=re.escape(name), n=NUMBER), text)
        assert head is not None, text
        where = [float(v) for v in head.groups()[:4]] + [int(v) for v in head.groups()[4:]]
    else:
        head = re.search(HEAD_OPTIMISED.format(n=NUMBER), text)
        assert head is not None, text
        where = [float(head[k]) for k in "xyza"] + [int(head["p"]), int(head["n"])]
    m = re.fullmatch(BODY.format(n=NUMBER), text[head.end() :])
    assert m is not None, text[head.end() :]
    g = m.groups()
    rows = csv[csv["study"] == name]
    ok = rows[rows["reachable"]]
    best = ok.loc[ok["value"].idxmax()]
    assert where[:4] == [best["x"], best["y"], best["z"], best["angle_deg"]]
    assert where[4] == best["position"] and where[5] == rows["position"].nunique()
    assert int(g[0].replace(",", "")) == rows["n_points"].iloc[0]
    median, worst = float(np.median(ok["value"])), float(ok["value"].min())
    assert close(g[1], best["value"])
    assert close(g[2], (best["value"] - median) / median * 100, 3)
    assert close(g[3], median)
    assert close(g[4], (best["value"] - worst) / worst * 100, 3)
    assert close(g[5], worst)
    assert int(g[6].replace(",", "")) == len(ok) and int(g[7].replace(",", "")) == len(rows)
    # The deflection: the largest of points-NAME.csv (the best placement's points), and where.
    k = points["deflection_mm"].idxmax()
    assert close(g[8], points.loc[k, "deflection_mm"])
    assert int(g[9].replace(",", "")) == points.loc[k, "point"]
    assert int(g[10].replace(",", "")) == len(points)
    for text_xyz, col in zip(g[11:14], ("x", "y", "z"), strict=True):
        assert abs(float(text_xyz) - points.loc[k, col]) <= 0.05 + 1e-9


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (.ci/run installs it)")
def test_the_report_opens_with_the_recommendation_read_in_chromium(tmp_path: Path) -> None:
    study = replace(paper_study(), optimiser=OptimiserSettings(maxiter=4))
    result = run_study(study)
    result = replace(result, optima=optimise_study(study, result))
    out = tmp_path / "out"
    save_study(result, out)
    dom, console_errors = render(out / "report.html", tmp_path / "profile")
    assert console_errors == []
    csv = pd.read_csv(out / "results.csv")
    optimum = json.loads((out / "optimum.json").read_text())
    # The page's first section after the title is the recommendation, one paragraph per study.
    body = dom[dom.index("<body") :]
    assert re.search(r"<h1>[^<]*</h1>\s*<section id=\"recommendation\">", body)
    section = body[body.index('<section id="recommendation">') : body.index("</section>")]
    paragraphs = dict(
        re.findall(r'<p class="recommendation" data-study="([^"]+)">([^<]*)</p>', section)
    )
    assert list(paragraphs) == ["paper-small", "paper-large"]
    for case in optimum["cases"]:
        name = case["study"]
        text = html_lib.unescape(paragraphs[name])
        m = re.match(OPTIMUM.format(name=re.escape(name), n=NUMBER), text)
        assert m is not None, text
        g = m.groups()
        o = case["optimum"]
        for got, key in zip(g[0:3], ("x_mm", "y_mm", "z_mm"), strict=True):
            assert abs(float(got) - o[key]) <= 0.05 + 1e-9
        assert abs(float(g[3]) - o["angle_deg"]) <= 0.005 + 1e-9
        assert close(g[4], o["value"])
        assert close(g[5], case["improvement"]["relative"] * 100, 3)
        assert close(g[6], case["grid_best"]["value"])
        assert case["grid_best"]["value"] == csv[csv["study"] == name]["value"].max()
        check_grid(text[m.end() :], name, csv, pd.read_csv(out / f"points-{name}.csv"))
        # The map marks the optimum and draws the robot's base, whichever angle is shown.
        case_spec = next(c for c in study.cases if c.name == name)
        web = cube_map_figure(result, case_spec, result.table[result.table["study"] == name])
        (mark,) = [t for t in web.data if t.name == "optimum"]
        (base,) = [t for t in web.data if t.name == "robot base"]
        assert (mark.x[0], mark.y[0]) == pytest.approx((o["x_mm"], o["y_mm"]))
        assert (base.x[0], base.y[0], base.z[0]) == (0.0, 0.0, 0.0)
        shown = [i for i, t in enumerate(web.data) if t.name in ("optimum", "robot base")]
        for button in web.layout.updatemenus[0].buttons:
            assert all(button.args[0]["visible"][i] for i in shown)
        assert "orange diamond: the optimum" in web.layout.title.text
    # The placeholder warning stands beside it and says what the placeholder does to the mm.
    warning = re.search(r'<p class="warn" id="placeholder-warning">(.*?)</p>', section, re.S)
    assert warning is not None
    words = html_lib.unescape(re.sub(r"<[^>]+>", "", warning[1]))
    assert "placeholder" in words and "ranking of placements" in words
    assert "the mm of deflection, do not" in words


def test_the_recommendation_without_optimise_and_in_the_summary(tmp_path: Path) -> None:
    result = run_study(paper_study())
    out = tmp_path / "out"
    save_study(result, out)
    csv = pd.read_csv(out / "results.csv")
    recs = recommendations(result)
    assert [r.study for r in recs] == ["paper-small", "paper-large"]
    for rec in recs:
        points = pd.read_csv(out / f"points-{rec.study}.csv")
        check_grid(rec.text, rec.study, csv, points)
    lines = summary_lines(result)
    assert lines[0] == "recommendation:" and lines[1] == f"  {recs[0].text}"
    assert lines[-1].startswith("  note: nachi-sc300f-02: the joint stiffness is a placeholder")
    page = (out / "report.html").read_text()
    assert html_lib.escape(recs[1].text) in page


def test_the_recommendation_of_one_placement_and_of_none(tmp_path: Path) -> None:
    one = tmp_path / "one.toml"
    one.write_text(
        zigzag_study(
            "one", angles=(0.0,), placements='kind = "list"\npositions = [[0.0, 1500.0, 1000.0]]'
        )
    )
    (rec,) = recommendations(run_study(load_study(one)))
    assert "(position 1 of 1)" in rec.text and "1 of 1 placement is reachable." in rec.text
    assert "Under the load" not in rec.text  # no load, no deflection
    none = tmp_path / "none.toml"
    none.write_text(
        zigzag_study("none", placements='kind = "list"\npositions = [[0.0, 9000.0, 1000.0]]')
    )
    (rec,) = recommendations(run_study(load_study(none)))
    assert rec.text == (
        "none: no placement of the grid is reachable (all 2 placements fail; most often: "
        "unreachable)."
    )


def test_large_studies_list_their_best_placements_readably(displacement, monkeypatch) -> None:
    """Above the caps the page lists the best placements (rank 1 first, words for booleans,
    blanks for what is missing) and the map draws markers with the same colour bar."""
    result, _ = displacement
    monkeypatch.setattr(report_page, "MAX_TABLE_POSITIONS", 3)
    monkeypatch.setattr(report_page, "MAX_MESH_CUBES", 1)
    page = report_page.report_html(result)
    assert "The 3 best of 16 placements" in page
    listed = page[page.index("The 3 best of 16 placements") :]
    listed = listed[: listed.index("</table>")]
    assert "<th>rank</th>" in listed and "<th>angle [°]</th>" in listed
    assert "[mm/N]</th>" in listed
    rows = re.findall(r"<tr>((?:<td>[^<]*</td>)+)</tr>", listed)
    cells = [re.findall(r"<td>([^<]*)</td>", r) for r in rows]
    assert [c[0] for c in cells] == ["1", "1", "3"]  # two mirror images tie for the best
    assert all(c[7] == "yes" and c[10] == "" for c in cells)
    assert "True" not in page and "&lt;NA&gt;" not in page and "<NA>" not in page
    fig = report_page.cube_map_figure(result, result.study.cases[0], result.table)
    markers = [t for t in fig.data if t.type == "scatter3d" and t.name != "best placement"]
    assert markers and markers[0].marker.colorbar.title.text.startswith("better →")
