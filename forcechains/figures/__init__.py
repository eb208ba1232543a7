"""The figures: the paper's maps and curves (`paper`), the report's and the track's files, and plots on your Axes.

* `plot_chains`, `plot_sigma3`, `plot_evolution`: draw on a matplotlib
  ``Axes`` you give (or a new one) and return it; nothing is chosen at import,
  so a notebook keeps its inline backend;
* `forcechains.figures.paper`: the paper's figures as PNG files (`forcechains report`);
* `forcechains.figures.tracks`: ``RUN/tracks/``'s age maps and event counts (`forcechains track`);
* `forcechains.figures.compare`: ``forcechains compare``'s figure;
* `place_labels` (`forcechains.figures.labels`): point labels that overlap nothing.

Lengths in mm on the axes, stresses in Pa (N/m per unit thickness in 2D), tension positive.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from analysis.finder import ForceChains
from analysis.snapshot import Snapshot

from .labels import place_labels
from .paper import EVOLUTION_SIZE, Window, draw_chains, draw_evolution, draw_sigma3, frame, map_size, sigma3_label

__all__ = ["Window", "place_labels", "plot_chains", "plot_evolution", "plot_sigma3"]


def _new_axes(size: tuple[float, float], columns: int = 1):
    import matplotlib.pyplot as plt  # pyplot only when a new figure is asked for: the user's backend

    _, axes = plt.subplots(1, columns, figsize=size, constrained_layout=True)
    return axes


def _map_axes(snapshot: Snapshot, ax, window: Window | None, title: str):
    """(ax, window) of a map: `window` (default: the whole bed) framed on `ax` (default: a new figure's)."""
    window = window or Window.around(snapshot)
    ax = _new_axes(map_size(window)) if ax is None else ax
    frame(ax, window, title)
    return ax, window


def plot_chains(snapshot: Snapshot, result: ForceChains, ax=None, window: Window | None = None,
                title: str = "Force chains"):
    """Figs. 10-11 on `ax`: the particles in chains (red) and the others (blue), each chain a polyline.

    Parameters
    ----------
    snapshot : Snapshot
    result : ForceChains
        `analysis.find_force_chains` of `snapshot`.
    ax : matplotlib Axes, optional
        Drawn on; None: a new figure's.
    window : Window, optional
        The part of the bed drawn (m); None: all of it.
    title : str

    Returns
    -------
    matplotlib Axes
    """
    ax, window = _map_axes(snapshot, ax, window, title)
    draw_chains(ax, snapshot, result, window)
    return ax


def plot_sigma3(snapshot: Snapshot, result: ForceChains, ax=None, window: Window | None = None,
                title: str = "|sigma3|", colorbar: bool = True):
    """Fig. 4 on `ax`: every particle coloured by ``|sigma3|`` (Pa; N/m per unit thickness in 2D), log scale.

    Parameters
    ----------
    snapshot : Snapshot
    result : ForceChains
        `analysis.find_force_chains` of `snapshot`.
    ax : matplotlib Axes, optional
        Drawn on; None: a new figure's.
    window : Window, optional
        The part of the bed drawn (m); None: all of it.
    title : str
    colorbar : bool
        Add a colour bar of ``|sigma3|`` beside `ax`.

    Returns
    -------
    matplotlib Axes
    """
    ax, window = _map_axes(snapshot, ax, window, title)
    disks = draw_sigma3(ax, snapshot, result, window)
    if colorbar:
        ax.figure.colorbar(disks, ax=ax, label=sigma3_label(result), shrink=0.8)
    return ax


def plot_evolution(depth_percent: Sequence[float], rows: dict[str, np.ndarray],
                   errors: dict[str, np.ndarray] | None = None, axes=None):
    """Figs. 12-14 on three Axes: % highly stressed and in chains, number of chains, mean length against depth.

    Parameters
    ----------
    depth_percent : (D,) float
        Indentation depths, % of the bed height.
    rows : dict of str to (D,) float
        ``fraction_high_stress``, ``fraction_in_chains``, ``n_chains``, ``mean_length`` per depth
        (e.g. the columns of a run's ``analysis/summary.csv``).
    errors : dict, optional
        The same keys' error bars.
    axes : three matplotlib Axes, optional
        None: a new figure's.

    Returns
    -------
    the three Axes
    """
    axes = _new_axes(EVOLUTION_SIZE, 3) if axes is None else axes
    draw_evolution(axes, np.asarray(depth_percent, dtype=float), {k: np.asarray(v, dtype=float) for k, v in rows.items()},
                   errors)
    return axes
