"""The `Snapshot` container: one state of a granular packing and its contacts.

Every reader (CSV, LAMMPS, LIGGGHTS, a run folder) produces a `Snapshot`, and
every analysis takes one. It is a plain container of NumPy arrays in SI
units; `Snapshot.validate` is the one place where its consistency is checked.

Conventions
-----------
* ``d`` is the dimension, 2 or 3; ``N`` particles, ``M`` particle-particle
  contacts, ``K`` particle-wall contacts.
* ``forces[c]`` is the force on particle ``pairs[c, 0]`` due to particle
  ``pairs[c, 1]``; the second particle receives its opposite (Newton's third
  law). ``wall_forces[k]`` is the force of wall ``wall_ids[k]`` on particle
  ``wall_particles[k]``.
* Walls have negative ids. A run folder of this project uses -1 for the
  bottom wall, -2 for the side walls and -3 for the punch.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .errors import InputError

Labeller = Callable[[int], str]
"""Maps a row index of one array family to a human-readable place, e.g.
``"contacts.csv, line 7"``; used by readers to make `validate` errors point
into the user's file."""


def _index_label(kind: str) -> Labeller:
    return lambda k: f"{kind} {k}"


@dataclass
class Where:
    """How `Snapshot.validate` names the row of a problem.

    Each member maps an index into the particle, pair-contact or wall-contact
    arrays to a place the user can find (a file and line).
    """

    particle: Labeller = field(default_factory=lambda: _index_label("particle index"))
    pair: Labeller = field(default_factory=lambda: _index_label("contact index"))
    wall: Labeller = field(default_factory=lambda: _index_label("wall contact index"))


@dataclass(frozen=True)
class Provenance:
    """How a reader made a `Snapshot` from its files: what a user should know about the reading.

    Attributes
    ----------
    timestep : int or None
        The timestep of the frame read (dump files), None where the source has none (CSV).
    boundary : tuple of str or None
        The source's boundary flags as LAMMPS writes them (``"pp"``, ``"ff"``,
        ``"fm"`` ...), those of the snapshot's axes first, then those of any
        axis the reading dropped (a 2D run's z); None where the source has none.
    notes : tuple of str
        One sentence per decision or drop a user must know of (zero-force
        rows dropped, a flat z read as 2D, frames skipped), for the summary.
    dropped_zero_force : dict of str to int
        Rows dropped because their force is exactly zero in every component:
        ``{"pairs": M0, "walls": K0}`` (`analysis.io.assemble`).
    plane : str or None
        The plane a 3D file was read in (``"xy"``: its z was the same for
        every particle, or ``--plane``), None where the file's own dimension was kept.
    """

    timestep: int | None = None
    boundary: tuple[str, ...] | None = None
    notes: tuple[str, ...] = ()
    dropped_zero_force: dict = field(default_factory=dict)
    plane: str | None = None

    def with_notes(self, notes: tuple[str, ...]) -> "Provenance":
        """A copy with `notes` put before this one's (a stream's notes before its frame's)."""
        return dataclasses.replace(self, notes=tuple(notes) + self.notes)

    def to_json(self) -> dict:
        """The ``reading`` block of an analysis document: the fields that are set."""
        out: dict = {}
        if self.timestep is not None:
            out["timestep"] = self.timestep
        if self.plane is not None:
            out["plane"] = self.plane
        if self.dropped_zero_force:
            out["dropped_zero_force"] = dict(self.dropped_zero_force)
        if self.notes:
            out["notes"] = list(self.notes)
        return out


ARRAY_FIELDS = (
    "ids", "positions", "radii", "pairs", "forces", "contact_points", "wall_particles", "wall_ids", "wall_forces",
    "wall_points", "box", "periodic", "velocities", "total_forces", "masses",
)
"""The `Snapshot` fields that are arrays (what an NPZ snapshot file holds)."""


