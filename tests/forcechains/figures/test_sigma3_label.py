"""The |sigma3| colour bar says the unit eq. (1) gave: N/m per unit thickness only when no thickness was known."""

from __future__ import annotations

import dataclasses

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from analysis import find_force_chains  # noqa: E402
from analysis.testing import synthetic_packing  # noqa: E402
from forcechains.figures import plot_sigma3  # noqa: E402


def colourbar_label(snapshot, **options) -> str:
    figure, ax = plt.subplots()
    plot_sigma3(snapshot, find_force_chains(snapshot, **options), ax=ax)
    label = figure.axes[-1].get_ylabel()
    plt.close(figure)
    return label


def test_the_label_follows_the_thickness():
    snapshot = synthetic_packing(60, seed=1)
    assert snapshot.thickness is None
    assert colourbar_label(snapshot) == "|sigma3| (N/m, per unit thickness)"
    assert colourbar_label(snapshot, thickness=0.0254) == "|sigma3| (Pa)"
    assert colourbar_label(dataclasses.replace(snapshot, thickness=0.0254)) == "|sigma3| (Pa)"
    assert colourbar_label(snapshot, volume="sphere") == "|sigma3| (Pa)"
