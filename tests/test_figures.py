"""Every figure the report writes is readable: no legend covers data (of any panel)."""

import numpy as np
import pytest

from c0tool.report import plots
from c0tool.report.build import FIGURES, figure_makers


def _line_points(fig):
    """Display coordinates of every drawn line and filled area, segments sampled densely
    (so that a straight line crossing a legend is caught between its two vertices), kept
    only where they are inside their own axes (clipped data is not drawn)."""
    pts = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        box = ax.get_window_extent()
        paths = [(ln.get_transform(), ln.get_path().vertices) for ln in ax.get_lines()]
        paths += [(c.get_transform(), p.vertices) for c in ax.collections for p in c.get_paths()]
        for transform, xy in paths:
            xy = xy[np.isfinite(xy).all(axis=1)]
            if len(xy) == 0:
                continue
            disp = transform.transform(xy)
            t = np.linspace(0, 1, 25)[:, None, None]
            dense = (disp[:-1] * (1 - t) + disp[1:] * t).reshape(-1, 2) if len(disp) > 1 else disp
            inside = ((dense[:, 0] >= box.x0) & (dense[:, 0] <= box.x1)
                      & (dense[:, 1] >= box.y0) & (dense[:, 1] <= box.y1))
            pts.append(dense[inside])
    return np.concatenate(pts) if pts else np.empty((0, 2))


def _legend_boxes(fig, renderer):
    return [leg.get_window_extent(renderer) for ax in fig.axes if (leg := ax.get_legend()) is not None]


@pytest.mark.parametrize("name", list(FIGURES))
def test_no_legend_overlaps_data(name):
    fig = figure_makers(20, 0.1)[name]()
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        boxes = _legend_boxes(fig, renderer)
        assert boxes, f"{name} has no legend"
        pts = _line_points(fig)
        assert len(pts) > 100
        for box in boxes:
            hit = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
            assert not hit.any(), f"{name}: a legend covers {hit.sum()} data points"
        # legends stay on the canvas
        W, H = fig.canvas.get_width_height()
        for box in boxes:
            assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= W and box.y1 <= H, (name, box)
    finally:
        plots.pyplot().close(fig)


def test_the_check_sees_a_legend_on_a_curve():
    # the test above can fail: a legend placed over the data is caught
    plt = plots.pyplot()
    fig, ax = plt.subplots()
    x = np.linspace(0, 1, 200)
    ax.plot(x, np.full_like(x, 0.5), label="flat")
    ax.set_ylim(0, 1)
    ax.legend(loc="center")
    try:
        fig.canvas.draw()
        box = _legend_boxes(fig, fig.canvas.get_renderer())[0]
        pts = _line_points(fig)
        assert ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)).any()
    finally:
        plt.close(fig)


def test_composite_is_drawn_with_the_others():
    fig = figure_makers(20, 0.1)["eps_period.png"]()
    try:
        titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
        assert any(t.startswith("composite") for t in titles) and len(titles) == 5
    finally:
        plots.pyplot().close(fig)


def test_the_tune_figure_draws_the_tolerance_asked_and_coinciding_criteria_both():
    """The report's speed figures show the verdict at the text's tolerance (1 %), not the
    tune's first (0.5 %); the 10 U rule and Morris 1997 at the same c0 both stay visible."""
    import json
    from pathlib import Path

    from c0tool.report.build import SPEED_EPS0

    path = Path(__file__).resolve().parents[1] / "reports" / "tune" / "monaghan_summation_N16_re10_a0.1_k1_j0_mrho0.json"
    doc = json.loads(path.read_text())["summary"]
    at = next(v for v in doc["by_tolerance"] if v["eps_tol"] == SPEED_EPS0)
    assert doc["by_tolerance"][0]["eps_tol"] != SPEED_EPS0  # the default would draw another tolerance
    fig = plots.tune_figure(doc, SPEED_EPS0)
    try:
        ax = fig.axes[0]
        stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert [float(stars[0].get_xdata()[0])] == [at["cheapest"]["c0_over_U"]]
        assert f"feasible at {SPEED_EPS0:g}" in ax.get_legend_handles_labels()[1]
        ten = at["criteria"]["rule_10U"]["c0_over_U"]
        assert ten == at["criteria"]["morris1997"]["c0_over_U"]
        verticals = [ln for ln in ax.get_lines() if len(set(ln.get_xdata())) == 1 and ln.get_xdata()[0] == ten]
        assert len(verticals) == 2
        # matplotlib keeps a line's dashes as (offset, pattern) in _dash_pattern (no public getter)
        (o1, d1), (o2, d2) = (ln._dash_pattern for ln in verticals)
        assert o1 != o2 and d1 == d2  # the same pattern, shifted: the two colours alternate along one line
        assert verticals[0].get_color() != verticals[1].get_color()
        with pytest.raises(ValueError):
            plots.tune_figure(doc, 0.03)  # not a tolerance of this tune
    finally:
        plots.pyplot().close(fig)


def test_a_flat_cost_line_is_not_drawn_on_a_tolerance_line():
    """wendland-c2 N 24, Re 1: the viscous limit binds for every c0 of the scan, so the cost is one
    value; its grey line sat on the 2 % tolerance line. It is now drawn where no tolerance line or
    run of the left axis lies, and its value is the right axis's one tick."""
    import json
    import math
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "reports" / "tune" / "wendland-c2_summation_N24_re1_a0.1_k1_j0_mrho0.json"
    doc = json.loads(path.read_text())["summary"]
    fig = plots.tune_figure(doc)
    try:
        ax, cost = fig.axes[0], fig.axes[1]
        (line,) = cost.get_lines()
        ys = set(line.get_ydata())
        assert len(ys) == 1  # the premise: one cost for every run
        y = cost.transAxes.inverted().transform(cost.transData.transform((1.0, ys.pop())))[1]
        lo, hi = (math.log(v) for v in ax.get_ylim())
        marks = [math.log(v["eps_tol"]) for v in doc["by_tolerance"]] + [
            math.log(r[k]) for r in doc["runs"] if r["stable"] and r["eps_max"] for k in ("eps_max", "u_err_l2")]
        assert min(abs(y - (m - lo) / (hi - lo)) for m in marks) > 0.05
        assert [t.get_text() for t in cost.get_yticklabels()] == [f"{line.get_ydata()[0]:.3g}"]
    finally:
        plots.pyplot().close(fig)
