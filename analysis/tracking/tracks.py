"""Tracks through a run: identities, ages, lifetimes, survival and the per-chain and per-transition tables."""

from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..finder import ForceChains
from ..lib.readonly import read_only
from .events import (
    CLASS_NAMES,
    CLASSES,
    CONTRIBUTIONS,
    EVENT_COUNT_COLUMNS,
    FINAL_CODE,
    INITIAL_CODE,
    MIN_OVERLAP,
    Continuation,
    Transition,
    transition_between,
)
from .steps import ChainStep, Prepared, as_steps, prepare


@dataclass(frozen=True, eq=False)
class ChainTracks:
    """Result of `track_chains`; every array is read-only.

    S steps, T tracks, R = total number of chains over all steps (rows), P
    particles.

    Attributes
    ----------
    labels : (S,) float64
        Step labels.
    rows : dict of (R,) arrays
        One row per chain per step, by step then chain index (tracks.csv):
        ``step``, ``chain``, ``track``, ``age`` (steps since its track
        began), ``length`` (particles): int64; ``label``: float64;
        ``arrival``, ``departure``: str (`CLASSES`, `INITIAL`, `FINAL`);
        ``centre_x``, ``centre_y``, ``centre_z`` (m; mean position of its
        particles, NaN without positions, ``centre_z`` NaN in 2D),
        ``mean_abs_sigma3`` (Pa, N/m per unit thickness in 2D; NaN without sigma3), ``orientation_deg``
        (degrees in [0, 180) of the end-to-end vector's xy part from +x; NaN
        without positions or where that part is zero): float64.
    events : dict of (S - 1,) arrays
        One row per transition (events.csv): ``step_from`` (int64),
        ``label_from``, ``label_to`` (float64), ``n_chains_from``,
        ``n_chains_to``, the event count of each class
        (`EVENT_COUNT_COLUMNS`), the contributions ``from_<class>`` of
        `CONTRIBUTIONS` and their sum ``change`` (= n_chains_to -
        n_chains_from): int64; ``matching_rate`` (fraction of the chains of
        step t that are continued, NaN when step t has none): float64.
    continuations : tuple of S - 1 `Continuation`
    lifetimes : dict of (T,) arrays
        ``track``, ``first_step``, ``last_step``, ``lifetime`` (steps
        spanned, >= 1): int64; ``censored`` (reaches the last step): bool.
    survival : (S,) float64
        Fraction of the tracks of step 0 still present at each step (NaN
        when step 0 has no chains).
    particle_ids : (P,) int64
        Particle ids, ascending.
    particle_steps_in_chain : (P,) int64
        Number of steps in which each of `particle_ids` is in a chain.
    min_overlap : float
        The relation threshold used.
    """

    labels: np.ndarray
    rows: dict[str, np.ndarray]
    events: dict[str, np.ndarray]
    continuations: tuple[Continuation, ...]
    lifetimes: dict[str, np.ndarray]
    survival: np.ndarray
    particle_ids: np.ndarray
    particle_steps_in_chain: np.ndarray
    min_overlap: float

    def tracks_csv(self) -> str:
        """tracks.csv: a header line and one line per row of `rows`."""
        return csv_text(self.rows)

    def events_csv(self) -> str:
        """events.csv: a header line and one line per transition of `events`."""
        return csv_text(self.events)

