"""Chain tracking: follow each force chain from one snapshot (step) to the next.

The project's rules (for the README section "How chains are tracked"), in short:

* Chains a (step t) and b (step t+1) sharing s = |a ∩ b| particle ids are
  *related* when s >= 1 and the overlap coefficient s / min(|a|, |b|) is at
  least `min_overlap` (`MIN_OVERLAP` = 0.5); their Jaccard index is
  J = s / (|a| + |b| - s).
* Every connected component of the bipartite graph of related chains is one
  *event*; with p chains of step t and q of step t+1 it ``ends`` (1, 0),
  ``begins`` (0, 1), ``persists``, ``grows`` or ``shrinks`` (1, 1: equal,
  longer, shorter), ``splits`` (1, >= 2), ``merges`` (>= 2, 1) or
  ``rearranges`` (>= 2, >= 2). The change in the number of chains is split
  into the contributions of ends, begins, splits, merges and rearrangements;
  each is the sum of q - p over the events of its class, so they add up to it.
* The *continuation* of a transition is the one-to-one pairing of related
  chains that maximises the sum of J. A continued chain keeps its track; every
  other chain starts a new one. Tracks are numbered in order of first
  appearance (within a step, in chain index order).

Choices where the rules leave room
----------------------------------
* A chain must have at least one particle: an empty chain is an `InputError`
  (the finder never makes one, and it would have no centre, no orientation
  and no overlap with anything). A particle listed twice in the same chain is
  an `InputError` too, as is a particle in two chains.
* Ids and chain members must be integer arrays (an array of floats is an
  `InputError`, not silently truncated); `sigma3` must have shape (N,) and
  `positions` (N, 2) or (N, 3).
* `min_overlap` must lie in [0, 1]; 0 relates every pair sharing a particle.
  The overlap test is ``s / min(|a|, |b|) >= min_overlap`` on the correctly
  rounded quotient, so a ratio equal to a decimal threshold (3/10 at 0.3)
  passes.
* Ties between optimal continuations: where one side of a component has a
  single chain, the related pair of largest J is taken, ties by smallest
  (chain at t, chain at t+1); otherwise `scipy.optimize.linear_sum_assignment`
  decides.
* Survival is NaN at every step when step 0 has no chains (the fraction of
  zero tracks is undefined), as the matching rate is NaN for a transition from
  a step without chains.
* The count columns of `ChainTracks.events` follow `EVENT_COUNT_COLUMNS`
  (persists, grows, shrinks, splits, merges, ends, begins, rearranges); the
  arrival and departure classes also take the values `INITIAL` (the chains of
  step 0) and `FINAL` (the chains of the last step).
* The results are read-only: every array of a `ChainTracks` is made
  non-writeable (the dicts holding them are plain dicts).
"""

from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .errors import InputError
from .finder import ForceChains

MIN_OVERLAP = 0.5
"""Default overlap coefficient from which two chains of consecutive steps are related."""

CLASSES = ("ends", "begins", "persists", "grows", "shrinks", "splits", "merges", "rearranges")
"""Event classes, in the order of the rules; a class code is an index into this tuple."""

INITIAL, FINAL = "initial", "final"
"""Arrival class of the chains of step 0, departure class of those of the last step."""

EVENT_COUNT_COLUMNS = ("persists", "grows", "shrinks", "splits", "merges", "ends", "begins", "rearranges")
"""Order of the per-class event counts in `ChainTracks.events` and events.csv."""

CONTRIBUTIONS = ("ends", "begins", "splits", "merges", "rearranges")
"""Classes whose contribution to the change in the number of chains is reported (``from_<class>``)."""

_CLASS_NAMES = np.array((*CLASSES, INITIAL, FINAL))
_INITIAL_CODE, _FINAL_CODE = len(CLASSES), len(CLASSES) + 1
_SHOWN_IDS = 5


