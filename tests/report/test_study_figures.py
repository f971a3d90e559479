"""``spread-STUDY.png`` and ``tool-angles-STUDY.png``: written, not blank, and drawn from the
right data (the spread recomputed from results.csv; the tool angles of the best placement)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from figure_text import assert_text_fits
from stiffmap.report import figures, save_study
from stiffmap.study import load_study, run_study

from conftest import zigzag_study

POINT_MODE = (
    '[robot]\npreset = "nachi-sc300f-02"\n'
    '[tool_axis]\nmode = "point"\nrange = [-60, 60]\nstep = 20\n'
)


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("figures")
    (folder / "s.toml").write_text(
        zigzag_study("part A", angles=(0.0, 60.0, 120.0), x=(0.0, 800.0), head=POINT_MODE)
    )
    result = run_study(load_study(folder / "s.toml"))
    save_study(result, folder / "out")
    return result, folder / "out"


def assert_not_blank(png: Path) -> None:
    image = matplotlib.image.imread(png)
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    colours = np.unique(image[..., :3].reshape(-1, 3), axis=0)
    assert len(colours) > 10  # more than a background and a frame
    assert (image[..., :3] < 0.5).mean() > 0.001  # some dark ink: text, lines, bars


def test_spread_figure_shows_the_spread_across_angles(written) -> None:
    result, out = written
    png = out / f"spread-{figures.slug('part A')}.png"
    assert png.exists(), sorted(p.name for p in out.iterdir())
    assert_not_blank(png)
    table = pd.read_csv(out / "results.csv")
    by_position = table.groupby("position")["value"]
    want = ((by_position.max() - by_position.min()) / by_position.min() * 100).to_numpy()
    case = result.study.cases[0]
    rows = result.table[result.table["study"] == case.name]
    fig = figures.spread_chart(result, case, rows)
    assert_text_fits(fig)
    ax = fig.axes[0]
    bars = [p.get_height() for p in ax.patches]
    np.testing.assert_allclose(bars, want, rtol=1e-9)
    wide = table.pivot(index="position", columns="angle_deg", values="value")
    across = ((wide.max(axis=0) - wide.min(axis=0)) / wide.min(axis=0) * 100).mean()
    (line,) = ax.get_lines()
    np.testing.assert_allclose(line.get_ydata(), across, rtol=1e-9)
    assert across > 1.0  # the two positions differ
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"spread across positions (mean over angles) {across:.1f}%" in labels


def test_tool_angle_figure_shows_the_best_placements_angles(written) -> None:
    result, out = written
    png = out / f"tool-angles-{figures.slug('part A')}.png"
    assert png.exists(), sorted(p.name for p in out.iterdir())
    assert_not_blank(png)
    case = result.study.cases[0]
    detail = result.details[case.name]
    angles = detail.best_tool_angles
    assert len(angles) == case.path.n_turning == 48
    assert set(np.unique(angles)) <= {-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0}
    # The points file of the best placement lists the same angles, point by point.
    points = pd.read_csv(out / f"points-{figures.slug('part A')}.csv")
    column = next(c for c in points.columns if "tool_angle" in c)
    np.testing.assert_array_equal(points[column].to_numpy(float), angles)
    fig = figures.tool_angle_chart(result, case)
    assert_text_fits(fig)
    (line,) = fig.axes[0].get_lines()
    np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 49))
    np.testing.assert_array_equal(line.get_ydata(), angles)


def fits(fig) -> bool:
    """Whether everything drawn lies inside the canvas (so png_bytes draws it once)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig.set_dpi(figures.PNG_DPI)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    box = fig.get_tightbbox(canvas.get_renderer())
    width, height = fig.get_size_inches()
    return 0 <= box.x0 and 0 <= box.y0 and box.x1 <= width and box.y1 <= height


def test_the_built_in_studys_figures_fit_their_canvas() -> None:
    # png_bytes draws a figure once when its content fits; matplotlib's tight mode, its route
    # otherwise, draws three times. The deflection chart's note and the path charts' axis
    # labels used to hang below the canvas.
    from dataclasses import replace

    from stiffmap.study import paper_study

    study = paper_study()
    result = run_study(study)
    names = []
    for name, build in figures.figure_plan(result):
        fig = build()
        assert fits(fig), name
        names.append(name.split("-")[0])
        if name.startswith("spread-"):  # plain tick labels, no mathtext
            labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
            assert "100" in labels and not any("$" in t for t in labels), labels
    assert {"map", "spread", "orientation", "path", "deflection"} <= set(names)
    # A long stiffness source is cut to one line, and a dollar sign stays text.
    long = replace(study.robot, stiffness_source="measured by $us$ on a long day; " * 20)
    result = run_study(replace(study, robot=long, cases=study.cases[:1]))
    fig = figures.deflection_chart(result, result.study.cases[0])
    assert fits(fig)
    assert_text_fits(fig)
    (note,) = fig.texts
    assert len(note.get_text()) == figures.NOTE_CHARS and note.get_text().endswith("…")
    assert r"\$us\$" in note.get_text()