@dataclass
class Snapshot:
    """One state of a packing: particles, their contacts and wall contacts.

    Attributes
    ----------
    ids : (N,) int64
        Particle ids, unique, as the engine numbered them.
    positions : (N, d) float64, m
        Particle centres.
    radii : (N,) float64, m
        Particle radii, > 0.
    pairs : (M, 2) int64
        Particle-particle contacts as indices (not ids) into the particle
        arrays; each contact appears once.
    forces : (M, d) float64, N
        Total contact force (normal + tangential) on ``pairs[:, 0]`` due to
        ``pairs[:, 1]``.
    contact_points : (M, d) float64, m, or None
        Contact points; where None, and on a row of NaN (the point of that
        contact not given), the analysis puts the contact on the line of
        centres (see `analysis.stress.particle_stress`).
    wall_particles : (K,) int64
        Indices of the particles touching a wall.
    wall_ids : (K,) int64
        Negative wall ids.
    wall_forces : (K, d) float64, N
        Force of the wall on the particle.
    wall_points : (K, d) float64, m
        Contact points on the walls (required: a wall has no centre).
    box : (d, 2) float64, m, or None
        Lower and upper box bounds per axis.
    periodic : (d,) bool or None
        Which axes are periodic (needs ``box``); branch vectors and contact
        offsets then use the minimum image.
    velocities : (N, d) float64, m/s, or None
        Particle velocities, where the source has them.
    total_forces : (N, d) float64, N, or None
        The total force on each particle as the engine computed it (LAMMPS'
        per-atom ``fx fy fz``: contacts, walls and body forces), where the
        source has it; read by the force-balance check
        (`analysis.balance.force_balance`), not by the analysis.
    masses : (N,) float64, kg, or None
        Particle masses, where the source has them (body forces of the
        force-balance check).
    thickness : float, m, or None
        Disk thickness of a 2D snapshot (``V = pi r^2 t`` in eq. 1): a run
        folder's snapshots carry their scene's. None: the analysis' default
        (1 m, stress per unit thickness) unless the caller gives one.
    provenance : Provenance or None
        How a reader made the snapshot (timestep, boundary flags, what it
        dropped or decided); None for snapshots built in code.
    """

    ids: np.ndarray
    positions: np.ndarray
    radii: np.ndarray
    pairs: np.ndarray
    forces: np.ndarray
    contact_points: np.ndarray | None = None
    wall_particles: np.ndarray | None = None
    wall_ids: np.ndarray | None = None
    wall_forces: np.ndarray | None = None
    wall_points: np.ndarray | None = None
    box: np.ndarray | None = None
    periodic: np.ndarray | None = None
    velocities: np.ndarray | None = None
    total_forces: np.ndarray | None = None
    masses: np.ndarray | None = None
    thickness: float | None = None
    provenance: Provenance | None = None

    def __post_init__(self) -> None:
        self.ids = np.asarray(self.ids, dtype=np.int64)
        self.positions = np.asarray(self.positions, dtype=np.float64)
        self.radii = np.asarray(self.radii, dtype=np.float64)
        d = self.positions.shape[1] if self.positions.ndim == 2 else 0
        self.pairs = np.asarray(self.pairs, dtype=np.int64).reshape(-1, 2)
        self.forces = np.asarray(self.forces, dtype=np.float64).reshape(-1, d)
        if self.contact_points is not None:
            self.contact_points = np.asarray(self.contact_points, dtype=np.float64)
        if self.wall_particles is None:
            self.wall_particles = np.zeros(0, dtype=np.int64)
            self.wall_ids = np.zeros(0, dtype=np.int64)
            self.wall_forces = np.zeros((0, d))
            self.wall_points = np.zeros((0, d))
        self.wall_particles = np.asarray(self.wall_particles, dtype=np.int64)
        self.wall_ids = np.asarray(self.wall_ids, dtype=np.int64)
        self.wall_forces = np.asarray(self.wall_forces, dtype=np.float64).reshape(-1, d)
        self.wall_points = np.asarray(self.wall_points, dtype=np.float64).reshape(-1, d)
        if self.box is not None:
            self.box = np.asarray(self.box, dtype=np.float64)
        if self.periodic is not None:
            self.periodic = np.asarray(self.periodic, dtype=bool)
        if self.velocities is not None:
            self.velocities = np.asarray(self.velocities, dtype=np.float64)
        if self.total_forces is not None:
            self.total_forces = np.asarray(self.total_forces, dtype=np.float64)
        if self.masses is not None:
            self.masses = np.asarray(self.masses, dtype=np.float64)
        if self.thickness is not None:
            self.thickness = float(self.thickness)

    @property
    def dimension(self) -> int:
        """d, the number of axes of `positions`: 2 or 3."""
        return self.positions.shape[1]

    @property
    def n_particles(self) -> int:
        """N, the number of particles."""
        return self.ids.shape[0]

    def validate(self, where: Where | None = None) -> "Snapshot":
        """Check shapes, finiteness and consistency; return self.

        Parameters
        ----------
        where : Where, optional
            How to name a row in a message (a file and its line numbers, as
            the readers give it); None: by array index.

        Returns
        -------
        Snapshot
            This snapshot, unchanged.

        Raises
        ------
        InputError
            At the first problem, naming the row through `where`.
        """
        where = where or Where()
        n, d = self.positions.shape if self.positions.ndim == 2 else (0, 0)
        if d not in (2, 3):
            raise InputError(f"positions must have shape (N, 2) or (N, 3), got {self.positions.shape}")
        if n == 0:
            raise InputError("no particles")
        _shape("ids", self.ids, (n,))
        _shape("radii", self.radii, (n,))
        m = self.pairs.shape[0]
        _shape("forces", self.forces, (m, d))
        if self.contact_points is not None:
            _shape("contact_points", self.contact_points, (m, d))
        k = self.wall_particles.shape[0]
        _shape("wall_ids", self.wall_ids, (k,))
        _shape("wall_forces", self.wall_forces, (k, d))
        _shape("wall_points", self.wall_points, (k, d))
        if self.velocities is not None:
            _shape("velocities", self.velocities, (n, d))
        if self.total_forces is not None:
            _shape("total_forces", self.total_forces, (n, d))
            _finite("total force", self.total_forces, where.particle)
        if self.masses is not None:
            _shape("masses", self.masses, (n,))
            _finite("mass", self.masses, where.particle)
        if self.thickness is not None and not (np.isfinite(self.thickness) and self.thickness > 0):
            raise InputError(f"thickness must be a positive number of m, got {self.thickness!r}")
        if self.box is not None:
            _shape("box", self.box, (d, 2))
            _finite("box", self.box, _index_label("box axis"))
            if np.any(self.box[:, 1] <= self.box[:, 0]):
                raise InputError(f"box upper bounds must exceed lower bounds, got {self.box.tolist()}")
        if self.periodic is not None:
            _shape("periodic", self.periodic, (d,))
            if self.periodic.any() and self.box is None:
                raise InputError("periodic axes need a box")

        _finite("position", self.positions, where.particle)
        _finite("radius", self.radii, where.particle)
        bad = np.flatnonzero(self.radii <= 0)
        if bad.size:
            raise InputError(f"{where.particle(bad[0])}: radius must be > 0, got {self.radii[bad[0]]!r}")
        _refuse_duplicates(self.ids, lambda first, second: f"{where.particle(second)}: duplicate particle id "
                           f"{self.ids[second]} (first at {where.particle(first)})")

        _finite("force", self.forces, where.pair)
        if self.contact_points is not None:
            given = np.flatnonzero(~np.isnan(self.contact_points).all(axis=1))  # a row of NaN: not given
            _finite("contact point", self.contact_points[given], lambda k: where.pair(int(given[k])))
        first, second = self.pairs[:, 0], self.pairs[:, 1]
        bad = np.flatnonzero((first < 0) | (first >= n) | (second < 0) | (second >= n))
        if bad.size:
            raise InputError(f"{where.pair(bad[0])}: particle index out of range 0..{n - 1}: {self.pairs[bad[0]].tolist()}")
        bad = np.flatnonzero(first == second)
        if bad.size:
            raise InputError(f"{where.pair(bad[0])}: self-contact of particle id {self.ids[self.pairs[bad[0], 0]]}")

        keys = np.minimum(first, second)  # the key of the unordered pair: low n + high, built in place
        keys *= n
        keys += np.maximum(first, second)
        _refuse_duplicates(keys, lambda first, second: (
            f"{where.pair(second)}: particles {self.ids[self.pairs[second].min()]} and "
            f"{self.ids[self.pairs[second].max()]} are in contact twice (first at {where.pair(first)}); "
            "each contact must appear once"))
        del keys

        _finite("wall force", self.wall_forces, where.wall)
        _finite("wall contact point", self.wall_points, where.wall)
        bad = np.flatnonzero((self.wall_particles < 0) | (self.wall_particles >= n))
        if bad.size:
            raise InputError(f"{where.wall(bad[0])}: particle index out of range 0..{n - 1}: {self.wall_particles[bad[0]]}")
        bad = np.flatnonzero(self.wall_ids >= 0)
        if bad.size:
            raise InputError(f"{where.wall(bad[0])}: wall ids must be negative, got {self.wall_ids[bad[0]]}")
        return self


