"""The one law YADE runs (`workflow.contact.Viscoelastic`), as YADE's material numbers; the scenes it refuses.

YADE 2023.02's ``Ip2_ViscElMat_ViscElMat_ViscElPhys`` gives a contact of
two bodies the stiffnesses and the dashpot of their materials in series,
1/(1/a_1 + 1/a_2) (its ``contactParameterCalculation``), so a material
holds twice the contact's value, the walls' materials too: `material_value`
searches the doubles next to 2 a for the one whose series with itself is a.
The friction of a contact is tan of an angle (``tangensOfFrictionAngle``),
per pair of materials through a ``MatchMaker``: `friction_angle` searches
the doubles next to atan(mu) for the one whose tan is mu. Both searches are
Python's float arithmetic, which is YADE's (IEEE doubles, libm ``tan``). The
result is exact where a double gives it (525000, 0.1: the scenes of
``inputs/``), else the nearest one can, one ulp off: about one value in
seven has no exact material value (e.g. 0.1 + 2**-50), one in five no exact
angle (1.0 has none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.errors import InputError

from ..contact import Viscoelastic, law_of
from ..scene import Scene

SEARCH_ULPS = 4
"""How many doubles on each side of the first guess the searches try (measured: the exact one, where it exists,
is 2 a itself, and within one of atan(mu))."""


def yade_law(scene: Scene) -> Viscoelastic:
    """The law YADE runs `scene` with.

    Raises
    ------
    InputError
        In one line naming the ingredient, for any other ``[contact] model``,
        for ``[fill] friction``, ``[settle] damping`` and ``[compress]`` (LAMMPS only), for
        ``[walls] sides = false`` (a periodic x axis, which this route does not write) and for
        ``[numerics]`` neighbour-list settings other than the skin.
    """
    where, law = scene.source or "scene", law_of(scene)
    if not isinstance(law, Viscoelastic):
        raise InputError(
            f'{where}: YADE runs only [contact] model = "viscoelastic" (got {scene.contact.model!r}), the law it '
            "shares with LAMMPS and LIGGGHTS (see workflow.contact); use --engine lammps or liggghts"
        )
    refused = [name for name, given in (
        ("[fill] friction (LAMMPS only)", scene.fill.friction is not None),
        ("[settle] damping (LAMMPS only)", scene.settle.damping > 0),
        ("[compress] (LAMMPS only)", scene.compress is not None),
        ("[walls] sides = false (a periodic x axis)", not scene.walls.sides),
        ("[numerics] neigh_every, neigh_delay, binsize or balance (LAMMPS and LIGGGHTS neighbour lists; YADE's "
         "collider takes the skin alone)",
         (scene.numerics.neigh_every, scene.numerics.neigh_delay, scene.numerics.binsize, scene.numerics.balance)
         != (1, 0, 0.0, 0)),
    ) if given]
    if refused:
        raise InputError(f"{where}: YADE does not run {' and '.join(refused)}; use --engine lammps or drop it")
    return law


def series(a: float, b: float) -> float:
    """YADE's combination of two materials' values: 1/(1/a + 1/b)."""
    return 1.0 / (1.0 / a + 1.0 / b)


def _nearest(start: float, value, target: float) -> float:
    """Of `start` and the `SEARCH_ULPS` doubles on each side, the one whose `value` is nearest `target` (`start`'s
    side first on a tie)."""
    candidates, up, down = [start], start, start
    for _ in range(SEARCH_ULPS):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    return min(candidates, key=lambda candidate: abs(value(candidate) - target))


def material_value(contact: float) -> float:
    """The material value whose series with itself is `contact` (N/m or N s/m; about 2 x `contact`): exactly
    where a double gives it, else to one ulp."""
    return _nearest(2.0 * contact, lambda value: series(value, value), contact)


def friction_angle(coefficient: float) -> float:
    """The angle, rad, whose tan is the friction `coefficient`: exactly where a double gives it, else to one ulp."""
    return _nearest(math.atan(coefficient), math.tan, coefficient)


@dataclass(frozen=True)
class Materials:
    """The numbers of YADE's ``ViscElMat`` materials and ``MatchMaker`` that make a `Viscoelastic` law.

    Attributes
    ----------
    kn, ks : float, N/m
        Material stiffnesses (twice the contact's kn and kt, to the last bit where a double gives it).
    cn : float, N s/m
        Material dashpot (twice the contact's c_n, as kn).
    disk_angle, wall_angle, side_angle : float, rad
        Friction angles of disk-disk, disk-bottom and disk-punch, disk-side wall contacts.
    """

    kn: float
    ks: float
    cn: float
    disk_angle: float
    wall_angle: float
    side_angle: float

    @classmethod
    def of(cls, law: Viscoelastic) -> "Materials":
        """The materials of `law`."""
        return cls(
            kn=material_value(law.kn),
            ks=material_value(law.kt),
            cn=material_value(law.damping),
            disk_angle=friction_angle(law.friction),
            wall_angle=friction_angle(law.wall_friction),
            side_angle=friction_angle(law.side_friction),
        )
