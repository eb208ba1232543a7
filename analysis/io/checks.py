"""Checks of contact files against their particles: ids (LAMMPS' ``%g`` rounding, unknown ids) and periodic flags."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..snapshot import Labeller, Snapshot
from .text.table import ids_to_indices, integer_column

CHECK_ROWS = 1 << 16
"""Contacts per piece of the checks over all pair contacts (`check_touching`, `pair_distances`)."""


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


TOUCHING_SLACK = 0.01
"""How far (relative) a contact's centre distance may exceed the sum of the radii before it is refused (the
readers' ``touching_tolerance``; a cohesive law may need more)."""


def wrap_lengths(box: np.ndarray | None, periodic: np.ndarray | None, d: int) -> np.ndarray:
    """Box length of each periodic axis, 0 for the others, (d,) m: what separations are wrapped by."""
    if periodic is None or box is None:
        return np.zeros(d)
    return np.where(periodic, box[:, 1] - box[:, 0], 0.0)


def _wrapped_norms(separation: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """|separation| row by row, minimum image on the axes of non-zero `lengths` (in place)."""
    wrapped = lengths > 0
    if wrapped.any():
        separation[:, wrapped] -= lengths[wrapped] * np.rint(separation[:, wrapped] / lengths[wrapped])
    return np.sqrt(np.einsum("ij,ij->i", separation, separation))


def pair_distances(positions: np.ndarray, pairs: np.ndarray, lengths: np.ndarray,
                   rows: np.ndarray | None = None) -> np.ndarray:
    """Centre distances (m, minimum image) of the pair contacts `pairs` (M, 2) indices, or of their `rows`, in pieces."""
    rows = np.arange(pairs.shape[0]) if rows is None else rows
    out = np.empty(rows.size)
    for start in range(0, rows.size, CHECK_ROWS):  # (rows, d) temporaries only
        chunk = pairs[rows[start : start + CHECK_ROWS]]
        out[start : start + CHECK_ROWS] = _wrapped_norms(positions[chunk[:, 1]] - positions[chunk[:, 0]], lengths)
    return out


def check_touching(snapshot: Snapshot, label: Labeller, hint: str, slack: float = TOUCHING_SLACK,
                   periodic_flags: np.ndarray | None = None) -> None:
    """Refuse a pair contact whose particles are too far apart to touch, or whose periodic flag is wrong.

    A contact whose centre distance (minimum image on the snapshot's
    periodic axes) exceeds ``(1 + slack) (r_i + r_j)`` cannot be one: its
    file, its box or its units are wrong (a periodic contact read without
    its box is mis-imaged across the whole box). Rows whose force is
    exactly zero (kept with ``keep_zero_force``) are not checked: they are
    neighbours, not contacts. Given a dump's per-contact `periodic_flags`,
    each is checked against the geometry in the same pass: a contact
    crosses a periodic boundary exactly when the separation of the two
    centres exceeds half the box length on some periodic axis.

    Parameters
    ----------
    snapshot : Snapshot
        Validated; positions as the particle file gives them.
    label : Labeller
        Names the file line of a pair contact.
    hint : str
        What the user can do about it (the options of the route).
    slack : float
        Relative tolerance, 0.01.
    periodic_flags : (M,) float64, optional
        1 (crossing) or 0 per pair contact (LIGGGHTS' ``periodic`` column).

    Raises
    ------
    InputError
        At the first such contact, naming its line, the two ids and the distance and radii, or the flag and
        the separation.
    """
    lengths = wrap_lengths(snapshot.box, snapshot.periodic, snapshot.dimension)
    half = np.where(lengths > 0, 0.5 * lengths, np.inf)
    for start in range(0, snapshot.pairs.shape[0], CHECK_ROWS):  # in pieces: (rows, d) temporaries only
        pairs = snapshot.pairs[start : start + CHECK_ROWS]
        separation = snapshot.positions[pairs[:, 1]] - snapshot.positions[pairs[:, 0]]
        crossing = None if periodic_flags is None else np.any(np.abs(separation) > half, axis=1)
        distance = _wrapped_norms(separation, lengths)
        reach = snapshot.radii[pairs[:, 0]] + snapshot.radii[pairs[:, 1]]
        bad = np.flatnonzero((distance > (1.0 + slack) * reach)
                             & np.any(snapshot.forces[start : start + CHECK_ROWS] != 0, axis=1))
        if bad.size:
            row = int(bad[0])
            first, second = snapshot.ids[pairs[row]]
            raise InputError(
                f"{label(start + row)}: particles {first} and {second} do not touch: their centres are "
                f"{distance[row]:.6g} apart, {distance[row] / reach[row]:.4g} times the sum of their radii "
                f"({reach[row]:.6g}), beyond the {100 * slack:g}% a contact may reach: a minimum image, a unit or an "
                f"id is wrong ({hint}); a cohesive law (JKR, DMT) holds contacts further out: allow them with "
                f"--touching-tolerance (Python: touching_tolerance=), e.g. 0.1 for 10%"
            )
        if crossing is not None:
            _check_flags(snapshot, crossing, periodic_flags, start, label)


def _check_flags(snapshot: Snapshot, crossing: np.ndarray, flags: np.ndarray, start: int, label: Labeller) -> None:
    """Refuse the first contact of a piece whose periodic flag disagrees with its `crossing` (`check_touching`)."""
    bad = np.flatnonzero(crossing != (flags[start : start + crossing.size] != 0))
    if not bad.size:
        return
    k = start + int(bad[0])
    first, second = snapshot.ids[snapshot.pairs[k]]
    separation = snapshot.positions[snapshot.pairs[k, 1]] - snapshot.positions[snapshot.pairs[k, 0]]
    geometry = "cross" if crossing[bad[0]] else "do not cross"
    raise InputError(
        f"{label(k)}: periodic flag {flags[k]:g}, but particles {first} and {second} "
        f"(separation {np.round(separation, 9).tolist()} m, periodic box lengths "
        f"{(snapshot.box[:, 1] - snapshot.box[:, 0]).tolist()} m, periodic axes {snapshot.periodic.tolist()}) "
        f"{geometry} a periodic boundary: the particle file, the contact file and the box do not describe "
        "one state"
    )


def untouched_pairs(forces: np.ndarray, positions: np.ndarray, radii: np.ndarray, pairs: np.ndarray,
                    lengths: np.ndarray) -> np.ndarray:
    """Pair rows that are neighbours, not contacts: zero force in every component, centres at least r_i + r_j apart.

    Parameters
    ----------
    forces : (M, d) float64, N
    positions : (N, d) float64, m
    radii : (N,) float64, m
    pairs : (M, 2) int64
        Indices into the particles.
    lengths : (d,) float64, m
        `wrap_lengths` of the box (minimum image).

    Returns
    -------
    (M,) bool
    """
    out = np.zeros(forces.shape[0], dtype=bool)
    rows = np.flatnonzero(np.all(forces == 0, axis=1))
    if rows.size:
        reach = radii[pairs[rows, 0]] + radii[pairs[rows, 1]]
        out[rows] = pair_distances(positions, pairs, lengths, rows) >= reach
    return out


def untouched_walls(forces: np.ndarray, points: np.ndarray, positions: np.ndarray, radii: np.ndarray,
                    particles: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Wall rows that do not touch: zero force in every component, contact point at least the radius from the centre.

    Parameters
    ----------
    forces, points : (K, d) float64, N and m
    positions : (N, d) float64, m
    radii : (N,) float64, m
    particles : (K,) int64
        Indices into the particles.
    lengths : (d,) float64, m

    Returns
    -------
    (K,) bool
    """
    out = np.zeros(forces.shape[0], dtype=bool)
    rows = np.flatnonzero(np.all(forces == 0, axis=1))
    if rows.size:
        at = particles[rows]
        out[rows] = _wrapped_norms(points[rows] - positions[at], lengths) >= radii[at]
    return out