@dataclass(frozen=True, eq=False)
class ChainStep:
    """The chains of one snapshot: the input of `track_chains`.

    Attributes
    ----------
    label : float
        Where the step is: the depth as a fraction of the bed height, or a
        timestep.
    ids : (N,) int64
        Particle ids, unique; the same set at every step of a run (any order).
    chains : list of (L,) int64
        Particle ids of each chain, in order along it; chain k is
        ``chains[k]``. A particle is in at most one chain.
    sigma3 : (N,) float64, Pa (N/m per unit thickness in 2D), or None
        Minor principal stress, indexed like `ids`, tension positive.
    positions : (N, d) float64, m, or None
        Particle centres, indexed like `ids`, d = 2 or 3.
    """

    label: float
    ids: np.ndarray
    chains: list[np.ndarray]
    sigma3: np.ndarray | None = None
    positions: np.ndarray | None = None

    def __post_init__(self) -> None:
        label = float(self.label)
        name = f"step (label {label!r})"
        ids = _id_array(self.ids, f"{name}: ids")
        chains = [_id_array(chain, f"{name}: chain {k}") for k, chain in enumerate(self.chains)]
        empty = next((k for k, chain in enumerate(chains) if chain.size == 0), None)
        if empty is not None:
            raise InputError(f"{name}: chain {empty} is empty")
        n = ids.shape[0]
        fields = {
            "label": label,
            "ids": ids,
            "chains": chains,
            "sigma3": _float_array(self.sigma3, f"{name}: sigma3", (n,)),
            "positions": _float_array(self.positions, f"{name}: positions", (n, 2), (n, 3)),
        }
        for key, value in fields.items():
            object.__setattr__(self, key, value)

    @classmethod
    def from_result(cls, result: ForceChains, label: float, positions: np.ndarray | None = None) -> ChainStep:
        """The step of a `find_force_chains` result.

        Parameters
        ----------
        result : ForceChains
        label : float
            Depth fraction or timestep of the snapshot.
        positions : (N, d) float64, m, optional
            Particle centres, indexed like ``result.ids`` (the snapshot's
            ``positions``), for the chain centres and orientations.
        """
        return cls(label, result.ids, result.chains, result.sigma3, positions)

    @classmethod
    def from_document(cls, document: dict, label: float | None = None,
                      positions: np.ndarray | None = None) -> ChainStep:
        """The step of an analysis JSON document (README, "Output (`--json`)").

        Parameters
        ----------
        document : dict
            With ``chains`` and ``particles.id`` (and ``particles.sigma3`` if
            present), as written by ``forcechains analyze``.
        label : float, optional
            Default: the document's ``depth`` if present, else its
            ``timestep``.
        positions : (N, d) float64, m, optional
            Particle centres, indexed like ``particles.id``.

        Raises
        ------
        InputError
            A missing key, or no label to be found.
        """
        if label is None:
            label = document["depth"] if "depth" in document else document.get("timestep")
        if label is None:
            raise InputError("analysis document has neither a depth nor a timestep: pass label=")
        try:
            particles, chains = document["particles"], document["chains"]
            ids = particles["id"]
        except KeyError as error:
            raise InputError(f"analysis document lacks {error}") from None
        return cls(label, ids, chains, particles.get("sigma3"), positions)


class Continuation(NamedTuple):
    """The continuation of one transition t -> t+1 (the optimal one-to-one pairing).

    Attributes
    ----------
    pairs : (k, 2) int64
        Continued (chain index at t, chain index at t+1), by the first column.
    total_jaccard : float
        Sum of the Jaccard indices of the pairs, the maximised quantity.
    """

    pairs: np.ndarray
    total_jaccard: float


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
        return _csv(self.rows)

    def events_csv(self) -> str:
        """events.csv: a header line and one line per transition of `events`."""
        return _csv(self.events)


