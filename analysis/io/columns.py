"""Column mappings: which columns of a contact dump hold each contact field.

``dump local`` columns carry user-chosen names (``c_pl[1]``), so a *column
mapping* says where each field is. Fields:

=============  =====================================================  =======
field          meaning                                                needed
=============  =====================================================  =======
``id1``        id of the particle the force acts on                   always
``id2``        id of the other particle                               pairs
``fx fy fz``   force on ``id1`` due to ``id2`` (or the wall), N       always
``cx cy cz``   contact point, m                                       walls
``wall``       wall id, negative (a column or a constant)             walls
``periodic``   1 where the contact crosses a periodic boundary        no
``touching``   rows where this is 0 are not contacts (dropped)        no
=============  =====================================================  =======

(``fz``, ``cz`` only in 3D.) A mapping is written as a string,
``"id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[3],fy=c_pf[2]+c_pf[4]"``, or as a
small TOML file with the same keys (``fx = "c_pf[1]+c_pf[3]"``, or a list
of column names); a ``+`` sums columns (normal plus tangential force, as
``compute pair/local fx fy p1 p2`` of a granular pair style gives them) and a
number is a constant (``wall=-3``: every row of the file touches wall -3).
A field the mapping does not name is read from a column of its own name
(``id1``, ``fx``, ...), where the file has one.

Wall contacts come from a second file and mapping: either a ``dump local``
with a wall-id column or a constant wall id, or the per-atom ``contacts``
array of ``fix wall/gran`` (or ``wall/gran/region``) in a per-atom dump
(``id1=id,touching=f_w[1],fx=f_w[2],fy=f_w[3],cx=f_w[5],cy=f_w[6],wall=-1``).

"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from ..errors import InputError
from .text.header import FrameHeader
from .text.table import is_number

FIELDS = ("id1", "id2", "fx", "fy", "fz", "cx", "cy", "cz", "wall", "periodic", "touching")
WALL_IDS = {"bottom": -1, "sides": -2, "punch": -3}
"""This project's walls: name (its fix ID in the engines' inputs) -> its (negative) id in snapshots."""
WALL_NAMES = {wall_id: name for name, wall_id in WALL_IDS.items()}
LID_ID = -4
"""The lid of a compressed bed (``[compress]``, LAMMPS only) in snapshots."""
WALL_FIXES = {**WALL_IDS, "left": WALL_IDS["sides"], "right": WALL_IDS["sides"], "lid": LID_ID, "lid_left": LID_ID,
              "lid_right": LID_ID}
"""Fix ID of a wall in this project's LAMMPS inputs -> its id in snapshots: a compressed bed's side walls
(``left``, ``right``: moved by the servo) are the side walls, -2; its lid (``lid``, or ``lid_left`` and
``lid_right`` either side of a punch) -4."""


@dataclass(frozen=True)
class Source:
    """A contact field as ``scale * (sum of columns) + offset``; no columns: the constant `offset`."""

    columns: tuple[str, ...] = ()
    scale: float = 1.0
    offset: float = 0.0


class ColumnSource(Protocol):
    """Anything that tells, for a frame header, where each contact field comes from."""

    def resolve(self, header: FrameHeader) -> dict[str, Source]: ...


@dataclass(frozen=True)
class ColumnMap:
    """A named column mapping of a contact file (see the module docstring).

    Attributes
    ----------
    fields : dict of str to Source
        Fields not in it are read from the column of their own name, where
        the file has one.
    """

    fields: Mapping[str, Source]

    def resolve(self, header: FrameHeader) -> dict[str, Source]:
        """Each field's source: the mapping's, else a column of `header` with the field's name."""
        return {name: Source((name,)) for name in FIELDS if name in header.columns} | dict(self.fields)


ColumnSpec = str | Path | Mapping[str, object] | ColumnSource | None
"""A column mapping as the readers accept it: string, TOML path, dict, `ColumnMap` or other `ColumnSource`."""


def parse_columns(spec: str | Path | Mapping[str, object] | ColumnMap | None) -> ColumnMap:
    """A `ColumnMap` from a ``--columns`` string, a TOML file, a dict, or None (names as they are).

    A string ending in ``.toml`` (or a Path) is a file; any other string is
    ``field=column[+column...],field=number,...``.

    Raises
    ------
    InputError
        For an unknown field, an empty value or an unreadable TOML file.
    """
    if spec is None:
        return ColumnMap({})
    if isinstance(spec, ColumnMap):
        return spec
    if isinstance(spec, Path) or (isinstance(spec, str) and spec.endswith(".toml")):
        try:
            with open(spec, "rb") as handle:
                spec = tomllib.load(handle)
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise InputError(f"{spec}: cannot read the column mapping: {error}") from None
    elif isinstance(spec, str):
        entries = [entry.partition("=") for entry in spec.split(",") if entry.strip()]
        bad = [key for key, equals, _ in entries if not equals]
        if bad:
            raise InputError(f"column mapping: expected field=column, got {bad[0].strip()!r}")
        spec = {key.strip(): value.strip() for key, _, value in entries}
    return ColumnMap({field: _source(field, value) for field, value in spec.items()})


