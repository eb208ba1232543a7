"""Helpers shared by the figures: point labels that overlap nothing (`place_labels`).

Matplotlib is not imported here: the helpers take the caller's axes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence

import numpy as np

# Directions tried around a point, degrees, in order of preference at equal distance: the eight
# principal ones, upper right first (where a reader looks for a label), then every 7.5 degrees between
# them (where the gaps between labels already placed are).
_PRINCIPAL = (45.0, 0.0, 90.0, -45.0, 135.0, 180.0, -90.0, -135.0)
_ANGLES = _PRINCIPAL + tuple(sorted((float(a) for a in np.arange(-172.5, 180.0, 7.5) if a not in _PRINCIPAL),
                                    key=lambda a: (min(abs(a - 45.0), 360 - abs(a - 45.0)), a)))
_ATTEMPTS = 20
"""How many orders `place_labels` tries before it settles for overlaps."""
_MOST = 144
"""The most spots on one ring (every 2.5 degrees)."""
_BESIDE, _CROWDED = 1.0, 4.0
"""A spot within `_BESIDE` label heights of another point's marker counts `_CROWDED` label heights farther."""


def place_labels(ax, xs: Sequence[float], ys: Sequence[float], labels: Sequence[str], *, fontsize: float = 7,
                 marker_size: float | Sequence[float] = 7.0, gap: float = 1.5, leader_after: float = 6.0,
                 avoid: Iterable = (), **text_kw) -> list:
    """Label points so that no label overlaps another label, a marker or the axes' edge.

    Labels are placed greedily: each goes to the best free spot among
    candidates around its point, on rings of growing radius up to the axes'
    diagonal (48 directions each near the point, upper right preferred at
    equal distance; farther out, one spot every half label height along the
    ring, at most 144, so that labels can stand in columns with their
    leaders side by side). A spot is free when the label's rendered extent,
    grown by `gap`, lies inside the axes and meets no label placed before,
    no marker of any point, no artist of `avoid` (nor the axes' legend) and
    no leader line. Nearer is better, but a spot beside another point's
    marker (within a label height), or whose leader crosses one, counts as
    four label heights farther: a label is not to be read as another
    point's. A label placed farther than `leader_after` from its marker
    gets a thin grey leader line, which crosses no label.

    Points whose markers meet (centres closer than the two half widths)
    share one block of labels, one line each, from the highest point down
    (in the order given at equal height). The labels go in the order given;
    when some find no free spot, they are placed again with the ones that
    failed first, then from the most crowded point out (20 orders at most).

    Call it once the axes are final (data, limits, scales, legend): it draws
    the figure to measure the text, and places labels in points from their
    data point (``textcoords="offset points"``), so they follow the points
    if a layout engine later moves the axes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes holding the points.
    xs, ys : sequence of float
        The points, in data coordinates (non-finite points are skipped).
    labels : sequence of str
        One label per point.
    fontsize : float, optional
        Font size of the labels, points.
    marker_size : float or sequence of float, optional
        Width of the points' markers, points, one for all or one per point
        (a marker is kept clear as a square of that side; a scatter's ``s``
        is its square, but a ``"D"`` diamond is sqrt(2) times wider).
    gap : float, optional
        Clearance between a label and anything else, points.
    leader_after : float, optional
        A label whose spot is farther than this beyond the nearest clear of
        its marker gets a leader line, points.
    avoid : iterable of matplotlib artists, optional
        Further artists to keep clear of (their window extent). The axes'
        legend is always kept clear; a legend placed at ``loc="best"`` is
        fixed where it is, so that it does not move onto the labels.
    **text_kw
        Passed on to `matplotlib.axes.Axes.annotate` for every label.

    Returns
    -------
    list of matplotlib.text.Text
        The labels (annotations), in the order of `labels`; ``None`` for a
        skipped point.

    Warns
    -----
    UserWarning
        When a label finds no free spot in any order: it then goes where it
        overlaps least.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots()
    >>> _ = ax.scatter([1, 1.1, 2], [1, 1.05, 2], s=49)
    >>> texts = place_labels(ax, [1, 1.1, 2], [1, 1.05, 2], ["a", "b", "c"])
    >>> [t.get_text() for t in texts]
    ['a', 'b', 'c']
    """
    if not len(xs) == len(ys) == len(labels):
        raise ValueError(f"place_labels: {len(xs)} xs, {len(ys)} ys and {len(labels)} labels")
    figure = ax.figure
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    px = figure.dpi / 72.0  # pixels per point
    legend = ax.get_legend()
    obstacles = [artist for artist in avoid if artist is not None and artist.get_visible()]
    if legend is not None and legend.get_visible():
        if legend._loc == 0:  # "best": fix it where it is, or a later draw moves it onto the labels
            corner = ax.transAxes.inverted().transform(legend.get_window_extent(renderer).p0)
            legend.set_loc(tuple(corner))
        obstacles.append(legend)
    fixed = np.array([_bounds(artist.get_window_extent(renderer)) for artist in obstacles]).reshape(-1, 4)

    points = np.column_stack([np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)])
    shown = np.isfinite(points).all(axis=1)
    display = np.full_like(points, np.nan)
    display[shown] = ax.transData.transform(points[shown])
    halves = 0.5 * px * np.broadcast_to(np.asarray(marker_size, dtype=float), len(points))
    markers = np.column_stack([display - halves[:, None], display + halves[:, None]])
    frame = _bounds(ax.get_window_extent(renderer))
    pad, leader = gap * px, leader_after * px

    groups: list[list[int]] = []  # the points of one block of labels: the first, and those whose marker meets its
    for i in np.flatnonzero(shown):
        for group in groups:
            if np.hypot(*(display[i] - display[group[0]])) < halves[i] + halves[group[0]]:
                group.append(int(i))
                break
        else:
            groups.append([int(i)])
    groups = [sorted(group, key=lambda i: -display[i, 1]) for group in groups]  # lines top down as the markers
    texts: list = [None] * len(points)
    blocks = []
    for group in groups:
        seed = group[0]
        for i in group:
            texts[i] = ax.annotate(labels[i], points[seed], xytext=(0, 0), textcoords="offset points",
                                   fontsize=fontsize, ha="left", va="bottom", annotation_clip=False, **text_kw)
        sizes = np.array([(e.width, e.height) for e in (texts[i].get_window_extent(renderer) for i in group)])
        others = np.ones(len(points), bool)
        others[group] = False
        others &= shown
        blocks.append(_Block(group, sizes, display[seed], halves[group].max(), pad, leader, frame,
                             markers[shown], fixed, markers[others]))

    # Greedy in the order given, then from the most crowded point out; after each pass, the blocks that
    # found no free spot go first
    seeds = np.array([display[block.members[0]] for block in blocks]).reshape(-1, 2)
    near = 4.0 * max((block.sizes[:, 1].max() for block in blocks), default=0.0)
    crowd = (np.hypot(*(seeds[:, None, :] - seeds[None, :, :]).transpose(2, 0, 1)) < near).sum(axis=1)
    tried, best = set(), None
    for order in (list(range(len(blocks))), [int(b) for b in np.argsort(-crowd, kind="stable")]):
        for _ in range(_ATTEMPTS // 2):
            if tuple(order) in tried:
                break
            tried.add(tuple(order))
            chosen, failed = _place_all(order, blocks)
            score = (len(failed), sum(blocks[b].cost[k] for b, k in chosen.items()))
            if best is None or score < best[0]:
                best = (score, chosen, failed)
            if not failed:
                break
            order = failed + [b for b in order if b not in failed]
        if not best[2]:
            break
    _, chosen, failed = best
    for b, k in chosen.items():
        block = blocks[b]
        for i, offset, ha in block.lines(k, px):
            texts[i].xyann = offset
            texts[i].set_horizontalalignment(ha)
        if block.distance[k] > leader:
            ax.annotate("", points[block.members[0]], xytext=(block.dx[k] / px, block.dy[k] / px),
                        textcoords="offset points", annotation_clip=False,
                        arrowprops=dict(arrowstyle="-", color="0.35", lw=0.7, shrinkA=0, shrinkB=block.half / px))
    for b in failed:
        names = ", ".join(repr(labels[i]) for i in blocks[b].members)
        warnings.warn(f"place_labels: no free spot for {names}; placed where it overlaps least", stacklevel=2)
    return texts


class _Block:
    """The candidate spots of one block of labels (the lines of points whose markers meet), best first.

    A spot is on a ring around the point (radius from just clear of the
    marker to the axes' diagonal), in one of the directions of
    `_ring_angles`; the block lies on the far side of its
    anchor from the point, so that a leader line from the marker's edge to
    the anchor meets it at its nearest side or corner. Display pixels
    throughout; boxes are grown by the pad. `area`: what a spot shares with
    the markers, the fixed boxes and the outside of the axes (0: free of
    them); `cost`: distance, plus `_CROWDED` line heights beside another
    marker; `free`: the free spots by cost.
    """

    def __init__(self, members, sizes, point, half, pad, leader, frame, markers, fixed, others):
        self.members, self.sizes, self.point, self.half, self.pad, self.leader = members, sizes, point, half, pad, leader
        # each line in a slot of its height and a little leading, so that the lines of a block do not touch
        self.leading = max(0.5 * pad, 0.5) if len(members) > 1 else 0.0
        self.slots = sizes[:, 1] + self.leading
        width, height = sizes[:, 0].max(), self.slots.sum()
        line = sizes[:, 1].max()
        first = half * math.sqrt(2.0) + pad  # a box's corner at this distance clears the square marker
        step = max(0.5 * line, 2.0)  # rings half a line apart near the marker, a line beyond six lines
        reach = math.hypot(frame[2] - frame[0], frame[3] - frame[1])
        radii = first + np.concatenate([step * np.arange(12), step * (12 + 2 * np.arange(int(reach / (2 * step)) + 1))])
        angles = [_ring_angles(r, step) for r in radii]
        theta = np.concatenate(angles)
        cos, sin = np.cos(theta), np.sin(theta)
        ring = np.repeat(radii, [len(a) for a in angles])
        self.dx, self.dy, self.distance = ring * cos, ring * sin, ring - first
        self.ha_frac = np.where(cos > 0.5, 0.0, np.where(cos < -0.5, 1.0, 0.5))
        va_frac = np.where(sin > 0.5, 0.0, np.where(sin < -0.5, 1.0, 0.5))
        x0 = point[0] + self.dx - self.ha_frac * width
        y0 = point[1] + self.dy - va_frac * height
        self.boxes = np.column_stack([x0 - pad, y0 - pad, x0 + width + pad, y0 + height + pad])
        self.starts = np.column_stack([point[0] + half * cos, point[1] + half * sin])
        self.ends = np.column_stack([point[0] + self.dx, point[1] + self.dy])
        outside = (np.clip(frame[0] - self.boxes[:, 0], 0, None) + np.clip(self.boxes[:, 2] - frame[2], 0, None)
                   + np.clip(frame[1] - self.boxes[:, 1], 0, None) + np.clip(self.boxes[:, 3] - frame[3], 0, None))
        self.area = outside * height + sum(_overlap_area(self.boxes, o) for o in (markers, fixed) if len(o))
        free = np.flatnonzero(self.area == 0)
        beside = np.zeros(len(free), bool)
        if len(others):
            margin = _BESIDE * line
            beside = _overlap_area(self.boxes[free], others + np.array([-margin, -margin, margin, margin])) > 0
            far = self.distance[free] > leader
            beside[far] |= _crossings(self.starts[free[far]], self.ends[free[far]], others).any(axis=1)
        self.cost = self.distance.copy()
        self.cost[free[beside]] += _CROWDED * line
        self.free = free[np.argsort(self.cost[free], kind="stable")]

    def lines(self, k: int, px: float):
        """(member, offset from the point in points, horizontal alignment) of each line at spot `k`, top first."""
        width, height = self.sizes[:, 0].max(), self.slots.sum()
        ha = {0.0: "left", 0.5: "center", 1.0: "right"}[float(self.ha_frac[k])]
        x = self.boxes[k, 0] + self.pad + self.ha_frac[k] * width - self.point[0]
        top = self.boxes[k, 1] + self.pad + height - self.point[1]
        for i, below in zip(self.members, np.cumsum(self.slots)):
            yield i, (x / px, (top - below + 0.5 * self.leading) / px), ha


def _ring_angles(radius: float, step: float) -> np.ndarray:
    """The directions of the spots on a ring, radians, best first: `_ANGLES`, or as many as one per `step` of arc.

    Far from the point, spots one step apart along the ring, not along a
    few rays, so that labels can stand in columns with their leader lines
    side by side.
    """
    count = min(int(2 * math.pi * radius / step), _MOST)
    if count <= len(_ANGLES):
        return np.radians(_ANGLES)
    degrees = np.arange(count) * 360.0 / count - 180.0
    return np.radians(degrees[np.argsort(np.minimum(abs(degrees - 45.0), 360 - abs(degrees - 45.0)), kind="stable")])


def _place_all(order: list[int], blocks: list[_Block]) -> tuple[dict[int, int], list[int]]:
    """Place the blocks greedily in `order`: the chosen spot of each, and the blocks that found no free one."""
    placed = np.empty((0, 4))
    starts, ends = np.empty((0, 2)), np.empty((0, 2))
    chosen, failed = {}, []
    for b in order:
        block = blocks[b]
        k = None
        for part in np.array_split(block.free, max(1, len(block.free) // 256)):
            boxes = block.boxes[part]
            ok = _overlap_area(boxes, placed) == 0 if len(placed) else np.ones(len(part), bool)
            if len(starts):
                ok &= ~_crossings(starts, ends, boxes).any(axis=0)
            far = block.distance[part] > block.leader
            if len(placed) and far.any():
                ok[far] &= ~_crossings(block.starts[part[far]], block.ends[part[far]], placed).any(axis=1)
            if ok.any():
                k = int(part[np.argmax(ok)])
                break
        if k is None:  # where it overlaps least: markers, fixed boxes, the edge, the blocks placed
            extra = _overlap_area(block.boxes, placed) if len(placed) else 0.0
            k = int(np.argmin(block.area + extra + 1e-3 * block.distance))
            failed.append(b)
        chosen[b] = k
        placed = np.vstack([placed, block.boxes[k]])
        if block.distance[k] > block.leader:
            starts, ends = np.vstack([starts, block.starts[k]]), np.vstack([ends, block.ends[k]])
    return chosen, failed


def _bounds(bbox) -> tuple[float, float, float, float]:
    return (bbox.x0, bbox.y0, bbox.x1, bbox.y1)


def _overlap_area(boxes: np.ndarray, others: np.ndarray) -> np.ndarray:
    """For each of `boxes` (n, 4: x0, y0, x1, y1), the total area it shares with `others` (m, 4)."""
    w = np.minimum(boxes[:, None, 2], others[None, :, 2]) - np.maximum(boxes[:, None, 0], others[None, :, 0])
    h = np.minimum(boxes[:, None, 3], others[None, :, 3]) - np.maximum(boxes[:, None, 1], others[None, :, 1])
    return (np.clip(w, 0, None) * np.clip(h, 0, None)).sum(axis=1)


def _crossings(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Whether each segment a-b (n, 2 each) passes through the inside of each box (m, 4): (n, m), Liang-Barsky."""
    d = b - a
    low, high = np.zeros((len(a), len(boxes))), np.ones((len(a), len(boxes)))
    missed = np.zeros_like(low, dtype=bool)
    for p, q in ((-d[:, :1], a[:, :1] - boxes[None, :, 0]), (d[:, :1], boxes[None, :, 2] - a[:, :1]),
                 (-d[:, 1:], a[:, 1:] - boxes[None, :, 1]), (d[:, 1:], boxes[None, :, 3] - a[:, 1:])):
        p = np.broadcast_to(p, q.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = q / p
        low = np.where(p < 0, np.maximum(low, t), low)
        high = np.where(p > 0, np.minimum(high, t), high)
        missed |= (p == 0) & (q <= 0)
    return ~missed & (low < high)