def track_chains(steps: Sequence[ChainStep | ForceChains], min_overlap: float = MIN_OVERLAP) -> ChainTracks:
    """Follow the chains of a run through its steps.

    Parameters
    ----------
    steps : sequence of ChainStep or ForceChains
        In order; a `ForceChains` result at position i is the step labelled i
        (without positions, so without centres and orientations).
    min_overlap : float
        Overlap coefficient ``|A & B| / min(|A|, |B|)`` of two chains' particle
        sets from which chains of consecutive steps are related, in [0, 1]
        (default 0.5).

    Returns
    -------
    ChainTracks
        One row per chain per step (its track, age, arrival and departure
        class), the events of each transition, the tracks' lifetimes and the
        survival of the tracks of step 0.

    Raises
    ------
    InputError
        Fewer than two steps; a step whose id set differs from that of step
        0; a duplicate id; a chain member that is not an id of its step; a
        particle in two chains (or twice in one); `min_overlap` outside
        [0, 1].

    See Also
    --------
    find_force_chains : the chains of one snapshot.
    analysis.runs.tracks.track_run : a run folder's steps (``forcechains track RUN``).

    Examples
    --------
    Eight particles at two depths: the chain 1-2-3-4 moves up by one
    particle (overlap 3/4: it persists, same track) and a chain 6-7-8 begins.

    >>> import numpy as np
    >>> from analysis import ChainStep, track_chains
    >>> ids = np.arange(1, 9)
    >>> steps = [ChainStep(0.00, ids, [np.array([1, 2, 3, 4])]),
    ...          ChainStep(0.01, ids, [np.array([2, 3, 4, 5]), np.array([6, 7, 8])])]
    >>> tracks = track_chains(steps)
    >>> tracks.rows["track"].tolist()
    [0, 0, 1]
    >>> tracks.rows["arrival"].tolist(), tracks.rows["departure"].tolist()
    (['initial', 'persists', 'begins'], ['persists', 'final', 'final'])
    >>> tracks.lifetimes["lifetime"].tolist(), tracks.survival.tolist()
    ([2, 1], [1.0, 1.0])
    """
    steps = as_steps(steps)
    if not 0.0 <= min_overlap <= 1.0:
        raise InputError(f"min_overlap must be in [0, 1], got {min_overlap!r}")
    prepared = prepare(steps)
    transitions = [transition_between(before, after, min_overlap) for before, after in itertools.pairwise(prepared)]
    tracks, ages = _identities([step.lengths.shape[0] for step in prepared], transitions)
    labels = np.array([step.label for step in steps])
    rows = _rows(steps, prepared, transitions, tracks, ages)
    lifetimes = _lifetimes(rows["step"], rows["track"], rows["age"], len(steps))
    return ChainTracks(
        labels=read_only(labels),
        rows=read_only(rows),
        events=read_only(_events(labels, prepared, transitions)),
        continuations=tuple(Continuation(read_only(t.pairs), t.total_jaccard) for t in transitions),
        lifetimes=read_only(lifetimes),
        survival=read_only(_survival(lifetimes["last_step"][: tracks[0].shape[0]], len(steps))),
        particle_ids=read_only(prepared[0].sorted_ids),
        particle_steps_in_chain=read_only(sum((step.chain_of_particle >= 0).astype(np.int64) for step in prepared)),
        min_overlap=float(min_overlap),
    )

