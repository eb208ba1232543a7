"""Chains through time in a run folder (`forcechains track RUN`): ``RUN/analysis/`` and the snapshots -> ``RUN/tracks/``.

The chains of every analysed depth (``RUN/analysis/depth-*.json``, so that a
run is analysed once) with the particle positions of the run's snapshots
(``RUN/snapshots/depth-*.npz``, for the chain centres, orientations and the
window) are tracked twice with `analysis.tracking.track_chains`:

* **whole bed**: every chain of the analysis (the analysis region's only,
  when the run was analysed with ``--region``: its documents say so);
* **under the punch**: the same chains, restricted at each depth to those
  *more than half* of whose particles' centres lie in a window, tracked as a
  run of their own. The window is the report's (`analysis.region.under_punch_box`:
  three punch widths wide and deep, down from 5% of the bed height above
  its surface) moving down with the punch (depth x bed height), or a box
  given with ``--region`` (fixed, or following the punch). A chain that
  moves out of the window *ends* there and one that moves in *begins*; the
  under-punch ``events.csv`` counts them (``ends_leaving``: ends under the
  punch whose chain does not end in the whole bed, ``begins_entering`` the
  same for begins), so that the breakdown of chains can be told from their
  drift across the window's edge.

The chains stay those of the analysis: the window selects chains, it does
not re-run the finder (no second eq. (5) mean), so every chain under the
punch is a chain of the whole bed, with the same particles.

Files (`write_run_tracks`; names in `analysis.runs.folder`), in ``RUN/tracks/``
and ``RUN/tracks/under-punch/``: ``tracks.csv`` (one row per chain per
depth), ``events.csv`` (one row per transition), ``lifetimes.csv`` (one row
per track), ``survival.csv`` (one row per depth), ``particles.csv`` (steps
in a chain per particle), ``age-map.png``, ``events.png``; and
``RUN/tracks/tracking.json`` (the threshold, the depths, the window).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..region import Box, box_mask, chains_mostly_inside, lowered, under_punch_box
from .folder import (
    ANALYSIS_DIR,
    TRACKING_FILE,
    TRACKS_DIR,
    UNDER_PUNCH_DIR,
    depth_name,
    read_run_analyses,
    read_run_scene,
    read_snapshot_file,
    snapshot_path,
    write_atomically,
)
from ..tracking import MIN_OVERLAP, ChainStep, ChainTracks, csv_text, track_chains


__all__ = ["MAJORITY_RULE", "CROSSING_COLUMNS", "RunTracks", "window_at", "run_steps", "track_run", "track_steps",
    "steps_in_window", "track_tables", "write_run_tracks", "step_index", "pooled_matching_rate", "has_tracks", "read_track_table",
    "read_tracking"]

MAJORITY_RULE = "a chain is under the punch at a depth when more than half of its particles' centres are in the window"
CROSSING_COLUMNS = ("ends_leaving", "begins_entering")
"""Extra columns of the under-punch events.csv: ends and begins that are chains crossing the window's edge."""