def track_chains(steps: Sequence[ChainStep | ForceChains], min_overlap: float = MIN_OVERLAP) -> ChainTracks:
    """Follow the chains of a run through its steps.

    Parameters
    ----------
    steps : sequence of ChainStep or ForceChains
        In order; a `ForceChains` result at position i is the step labelled i
        (without positions, so without centres and orientations).
    min_overlap : float
        Overlap coefficient from which chains of consecutive steps are
        related, in [0, 1].

    Returns
    -------
    ChainTracks

    Raises
    ------
    InputError
        Fewer than two steps; a step whose id set differs from that of step
        0; a duplicate id; a chain member that is not an id of its step; a
        particle in two chains (or twice in one); `min_overlap` outside
        [0, 1].
    """
    steps = _as_steps(steps)
    if not 0.0 <= min_overlap <= 1.0:
        raise InputError(f"min_overlap must be in [0, 1], got {min_overlap!r}")
    prepared = _prepare(steps)
    transitions = [_transition(before, after, min_overlap) for before, after in itertools.pairwise(prepared)]
    tracks, ages = _identities([step.lengths.shape[0] for step in prepared], transitions)
    labels = np.array([step.label for step in steps])
    rows = _rows(steps, prepared, transitions, tracks, ages)
    lifetimes = _lifetimes(rows["step"], rows["track"], rows["age"], len(steps))
    return ChainTracks(
        labels=_read_only(labels),
        rows=_read_only(rows),
        events=_read_only(_events(labels, prepared, transitions)),
        continuations=tuple(Continuation(_read_only(t.pairs), t.total_jaccard) for t in transitions),
        lifetimes=_read_only(lifetimes),
        survival=_read_only(_survival(lifetimes["last_step"][: tracks[0].shape[0]], len(steps))),
        particle_ids=_read_only(prepared[0].sorted_ids),
        particle_steps_in_chain=_read_only(sum((step.chain_of_particle >= 0).astype(np.int64) for step in prepared)),
        min_overlap=float(min_overlap),
    )


class _Prepared(NamedTuple):
    """One validated step, its chains as flat arrays.

    The (M,) *member* arrays list the particles of all chains, chain after
    chain, each in order along its chain. Particle *indices* run over the ids
    of step 0 in ascending order (the same set at every step); *local*
    indices index the step's own arrays (`ChainStep.ids`, ...).
    """

    sorted_ids: np.ndarray  # (N,) int64, ascending
    lengths: np.ndarray  # (C,) int64
    offsets: np.ndarray  # (C + 1,) int64: chain k is members offsets[k] to offsets[k + 1] - 1
    chain_of_member: np.ndarray  # (M,) int64
    particle: np.ndarray  # (M,) int64, particle index of each member
    local: np.ndarray  # (M,) int64, local index of each member
    chain_of_particle: np.ndarray  # (N,) int64 by particle index, -1: in no chain


class _Transition(NamedTuple):
    """Events and continuation of one transition t -> t+1."""

    departure: np.ndarray  # (C_t,) class code of each chain of step t
    arrival: np.ndarray  # (C_t+1,) class code of each chain of step t+1
    counts: np.ndarray  # (len(CLASSES),) events per class
    contributions: np.ndarray  # (len(CLASSES),) sum of q - p per class
    pairs: np.ndarray  # (k, 2) continued chain indices
    total_jaccard: float


def _as_steps(steps: Sequence[ChainStep | ForceChains]) -> list[ChainStep]:
    """The steps as `ChainStep`s, a `ForceChains` labelled by its position."""
    converted = [ChainStep.from_result(step, float(index)) if isinstance(step, ForceChains) else step
                 for index, step in enumerate(steps)]
    if len(converted) < 2:
        raise InputError(f"tracking needs at least two snapshots, got {len(converted)}")
    wrong = next((step for step in converted if not isinstance(step, ChainStep)), None)
    if wrong is not None:
        raise TypeError(f"steps must be ChainStep or ForceChains, got {type(wrong).__name__} "
                        "(an analysis JSON document goes through ChainStep.from_document)")
    return converted


def _id_array(values, what: str) -> np.ndarray:
    """`values` as a (n,) int64 array; InputError if not 1-D integers."""
    array = np.asarray(values)
    if array.size == 0 and array.ndim == 1:
        return np.zeros(0, dtype=np.int64)
    if array.ndim != 1 or array.dtype.kind not in "iu":
        raise InputError(f"{what} must be a 1-D array of integer ids, got shape {array.shape} of {array.dtype}")
    return array.astype(np.int64, copy=False)


