"""The paper's figures (Figs. 2, 4, 5, 10-15) and the punch force curve, with matplotlib.

The file functions (`contact_network`, `sigma3_field`, ..., `evolution`) draw
one figure each into a PNG file and return nothing; inputs are a
`Snapshot`, its `ForceChains` and a plotting window, or the per-depth
statistics of a run. They draw on a `matplotlib.figure.Figure` of their own,
so no backend is chosen (a notebook keeps its inline one). The drawers they
share (`draw_chains`, `draw_sigma3`, `draw_evolution`) draw on given Axes:
`forcechains.figures.plot_chains` and friends. Lengths on the axes in mm,
forces in N, stresses in Pa (N/m per unit thickness in 2D), tension positive
(|sigma3| is plotted).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from analysis.finder import ForceChains
from analysis.snapshot import Snapshot

MM = 1e3
DPI = 130


@dataclass(frozen=True)
class Window:
    """A rectangle of the bed to draw, in m: [x0, x1] x [y0, y1].

    Attributes
    ----------
    x0, x1, y0, y1 : float, m
        Its left, right, bottom and top edges.
    name : str
        What it is, for titles (default ``"whole bed"``).

    Examples
    --------
    >>> import numpy as np
    >>> from forcechains.figures import Window
    >>> under_punch = Window(0.040, 0.060, 0.020, 0.050, name="under the punch")
    >>> under_punch.contains(np.array([[0.05, 0.03], [0.07, 0.03]])).tolist()
    [True, False]
    """

    x0: float
    x1: float
    y0: float
    y1: float
    name: str = "whole bed"

    @classmethod
    def around(cls, snapshot: Snapshot) -> "Window":
        """The particles' bounding box."""
        x, r = snapshot.positions, snapshot.radii[:, None]
        low, high = (x - r).min(axis=0), (x + r).max(axis=0)
        return cls(low[0], high[0], low[1], high[1])

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N,) bool: which of `points` ((N, >= 2), m) lie in the window grown by `margin` (m) on every side."""
        return (
            (points[:, 0] >= self.x0 - margin) & (points[:, 0] <= self.x1 + margin)
            & (points[:, 1] >= self.y0 - margin) & (points[:, 1] <= self.y1 + margin)
        )


def map_size(window: Window, width: float = 9.0) -> tuple[float, float]:
    """The figure size (inches) of a map of `window` `width` inches wide."""
    aspect = (window.y1 - window.y0) / max(window.x1 - window.x0, 1e-300)
    return width, min(max(2.5, width * aspect * 0.85), 9.0)


def frame(axis, window: Window, title: str) -> None:
    """`axis` as a map of `window`: its limits in mm, equal aspect, labels, `title`."""
    axis.set_xlim(window.x0 * MM, window.x1 * MM)
    axis.set_ylim(window.y0 * MM, window.y1 * MM)
    axis.set_aspect("equal")
    axis.set_xlabel("x (mm)")
    axis.set_ylabel("y (mm)")
    axis.set_title(title, fontsize=10)


def _axes(window: Window, title: str):
    figure = Figure(figsize=map_size(window), constrained_layout=True)
    axis = figure.subplots()
    frame(axis, window, title)
    return figure, axis


def _disks(axis, snapshot: Snapshot, mask: np.ndarray, **style) -> EllipseCollection:
    x = snapshot.positions[mask] * MM
    diameter = 2 * snapshot.radii[mask] * MM
    disks = EllipseCollection(diameter, diameter, np.zeros(mask.sum()), units="xy", offsets=x,
                              offset_transform=axis.transData, **style)
    axis.add_collection(disks)
    return disks


def _save(figure: Figure, path: Path) -> None:
    figure.savefig(path, dpi=DPI)


def _save_with_colorbar(figure, axis, mappable, label: str, path: Path) -> None:
    """A colour bar of `mappable` beside `axis`, then `_save`."""
    figure.colorbar(mappable, ax=axis, label=label, shrink=0.8)
    _save(figure, path)


def contact_network(path: Path, snapshot: Snapshot, window: Window, title: str) -> None:
    """Fig. 2: each particle-particle contact a line between the centres, colour and width by |f|."""
    figure, axis = _axes(window, title)
    x = snapshot.positions
    i, j = snapshot.pairs[:, 0], snapshot.pairs[:, 1]
    visible = window.contains(x[i], 0.005) | window.contains(x[j], 0.005)
    magnitude = np.linalg.norm(snapshot.forces[visible], axis=1)
    segments = np.stack([x[i[visible]], x[j[visible]]], axis=1) * MM
    order = np.argsort(magnitude)  # strongest on top
    top = magnitude.max() if magnitude.size and magnitude.max() > 0 else 1.0
    lines = LineCollection(segments[order], array=magnitude[order], cmap="jet", norm=Normalize(0, top),
                           linewidths=0.3 + 2.5 * magnitude[order] / top)
    axis.add_collection(lines)
    _save_with_colorbar(figure, axis, lines, "contact force |f| (N)", path)


def sigma3_label(result: ForceChains) -> str:
    """The colour-bar label of ``|sigma3|``: Pa, or N/m when eq. (1) took 1 m of disk thickness for want of one
    (`analysis.finder.ForceChains.per_unit_thickness`)."""
    return "|sigma3| (N/m, per unit thickness)" if result.per_unit_thickness else "|sigma3| (Pa)"


def sigma3_field(path: Path, snapshot: Snapshot, result: ForceChains, window: Window, title: str) -> None:
    """Fig. 4: every particle coloured by |sigma3|."""
    figure, axis = _axes(window, title)
    disks = draw_sigma3(axis, snapshot, result, window)
    _save_with_colorbar(figure, axis, disks, sigma3_label(result), path)


def draw_sigma3(axis, snapshot: Snapshot, result: ForceChains, window: Window) -> EllipseCollection:
    """Fig. 4 on `axis`: the particles of `window` coloured by |sigma3| (log scale); the disks, for a colour bar."""
    mask = window.contains(snapshot.positions, 0.005)
    magnitude = np.abs(result.sigma3[mask])
    positive = magnitude[magnitude > 0]
    norm = LogNorm(positive.min(), positive.max()) if positive.size > 1 else Normalize()
    return _disks(axis, snapshot, mask, array=np.maximum(magnitude, positive.min() if positive.size else 1.0),
                  cmap="viridis", norm=norm)


def sigma3_directions(path: Path, snapshot: Snapshot, result: ForceChains, window: Window, title: str) -> None:
    """Fig. 5: the sigma3 axis of each highly stressed particle as a bar, coloured by |sigma3|."""
    figure, axis = _axes(window, title)
    mask = window.contains(snapshot.positions, 0.005)
    _disks(axis, snapshot, mask, facecolors="none", edgecolors="0.85", linewidths=0.3)
    show = mask & result.high_stress & result.direction_defined
    centre = snapshot.positions[show]
    half = result.direction[show, :2] * snapshot.radii[show, None]
    magnitude = np.abs(result.sigma3[show])
    bars = LineCollection(np.stack([centre - half, centre + half], axis=1) * MM, array=magnitude, cmap="jet",
                          linewidths=1.4)
    axis.add_collection(bars)
    _save_with_colorbar(figure, axis, bars, "|sigma3| (Pa), highly stressed only", path)


def chain_particles(path: Path, snapshot: Snapshot, result: ForceChains, window: Window, title: str) -> None:
    """Figs. 10-11: particles in chains in red, the others in blue, chains as polylines."""
    figure, axis = _axes(window, title)
    draw_chains(axis, snapshot, result, window)
    _save(figure, path)


def draw_chains(axis, snapshot: Snapshot, result: ForceChains, window: Window) -> None:
    """Figs. 10-11 on `axis`: the particles of `window` in chains in red, the others in blue, chains as polylines."""
    mask = window.contains(snapshot.positions, 0.005)
    in_chain = result.chain_id >= 0
    _disks(axis, snapshot, mask & ~in_chain, facecolors="#9bb7d4", edgecolors="none")
    _disks(axis, snapshot, mask & in_chain, facecolors="#d62728", edgecolors="none")
    if result.branching == "paper":
        _chain_lines(axis, snapshot, result.chains)
    axis.plot([], [], "o", color="#d62728", label="in a chain")
    axis.plot([], [], "o", color="#9bb7d4", label="not in a chain")
    axis.legend(loc="lower right", fontsize=8, framealpha=0.8)


def _chain_lines(axis, snapshot: Snapshot, chains: list[np.ndarray]) -> None:
    """Each chain (particle ids, in order along it) as a thin black polyline through its centres."""
    index = np.empty(snapshot.ids.max() + 1 if snapshot.ids.size else 0, dtype=np.int64)
    index[snapshot.ids] = np.arange(snapshot.ids.size)
    polylines = [snapshot.positions[index[chain]] * MM for chain in chains]
    axis.add_collection(LineCollection(polylines, colors="k", linewidths=0.6))


def chain_ages(path: Path, snapshot: Snapshot, chains: list[np.ndarray], age_percent: np.ndarray, window: Window,
               title: str, outline: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """A chain map coloured by track age: the particles of each chain by how long its track has lasted.

    Parameters
    ----------
    chains : list of (L,) int
        Particle ids of each chain drawn.
    age_percent : (C,) float
        Each chain's track age as indentation since the track began, % of the bed height.
    outline : (lower, upper) corners, m, optional
        A box drawn dashed (the window under the punch).
    """
    figure, axis = _axes(window, title)
    mask = window.contains(snapshot.positions, 0.005)
    age = np.full(snapshot.n_particles, np.nan)
    if chains:
        order = np.argsort(snapshot.ids)
        members = order[np.searchsorted(snapshot.ids[order], np.concatenate(chains))]
        age[members] = np.repeat(age_percent, [len(chain) for chain in chains])
    in_chain = ~np.isnan(age)
    _disks(axis, snapshot, mask & ~in_chain, facecolors="0.88", edgecolors="none")
    top = float(np.max(age_percent)) if len(age_percent) and np.max(age_percent) > 0 else 1.0
    disks = _disks(axis, snapshot, mask & in_chain, array=age[mask & in_chain], cmap="viridis", norm=Normalize(0, top))
    _chain_lines(axis, snapshot, chains)
    if outline is not None:
        (x0, y0), (x1, y1) = (corner[:2] * MM for corner in outline)
        axis.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, linestyle="--", edgecolor="k", linewidth=0.8))
    _save_with_colorbar(figure, axis, disks, "track age (% of bed height)", path)


EVENT_LINES = (("ends", "ends"), ("begins", "begins"), ("splits", "splits"), ("merges", "merges"),
               ("rearranges", "rearranges"))
"""Event classes drawn one line each by `chain_events`; persists, grows and shrinks are drawn summed."""


def chain_events(path: Path, events: dict[str, np.ndarray], title: str) -> None:
    """Event counts per transition, and the five contributions to the change in the number of chains, over depth.

    `events` is `ChainTracks.events` (labels are depths, fractions of the
    bed height). Left: events of each class against the depth at the end of
    the transition; right: the contributions ``from_<class>`` as bars
    stacked above and below zero over each transition, and their sum, the
    net change.
    """
    figure = Figure(figsize=(13, 4.3), constrained_layout=True)
    counts, change = figure.subplots(1, 2)
    start, end = 100 * np.asarray(events["label_from"]), 100 * np.asarray(events["label_to"])
    continued = events["persists"] + events["grows"] + events["shrinks"]
    counts.plot(end, continued, "o-", markersize=3, label="continue (persist, grow, shrink)")
    for key, name in EVENT_LINES:
        counts.plot(end, events[key], "o-", markersize=3, label=name)
    counts.set_ylabel("events in the transition")
    counts.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    middle, width = (start + end) / 2, 0.8 * (end - start)
    above, below = np.zeros(middle.shape), np.zeros(middle.shape)
    for key, name in EVENT_LINES:
        value = np.asarray(events[f"from_{key}"], dtype=float)
        base = np.where(value >= 0, above, below)
        change.bar(middle, value, width, bottom=base, label=f"from {name}")
        above, below = np.where(value >= 0, above + value, above), np.where(value < 0, below + value, below)
    change.plot(middle, events["change"], "ko-", markersize=3, label="net change")
    change.axhline(0.0, color="0.5", linewidth=0.6)
    top, bottom = max(float(above.max(initial=0.0)), 1.0), min(float(below.min(initial=0.0)), -1.0)
    change.set_ylim(1.08 * bottom, 1.08 * top)  # the stacked bars' full height (autoscale stops at the last bar's base)
    change.set_ylabel("change in the number of chains")
    change.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    for axis in (counts, change):
        axis.set_xlabel("indentation depth (% of bed height)")
        axis.grid(alpha=0.3)
    figure.suptitle(title, fontsize=10)
    _save(figure, path)


EVOLUTION_SIZE = (13, 3.8)
"""Inches: the three panels of `evolution`."""


def evolution(path: Path, depth_percent, rows: dict[str, np.ndarray], errors: dict[str, np.ndarray] | None = None) -> None:
    """Figs. 12-14: % highly stressed and % in chains, number of chains, mean length against depth."""
    figure = Figure(figsize=EVOLUTION_SIZE, constrained_layout=True)
    draw_evolution(figure.subplots(1, 3), depth_percent, rows, errors)
    _save(figure, path)


def draw_evolution(axes, depth_percent, rows: dict[str, np.ndarray], errors: dict[str, np.ndarray] | None = None) -> None:
    """Figs. 12-14 on three Axes: % highly stressed and % in chains, number of chains, mean length against depth.

    `rows` holds ``fraction_high_stress``, ``fraction_in_chains``, ``n_chains``
    and ``mean_length`` per depth (% of the bed height in `depth_percent`);
    `errors` the same keys' error bars, where given.
    """
    errors = errors or {}
    panels = (
        (axes[0], ("fraction_high_stress", "highly stressed"), ("fraction_in_chains", "in chains"), 100, "particles (%)"),
        (axes[1], ("n_chains", "chains"), None, 1, "number of chains"),
        (axes[2], ("mean_length", "mean length"), None, 1, "mean chain length (particles)"),
    )
    for axis, first, second, scale, label in panels:
        for key, name in [first] + ([second] if second else []):
            axis.errorbar(depth_percent, scale * rows[key], yerr=None if key not in errors else scale * errors[key],
                          marker="o", capsize=3, label=name)
        axis.set_xlabel("indentation depth (% of bed height)")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        if second:
            axis.legend(fontsize=8)
    axes[0].set_title("Fig. 12: strong network and chains")
    axes[1].set_title("Fig. 13: number of chains")
    axes[2].set_title("Fig. 14: mean chain length")


def length_distribution(path: Path, histograms: list[tuple[float, dict[int, int], float | None]]) -> None:
    """Fig. 15: chain-length distributions at a few depths, log-scale inset with the exponential fits.

    `histograms` holds (depth %, {length: count}, decay length or None).
    """
    figure = Figure(figsize=(7.5, 4.8), constrained_layout=True)
    axis = figure.subplots()
    inset = axis.inset_axes([0.55, 0.45, 0.42, 0.5])
    for depth, histogram, decay in histograms:
        lengths = np.array(sorted(histogram))
        counts = np.array([histogram[k] for k in lengths])
        line, = axis.plot(lengths, counts, "o-", label=f"{depth:.0f}%")
        inset.semilogy(lengths, counts, "o", color=line.get_color(), markersize=3)
        if decay:
            k = np.arange(3, lengths.max() + 1)
            q = np.exp(-1.0 / decay)
            inset.semilogy(k, counts.sum() * (1 - q) * q ** (k - 3), "-", color=line.get_color(), linewidth=0.8)
    axis.set_xlabel("chain length (particles)")
    axis.set_ylabel("number of chains")
    axis.set_title("Fig. 15: chain-length distribution by indentation depth")
    axis.legend(title="depth", fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    inset.set_title("log scale, exponential fit", fontsize=8)
    inset.tick_params(labelsize=7)
    _save(figure, path)


def punch_force(path: Path, displacement: np.ndarray, force: np.ndarray, snapshot_displacement=None) -> None:
    """The punch reaction force (vertical, on the punch, N) against its displacement (mm)."""
    figure = Figure(figsize=(6.5, 4.2), constrained_layout=True)
    axis = figure.subplots()
    axis.plot(displacement * MM, force, "-", linewidth=1)
    if snapshot_displacement is not None:
        for value in snapshot_displacement:
            axis.axvline(value * MM, color="0.85", linewidth=0.6, zorder=0)
    axis.set_xlabel("punch displacement (mm)")
    axis.set_ylabel("punch reaction force (N)")
    axis.set_title("Punch reaction force against displacement (grey: snapshots)")
    axis.grid(alpha=0.3)
    _save(figure, path)


def matching_rates(path: Path, spacing_percent: list[float], series: dict[str, tuple[list, list]], title: str) -> None:
    """Matching rate against snapshot spacing (% of bed height, log axis); `series` name -> (means, spreads or None)."""
    figure = Figure(figsize=(6.5, 4.2), constrained_layout=True)
    axis = figure.subplots()
    for name, (means, spreads) in series.items():
        errors = [np.nan if spread is None else spread for spread in spreads]
        values = [np.nan if mean is None else mean for mean in means]
        axis.errorbar(spacing_percent, values, yerr=errors, marker="o", capsize=3, label=name)
    axis.set_xscale("log")
    axis.set_xticks(spacing_percent, [f"{value:g}" for value in spacing_percent])
    axis.set_xlabel("snapshot spacing (% of bed height)")
    axis.set_ylabel("matching rate (chains continued)")
    axis.set_ylim(0.0, 1.0)
    axis.set_title(title, fontsize=10)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    _save(figure, path)
