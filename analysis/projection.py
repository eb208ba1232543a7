"""Quasi-2D data: project a 3D snapshot onto a coordinate plane."""

from __future__ import annotations

import dataclasses

import numpy as np

from .errors import InputError
from .snapshot import ARRAY_FIELDS, Provenance, Snapshot

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def project_to_plane(snapshot: Snapshot, plane: str = "xy") -> Snapshot:
    """The 2D snapshot of a 3D one: the third axis dropped everywhere.

    Positions, velocities, forces, contact points, wall forces, wall points,
    box and periodic flags keep the two axes of `plane`; ids, contacts and
    radii are unchanged. The result is analysed as disks (``volume="auto"``
    gives ``V = pi r^2 t``, stress in N/m per unit thickness).

    Notes
    -----
    When to use it: project a *quasi-2D* packing: one layer of spheres between two close
    planes, whose out-of-plane coordinate varies only slightly (the LIGGGHTS
    ``liggghts-compression-2d`` dataset, or a LAMMPS ``dimension 2`` run
    dumped with its constant ``z``). The in-plane stress components
    ``f_a r_b`` do not depend on the dropped axis, so the projection analyses
    exactly the in-plane block of eq. (1) with disk volumes, as the paper (a
    2D method) does; branch vectors lose their small out-of-plane tilt. Keep
    the 3D analysis (no projection) for packings several particles thick, or
    when out-of-plane forces matter: it diagonalises the full 3x3 stress
    (``eigh``, ``V = 4/3 pi r^3``), so sigma3 and the links may tilt out of
    the plane, and the stresses differ from the projected ones by the volume
    ratio and the out-of-plane couplings. Neither is chosen silently: the
    readers return the data in the dimension of the file (3D when it has
    ``z``), and projecting is an explicit step (``--plane xy``).

    Parameters
    ----------
    snapshot : Snapshot
        3D, validated.
    plane : {"xy", "xz", "yz"}
        The two axes kept.

    Returns
    -------
    Snapshot
        2D; arrays are copies. A 2D snapshot asked for its xy plane is
        returned as it is (the readers already read a flat z in the plane).

    Raises
    ------
    InputError
        For a 2D snapshot and another plane than xy, or an unknown plane.
    """
    if plane not in PLANES:
        raise InputError(f"unknown plane {plane!r} (choose one of {', '.join(PLANES)})")
    if snapshot.dimension == 2 and plane == "xy":
        return snapshot  # already in the plane: the readers read a flat z as a 2D run
    if snapshot.dimension != 3:
        raise InputError(f"projection onto {plane} needs 3D data, got {snapshot.dimension}D")
    axes = list(PLANES[plane])
    fields = {name: _keep(name, getattr(snapshot, name), axes) for name in ARRAY_FIELDS}
    provenance = snapshot.provenance or Provenance()
    provenance = dataclasses.replace(provenance, plane=plane, boundary=_kept_flags(provenance.boundary, axes))
    return Snapshot(**{name: value for name, value in fields.items() if value is not None},
                    thickness=snapshot.thickness, provenance=provenance)


def _kept_flags(boundary: tuple[str, ...] | None, axes: list[int]) -> tuple[str, ...] | None:
    """The boundary flags of the kept axes, then the dropped one's (None stays None)."""
    if boundary is None:
        return None
    return tuple(boundary[axis] for axis in axes) + tuple(flag for axis, flag in enumerate(boundary) if axis not in axes)


_PER_ROW = {"positions", "velocities", "forces", "contact_points", "wall_forces", "wall_points", "total_forces"}
_PER_AXIS = {"box", "periodic"}


def _keep(name: str, value: np.ndarray | None, axes: list[int]) -> np.ndarray | None:
    """A copy of one `Snapshot` array field with only `axes` of its spatial dimension (None stays None)."""
    if value is None:
        return None
    if name in _PER_ROW:
        return value[:, axes]
    return value[axes] if name in _PER_AXIS else value.copy()
