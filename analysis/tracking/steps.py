"""The input of chain tracking: one step's chains (`ChainStep`), validated and flattened for the transitions."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..finder import ForceChains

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
        """The step of an analysis JSON document (docs/guide/run-folders.md, "Output (``--json``)").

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

class Prepared(NamedTuple):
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

def as_steps(steps: Sequence[ChainStep | ForceChains]) -> list[ChainStep]:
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

def prepare(steps: list[ChainStep]) -> list[Prepared]:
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

def _flatten(step: ChainStep, name: str, sorted_ids: np.ndarray, order: np.ndarray) -> Prepared:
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
    return Prepared(sorted_ids, lengths, np.concatenate(([0], np.cumsum(lengths))), chain_of_member, particle,
                     order[particle], chain_of_particle)
