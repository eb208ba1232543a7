"""Checks of contact files against their particles: ids (LAMMPS' ``%g`` rounding, unknown ids) and periodic flags."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..snapshot import Labeller, Snapshot
from .table import ids_to_indices, integer_column

CHECK_ROWS = 1 << 16
"""Contacts per piece of `check_periodic_flags`."""


def contact_indices(ids: np.ndarray, wanted: np.ndarray, label: Labeller) -> np.ndarray:
    """Indices into `ids` (N,) of the particle ids `wanted` (K,) of a contact file, (K,) int64.

    `ids_to_indices` after refusing ids that LAMMPS rounded to 6 digits;
    `wanted` may be float64 (checked to be integers) or int64.
    """
    refuse_rounded_ids(wanted, label)
    return ids_to_indices(ids, integer_column(wanted, "particle id", label), label)


def refuse_rounded_ids(values: np.ndarray, label: Labeller, digits: int = 6, evidence: int = 20) -> None:
    """InputError when the ids of a contact file were written with ``%g`` (6 significant digits).

    LAMMPS writes ``dump local`` values with ``%g``: id 1234567 becomes
    ``1.23457e+06``, which reads back as another particle's id. Ids of 7 or
    more digits whose trailing digits are all zero give it away once there
    are `evidence` of them (chance of a false alarm below 1e-20).
    """
    large = values[values >= 10.0**digits][:1000]
    if large.size < evidence:
        return
    places = np.floor(np.log10(large)) + 1
    if np.all(np.mod(large, 10.0 ** (places - digits)) == 0):
        row = int(np.flatnonzero(values >= 10.0**digits)[0])
        raise InputError(
            f"{label(row)}: particle id {values[row]:.0f}: the first {large.size} ids of {digits + 1} or more "
            f"digits in this column have only {digits} significant digits, so the file was written with %g "
            "(the LAMMPS default for dump local); "
            "write it with 'dump_modify ID format float %.16g' (or 'modify format float %.16g' in write_dump)"
        )


def check_periodic_flags(snapshot: Snapshot, flags: np.ndarray, label: Labeller) -> None:
    """Check a dump's per-contact periodic flags against the minimum image.

    A contact crosses a periodic boundary exactly when the separation of the
    two centres exceeds half the box length on some periodic axis.

    Parameters
    ----------
    snapshot : Snapshot
        With ``box`` and ``periodic``; positions as the particle file gives them.
    flags : (M,) float64
        1 (crossing) or 0 per pair contact.
    label : Labeller
        Names the file line of a pair contact.

    Raises
    ------
    InputError
        At the first contact whose flag disagrees with the geometry.
    """
    lengths = np.where(snapshot.periodic, snapshot.box[:, 1] - snapshot.box[:, 0], np.inf)
    for start in range(0, snapshot.pairs.shape[0], CHECK_ROWS):  # in pieces: (rows, d) temporaries only
        pairs = snapshot.pairs[start : start + CHECK_ROWS]
        separation = snapshot.positions[pairs[:, 1]] - snapshot.positions[pairs[:, 0]]
        crossing = np.any(np.abs(separation) > 0.5 * lengths, axis=1)
        bad = np.flatnonzero(crossing != (flags[start : start + CHECK_ROWS] != 0))
        if bad.size:
            k = start + bad[0]
            first, second = snapshot.ids[snapshot.pairs[k]]
            geometry = "cross" if crossing[bad[0]] else "do not cross"
            raise InputError(
                f"{label(int(k))}: periodic flag {flags[k]:g}, but particles {first} and {second} "
                f"(separation {np.round(separation[bad[0]], 9).tolist()} m, periodic box lengths "
                f"{(snapshot.box[:, 1] - snapshot.box[:, 0]).tolist()} m, periodic axes {snapshot.periodic.tolist()}) "
                f"{geometry} a periodic boundary: the particle file, the contact file and the box do not describe "
                "one state"
            )


TOUCHING_SLACK = 0.01
"""How far (relative) a contact's centre distance may exceed the sum of the radii before it is refused."""


