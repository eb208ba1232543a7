"""Particle stress (eq. 1) and principal stresses (eqs. 2-4), vectorised.

Sign convention: tension positive, as the paper's DEM code, so the minor
principal stress sigma3 is the most compressive one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import branch_vectors, minimum_image
from .snapshot import Snapshot

ISOTROPIC_TOL = 1e-10
"""Relative eigenvalue gap below which the sigma3 direction is undefined."""

AXIS_ZERO_TOL = 1e-12
"""A direction component smaller than this counts as zero for the sign rule."""


def particle_volumes(snapshot: Snapshot, volume: str | np.ndarray = "auto", thickness: float = 1.0) -> np.ndarray:
    """Volume V_i of each particle, the denominator of eq. (1).

    Parameters
    ----------
    snapshot : Snapshot
    volume : {"auto", "disk", "sphere"} or (N,) float64 array, m^3
        ``"disk"``: V = pi r^2 * thickness (2D; with the default thickness
        of 1 the stress is per unit thickness, in N/m); ``"sphere"``:
        V = 4/3 pi r^3 (3D, stress in Pa); ``"auto"``: disk in 2D, sphere in
        3D; an array gives each particle's volume.
    thickness : float, m
        Disk thickness for ``"disk"``.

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
        return np.pi * r**2 * thickness
    if volume == "sphere":
        return 4.0 / 3.0 * np.pi * r**3
    raise ValueError(f"volume must be 'auto', 'disk', 'sphere' or an array, got {volume!r}")


def contact_arms(snapshot: Snapshot) -> tuple[np.ndarray, np.ndarray]:
    """Vectors r_c from each contact's two particle centres to the contact point.

    The contact point is ``snapshot.contact_points`` where given; otherwise
    it lies on the line of centres at distance r_i - delta/2 from centre i
    (and r_j - delta/2 from centre j), delta = r_i + r_j - |l| the overlap.

    Returns
    -------
    arm_i, arm_j : (M, d) float64, m
        From the centre of ``pairs[:, 0]`` (resp. ``pairs[:, 1]``) to the
        contact point, minimum image on periodic axes.
    """
    i, j = snapshot.pairs[:, 0], snapshot.pairs[:, 1]
    x = snapshot.positions
    if snapshot.contact_points is not None:
        p = snapshot.contact_points
        return minimum_image(p - x[i], snapshot), minimum_image(p - x[j], snapshot)
    branch = branch_vectors(snapshot)
    dist = np.sqrt(np.einsum("md,md->m", branch, branch))
    unit = branch / dist[:, None]
    half_overlap = 0.5 * (snapshot.radii[i] + snapshot.radii[j] - dist)
    arm_i = unit * (snapshot.radii[i] - half_overlap)[:, None]
    arm_j = -unit * (snapshot.radii[j] - half_overlap)[:, None]
    return arm_i, arm_j


def particle_stress(snapshot: Snapshot, volume: str | np.ndarray = "auto", thickness: float = 1.0) -> np.ndarray:
    """Particle stress tensors, eq. (1), symmetric part.

    sigma_i[a, b] = (1/V_i) sum_c f_a^c r_b^c over every contact c of
    particle i, particle-particle and wall contacts alike (the external
    forces on the particle); body forces are excluded. f^c is the force on
    i at c and r^c runs from the centre of i to the contact point. The
    symmetric part (sigma + sigma^T)/2 is returned.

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
    n, d = snapshot.positions.shape
    i, j = snapshot.pairs[:, 0], snapshot.pairs[:, 1]
    arm_i, arm_j = contact_arms(snapshot)
    wall_arm = minimum_image(snapshot.wall_points - snapshot.positions[snapshot.wall_particles], snapshot)
    force, wall_force = snapshot.forces, snapshot.wall_forces
    sigma = np.empty((n, d, d))
    for a in range(d):
        for b in range(a, d):
            # Symmetric part of f (outer) r, accumulated per particle; particle j
            # receives -F at the same contact point.
            on_i = 0.5 * (force[:, a] * arm_i[:, b] + force[:, b] * arm_i[:, a])
            on_j = -0.5 * (force[:, a] * arm_j[:, b] + force[:, b] * arm_j[:, a])
            on_wall = 0.5 * (wall_force[:, a] * wall_arm[:, b] + wall_force[:, b] * wall_arm[:, a])
            total = (
                np.bincount(i, on_i, minlength=n)
                + np.bincount(j, on_j, minlength=n)
                + np.bincount(snapshot.wall_particles, on_wall, minlength=n)
            )
            sigma[:, a, b] = total
            sigma[:, b, a] = total
    return sigma / particle_volumes(snapshot, volume, thickness)[:, None, None]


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

    In 2D the closed form of eqs. (2)-(3), with the major direction
    theta = atan2(2 s13, s11 - s33)/2 of eq. (4) and v3 perpendicular to it;
    in 3D `numpy.linalg.eigh`.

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
    d = sigma.shape[1]
    if d == 2:
        s11, s33, s13 = sigma[:, 0, 0], sigma[:, 1, 1], sigma[:, 0, 1]
        mean = 0.5 * (s11 + s33)
        radius = np.hypot(0.5 * (s11 - s33), s13)
        sigma1, sigma3 = mean + radius, mean - radius
        middle = sigma1
        theta = 0.5 * np.arctan2(2.0 * s13, s11 - s33)
        direction = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    else:
        values, vectors = np.linalg.eigh(sigma)
        sigma1, middle, sigma3 = values[:, 2], values[:, 1], values[:, 0]
        direction = np.ascontiguousarray(vectors[:, :, 0])
    scale = np.maximum(np.abs(sigma1), np.abs(sigma3))
    defined = (middle - sigma3) > isotropic_tol * scale
    direction = _canonical_sign(direction)
    direction[~defined] = np.nan
    return PrincipalStresses(sigma1=sigma1, sigma3=sigma3, direction=direction, defined=defined)


def _canonical_sign(direction: np.ndarray) -> np.ndarray:
    """Flip each axis so that its first component with |v_k| > AXIS_ZERO_TOL is positive."""
    significant = np.abs(direction) > AXIS_ZERO_TOL
    first = np.argmax(significant, axis=1)
    leading = direction[np.arange(direction.shape[0]), first]
    return direction * np.where(leading < 0, -1.0, 1.0)[:, None] + 0.0  # + 0.0 turns -0.0 into 0.0