def _float_array(values, what: str, *shapes: tuple[int, ...]) -> np.ndarray | None:
    """`values` as float64 of one of `shapes` (None stays None); InputError otherwise."""
    if values is None:
        return None
    array = np.asarray(values, dtype=np.float64)
    if array.shape not in shapes:
        raise InputError(f"{what} must have shape {' or '.join(map(str, shapes))}, got {array.shape}")
    return array


def _step_name(index: int, step: ChainStep) -> str:
    return f"step {index} (label {step.label!r})"


def _some(ids: np.ndarray) -> str:
    """Up to `_SHOWN_IDS` of `ids` for a message."""
    shown = ", ".join(map(str, ids[:_SHOWN_IDS].tolist()))
    return f" ({shown}{', ...' if ids.shape[0] > _SHOWN_IDS else ''})" if ids.shape[0] else ""


def _prepare(steps: list[ChainStep]) -> list[_Prepared]:
    """Validate the steps (rules, "Input") and flatten their chains."""
    orders = _id_orders(steps)
    reference = steps[0].ids[orders[0]]
    return [_flatten(step, _step_name(index, step), reference, order)
            for index, (step, order) in enumerate(zip(steps, orders))]


def _id_orders(steps: list[ChainStep]) -> list[np.ndarray]:
    """Per step, the (N,) order that sorts its ids.

    A step that lists the same ids as the step before, in the same order,
    takes its order (and its checks) as they are.

    Raises
    ------
    InputError
        A duplicate id; an id set unlike that of step 0.
    """
    orders, reference = [], None
    for index, step in enumerate(steps):
        if index and np.array_equal(step.ids, steps[index - 1].ids):
            orders.append(orders[-1])
            continue
        name = _step_name(index, step)
        order = np.argsort(step.ids)
        sorted_ids = step.ids[order]
        duplicate = np.flatnonzero(np.diff(sorted_ids) == 0)
        if duplicate.size:
            raise InputError(f"{name}: duplicate particle id {sorted_ids[duplicate[0]]}")
        if reference is None:
            reference = sorted_ids
        elif not np.array_equal(sorted_ids, reference):
            only_here = np.setdiff1d(sorted_ids, reference, assume_unique=True)
            only_first = np.setdiff1d(reference, sorted_ids, assume_unique=True)
            first = _step_name(0, steps[0])
            raise InputError(
                f"{name} has other particle ids than {first}: {only_here.shape[0]} only in {name}{_some(only_here)}, "
                f"{only_first.shape[0]} only in {first}{_some(only_first)}"
            )
        orders.append(order)
    return orders


def _flatten(step: ChainStep, name: str, sorted_ids: np.ndarray, order: np.ndarray) -> _Prepared:
    """The chains of a step as flat arrays.

    Raises
    ------
    InputError
        A chain member that is not an id of the step; a particle in two
        chains, or twice in one.
    """
    lengths = np.fromiter(map(len, step.chains), dtype=np.int64, count=len(step.chains))
    members = np.concatenate(step.chains) if step.chains else np.zeros(0, dtype=np.int64)
    chain_of_member = np.repeat(np.arange(lengths.shape[0]), lengths)
    by_id = np.argsort(members)
    member_ids = members[by_id]
    found = np.searchsorted(sorted_ids, member_ids)  # ascending keys: a fast search
    known = found < sorted_ids.shape[0]
    known[known] = sorted_ids[found[known]] == member_ids[known]
    if not known.all():
        bad = by_id[np.flatnonzero(~known)[0]]
        raise InputError(f"{name}: chain {chain_of_member[bad]} has particle id {members[bad]}, "
                         "which is not an id of the step")
    repeated = np.flatnonzero(np.diff(member_ids) == 0)
    if repeated.size:
        first, second = np.sort(chain_of_member[by_id[repeated[0]:repeated[0] + 2]])
        where = f"twice in chain {first}" if first == second else f"in chains {first} and {second}"
        raise InputError(f"{name}: particle id {member_ids[repeated[0]]} is {where}")
    particle = np.empty_like(found)
    particle[by_id] = found
    chain_of_particle = np.full(sorted_ids.shape[0], -1, dtype=np.int64)
    chain_of_particle[particle] = chain_of_member
    return _Prepared(sorted_ids, lengths, np.concatenate(([0], np.cumsum(lengths))), chain_of_member, particle,
                     order[particle], chain_of_particle)


