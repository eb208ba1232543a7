"""Particle stress (eq. 1) and principal stresses (eqs. 2-4), vectorised.

Sign convention: tension positive, as the paper's DEM code, so the minor
principal stress sigma3 is the most compressive one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import periodic_lengths
from .lib.kernels import principal_2d, stress_sum
from .snapshot import Snapshot

ISOTROPIC_TOL = 1e-10
"""Relative eigenvalue gap below which the sigma3 direction is undefined."""

AXIS_ZERO_TOL = 1e-12
"""A direction component smaller than this counts as zero for the sign rule."""


def particle_volumes(snapshot: Snapshot, volume: str | np.ndarray = "auto", thickness: float | None = None) -> np.ndarray:
    """Volume V_i of each particle, the denominator of eq. (1).

    Parameters
    ----------
    snapshot : Snapshot
    volume : {"auto", "disk", "sphere"} or (N,) float64 array, m^3
        ``"disk"``: V = pi r^2 * thickness (2D; with the default thickness
        of 1 the stress is per unit thickness, in N/m); ``"sphere"``:
        V = 4/3 pi r^3 (3D, stress in Pa); ``"auto"``: disk in 2D, sphere in
        3D; an array gives each particle's volume.
    thickness : float or None, m
        Disk thickness for ``"disk"``; None: the snapshot's own
        (``snapshot.thickness``, a run folder's scene), else 1.

    Returns
    -------
    (N,) float64, m^3 (m^2 per unit thickness for 2D disks)
    """
    r = snapshot.radii
    if isinstance(volume, np.ndarray):
        if volume.shape != r.shape or not np.all(volume > 0):
            raise ValueError(f"volume array must have shape {r.shape} and be > 0")
        return volume.astype(np.float64)
    if volume == "auto":
        volume = "disk" if snapshot.dimension == 2 else "sphere"
    if volume == "disk":
        return np.pi * r**2 * disk_thickness(snapshot, thickness)
    if volume == "sphere":
        return 4.0 / 3.0 * np.pi * r**3
    raise ValueError(f"volume must be 'auto', 'disk', 'sphere' or an array, got {volume!r}")


def disk_thickness(snapshot: Snapshot, thickness: float | None = None) -> float:
    """The disk thickness of eq. (1)'s volumes, m: `thickness` if given, else the snapshot's, else 1 (per unit thickness)."""
    if thickness is not None:
        return thickness
    return 1.0 if snapshot.thickness is None else snapshot.thickness


def particle_stress(snapshot: Snapshot, volume: str | np.ndarray = "auto", thickness: float | None = None) -> np.ndarray:
    """Particle stress tensors, eq. (1), symmetric part.

    sigma_i[a, b] = (1/V_i) sum_c f_a^c r_b^c over every contact c of
    particle i, particle-particle and wall contacts alike (the external
    forces on the particle); body forces are excluded. f^c is the force on
    i at c (particle j of a pair receives -f^c) and r^c runs from the centre
    of i to the contact point, minimum image on periodic axes. The contact
    point is ``snapshot.contact_points`` where given (a row of NaN: not
    given for that contact); otherwise it lies on the line of centres at
    distance r_i - delta/2 from centre i (and r_j - delta/2 from centre j),
    delta = r_i + r_j - |l| the overlap. The symmetric part
    (sigma + sigma^T)/2 is returned.

    Parameters
    ----------
    snapshot : Snapshot
    volume, thickness
        See `particle_volumes`.

    Returns
    -------
    (N, d, d) float64, Pa (N/m for 2D disks per unit thickness), tension
    positive.
    """
    d = snapshot.dimension
    has_points = snapshot.contact_points is not None
    return stress_sum(
        snapshot.positions,
        snapshot.radii,
        particle_volumes(snapshot, volume, thickness),
        snapshot.pairs,
        snapshot.forces,
        snapshot.contact_points if has_points else np.zeros((0, d)),
        has_points,
        snapshot.wall_particles,
        snapshot.wall_forces,
        snapshot.wall_points,
        periodic_lengths(snapshot),
    )


@dataclass(frozen=True)
class PrincipalStresses:
    """Principal stresses of each particle (eqs. 2-4), tension positive.

    Attributes
    ----------
    sigma1 : (N,) float64
        Major (largest) principal stress.
    sigma3 : (N,) float64
        Minor (smallest, most compressive) principal stress.
    direction : (N, d) float64
        Unit eigenvector v3 of sigma3, the chain direction; an axis reported
        with the sign that makes its first non-zero component (x, then y,
        then z, |v_k| > `AXIS_ZERO_TOL`) positive. NaN where undefined.
    defined : (N,) bool
        False where sigma3 is degenerate (isotropic or zero stress): the
        gap to the next eigenvalue is at most `ISOTROPIC_TOL` times the
        largest |eigenvalue|.
    """

    sigma1: np.ndarray
    sigma3: np.ndarray
    direction: np.ndarray
    defined: np.ndarray


def principal_stresses(sigma: np.ndarray, isotropic_tol: float = ISOTROPIC_TOL) -> PrincipalStresses:
    """Principal stresses and the sigma3 direction of symmetric tensors.

    In 2D the closed form of eqs. (2)-(3); v3, perpendicular to the major
    direction theta of eq. (4), is taken from the eigenvector equation in
    the form free of cancellation (no trigonometry: faster, and exact for
    axis-aligned stress). In 3D `numpy.linalg.eigh`.

    Parameters
    ----------
    sigma : (N, d, d) float64
        Symmetric stress tensors, tension positive.
    isotropic_tol : float
        Relative eigenvalue gap below which the direction is undefined.

    Returns
    -------
    PrincipalStresses
    """
    if sigma.shape[1] == 2:
        sigma1, sigma3, direction, defined = principal_2d(sigma, isotropic_tol, AXIS_ZERO_TOL)
        return PrincipalStresses(sigma1=sigma1, sigma3=sigma3, direction=direction, defined=defined)
    values, vectors = np.linalg.eigh(sigma)
    sigma1, middle, sigma3 = values[:, 2], values[:, 1], values[:, 0]
    defined = (middle - sigma3) > isotropic_tol * np.maximum(np.abs(sigma1), np.abs(sigma3))
    direction = _canonical_sign(np.ascontiguousarray(vectors[:, :, 0]))
    direction[~defined] = np.nan
    return PrincipalStresses(sigma1=sigma1, sigma3=sigma3, direction=direction, defined=defined)


def _canonical_sign(direction: np.ndarray) -> np.ndarray:
    """Flip each axis so that its first component with |v_k| > AXIS_ZERO_TOL is positive."""
    significant = np.abs(direction) > AXIS_ZERO_TOL
    first = np.argmax(significant, axis=1)
    leading = direction[np.arange(direction.shape[0]), first]
    return direction * np.where(leading < 0, -1.0, 1.0)[:, None] + 0.0  # + 0.0 turns -0.0 into 0.0