def _identities(n_chains: list[int], transitions: list[Transition]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Track id and age of every chain of every step (one (C,) int64 array each per step)."""
    tracks, ages = [np.arange(n_chains[0])], [np.zeros(n_chains[0], dtype=np.int64)]
    next_track = n_chains[0]
    for n, transition in zip(n_chains[1:], transitions):
        before, after = transition.pairs.T
        track, age = np.full(n, -1), np.zeros(n, dtype=np.int64)
        track[after], age[after] = tracks[-1][before], ages[-1][before] + 1
        new = np.flatnonzero(track < 0)
        track[new] = next_track + np.arange(new.shape[0])
        next_track += new.shape[0]
        tracks.append(track)
        ages.append(age)
    return tracks, ages

def _lifetimes(step: np.ndarray, track: np.ndarray, age: np.ndarray, n_steps: int) -> dict[str, np.ndarray]:
    """First and last step, lifetime and censoring of each track, from the rows' (R,) columns."""
    lifetime = np.bincount(track)
    first = np.empty(lifetime.shape[0], dtype=np.int64)
    first[track] = step - age  # the same value from every row of a track
    last = first + lifetime - 1
    return {"track": np.arange(lifetime.shape[0]), "first_step": first, "last_step": last, "lifetime": lifetime,
            "censored": last == n_steps - 1}

def _survival(last_step: np.ndarray, n_steps: int) -> np.ndarray:
    """Fraction of the tracks of step 0 (their last steps `last_step`) present at each step."""
    if last_step.shape[0] == 0:
        return np.full(n_steps, np.nan)
    present = np.cumsum(np.bincount(last_step, minlength=n_steps)[::-1])[::-1]
    return present / last_step.shape[0]

def _rows(steps: list[ChainStep], prepared: list[Prepared], transitions: list[Transition],
          tracks: list[np.ndarray], ages: list[np.ndarray]) -> dict[str, np.ndarray]:
    """The per-chain-per-step table, see `ChainTracks.rows`."""
    arrivals = [np.full(prepared[0].lengths.shape[0], INITIAL_CODE)] + [t.arrival for t in transitions]
    departures = [t.departure for t in transitions] + [np.full(prepared[-1].lengths.shape[0], FINAL_CODE)]
    parts = []
    for index, (step, flat) in enumerate(zip(steps, prepared)):
        n = flat.lengths.shape[0]
        centre = _centres(step.positions, flat)
        parts.append({
            "step": np.full(n, index),
            "label": np.full(n, step.label),
            "chain": np.arange(n),
            "track": tracks[index],
            "age": ages[index],
            "length": flat.lengths,
            "arrival": arrivals[index],
            "departure": departures[index],
            "centre_x": centre[:, 0],
            "centre_y": centre[:, 1],
            "centre_z": centre[:, 2],
            "mean_abs_sigma3": _chain_means(None if step.sigma3 is None else np.abs(step.sigma3[flat.local]), flat),
            "orientation_deg": _orientations(step.positions, flat),
        })
    rows = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    rows["arrival"], rows["departure"] = CLASS_NAMES[rows["arrival"]], CLASS_NAMES[rows["departure"]]
    return rows

def _chain_means(values: np.ndarray | None, flat: Prepared) -> np.ndarray:
    """(C, ...) mean over each chain of `values` (M, ...), given for its members in order; NaN if None."""
    if values is None:
        return np.full(flat.lengths.shape[0], np.nan)
    sums = np.add.reduceat(values, flat.offsets[:-1], axis=0)
    return sums / flat.lengths.reshape(-1, *(1,) * (values.ndim - 1))

def _centres(positions: np.ndarray | None, flat: Prepared) -> np.ndarray:
    """(C, 3) mean position of each chain's particles, m; NaN without positions, z NaN in 2D."""
    centre = np.full((flat.lengths.shape[0], 3), np.nan)
    if positions is not None:
        centre[:, :positions.shape[1]] = _chain_means(positions[flat.local], flat)
    return centre

def _orientations(positions: np.ndarray | None, flat: Prepared) -> np.ndarray:
    """(C,) angle in [0, 180) degrees of each chain's end-to-end vector's xy part from +x.

    NaN without positions or where that part is zero.
    """
    if positions is None:
        return np.full(flat.lengths.shape[0], np.nan)
    vector = positions[flat.local[flat.offsets[1:] - 1], :2] - positions[flat.local[flat.offsets[:-1]], :2]
    angle = np.mod(np.degrees(np.arctan2(vector[:, 1], vector[:, 0])), 180.0)
    angle[angle >= 180.0] = 0.0  # a tiny negative angle rounds to 180 under mod
    angle[~vector.any(axis=1)] = np.nan
    return angle

def _events(labels: np.ndarray, prepared: list[Prepared], transitions: list[Transition]) -> dict[str, np.ndarray]:
    """The per-transition table, see `ChainTracks.events`."""
    n_chains = np.array([flat.lengths.shape[0] for flat in prepared])
    counts = np.stack([t.counts for t in transitions])
    contributions = np.stack([t.contributions for t in transitions])
    continued = np.array([t.pairs.shape[0] for t in transitions])
    matching_rate = np.full(continued.shape[0], np.nan)
    np.divide(continued, n_chains[:-1], out=matching_rate, where=n_chains[:-1] > 0)
    return {
        "step_from": np.arange(len(transitions)),
        "label_from": labels[:-1],
        "label_to": labels[1:],
        "n_chains_from": n_chains[:-1],
        "n_chains_to": n_chains[1:],
        **{name: counts[:, CLASSES.index(name)] for name in EVENT_COUNT_COLUMNS},
        **{f"from_{name}": contributions[:, CLASSES.index(name)] for name in CONTRIBUTIONS},
        "change": np.diff(n_chains),
        "matching_rate": matching_rate,
    }


def csv_text(table: dict[str, np.ndarray]) -> str:
    """CSV text of a dict of equal-length columns: a header, floats at full precision (repr)."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(table)
    writer.writerows(zip(*(column.tolist() for column in table.values())))
    return text.getvalue()
