"""The figures of ``forcechains track`` (``RUN/tracks/``, and the same under the punch): age maps and event counts.

`analysis.runs.tracks.write_run_tracks` writes the tables; `draw_run_tracks`
draws, for the whole bed and the window under the punch, ``age-map.png``
(the chains at one depth by how much indentation their track has lasted,
the window dashed) and ``events.png`` (`forcechains.figures.paper.chain_events`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.runs.folder import TRACKS_DIR, UNDER_PUNCH_DIR, read_snapshot_file, snapshot_path
from analysis.runs.tracks import RunTracks, step_index
from analysis.snapshot import Snapshot
from analysis.tracking import ChainTracks

from . import paper


def draw_run_tracks(run: RunTracks, age_depth: float | None = None) -> Path:
    """Draw the figures of ``RUN/tracks/`` (module docstring); return the folder.

    Parameters
    ----------
    run : RunTracks
    age_depth : float, optional
        Depth (fraction of the bed height) of the age maps; default the
        deepest. It must be one of the tracked depths.
    """
    labels = run.whole.labels
    index = labels.shape[0] - 1 if age_depth is None else step_index(labels, age_depth, run.folder)
    out = run.folder / TRACKS_DIR
    _, snapshot = read_snapshot_file(snapshot_path(run.folder, labels[index]))
    window = run.window_at(labels[index])
    whole_map = paper.Window.around(snapshot)
    under_map = paper.Window(window[0][0], window[1][0], window[0][1], window[1][1], "under the punch")
    region_note = " (chains of the analysis region)" if run.analysis_region else ""
    for folder, tracks, chains, view in (
        (out, run.whole, list(range(len(run.steps[index].chains))), whole_map),
        (out / UNDER_PUNCH_DIR, run.under, run.under_chains[index].tolist(), under_map),
    ):
        where = view.name + region_note
        _age_map(folder / "age-map.png", snapshot, run, tracks, index, chains, view, window,
                 f"Chains at {100 * labels[index]:g}% indentation by track age, {where}")
        paper.chain_events(folder / "events.png", tracks.events,
                           f"Chain events between snapshots, {where} (min overlap {tracks.min_overlap:g})")
    return out


def _age_map(path: Path, snapshot: Snapshot, run: RunTracks, tracks: ChainTracks, index: int, whole_chains: list[int],
             view: paper.Window, window: tuple[np.ndarray, np.ndarray], title: str) -> None:
    """The age map of step `index`: `whole_chains` (indices among the whole bed's chains) by track age."""
    at_step = tracks.rows["step"] == index
    age_steps = tracks.rows["age"][at_step]
    age_percent = 100 * (tracks.labels[index] - tracks.labels[index - age_steps])
    chains = [run.steps[index].chains[k] for k in whole_chains]
    paper.chain_ages(path, snapshot, chains, age_percent, view, title, outline=window)
