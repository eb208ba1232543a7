"""The force-balance check: do a snapshot's contacts account for the force on each particle?

Eq. (1) is a static stress: it sums the forces of a particle's contacts, so
a contact missing from the files (a second wall contact that ``fix
wall/gran ... contacts`` cannot hold, a wall fix left out of the reading)
makes that particle's stress wrong, and nothing in the contacts themselves
can tell. The engine's own total force per particle can: LAMMPS' per-atom
``fx fy fz`` is everything it applied (pair contacts, walls and body
forces), so for each particle i

    r_i = F_i - sum_c f_c - m_i g,

the total force minus its contact forces (pairs with the sign of Newton's
third law, walls) minus its weight, is zero to round-off when every contact
is in the files. It is reported relative to the particle's summed contact
force magnitude, ``|r_i| / sum_c |f_c|``, or its weight m_i |g| where that
is larger (a particle on a grazing contact; particles without contacts are
not checked). A few particles above `TOLERANCE` say a force is missing; many
(more than `MANY` of them, and `MANY_COUNT` at least) say that the dumped state is not the one the
forces were computed in: LAMMPS' ``compute pair/local`` recomputes the pair
forces at the dump with the end-of-step velocities, while the force loop
used the half-step ones, so the dashpot forces of a moving bed differ
(measured: 1e-7 of the contact force on a settled bed, 5e-3 on a cohesive
JKR bed). Dumps written after a ``run 0`` (a set-up evaluates every force
from one state) balance to round-off.

Gravity: given (m/s^2), or, where the file has masses, fitted as the
median of ``(F_i - sum_c f_c) / m_i`` over the checked particles (a uniform
body force: robust to the few particles a missing contact spoils); without
masses no body force is subtracted (the summary says so). SI units: N, kg,
m/s^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .snapshot import Snapshot

TOLERANCE = 0.01
"""Relative residual (of the summed contact force) above which a particle is named: a force is missing."""
SHOWN_IDS = 10
"""Ids of flagged particles kept in the result (the largest residuals first)."""
MANY = 0.05
"""A share of flagged particles above which (and at least `MANY_COUNT` of them) the residuals say the dumped
state, not a missing contact."""
MANY_COUNT = 10


@dataclass(frozen=True)
class ForceBalance:
    """The result of `force_balance`.

    Attributes
    ----------
    checked : bool
        Whether the check ran (the snapshot has total forces).
    reason : str
        Why it did not run; empty when it did.
    n_checked : int
        Particles with at least one contact (the others cannot be checked).
    median, p95, largest : float or None
        Median, 95th percentile and largest relative residual ``|r_i| / max(sum_c |f_c|, m_i |g|)``.
    tolerance : float
        The relative residual above which a particle is flagged.
    n_flagged : int
        Particles above `tolerance`.
    flagged_ids : (k,) int64
        Up to `SHOWN_IDS` of them, the largest residual first.
    gravity : (d,) float64, m/s^2, or None
        The body-force acceleration subtracted (None: none, no masses).
    gravity_source : {"given", "fitted", "none"}
    """

    checked: bool
    reason: str = ""
    n_checked: int = 0
    median: float | None = None
    p95: float | None = None
    largest: float | None = None
    tolerance: float = TOLERANCE
    n_flagged: int = 0
    flagged_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    gravity: np.ndarray | None = None
    gravity_source: str = "none"

    def to_json(self) -> dict:
        """The ``force_balance`` block of an analysis document (with `summary`'s line)."""
        if not self.checked:
            return {"checked": False, "reason": self.reason, "summary": self.summary()}
        return {
            "checked": True, "n_checked": self.n_checked, "median": self.median, "p95": self.p95,
            "max": self.largest, "tolerance": self.tolerance, "n_flagged": self.n_flagged,
            "flagged_ids": self.flagged_ids.tolist(),
            "gravity": None if self.gravity is None else self.gravity.tolist(), "gravity_source": self.gravity_source,
            "summary": self.summary(),
        }

    def summary(self) -> str:
        """One line for the command line's summary."""
        if not self.checked:
            return f"force balance: could not run: {self.reason}"
        if not self.n_checked:
            return "force balance: no particle has a contact; nothing to check"
        gravity = {"given": "gravity as given", "fitted": "gravity fitted",
                   "none": "no masses: body forces not subtracted"}[self.gravity_source]
        if self.gravity is not None:
            gravity += " (" + ", ".join(f"{g:.6g}" for g in self.gravity) + " m/s^2)"
        line = (f"force balance ({gravity}): {self.n_checked} particles, residual / summed contact force: median "
                f"{self.median:.2g}, 95th percentile {self.p95:.2g}, largest {self.largest:.2g}")
        if not self.n_flagged:
            return line + f"; none above {self.tolerance:g}"
        ids = ", ".join(map(str, self.flagged_ids.tolist())) + (", ..." if self.n_flagged > self.flagged_ids.size else "")
        above = f"; {self.n_flagged} above {self.tolerance:g} (ids {ids})"
        if self.n_flagged > MANY * self.n_checked and self.n_flagged >= MANY_COUNT:
            return (line + above + f": {100 * self.n_flagged / self.n_checked:.0f}% of the particles, so the dumped "
                    "forces are not those of the dumped state (compute pair/local recomputes the dashpots with the "
                    "end-of-step velocities: a moving or damped bed); dump after a 'run 0' for an exact balance")
        return (line + above + ": a force is missing from the files (e.g. a second wall contact, which fix wall/gran "
                "contacts cannot hold, or a wall fix not read)")


def contact_force_sums(snapshot: Snapshot) -> tuple[np.ndarray, np.ndarray]:
    """Each particle's summed contact force and summed contact-force magnitude.

    Returns
    -------
    total : (N, d) float64, N
        The sum over its pair contacts (``forces`` on the first particle,
        their opposite on the second) and its wall contacts.
    magnitude : (N,) float64, N
        The sum of the magnitudes of the same forces.
    """
    n, d = snapshot.n_particles, snapshot.dimension
    first, second, walls = snapshot.pairs[:, 0], snapshot.pairs[:, 1], snapshot.wall_particles
    total = np.empty((n, d))
    for axis in range(d):
        total[:, axis] = (np.bincount(first, snapshot.forces[:, axis], n) - np.bincount(second, snapshot.forces[:, axis], n)
                          + np.bincount(walls, snapshot.wall_forces[:, axis], n))
    pair_size = np.linalg.norm(snapshot.forces, axis=1)
    magnitude = (np.bincount(first, pair_size, n) + np.bincount(second, pair_size, n)
                 + np.bincount(walls, np.linalg.norm(snapshot.wall_forces, axis=1), n))
    return total, magnitude


def force_balance(snapshot: Snapshot, gravity: np.ndarray | None = None, tolerance: float = TOLERANCE) -> ForceBalance:
    """Compare each particle's total force with its contact forces (module docstring).

    Parameters
    ----------
    snapshot : Snapshot
        With ``total_forces`` (N, d), N, and optionally ``masses`` (N,), kg.
    gravity : (d,) array-like, m/s^2, optional
        The body-force acceleration; None: fitted where there are masses.
    tolerance : float
        Relative residual above which a particle is flagged (`TOLERANCE`).

    Returns
    -------
    ForceBalance
        ``checked`` False, with the reason, where the snapshot has no total forces.

    Raises
    ------
    ValueError
        For a `gravity` of another dimension, or given without masses.
    """
    if snapshot.total_forces is None:
        return ForceBalance(False, "no total force per particle (the per-atom file has no fx fy"
                            + (" fz" if snapshot.dimension == 3 else "") + " columns)", tolerance=tolerance)
    contact, magnitude = contact_force_sums(snapshot)
    rest = snapshot.total_forces - contact
    touched = np.flatnonzero(magnitude > 0)
    if gravity is not None:
        gravity = np.asarray(gravity, dtype=np.float64)
        if gravity.shape != (snapshot.dimension,):
            raise ValueError(f"gravity needs {snapshot.dimension} components, got {gravity.tolist()}")
        if snapshot.masses is None:
            raise ValueError("gravity needs the particles' masses (a mass column in the per-atom file)")
        source = "given"
    elif snapshot.masses is not None and touched.size:
        gravity, source = np.median(rest[touched] / snapshot.masses[touched, None], axis=0), "fitted"
    else:
        source = "none"
    if gravity is not None:
        rest = rest - snapshot.masses[:, None] * gravity
    if not touched.size:
        return ForceBalance(True, tolerance=tolerance, gravity=gravity, gravity_source=source)
    scale = magnitude[touched]
    if gravity is not None:
        scale = np.maximum(scale, snapshot.masses[touched] * np.linalg.norm(gravity))
    relative = np.linalg.norm(rest[touched], axis=1) / scale
    above = np.flatnonzero(relative > tolerance)
    worst = above[np.argsort(-relative[above], kind="stable")][:SHOWN_IDS]
    return ForceBalance(
        True, n_checked=int(touched.size), median=float(np.median(relative)), p95=float(np.percentile(relative, 95)),
        largest=float(relative.max()), tolerance=tolerance, n_flagged=int(above.size),
        flagged_ids=snapshot.ids[touched[worst]], gravity=gravity, gravity_source=source,
    )