@dataclass(frozen=True)
class RunTracks:
    """The tracks of one run folder, of the whole bed and under the punch.

    Attributes
    ----------
    folder : Path
    whole : ChainTracks
        Every chain of the analysis, labelled by depth (fraction of the bed height).
    under : ChainTracks
        The chains under the punch (module docstring).
    under_chains : tuple of (C_t,) int64
        Per depth, the index among that depth's chains of `whole` of each
        chain of `under` (in chain order).
    steps : tuple of ChainStep
        The whole bed's steps (with positions, m).
    window : Box
        The window under the punch at depth 0, m.
    follow_punch : bool
        The window moves down by depth x `bed_height`.
    bed_height : float, m
    default_window : bool
        The window is the report's (not given with ``--region``).
    analysis_region : dict or None
        The ``region`` of the analysis documents (``--region`` of ``forcechains analyze``), if any.
    """

    folder: Path
    whole: ChainTracks
    under: ChainTracks
    under_chains: tuple[np.ndarray, ...]
    steps: tuple[ChainStep, ...]
    window: Box
    follow_punch: bool
    bed_height: float
    default_window: bool
    analysis_region: dict | None

    def window_at(self, depth: float) -> tuple[np.ndarray, np.ndarray]:
        """The window's (lower, upper) corners at `depth` (fraction of the bed height), m."""
        return window_at(self.window, depth, self.bed_height, self.follow_punch)

    def crossings(self) -> dict[str, np.ndarray]:
        """Per transition, (S - 1,) int64: `CROSSING_COLUMNS`.

        ``ends_leaving``: chains under the punch that end there while their
        whole-bed chain does not end (it moves out of the window, or its
        continuation lies mostly outside); ``begins_entering``: the same for
        chains that begin under the punch.
        """
        whole, under = self.whole.rows, self.under.rows
        first_row = np.searchsorted(whole["step"], np.arange(self.whole.labels.shape[0]))
        whole_row = first_row[under["step"]] + np.concatenate(self.under_chains).astype(np.int64)
        transitions = self.whole.labels.shape[0] - 1
        leaving = (under["departure"] == "ends") & (whole["departure"][whole_row] != "ends")
        entering = (under["arrival"] == "begins") & (whole["arrival"][whole_row] != "begins")
        counts = (np.bincount(under["step"][leaving], minlength=transitions)[:transitions],
                  np.bincount(under["step"][entering] - 1, minlength=transitions))
        return dict(zip(CROSSING_COLUMNS, counts))

    def settings(self) -> dict:
        """The content of ``tracking.json``: how these tracks were made."""
        lower, upper = self.window
        return {
            "min_overlap": self.whole.min_overlap,
            "depths": self.whole.labels.tolist(),
            "window": {"lower": list(lower), "upper": list(upper), "follow_punch": self.follow_punch,
                       "default": self.default_window, "rule": MAJORITY_RULE},
            "analysis_region": self.analysis_region,
        }


def window_at(window: Box, depth: float, bed_height: float, follow_punch: bool) -> tuple[np.ndarray, np.ndarray]:
    """The (lower, upper) corners, m, at `depth` (fraction of `bed_height`, m) of a `window` given at depth 0."""
    return lowered(window, depth * bed_height if follow_punch else 0.0)


def run_steps(folder: Path) -> tuple[list[ChainStep], dict | None]:
    """The chains of every analysed depth of a run folder, with positions; and the analysis region, if any.

    Raises
    ------
    InputError
        No analysis (naming the command that makes it); fewer than two
        analysed depths; a depth without its snapshot; a snapshot whose
        particle ids differ from its analysis's.
    """
    documents = read_run_analyses(folder)
    if len(documents) < 2:
        names = ", ".join(f"{ANALYSIS_DIR}/{depth_name(d['depth'])}.json" for d in documents)
        raise InputError(f"{folder}: tracking needs at least two snapshots, got {len(documents)} ({names}); "
                         "no tracks written")
    steps = []
    for document in documents:
        file = snapshot_path(folder, document["depth"])
        if not file.exists():
            raise InputError(f"{file}: missing; tracking takes the particle positions from the run's snapshots")
        _, snapshot = read_snapshot_file(file)
        if not np.array_equal(snapshot.ids, document["particles"]["id"]):
            raise InputError(f"{file}: its particle ids are not those of {ANALYSIS_DIR}/{depth_name(document['depth'])}"
                             f".json; analyse the run again (`forcechains analyze {folder}`)")
        steps.append(ChainStep.from_document(document, positions=snapshot.positions))
    return steps, documents[0].get("region")


