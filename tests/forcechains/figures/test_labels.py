"""`forcechains.figures.place_labels`: crowded labels overlap nothing and stay inside the axes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests.support import ROOT

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from forcechains.figures import place_labels  # noqa: E402

MARKER = 6.0  # points: scatter s = 36


def _label_boxes(texts) -> list:
    figure = texts[0].get_figure(root=True)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    return [text.get_window_extent(renderer) for text in texts]


def _marker_boxes(ax, xs, ys, width=MARKER) -> np.ndarray:
    half = 0.5 * width * ax.figure.dpi / 72
    centres = ax.transData.transform(np.column_stack([xs, ys]))
    return np.column_stack([centres - half, centres + half])


def _assert_clear(ax, texts, xs, ys):
    """No two labels meet, none meets a marker, each lies inside the axes (hence the figure)."""
    boxes = _label_boxes(texts)
    for i, a in enumerate(boxes):
        for j in range(i):
            assert not a.overlaps(boxes[j]), f"{texts[i].get_text()!r} overlaps {texts[j].get_text()!r}"
    frame, page = ax.get_window_extent(), ax.figure.bbox
    for text, box in zip(texts, boxes):
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1, text
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1, text
        for x0, y0, x1, y1 in _marker_boxes(ax, xs, ys):
            assert not (box.x0 < x1 and x0 < box.x1 and box.y0 < y1 and y0 < box.y1), f"{text.get_text()!r} on a marker"


def test_crowded_labels_overlap_nothing():
    """45 points, 20 of them in a clump (markers on one another), labels of two lengths: all clear.

    Labels moved far from their point get leader lines.
    """
    rng = np.random.default_rng(0)
    xs = np.concatenate([rng.normal(0.4, 0.05, 20), rng.uniform(0, 1, 25)])
    ys = np.concatenate([rng.normal(0.55, 0.05, 20), rng.uniform(0, 1, 25)])
    xs[1], ys[1] = xs[0], ys[0]  # two points on the same spot
    labels = [f"setting {i}" + " with a longer name" * (i % 3 == 0) for i in range(len(xs))]
    figure, ax = plt.subplots(figsize=(8, 6), dpi=100)
    ax.scatter(xs, ys, s=MARKER**2)
    ax.set_xlim(-0.05, 1.05)
    ax.set_ylim(-0.05, 1.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a label with no free spot warns
        texts = place_labels(ax, xs, ys, labels, marker_size=MARKER)
    assert [t.get_text() for t in texts] == labels
    _assert_clear(ax, texts, xs, ys)
    assert any(t.arrow_patch is not None for t in ax.texts), "no leader line"
    plt.close(figure)


def test_labels_of_points_on_the_edges_stay_inside():
    """Points on the corners and edges of the axes (half their marker outside) and a legend: labels inside, off it."""
    xs = np.array([0, 1, 0, 1, 0.5, 0.5, 0, 1, 0.02, 0.98])
    ys = np.array([0, 0, 1, 1, 0, 1, 0.5, 0.5, 0.98, 0.02])
    labels = [f"edge point {i}" for i in range(len(xs))]
    figure, ax = plt.subplots(figsize=(5, 4), dpi=100, constrained_layout=True)
    ax.scatter(xs, ys, s=MARKER**2, label="points")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    legend = ax.legend(loc="best")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        texts = place_labels(ax, xs, ys, labels, marker_size=MARKER)
    _assert_clear(ax, texts, xs, ys)
    legend_box = legend.get_window_extent()
    assert not any(box.overlaps(legend_box) for box in _label_boxes(texts))
    plt.close(figure)


def test_skipped_points_and_mismatched_lengths():
    """A non-finite point has no label (None); xs, ys and labels of different lengths are refused."""
    figure, ax = plt.subplots()
    ax.scatter([1, 2], [1, 2])
    texts = place_labels(ax, [1, np.nan, 2], [1, 1, 2], ["a", "b", "c"])
    assert texts[1] is None and [texts[0].get_text(), texts[2].get_text()] == ["a", "c"]
    with pytest.raises(ValueError):
        place_labels(ax, [1, 2], [1], ["a", "b"])
    plt.close(figure)


def test_the_study_figure_from_its_committed_table(tmp_path):
    """pareto.png redrawn from docs/study/study.csv: its labels overlap nothing, in the figure as saved."""
    from forcechains.study.speed.tables import CSV_FILE, pareto_figure, read_rows, redraw_pareto

    table = ROOT / "docs" / "study" / CSV_FILE
    rows = read_rows(table)
    assert rows and all(isinstance(r["indent_seconds"], float | None) for r in rows)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figure = pareto_figure(rows)
    for ax in figure.axes:
        texts = [t for t in ax.texts if t.get_text()]
        assert texts
        boxes = _label_boxes(texts)
        frame = ax.get_window_extent()
        for i, a in enumerate(boxes):
            assert frame.x0 <= a.x0 and a.x1 <= frame.x1 and frame.y0 <= a.y0 and a.y1 <= frame.y1
            assert not any(a.overlaps(b) for b in boxes[:i])
    plt.close(figure)
    (tmp_path / CSV_FILE).write_text(table.read_text())
    assert redraw_pareto(tmp_path).stat().st_size > 0