def _refuse_duplicates(keys: np.ndarray, message: Callable[[int, int], str]) -> None:
    """Raise InputError(message(first, second)) for the first pair of equal `keys` (in sorted order), if any.

    The check holds one sorted copy of `keys`; the positions are sought only when there is a duplicate.
    A stable sort (NumPy's timsort) runs through the already ordered stretches of an engine's ids and pairs
    (a dump sorted by id; pairs listed atom by atom): 0.05 s for 3.8M pair keys of a LIGGGHTS-style dump
    against 0.40 s for the default quicksort, and not slower on shuffled keys.
    """
    ordered = np.sort(keys, kind="stable")
    if not np.any(ordered[1:] == ordered[:-1]):
        return
    del ordered
    order = np.argsort(keys, kind="stable")
    equal = np.flatnonzero(np.diff(keys[order]) == 0)
    raise InputError(message(int(order[equal[0]]), int(order[equal[0] + 1])))


def _shape(name: str, array: np.ndarray, expected: tuple[int, ...]) -> None:
    if array.shape != expected:
        raise InputError(f"{name} must have shape {expected}, got {array.shape}")


def _finite(what: str, array: np.ndarray, label: Labeller) -> None:
    if np.isfinite(array).all():
        return
    row = int(np.flatnonzero((~np.isfinite(array)).reshape(array.shape[0], -1).any(axis=1))[0])
    raise InputError(f"{label(row)}: {what} is not finite: {array[row].tolist()}")
