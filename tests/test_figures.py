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
