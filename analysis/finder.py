"""`find_force_chains`: the whole method of Peters et al. (2005) on one snapshot."""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .chains import cluster_chains, find_links, start_order, strong_network, walk_chains
from .lib.readonly import read_only
from .readings import (
    VERTICAL_AXIS,
    banded_strong_network,
    check_readings,
    reorder_starts,
    step3_candidates,
    volume_reading,
)
from .snapshot import Snapshot
from .stats import chain_statistics, strong_network_structure
from .stress import ISOTROPIC_TOL, particle_stress, principal_stresses

BRANCHING = ("paper", "all")
ARRAY_FIELDS = ("ids", "sigma", "sigma1", "sigma3", "direction", "direction_defined", "high_stress", "chain_id",
                "chain_members", "chain_offsets")
"""The result arrays of `ForceChains`: read-only views (writing into one raises ValueError)."""
JSON_ITEMS = 1 << 14
"""Array items per piece of `ForceChains.iter_json`."""


@dataclass(frozen=True)
class ForceChains:
    """Result of `find_force_chains`; arrays indexed like the snapshot's particles, read-only (`ARRAY_FIELDS`).

    Attributes
    ----------
    alpha : float, degrees
        Search angle used.
    branching : {"paper", "all"}
        Chain rule used (see `find_force_chains`).
    ids : (N,) int64
        Particle ids.
    sigma : (N, d, d) float64, Pa (N/m per unit thickness in 2D)
        Symmetric particle stress, eq. (1), tension positive.
    sigma1, sigma3 : (N,) float64, same unit
        Major and minor (most compressive) principal stress, eqs. (2)-(3).
    direction : (N, d) float64
        Unit sigma3 axis v3 (first non-zero component positive); NaN where
        undefined.
    direction_defined : (N,) bool
    high_stress : (N,) bool
        Strong network, eq. (5).
    chain_id : (N,) int64
        Index into `chains`, -1 for particles in no chain.
    chain_members : (C,) int64
        Particle ids of all chains, chain after chain, each ordered along
        the chain from the end of its backward walk to the end of its
        forward walk.
    chain_offsets : (n_chains + 1,) int64
        Chain k is ``chain_members[chain_offsets[k]:chain_offsets[k + 1]]``.
    n_links : int
        Links of eqs. (6)-(7).
    stats : dict
        See `analysis.stats.chain_statistics`, and ``strong_network``
        (`analysis.stats.strong_network_structure`); with a `step3` other
        than ``"walk"``, also ``n_step3_dropped``.
    step3 : {"walk", "literal", "fixed-point", "linked"}
        Reading of Section V step 3 used (`find_force_chains`).
    start : {"stress", "id", "random"}
        Start order of Section V step 4(a) used.
    start_seed : int
        Seed of ``start="random"``.
    strong_bands : int
        Horizontal bands of the eq. (5) mean (1: the global mean).
    mean_filter : bool
        Only highly stressed particles could link (eq. 5, the paper); False:
        every particle with a defined direction could.
    volume : {"auto", "disk", "sphere", "array"}
        Volume rule of eq. (1) (`analysis.readings.volume_reading`):
        ``"auto"`` where it is the dimension's own (disk in 2D, sphere in
        3D), else the rule used; ``"array"`` for volumes given per particle.
    per_unit_thickness : bool
        True when the 2D disk volumes of eq. (1) took 1 m of thickness for
        want of one (no ``thickness`` given, none in the snapshot): the
        stresses are then N/m, per unit thickness; otherwise Pa.
    """

    alpha: float
    branching: str
    ids: np.ndarray
    sigma: np.ndarray
    sigma1: np.ndarray
    sigma3: np.ndarray
    direction: np.ndarray
    direction_defined: np.ndarray
    high_stress: np.ndarray
    chain_id: np.ndarray
    chain_members: np.ndarray
    chain_offsets: np.ndarray
    n_links: int
    stats: dict
    step3: str = "walk"
    start: str = "stress"
    start_seed: int = 0
    strong_bands: int = 1
    mean_filter: bool = True
    volume: str = "auto"
    per_unit_thickness: bool = False

    def __post_init__(self) -> None:
        for name in ARRAY_FIELDS:
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @cached_property
    def chains(self) -> list[np.ndarray]:
        """Particle ids of each chain, in order along it: a list of (L,) int64 arrays."""
        return np.split(self.chain_members, self.chain_offsets[1:-1]) if self.chain_offsets.size > 1 else []

    def readings(self) -> dict:
        """The readings of Section V that differ from the defaults, as JSON keys.

        ``step3``, ``start`` (with ``start_seed`` when ``"random"``),
        ``strong_bands``, ``branching``, ``mean_filter`` (``false``) and
        ``volume`` (eq. 1's rule), each only when not the default, so that a
        default analysis' document is unchanged. With `alpha`, they are every
        option that changes the chains or the stresses (apart from a uniform
        disk thickness).
        """
        keys: dict = {}
        if self.step3 != "walk":
            keys["step3"] = self.step3
        if self.start != "stress":
            keys["start"] = self.start
            if self.start == "random":
                keys["start_seed"] = self.start_seed
        if self.strong_bands != 1:
            keys["strong_bands"] = self.strong_bands
        if self.branching != "paper":
            keys["branching"] = self.branching
        if not self.mean_filter:
            keys["mean_filter"] = False
        if self.volume != "auto":
            keys["volume"] = self.volume
        return keys

    def to_json(self) -> dict:
        """The JSON document of `forcechains analyze` (the user guide's run-folder page, "Outputs")."""
        return {
            "alpha": self.alpha,
            **self.readings(),
            "stats": self.stats,
            "chains": [chain.tolist() for chain in self.chains],
            "particles": {
                "id": self.ids.tolist(),
                "sigma3": self.sigma3.tolist(),
                "high_stress": self.high_stress.tolist(),
                "chain": self.chain_id.tolist(),
            },
        }

    def iter_json(self, labels: Mapping[str, object] | None = None) -> Iterator[str]:
        """The text of ``json.dumps({**labels, **self.to_json()})``, piece by piece, without building the document.

        The arrays are encoded `JSON_ITEMS` at a time by `json.dumps` itself
        (so floats are written by ``repr``, NaN as ``NaN``, exactly as the
        whole document would be); only one piece is in memory at once.

        Parameters
        ----------
        labels : mapping, optional
            Keys put before the analysis (``{"depth": 0.03}``); a key of the
            analysis itself keeps the analysis' value, at the label's place.

        Yields
        ------
        str
            Consecutive pieces of the JSON text.
        """
        particles = {"id": self.ids, "sigma3": self.sigma3, "high_stress": self.high_stress, "chain": self.chain_id}
        document = {**(labels or {}), "alpha": self.alpha, **self.readings(), "stats": self.stats, "chains": None,
                    "particles": None}
        yield "{"
        for k, (key, value) in enumerate(document.items()):
            if key == "chains":
                yield (", " if k else "") + json.dumps({key: None})[1:-5]
                yield from self._iter_chains()
            elif key == "particles":
                yield (", " if k else "") + json.dumps({key: None})[1:-5] + "{"
                for j, (name, values) in enumerate(particles.items()):
                    yield (", " if j else "") + json.dumps(name) + ": "
                    yield from _iter_array(values)
                yield "}"
            else:
                yield (", " if k else "") + json.dumps({key: value})[1:-1]
        yield "}"

    def _iter_chains(self) -> Iterator[str]:
        """``json.dumps([chain.tolist() for chain in self.chains])`` in pieces of about `JSON_ITEMS` ids."""
        offsets, n_chains = self.chain_offsets, self.chain_offsets.size - 1
        yield "["
        first = 0
        while first < n_chains:
            last = max(first + 1, int(np.searchsorted(offsets, offsets[first] + JSON_ITEMS, side="right")) - 1)
            last = min(last, n_chains)
            ids = self.chain_members[offsets[first] : offsets[last]].tolist()
            bounds = (offsets[first : last + 1] - offsets[first]).tolist()
            chains = [ids[start:stop] for start, stop in zip(bounds, bounds[1:])]
            yield (", " if first else "") + json.dumps(chains)[1:-1]
            first = last
        yield "]"