def track_run(folder: Path, min_overlap: float = MIN_OVERLAP, window: Box | None = None,
              follow_punch: bool = True) -> RunTracks:
    """Track the chains of an analysed run folder, whole bed and under the punch.

    Parameters
    ----------
    folder : Path
        A run folder analysed by ``forcechains analyze RUN``.
    min_overlap : float
        Overlap coefficient from which chains of consecutive depths are related, in [0, 1].
    window : Box, optional
        The window under the punch at depth 0, m (default: the report's,
        `analysis.region.under_punch_box`).
    follow_punch : bool
        Move the window down with the punch.

    Raises
    ------
    InputError
        As `run_steps`; particle ids that differ between depths (naming
        both and some of the ids); a window of another dimension than the run.
    """
    scene = read_run_scene(folder)
    steps, analysis_region = run_steps(folder)
    default = window is None
    try:
        return track_steps(folder, steps, under_punch_box(scene) if default else window, float(scene["box"]["bed_height"]),
                           follow_punch, min_overlap, default, analysis_region)
    except InputError as error:
        raise InputError(f"{folder}: {error}") from None


def track_steps(folder: Path, steps: list[ChainStep], window: Box, bed_height: float, follow_punch: bool = True,
                min_overlap: float = MIN_OVERLAP, default_window: bool = False,
                analysis_region: dict | None = None) -> RunTracks:
    """Track `steps` (labelled by depth, with positions), whole bed and under the punch; see `track_run`.

    Parameters
    ----------
    folder : Path
        The run folder the tracks belong to (where `write_run_tracks` writes them).
    steps : list of ChainStep
    window : Box
        At depth 0, m.
    bed_height : float, m
    follow_punch, min_overlap
        As `track_run`.
    default_window : bool
        `window` is the report's.
    analysis_region : dict, optional
        The analysis documents' ``region``.
    """
    dimension = steps[0].positions.shape[1] if steps and steps[0].positions is not None else None
    if dimension is not None and any(len(corner) != dimension for corner in window):
        raise InputError(f"the window {window} has not the run's {dimension} dimensions")
    whole = track_chains(steps, min_overlap)
    under_steps, under_chains = steps_in_window(steps, window, bed_height, follow_punch)
    under = track_chains(under_steps, min_overlap)
    return RunTracks(folder, whole, under, tuple(under_chains), tuple(steps), window, follow_punch, bed_height,
                     default_window, analysis_region)


def steps_in_window(steps: list[ChainStep], window: Box, bed_height: float,
                    follow_punch: bool) -> tuple[list[ChainStep], list[np.ndarray]]:
    """The steps restricted to their chains under the punch (`MAJORITY_RULE`), and which chains those are.

    Parameters
    ----------
    steps : list of ChainStep
        With positions (m), labelled by depth (fraction of `bed_height`).
    window : Box
        At depth 0, m.
    bed_height : float, m
    follow_punch : bool
        Move the window down by depth x `bed_height`.

    Returns
    -------
    steps : list of ChainStep
    chains : list of (C_t,) int64
        Per step, the indices of the kept chains among the step's chains.
    """
    kept_steps, kept_chains = [], []
    for step in steps:
        inside = box_mask(step.positions, *window_at(window, step.label, bed_height, follow_punch))
        kept = np.flatnonzero(chains_mostly_inside(step.chains, step.ids, inside))
        kept_chains.append(kept)
        kept_steps.append(ChainStep(step.label, step.ids, [step.chains[k] for k in kept], step.sigma3, step.positions))
    return kept_steps, kept_chains


def track_tables(tracks: ChainTracks) -> dict[str, dict[str, np.ndarray]]:
    """The tables of one tracking by file name (`analysis.runs.folder.TRACK_TABLES`), as dicts of columns."""
    labels = tracks.labels
    lifetimes = tracks.lifetimes
    initial = lifetimes["first_step"] == 0
    steps = np.arange(labels.shape[0])
    present = (lifetimes["last_step"][initial][None, :] >= steps[:, None]).sum(axis=1)
    return {
        "tracks.csv": tracks.rows,
        "events.csv": tracks.events,
        "lifetimes.csv": {**lifetimes, "first_label": labels[lifetimes["first_step"]],
                          "last_label": labels[lifetimes["last_step"]]},
        "survival.csv": {"step": steps, "label": labels, "present": present, "survival": tracks.survival},
        "particles.csv": {"id": tracks.particle_ids, "steps_in_chain": tracks.particle_steps_in_chain,
                          "fraction_of_steps": tracks.particle_steps_in_chain / labels.shape[0]},
    }