def wrap_lengths(box: np.ndarray | None, periodic: np.ndarray | None, d: int) -> np.ndarray:
    """Box length of each periodic axis, 0 for the others, (d,) m: what separations are wrapped by."""
    if periodic is None or box is None:
        return np.zeros(d)
    return np.where(periodic, box[:, 1] - box[:, 0], 0.0)


def distances(points: np.ndarray, centres: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """|points - centres| row by row, minimum image on the axes of non-zero `lengths`, (M,) float64 m, in pieces."""
    out = np.empty(points.shape[0])
    wrapped = lengths > 0
    for start in range(0, points.shape[0], CHECK_ROWS):  # (rows, d) temporaries only
        separation = points[start : start + CHECK_ROWS] - centres[start : start + CHECK_ROWS]
        if wrapped.any():
            separation[:, wrapped] -= lengths[wrapped] * np.rint(separation[:, wrapped] / lengths[wrapped])
        out[start : start + CHECK_ROWS] = np.sqrt(np.einsum("ij,ij->i", separation, separation))
    return out


def check_touching(snapshot: Snapshot, label: Labeller, hint: str, slack: float = TOUCHING_SLACK) -> None:
    """Refuse a pair contact whose particles are too far apart to touch.

    A contact whose centre distance (minimum image on the snapshot's
    periodic axes) exceeds ``(1 + slack) (r_i + r_j)`` cannot be one: its
    file, its box or its units are wrong (a periodic contact read without
    its box is mis-imaged across the whole box). Rows whose force is
    exactly zero (kept with ``keep_zero_force``) are not checked: they are
    neighbours, not contacts.

    Parameters
    ----------
    snapshot : Snapshot
        Validated.
    label : Labeller
        Names the file line of a pair contact.
    hint : str
        What the user can do about it (the options of the route).
    slack : float
        Relative tolerance, 0.01.

    Raises
    ------
    InputError
        At the first such contact, naming its line, the two ids, the distance and the radii.
    """
    first, second = snapshot.pairs[:, 0], snapshot.pairs[:, 1]
    lengths = wrap_lengths(snapshot.box, snapshot.periodic, snapshot.dimension)
    distance = distances(snapshot.positions[second], snapshot.positions[first], lengths)
    reach = snapshot.radii[first] + snapshot.radii[second]
    loaded = np.any(snapshot.forces != 0, axis=1)
    bad = np.flatnonzero((distance > (1.0 + slack) * reach) & loaded)
    if bad.size:
        k = int(bad[0])
        raise InputError(
            f"{label(k)}: particles {snapshot.ids[first[k]]} and {snapshot.ids[second[k]]} do not touch: their "
            f"centres are {distance[k]:.6g} m apart, {distance[k] / reach[k]:.4g} times the sum of their radii "
            f"({reach[k]:.6g} m), and a contact more than {100 * slack:g}% beyond it cannot be one: a minimum image "
            f"or a unit is wrong ({hint})"
        )


def untouched(forces: np.ndarray, points: np.ndarray, centres: np.ndarray, reach: np.ndarray,
              lengths: np.ndarray) -> np.ndarray:
    """Contact rows that are neighbours, not contacts: zero force in every component, and not touching.

    Parameters
    ----------
    forces : (M, d) float64, N
    points, centres : (M, d) float64, m
        The other particle's centre (pairs) or the contact point (walls), and the particle's centre.
    reach : (M,) float64, m
        The sum of the radii (pairs) or the radius (walls): a row touches
        when its point is nearer than this (minimum image on periodic axes).
    lengths : (d,) float64, m
        `wrap_lengths` of the box.

    Returns
    -------
    (M,) bool
        True where the force is exactly zero and the point is at least `reach` away.
    """
    out = np.zeros(forces.shape[0], dtype=bool)
    rows = np.flatnonzero(np.all(forces == 0, axis=1))
    if rows.size:
        out[rows] = distances(points[rows], centres[rows], lengths) >= reach[rows]
    return out