def _source(field: str, value: object) -> Source:
    """The `Source` of one mapping entry: a number, ``"a+b"``, or a list of column names."""
    if field not in FIELDS:
        raise InputError(f"column mapping: unknown field {field!r} (fields: {', '.join(FIELDS)})")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Source(offset=float(value))
    columns = [c.strip() for c in (value.split("+") if isinstance(value, str) else map(str, value))]
    if not columns or not all(columns):
        raise InputError(f"column mapping: no column given for {field!r}")
    if len(columns) == 1 and is_number(columns[0]):
        return Source(offset=float(columns[0]))
    return Source(tuple(columns))


PROJECT_CONTACT_HEADER = (
    "c_pair_atoms[1]", "c_pair_atoms[2]", "c_pair_force[1]", "c_pair_force[2]", "c_pair_force[3]", "c_pair_force[4]",
)
"""Columns of this project's contact dump: atom ids, normal force x y, tangential force x y (on the first atom)."""
PROJECT_CONTACT_COLUMNS = parse_columns(
    "id1=c_pair_atoms[1],id2=c_pair_atoms[2],fx=c_pair_force[1]+c_pair_force[3],fy=c_pair_force[2]+c_pair_force[4]"
)
"""The mapping of `PROJECT_CONTACT_HEADER`: the force is normal plus tangential."""
PROJECT_WALL_FIELDS = {"touching": 1, "fx": 2, "fy": 3, "fz": 4, "cx": 5, "cy": 6, "cz": 7}
"""Field -> column (1-based) of the per-atom ``contacts`` array of ``fix wall/gran`` and ``wall/gran/region``."""


@dataclass(frozen=True)
class DefaultPairColumns:
    """The pair mapping where none is given (a `ColumnSource`).

    `PROJECT_CONTACT_COLUMNS` on a header of exactly `PROJECT_CONTACT_HEADER`
    (this project's contact dump), else every field from the column of its
    own name.
    """

    def resolve(self, header: FrameHeader) -> dict[str, Source]:
        """Where each contact field of a frame of `header` is."""
        mapping = PROJECT_CONTACT_COLUMNS if header.columns == PROJECT_CONTACT_HEADER else ColumnMap({})
        return mapping.resolve(header)


def project_wall_columns(header: FrameHeader, axes: tuple[str, ...]) -> tuple[ColumnMap, ...]:
    """Mappings of the wall contacts in a per-atom frame of this project's layout.

    Parameters
    ----------
    header : FrameHeader
        A per-atom frame (``ITEM: ATOMS``).
    axes : tuple of str
        The particles' axes, ``("x", "y")`` in 2D: the force and point
        columns of the other axes are not needed.

    Returns
    -------
    tuple of ColumnMap
        One per wall fix of `WALL_FIXES` (in its order) of which the header
        has every column ``f_<wall>[k]`` of `PROJECT_WALL_FIELDS` the
        dimension needs, mapping those fields, ``id1`` (the ``id`` column)
        and the constant wall id; empty when the header has none.
    """
    needed = [name for name in PROJECT_WALL_FIELDS if name == "touching" or name[1] in axes]
    mappings = []
    for wall, wall_id in WALL_FIXES.items():
        fields = {name: Source((f"f_{wall}[{PROJECT_WALL_FIELDS[name]}]",)) for name in needed}
        if all(source.columns[0] in header.columns for source in fields.values()):
            mappings.append(ColumnMap({"id1": Source(("id",)), **fields, "wall": Source(offset=float(wall_id))}))
    return tuple(mappings)


def column_source(spec: ColumnSpec, default: ColumnSource = ColumnMap({})) -> ColumnSource:
    """The `ColumnSource` of a mapping as the readers accept it; `default` where `spec` is None.

    Raises
    ------
    InputError
        As `parse_columns`.
    """
    if spec is None:
        return default
    return parse_columns(spec) if isinstance(spec, (str, Path, Mapping)) else spec


def resolve_fields(
    mapping: ColumnSource, header: FrameHeader, required: list[str], optional: list[str]
) -> dict[str, Source]:
    """The sources of the `required` fields and of those `optional` ones the mapping gives, for one frame.

    Raises
    ------
    InputError
        Naming the fields the mapping does not give, and the file's columns.
    """
    sources = mapping.resolve(header)
    missing = [name for name in required if name not in sources]
    if missing:
        plane = ("; or, if the run is 2D (its z varies only slightly), read it in a plane: --plane xy "
                 "(Python: plane='xy')") if {"fz", "cz"} & set(missing) else ""
        raise InputError(
            f"{header.path}: the column mapping gives no {', '.join(missing)} "
            f"(ITEM: {header.kind} has: {' '.join(header.columns)}); pass a mapping, e.g. "
            f"'{','.join(f'{m}=COLUMN' for m in missing)}'{plane}"
        )
    return {name: sources[name] for name in required + optional if name in sources}


def evaluate(source: Source, table: dict[str, np.ndarray], rows: int) -> np.ndarray:
    """``scale * sum(columns) + offset`` over `rows` rows, (rows,) float64, from the columns in `table`."""
    if not source.columns:
        return np.full(rows, source.offset)
    total = sum((table[c] for c in source.columns[1:]), table[source.columns[0]])
    return total if (source.scale, source.offset) == (1.0, 0.0) else total * source.scale + source.offset