def write_run_tracks(run: RunTracks) -> Path:
    """Write the tables of ``RUN/tracks/`` and ``tracking.json`` (module docstring); return the folder.

    The figures (``age-map.png``, ``events.png``) are `forcechains.figures.tracks.draw_run_tracks`'.
    """
    out = run.folder / TRACKS_DIR
    for folder, tracks, extra in ((out, run.whole, {}), (out / UNDER_PUNCH_DIR, run.under, run.crossings())):
        tables = track_tables(tracks)
        tables["events.csv"] = {**tables["events.csv"], **extra}
        for name, table in tables.items():
            write_atomically(folder / name, csv_text(table))
    write_atomically(out / TRACKING_FILE, json.dumps(run.settings(), indent=1) + "\n")
    return out


def step_index(labels: np.ndarray, depth: float, folder: Path) -> int:
    """The index of `depth` among the tracked `labels`; InputError naming them if it is none."""
    found = np.flatnonzero(np.isclose(labels, depth, rtol=0.0, atol=5e-5))
    if not found.size:
        shown = ", ".join(f"{100 * label:g}%" for label in labels)
        raise InputError(f"{folder}: no tracked depth {100 * depth:g}% (the depths are {shown})")
    return int(found[0])


def pooled_matching_rate(events: dict[str, np.ndarray]) -> float | None:
    """Share of all chains at the start of the transitions of `events` that are continued; None without chains.

    `events` holds ``n_chains_from`` and ``matching_rate`` per transition
    (`ChainTracks.events`, or events.csv read back).
    """
    chains = np.asarray(events["n_chains_from"], dtype=float)
    if not chains.sum():
        return None
    return float(np.nansum(np.asarray(events["matching_rate"], dtype=float) * chains) / chains.sum())


def has_tracks(folder: Path) -> bool:
    """Whether ``forcechains track`` has written ``RUN/tracks/`` (its ``events.csv``)."""
    return (folder / TRACKS_DIR / "events.csv").exists()


def read_track_table(folder: Path, name: str, under_punch: bool = False) -> dict[str, np.ndarray]:
    """One table of ``RUN/tracks/`` (``under-punch/`` with `under_punch`) as columns.

    Numeric columns are float64 (NaN where empty or ``nan``), ``True``/``False``
    columns bool, the others str.

    Raises
    ------
    InputError
        When the file is missing (naming the command that makes it).
    """
    file = folder / TRACKS_DIR / (UNDER_PUNCH_DIR if under_punch else "") / name
    try:
        with open(file, newline="") as stream:
            rows = list(csv.reader(stream))
    except FileNotFoundError:
        raise InputError(f"{file}: missing; run `forcechains track {folder}` first") from None
    return {column[0]: _column(column[1:]) for column in zip(*rows)} if rows else {}


def read_tracking(folder: Path) -> dict:
    """``RUN/tracks/tracking.json`` (`RunTracks.settings`)."""
    return json.loads((folder / TRACKS_DIR / TRACKING_FILE).read_text())


def _column(values: tuple[str, ...]) -> np.ndarray:
    """One CSV column's text as bool (all True/False), float64 (empty: NaN) or str."""
    if values and all(value in ("True", "False") for value in values):
        return np.array([value == "True" for value in values])
    try:
        return np.array([float(value) if value else np.nan for value in values], dtype=float)
    except ValueError:
        return np.array(values)
