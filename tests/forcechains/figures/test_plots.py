"""`forcechains.plot_chains`, `plot_sigma3`, `plot_evolution`: on the caller's Axes, no backend chosen at import."""

import subprocess
import sys

import numpy as np
from matplotlib.figure import Figure

import forcechains
from analysis.testing import random_packing


def test_importing_the_figures_chooses_no_backend():
    code = ("import matplotlib, forcechains.figures, forcechains.figures.paper; "
            "print(matplotlib.rcParams._get_backend_or_none())")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin", "MPLBACKEND": ""})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "None"


def test_maps_draw_on_the_given_axes_and_return_them():
    snapshot = random_packing(np.random.default_rng(3), 8, 8)
    result = forcechains.find_force_chains(snapshot)
    assert result.chains, "the packing should have chains"
    figure = Figure()
    left, right = figure.subplots(1, 2)
    assert forcechains.plot_chains(snapshot, result, ax=left) is left
    assert forcechains.plot_sigma3(snapshot, result, ax=right) is right
    assert left.get_title() == "Force chains" and len(left.lines) + len(left.collections) >= len(result.chains)
    assert right.collections and len(figure.axes) == 3  # the colour bar's own Axes


def test_evolution_draws_three_axes():
    figure = Figure()
    axes = figure.subplots(1, 3)
    rows = {"fraction_high_stress": [0.4, 0.42], "fraction_in_chains": [0.2, 0.25], "n_chains": [100, 90],
            "mean_length": [4.6, 4.7]}
    assert list(forcechains.plot_evolution([0.0, 1.0], rows, axes=axes)) == list(axes)
    assert all(ax.lines or ax.collections for ax in axes)