def _iter_array(values: np.ndarray) -> Iterator[str]:
    """``json.dumps(values.tolist())`` of a 1-D array in pieces of `JSON_ITEMS` items."""
    yield "["
    for start in range(0, values.shape[0], JSON_ITEMS):
        yield (", " if start else "") + json.dumps(values[start : start + JSON_ITEMS].tolist())[1:-1]
    yield "]"


def find_force_chains(
    snapshot: Snapshot,
    alpha: float = 45.0,
    volume: str | np.ndarray = "auto",
    thickness: float | None = None,
    isotropic_tol: float = ISOTROPIC_TOL,
    min_length: int = 3,
    branching: str = "paper",
    region: np.ndarray | None = None,
    mean_filter: bool = True,
    step3: str = "walk",
    start: str = "stress",
    start_seed: int = 0,
    strong_bands: int = 1,
) -> ForceChains:
    """Particle stress, principal stress, strong network, links and chains.

    Parameters
    ----------
    snapshot : Snapshot
        Validated input (`Snapshot.validate`).
    alpha : float, degrees
        Search angle of eqs. (6)-(7), 0 to 90; 45 in the paper.
    volume, thickness
        Particle volume rule of eq. (1), see `analysis.stress.particle_volumes`
        (``"auto"``: disk in 2D, sphere in 3D; ``"sphere"`` on 2D data takes
        V = 4/3 pi r^3, m^3, and gives Pa whatever the thickness); thickness
        (m) None: the snapshot's (``snapshot.thickness``: a run folder's
        scene, via `analysis.read_run`), else 1 m.
    isotropic_tol : float
        Relative eigenvalue gap below which sigma3 has no direction.
    min_length : int
        Fewest particles in a chain (3, Section IV).
    branching : {"paper", "all"}
        ``"paper"``: the walks of Section V, one branch per chain (the
        documentation's method pages, "How chains are found"); ``"all"``: every connected cluster of
        linked particles is a chain, branches included
        (`analysis.chains.cluster_chains`).
    region : (N,) bool, optional
        Analyse only these particles (`analysis.region`): their stresses
        still sum all their contacts, but the eq. (5) mean is taken over the
        region, only region particles are highly stressed or in chains, and
        the statistics count the region (contacts: both ends inside).
    mean_filter : bool
        True (the paper, step 2 of Section V): only highly stressed particles
        (eq. 5) can link. False: every particle with a defined direction can,
        which is what the Force-Chain Finder of Ejtehadi et al. does in
        practice (the documentation's validation page, "Against the
        Force-Chain Finder"); `high_stress`
        still reports eq. (5).
    step3 : {"walk", "literal", "fixed-point", "linked"}
        Section V step 3 (drop highly stressed particles with fewer than two
        highly stressed contact neighbours). ``"walk"`` (default, the
        project's reading): not applied, the walk's minimum length does its
        work. ``"literal"``: applied once before the walk; ``"fixed-point"``:
        repeated until nothing drops; ``"linked"``: counting only the
        neighbours linked by eqs. (6)-(7), one pass
        (`analysis.readings.step3_candidates`). Dropped particles stay
        `high_stress` but are in no chain; ``stats["n_step3_dropped"]``
        counts them.
    start : {"stress", "id", "random"}
        Section V step 4(a), the start particles' order: ``|sigma3|``
        descending, ties by id (default); id ascending; or a permutation
        from ``numpy.random.default_rng(start_seed)``
        (`analysis.readings.reorder_starts`).
    start_seed : int
        Seed of ``start="random"``, >= 0.
    strong_bands : int
        Eq. (5) with its mean taken per horizontal band: the (region's)
        particles split into this many bands of equal height by y between
        the lowest and highest centre (`analysis.readings.banded_strong_network`).
        1 (default): the mean over all particles.

    Returns
    -------
    ForceChains
        Per-particle stress (eq. 1), principal stresses and sigma3 axis
        (eqs. 2-4), the strong network (eq. 5), the chains (eqs. 6-7,
        Section V) and their statistics (``stats``).

    Raises
    ------
    ValueError
        For an unknown `volume`, `branching`, `step3` or `start`, a negative
        `start_seed`, `strong_bands` < 1, or a `region` that is not a
        non-empty (N,) boolean mask.

    See Also
    --------
    track_chains : the chains of consecutive snapshots related.
    analysis.io.csvfile.read_csv, analysis.io.lammps.read_lammps : snapshots from files.

    Examples
    --------
    Five disks of unit radius in a row, pressed end to end by 10 N at each
    contact, and three unloaded ones (`analysis.testing.normal_contacts`).
    A middle disk carries two contacts, an end disk one, so eq. (1) gives
    sigma3 = -2 x 10 N x 1 m / (pi 1 m^2 x 1 m) = -6.37 N/m^2 in the middle
    and half that at the ends (tension positive: compression is negative);
    the eq. (5) mean over the eight disks is 3.18, so the three middle disks
    are highly stressed, and they form one chain of three.

    >>> import numpy as np
    >>> import forcechains
    >>> from analysis.testing import chain_pairs, line, normal_contacts
    >>> snapshot = normal_contacts(line([0, 0], [2, 0], 5), np.ones(5),
    ...                            chain_pairs(range(5)), np.full(4, 10.0), spectators=3)
    >>> result = forcechains.find_force_chains(snapshot, alpha=45.0)
    >>> np.round(result.sigma3[:5], 2).tolist()
    [-3.18, -6.37, -6.37, -6.37, -3.18]
    >>> result.high_stress.tolist()
    [False, True, True, True, False, False, False, False]
    >>> result.stats["n_chains"], [chain.tolist() for chain in result.chains]
    (1, [[2, 3, 4]])
    """
    check_readings(step3, start, start_seed, strong_bands)
    sigma = particle_stress(snapshot, volume, thickness)
    principal = principal_stresses(sigma, isotropic_tol)
    inside = np.ones(snapshot.n_particles, dtype=bool) if region is None else np.asarray(region, dtype=bool)
    if inside.shape != (snapshot.n_particles,) or not inside.any():
        raise ValueError("region must be a non-empty boolean mask over the particles")
    if strong_bands == 1:
        high = strong_network(principal.sigma3, inside)
    else:
        high = banded_strong_network(principal.sigma3, snapshot.positions[:, VERTICAL_AXIS], strong_bands, inside)
    candidate = (high if mean_filter else inside) & principal.defined
    if step3 == "walk":
        links = find_links(snapshot, principal.direction, candidate, alpha)
    else:
        kept, links = step3_candidates(snapshot, principal.direction, candidate, alpha, step3)
    order = reorder_starts(start_order(principal.sigma3, snapshot.ids, links), snapshot.ids, start, start_seed)
    if branching == "paper":
        walks = walk_chains(links, order, min_length)
    elif branching == "all":
        walks = cluster_chains(links, order, min_length)
    else:
        raise ValueError(f"branching must be one of {BRANCHING}, got {branching!r}")
    stats = chain_statistics(
        principal.sigma3[inside],
        high[inside],
        principal.defined[inside],
        np.diff(walks.offsets),
        n_contacts=int(np.count_nonzero(inside[snapshot.pairs].all(axis=1))),
        n_wall_contacts=int(np.count_nonzero(inside[snapshot.wall_particles])),
        n_links=links.count,
        min_length=min_length,
    )
    stats["strong_network"] = strong_network_structure(high, snapshot.pairs, walks.chain_id)
    if step3 != "walk":
        stats["n_step3_dropped"] = int(np.count_nonzero(candidate & ~kept))
    return ForceChains(
        alpha=float(alpha),
        branching=branching,
        ids=snapshot.ids,
        sigma=sigma,
        sigma1=principal.sigma1,
        sigma3=principal.sigma3,
        direction=principal.direction,
        direction_defined=principal.defined,
        high_stress=high,
        chain_id=walks.chain_id,
        chain_members=snapshot.ids[walks.members],
        chain_offsets=walks.offsets,
        n_links=links.count,
        stats=stats,
        step3=step3,
        start=start,
        start_seed=int(start_seed),
        strong_bands=int(strong_bands),
        mean_filter=bool(mean_filter),
        volume=volume_reading(volume, snapshot.dimension),
        per_unit_thickness=bool(snapshot.dimension == 2 and volume_reading(volume, 2) in ("auto", "disk")
                                and thickness is None and snapshot.thickness is None),
    )