def _related_pairs(before: _Prepared, after: _Prepared, min_overlap: float) -> tuple[np.ndarray, ...]:
    """The related pairs of chains of two consecutive steps.

    Returns
    -------
    a, b : (E,) int64
        Chain indices at t and t+1, ascending by (a, b).
    jaccard : (E,) float64
    """
    chain_after = after.chain_of_particle[before.particle]
    both = chain_after >= 0
    n_after = max(after.lengths.shape[0], 1)
    key, shared = np.unique(before.chain_of_member[both] * n_after + chain_after[both], return_counts=True)
    a, b = np.divmod(key, n_after)
    length_a, length_b = before.lengths[a], after.lengths[b]
    related = shared / np.minimum(length_a, length_b) >= min_overlap
    jaccard = shared / (length_a + length_b - shared)
    return a[related], b[related], jaccard[related]


def _components(a: np.ndarray, b: np.ndarray, n_before: int, n_after: int) -> tuple[int, np.ndarray, np.ndarray]:
    """Connected components of the bipartite graph of the related pairs (a, b).

    Returns
    -------
    n_components : int
    component_before, component_after : (C_t,), (C_t+1,) int
        Component of each chain of steps t and t+1.
    """
    n = n_before + n_after
    graph = coo_matrix((np.ones(a.shape[0]), (a, n_before + b)), shape=(n, n))
    n_components, component = connected_components(graph, directed=False)
    return n_components, component[:n_before], component[n_before:]


def _classify(p: np.ndarray, q: np.ndarray, growth: np.ndarray) -> np.ndarray:
    """Class code (index into `CLASSES`) of components with p chains at t, q at t+1 and `growth` in total length."""
    single = (p == 1) & (q == 1)
    conditions = {
        "ends": (p == 1) & (q == 0),
        "begins": (p == 0) & (q == 1),
        "persists": single & (growth == 0),
        "grows": single & (growth > 0),
        "shrinks": single & (growth < 0),
        "splits": (p == 1) & (q >= 2),
        "merges": (p >= 2) & (q == 1),
        "rearranges": (p >= 2) & (q >= 2),
    }
    return np.select([conditions[name] for name in CLASSES], np.arange(len(CLASSES)))


def _transition(before: _Prepared, after: _Prepared, min_overlap: float) -> _Transition:
    """Relations, events and continuation of one transition."""
    a, b, jaccard = _related_pairs(before, after, min_overlap)
    n_components, component_before, component_after = _components(a, b, before.lengths.shape[0],
                                                                   after.lengths.shape[0])
    p = np.bincount(component_before, minlength=n_components)
    q = np.bincount(component_after, minlength=n_components)
    growth = (np.bincount(component_after, weights=after.lengths, minlength=n_components)
              - np.bincount(component_before, weights=before.lengths, minlength=n_components))
    code = _classify(p, q, growth)
    chosen = _continuation(a, b, jaccard, component_before[a], np.minimum(p, q) >= 2)
    return _Transition(
        departure=code[component_before],
        arrival=code[component_after],
        counts=np.bincount(code, minlength=len(CLASSES)),
        contributions=np.bincount(code, weights=q - p, minlength=len(CLASSES)).astype(np.int64),
        pairs=np.stack([a[chosen], b[chosen]], axis=1),
        total_jaccard=float(jaccard[chosen].sum()),
    )


