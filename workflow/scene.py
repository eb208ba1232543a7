"""The scene: one punch experiment as typed, immutable dataclasses (SI units).

A scene holds every physical and numerical parameter of one run. Each
physical ingredient is a table of the scene file that switches it on:
without ``[rolling]`` there is no rolling resistance (`Scene.rolling` is
None), without ``[gravity]`` no gravity, without ``[punch]`` no punch;
``[walls]`` says which walls exist, ``[compress]`` closes a lid and
compresses the bed (`Compress`). `workflow.scene_file` reads and
validates scene files into these; the contact law a scene's numbers make is
`workflow.contact.law_of`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Box:
    """The container: side walls at x = 0 and x = ``width``, bottom at y = 0.

    Attributes
    ----------
    width : float, m
    bed_height : float, m
        The levelling height: disks reaching above it are deleted after the fill settles.
    fill_height : float, m
        Top of the simulation box, room for the fill grid.
    """

    width: float
    bed_height: float
    fill_height: float


@dataclass(frozen=True)
class Particles:
    """Disks with radii uniform in [``radius_min``, ``radius_max``].

    With ``[fill] positions`` the count and the radius range are those of
    the file's disks.
    """

    count: int
    radius_min: float
    radius_max: float
    density: float
    thickness: float

    @property
    def mass_min(self) -> float:
        """Mass of the smallest disk, kg (density x thickness x pi r^2)."""
        return self.density * self.thickness * math.pi * self.radius_min**2

    @property
    def radius_mean(self) -> float:
        return 0.5 * (self.radius_min + self.radius_max)


@dataclass(frozen=True)
class Contact:
    """Linear spring-dashpot contacts with Coulomb friction (pair and walls).

    ``restitution`` is the rebound a collision has, dashpot clipping
    included (`workflow.restitution`). ``model`` is ``"lammps"`` (the
    LAMMPS route's model, the default), ``"matched"``, the model both
    LAMMPS and LIGGGHTS express exactly (`workflow.contact`): its
    dashpot is proportional to the effective mass, so ``restitution`` holds
    for two disks of mean radius; it has no tangential dashpot and its
    rolling spring is kt R*^2; or ``"walton-braun"``, Table I's hysteretic
    law (loading kn, unloading kn / ``unloading_ratio``, no dashpot:
    ``restitution`` is then sqrt(``unloading_ratio``), not a key).
    """

    kn: float
    kt: float
    restitution: float
    tangential_damping: float
    friction: float
    wall_friction: float
    model: str = "lammps"
    unloading_ratio: float | None = None


@dataclass(frozen=True)
class Rolling:
    """Rolling resistance: a rotational spring with a Coulomb limit.

    LAMMPS' ``rolling sds`` spring acts on the rolling displacement
    R_eff x (relative rotation), so its torque stiffness is k_roll R_eff^2;
    `k_roll` makes that equal to ``stiffness`` for two disks of mean radius.
    """

    stiffness: float
    friction: float
    damping: float

    def k_roll(self, particles: Particles) -> float:
        """``rolling sds`` spring constant, N/m: stiffness / R_eff^2, R_eff = r_mean / 2."""
        reff = 0.5 * particles.radius_mean
        return self.stiffness / reff**2


@dataclass(frozen=True)
class Walls:
    """Which fixed walls exist, and the friction coefficient of the side walls.

    ``side_friction`` is ``[walls] side_friction``, by default ``[contact]
    wall_friction`` (which the bottom wall and the punch always have).
    """

    bottom: bool
    sides: bool
    side_friction: float


@dataclass(frozen=True)
class Punch:
    """A rigid flat punch, centred on the box, moving down at constant speed.

    Depths are fractions of the bed height, measured from the first contact
    (the punch starts at the top of the highest disk under its face).
    """

    width: float
    velocity: float
    height: float
    depths: tuple[float, ...]
    log_every: int

    @property
    def final_depth(self) -> float:
        return self.depths[-1]


@dataclass(frozen=True, eq=False)
class Packing:
    """Given initial disks (``[fill] positions``), as read and checked by `workflow.fill.read_packing`.

    A state (``[fill] state``, `workflow.fill.read_state`: a bed exported by
    ``forcechains export``) also gives each disk's id, velocity and spin, and
    the punch face's height: the run continues it, from the indent.

    Attributes
    ----------
    path : Path
        The CSV file (header ``x,y,radius``, m), or a state's folder.
    centres : (N, 2) float64, m
    radii : (N,) float64, m
    ids : (N,) int64 or None
        A state's particle ids (kept by the engines).
    velocities : (N, 2) float64, m/s, or None
    spins : (N,) float64, rad/s, or None
        Angular velocities about +z.
    punch_face : float or None, m
        A state's punch face height (None: the punch starts on the highest disk under it).
    radius_range : (float, float) or None, m
        A state's radius distribution (its scene's ``[particles]``, which the
        law's mean-disk numbers are set from); None: the disks' own extremes.
    """

    path: Path
    centres: np.ndarray
    radii: np.ndarray
    ids: np.ndarray | None = None
    velocities: np.ndarray | None = None
    spins: np.ndarray | None = None
    punch_face: float | None = None
    radius_range: tuple[float, float] | None = None

    @property
    def is_state(self) -> bool:
        """Whether the run continues this bed from the indent (``[fill] state``)."""
        return self.velocities is not None


@dataclass(frozen=True)
class Fill:
    """Initial placement: a jittered grid with no contacts, or the disks of ``positions``.

    ``spacing`` and ``jitter`` shape the grid; with ``positions`` there is no grid.
    ``friction`` is the disk-disk friction coefficient while the bed is
    poured (the ``settle_fill`` phase; LAMMPS only): None keeps ``[contact]
    friction``, 0 pours a frictionless, denser bed. The walls keep theirs,
    and ``[contact] friction`` holds from the levelling on.
    """

    spacing: float
    jitter: float
    positions: Packing | None = None
    friction: float | None = None


@dataclass(frozen=True)
class Settle:
    """Settling in chunks until the mean kinetic energy per disk is below ``mean_ke``.

    Attributes
    ----------
    mean_ke : float, J per disk
    chunk : int
        Steps between checks of the kinetic energy.
    max_time : float, s
        Simulated time after which settling stops anyway (with a warning).
    damping : float, kg/s
        Viscous drag -damping x v on every disk during both settle phases
        only (LAMMPS ``fix viscous``; LAMMPS only): it removes kinetic
        energy and leaves the forces of a bed at rest unchanged. 0: none.
    """

    mean_ke: float
    chunk: int
    max_time: float
    damping: float = 0.0


@dataclass(frozen=True)
class Compress:
    """A bed without a depth gradient: after the levelling settle, a lid closes on the bed and the lid and both
    side walls move, each under a servo on its own measured force, until each carries ``pressure``.

    The lid starts on the highest disk. A wall's normal stress is sigma = F / (L t): F the force of the
    bed on it (N), L its length in the plane (the lid: the distance between the side walls; a side wall:
    the height of the lid), t the disk thickness; compressive stresses here are positive magnitudes (the
    paper's sign convention, tension positive, gives the bed's stress -``pressure``). Each chunk of
    ``[settle] chunk`` steps a wall moves inward at ``speed`` x (``pressure`` - sigma) / ``pressure``,
    clipped to +-``speed``. The compression ends when every wall's sigma is within ``tolerance`` of
    ``pressure`` and the mean kinetic energy per disk is below ``mean_ke`` (or after ``max_time``,
    with a warning); the walls then stay where they are. Without a ``[punch]`` the compressed bed is the
    run's one snapshot (depth 0); with one, the lid opens above the punch's face, which starts at the lid.

    Attributes
    ----------
    pressure : float, Pa
        Target normal stress on every wall.
    gravity : bool
        False: gravity is switched off from the compression on.
    speed : float, m/s
        The fastest a wall moves.
    tolerance : float
        Relative: |sigma / pressure - 1| every wall must reach.
    mean_ke : float, J per disk
        The bed is at rest below it; by default ``[settle] mean_ke``. At Table I's time step a compressed
        bed never gets there: its disks, held by several sticking contacts, make the tangential dashpot
        ring (kinetic energy 7e-7 J per disk on the tiny bed at 100 rho g H, 3e-10 without that dashpot,
        1.3e-11 at dt / 2), so the compressed scenes run at dt / 2.
    max_time : float, s
        Simulated time after which the compression stops anyway.
    """

    pressure: float
    gravity: bool
    speed: float
    tolerance: float
    mean_ke: float
    max_time: float


@dataclass(frozen=True)
class Numerics:
    """How the equations are integrated: the ``timestep`` (s), the neighbour-list ``skin`` (m), the bound
    ``max_dt_ratio`` on dt / t_c (`workflow.stability`), the wall time between restart files
    ``restart_every`` (s) and the ``processors`` grid (LAMMPS and LIGGGHTS).

    The neighbour list (LAMMPS and LIGGGHTS): rebuilt when a disk has moved half the skin, checked every
    ``neigh_every`` steps, not before ``neigh_delay`` steps since the last build (``neigh_modify``), on bins
    of ``binsize`` m (0: the engine's own, half the neighbour cutoff 2 r_max + skin). ``balance`` (LAMMPS
    only): steps between ``fix balance`` shifts of the processor cuts (0: none).
    """

    timestep: float
    skin: float
    max_dt_ratio: float
    restart_every: float
    processors: str
    neigh_every: int = 1
    neigh_delay: int = 0
    binsize: float = 0.0
    balance: int = 0

    def neigh_modify(self) -> str:
        """The ``neigh_modify`` command of these settings (LAMMPS and LIGGGHTS share its syntax)."""
        binsize = f" binsize {self.binsize!r}" if self.binsize > 0 else ""
        return f"neigh_modify delay {self.neigh_delay} every {self.neigh_every} check yes{binsize}"

    def balance_axes(self) -> str:
        """The axes ``fix balance`` shifts: those the ``processors`` grid divides (not given as 1)."""
        counts = self.processors.split()
        return "".join(axis for axis, count in zip("xy", counts) if count != "1") or "xy"


@dataclass(frozen=True)
class Scene:
    """One punch experiment; see `workflow.scene_file.read_scene` for the file format.

    `source` is the scene file (None: a scene not read from one), `sources`
    the comment each of its keys has there, by ``"[table] key"``: where the
    value comes from (Table I, a choice), which the input scripts quote.
    """

    name: str
    seed: int
    box: Box
    particles: Particles
    contact: Contact
    rolling: Rolling | None
    gravity: float | None
    walls: Walls
    punch: Punch | None
    fill: Fill
    settle: Settle
    numerics: Numerics
    source: Path | None = None
    sources: Mapping[str, str] = field(default_factory=dict, compare=False)
    compress: Compress | None = None


GRID_SPACING, GRID_JITTER = 1.1, 0.5
"""Defaults of ``[fill] spacing`` and ``jitter`` (kept, unused, with ``positions``)."""


def grid_shape(scene: Scene) -> tuple[int, int, float]:
    """Columns, rows and pitch (m) of the fill grid: pitch = spacing x largest diameter."""
    pitch = scene.fill.spacing * 2.0 * scene.particles.radius_max
    columns = int(scene.box.width // pitch)
    rows = math.ceil(scene.particles.count / max(columns, 1))
    return columns, rows, pitch