def _continuation(a: np.ndarray, b: np.ndarray, jaccard: np.ndarray, component: np.ndarray,
                  crossing: np.ndarray) -> np.ndarray:
    """Indices of the related pairs in a one-to-one pairing of maximal total Jaccard, by chain at t.

    Parameters
    ----------
    a, b, jaccard : (E,)
        Related pairs, see `_related_pairs`.
    component : (E,) int64
        Component of each pair.
    crossing : (K,) bool
        Components with at least two chains on each side.

    Where one side of a component is a single chain, a one-to-one pairing
    makes at most one pair there, so the best is the pair of largest J; only
    the crossing components need an assignment.
    """
    order = np.lexsort((-jaccard, component))
    start = np.flatnonzero(np.diff(component[order], prepend=-1))
    best = order[start]
    needs_assignment = crossing[component[best]]
    bounds = np.append(start, order.shape[0])
    chosen = [best[~needs_assignment]]
    for first, stop in zip(bounds[:-1][needs_assignment], bounds[1:][needs_assignment]):
        pairs = order[first:stop]
        chosen.append(pairs[_assignment(a[pairs], b[pairs], jaccard[pairs])])
    chosen = np.concatenate(chosen)
    return chosen[np.argsort(a[chosen], kind="stable")]


def _assignment(a: np.ndarray, b: np.ndarray, jaccard: np.ndarray) -> np.ndarray:
    """Indices of the pairs (a, b) that `linear_sum_assignment` takes to maximise the sum of J."""
    _, row = np.unique(a, return_inverse=True)
    _, column = np.unique(b, return_inverse=True)
    weight = np.zeros((row.max() + 1, column.max() + 1))
    weight[row, column] = jaccard
    pair = np.full(weight.shape, -1)
    pair[row, column] = np.arange(a.shape[0])
    chosen = pair[linear_sum_assignment(weight, maximize=True)]
    return chosen[chosen >= 0]  # an unrelated pair (weight 0) is no continuation


def _identities(n_chains: list[int], transitions: list[_Transition]) -> tuple[list[np.ndarray], list[np.ndarray]]:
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


def _rows(steps: list[ChainStep], prepared: list[_Prepared], transitions: list[_Transition],
          tracks: list[np.ndarray], ages: list[np.ndarray]) -> dict[str, np.ndarray]:
    """The per-chain-per-step table, see `ChainTracks.rows`."""
    arrivals = [np.full(prepared[0].lengths.shape[0], _INITIAL_CODE)] + [t.arrival for t in transitions]
    departures = [t.departure for t in transitions] + [np.full(prepared[-1].lengths.shape[0], _FINAL_CODE)]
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
    rows["arrival"], rows["departure"] = _CLASS_NAMES[rows["arrival"]], _CLASS_NAMES[rows["departure"]]
    return rows


def _chain_means(values: np.ndarray | None, flat: _Prepared) -> np.ndarray:
    """(C, ...) mean over each chain of `values` (M, ...), given for its members in order; NaN if None."""
    if values is None:
        return np.full(flat.lengths.shape[0], np.nan)
    sums = np.add.reduceat(values, flat.offsets[:-1], axis=0)
    return sums / flat.lengths.reshape(-1, *(1,) * (values.ndim - 1))


def _centres(positions: np.ndarray | None, flat: _Prepared) -> np.ndarray:
    """(C, 3) mean position of each chain's particles, m; NaN without positions, z NaN in 2D."""
    centre = np.full((flat.lengths.shape[0], 3), np.nan)
    if positions is not None:
        centre[:, :positions.shape[1]] = _chain_means(positions[flat.local], flat)
    return centre


def _orientations(positions: np.ndarray | None, flat: _Prepared) -> np.ndarray:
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


def _events(labels: np.ndarray, prepared: list[_Prepared], transitions: list[_Transition]) -> dict[str, np.ndarray]:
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


def _read_only(value):
    """`value` (an array, or a dict of arrays) made non-writeable."""
    for array in value.values() if isinstance(value, dict) else (value,):
        array.flags.writeable = False
    return value


def _csv(table: dict[str, np.ndarray]) -> str:
    """CSV text of a dict of equal-length columns: a header, floats at full precision (repr)."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(table)
    writer.writerows(zip(*(column.tolist() for column in table.values())))
    return text.getvalue()
