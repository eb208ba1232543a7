"""The contact laws LIGGGHTS runs, as its commands: model keywords, their settings, material properties.

LIGGGHTS expresses three laws of `workflow.contact` exactly:

* ``model = "matched"`` (`Matched`): ``model hooke/stiffness tangential
  history [rolling_friction epsd2]`` with ``limitForce on`` (the dashpot
  never pulls) and properties ``kn kt gamman gammat coefficientFriction
  [coefficientRollingFriction]``;
* ``model = "viscoelastic"`` (`Viscoelastic`): ``model hooke/stiffness
  tangential history`` with ``absolute_damping on tangential_damping off
  limitForce on`` (the dashpot gamman_abs in N s/m, not per unit mass) and
  properties ``kn kt gamman_abs gammat_abs coefficientFriction``
  (``src/normal_model_hooke_stiffness.h``: gamman_abs is used as it is);
* ``model = "walton-braun"`` (`WaltonBraun`): ``model edinburgh/stiffness
  tangential history [rolling_friction epsd2]`` in its linear, non-adhesive
  limit, with ``fixKc on tangential_damping off limitForce on``:
  ``LoadingStiffness`` k1 = kn, ``UnloadingStiffness`` the ratio k2 / k1,
  ``coefficientAdhesionStiffness``, ``pullOffForce`` and ``surfaceEnergy``
  0, ``overlapExponent`` and ``adhesionExponent`` 1 (linear),
  ``coefficientRestitution`` 1 (its dashpot gamma_n = sqrt(4 m* kn / (1 +
  (pi / ln e)^2)) is then 0), and the friction coefficients. The model makes
  the tangential spring kn (``double kt = kn;`` in LIGGGHTS'
  ``src/normal_model_edinburgh_stiffness.h``), so kt must equal kn.

LIGGGHTS 3.8 stores each history value of a pair once and negates it for
the partner (``src/fix_contact_history.cpp``); edinburgh/stiffness
registers its ``deltaMax`` as such a value, so a pair stored the other way
round (its atoms' local order swapped by a spatial sort, or a rank change)
restarts on the loading line. A Walton-Braun run therefore switches atom
sorting off (`header_settings`, again after each ``clear``), runs on one
rank and levels the bed by parking the disks above it instead of deleting
them (``delete_atoms`` fills each hole with the last atom and swapped 5 of
716 contacts on the tiny bed; `workflow.liggghts.commands.level`): no
contact is reversed in any phase (docs/engines/walton-braun.md).

The properties are ``fix property/global ... peratomtypepair N`` matrices
over the atom types of `workflow.liggghts.data` (type 1: disks, type 2:
walls, for the wall friction; type 3: the side walls, only when ``[walls]
side_friction`` differs from ``[contact] wall_friction``).
"""

from __future__ import annotations

from analysis.errors import InputError

from ..contact import HookeRestitution, Matched, Viscoelastic, WaltonBraun, law_of
from ..scene import Scene
from ..script import float_text
from .data import DISK_TYPE, SIDE_TYPE, atom_types

LiggghtsLaw = Matched | WaltonBraun | Viscoelastic


def liggghts_law(scene: Scene) -> LiggghtsLaw:
    """The law LIGGGHTS runs `scene` with.

    Raises
    ------
    InputError
        For the LAMMPS route's model, for a Walton-Braun kt other than kn, and
        for the LAMMPS-only settings ``[fill] friction``, ``[settle] damping``, ``[compress]`` (LIGGGHTS'
        servo wall, ``mesh/surface/stress/servo``, runs a controller of its own, not this servo) and
        ``[numerics] balance``.
    """
    where, law = scene.source or "scene", law_of(scene)
    if isinstance(law, HookeRestitution):
        raise InputError(
            f'{where}: LIGGGHTS runs the engine-matched and the Walton-Braun contact models; add model = "matched" '
            f'(or "walton-braun") to [contact] (got {scene.contact.model!r}): the matched dashpot is gamma_n m* '
            "(restitution then holds for two mean disks), it has no tangential dashpot and its rolling spring is "
            "kt R*^2 (see workflow.contact)"
        )
    lammps_only = [name for name, given in (("[fill] friction", scene.fill.friction is not None),
                                            ("[settle] damping", scene.settle.damping > 0),
                                            ("[compress]", scene.compress is not None),
                                            ("[numerics] balance", scene.numerics.balance > 0)) if given]
    if lammps_only:
        raise InputError(f"{where}: {' and '.join(lammps_only)} run in LAMMPS only; use --engine lammps or drop them")
    if isinstance(law, WaltonBraun) and law.kt != law.kn:
        raise InputError(
            f'{where}: [contact] kt must equal kn with model = "walton-braun" in LIGGGHTS: its edinburgh/stiffness '
            f"model sets the tangential spring to kn (got kt = {law.kt!r}, kn = {law.kn!r} N/m)"
        )
    return law


def header_comments(scene: Scene, law: LiggghtsLaw) -> list[str]:
    """The comment lines naming the law at the top of ``in.liggghts``."""
    if isinstance(law, Matched):
        return [
            "# Contact model: engine-matched (workflow/contact.py); type 1 disks, type 2 walls.",
            f"# gamma_n = {law.gamma_n:.6g} 1/s: two disks of mean radius rebound with e = {scene.contact.restitution:.6g}",
        ]
    if isinstance(law, Viscoelastic):
        return [
            "# Contact model: viscoelastic, the law of LAMMPS, LIGGGHTS and YADE (workflow/contact.py); type 1 disks,",
            f"# type 2 walls. c_n = {law.damping:.6g} N s/m for every contact: two disks of mean radius rebound with "
            f"e = {scene.contact.restitution:.6g}",
        ]
    return [
        "# Contact model: walton-braun (workflow/contact.py), edinburgh/stiffness in its linear, non-adhesive limit;",
        f"# k1 = {law.kn:.6g} N/m loading, k2 = {law.unloading_stiffness:.6g} N/m un/reloading, no dashpot "
        f"(e = {law.restitution:.6g}); type 1 disks, type 2 walls.",
        "# Atom sorting off and one rank: LIGGGHTS 3.8 forgets deltaMax of a pair stored the other way round.",
    ]


def header_settings(law: LiggghtsLaw) -> str:
    """The ``atom_modify`` line of the header (every simulation, so again after ``clear``)."""
    if isinstance(law, WaltonBraun):
        return "atom_modify map array sort 0 0  # no spatial sort: a reordered pair would lose its deltaMax"
    return "atom_modify map array"


def model(law: LiggghtsLaw) -> str:
    """Contact model arguments of ``pair_style gran`` and ``fix wall/gran``."""
    rolling = " rolling_friction epsd2" if law.rolling_friction is not None else ""
    normal = "edinburgh/stiffness" if isinstance(law, WaltonBraun) else "hooke/stiffness"
    return f"model {normal} tangential history{rolling}"


def settings(law: LiggghtsLaw) -> str:
    """The model settings, after everything else on a ``pair_style gran`` or ``fix wall/gran`` line."""
    if isinstance(law, Matched):
        return "limitForce on"
    if isinstance(law, Viscoelastic):
        return "absolute_damping on tangential_damping off limitForce on"
    return "fixKc on tangential_damping off limitForce on"


def _per_type_pair(name: str, types: int, pair: float, wall: float, side: float) -> str:
    """``fix property/global`` of a type-pair matrix: disk-disk `pair`, disk-side wall `side`, else `wall`.

    The side-wall type exists when `types` is 3 (`atom_types`); walls never touch walls.
    """
    matrix = [
        pair if i == j == DISK_TYPE else side if SIDE_TYPE in (i, j) else wall
        for i in range(1, types + 1)
        for j in range(1, types + 1)
    ]
    return f"fix m_{name} all property/global {name} peratomtypepair {types} " + " ".join(map(float_text, matrix))


def _same(name: str, types: int, value: float) -> str:
    """A type-pair matrix with one value throughout."""
    return _per_type_pair(name, types, value, value, value)


def properties(scene: Scene, law: LiggghtsLaw) -> list[str]:
    """Material properties of the law (type 1 disks, type 2 walls, type 3 side walls if any)."""
    types = atom_types(scene)
    if isinstance(law, Matched):
        cmds = [
            _same("kn", types, law.kn),
            _same("kt", types, law.kt),
            _same("gamman", types, law.gamma_n),
            _same("gammat", types, 0.0) + "  # no tangential dashpot (dumped forces would not match the applied ones)",
        ]
    elif isinstance(law, Viscoelastic):
        cmds = [
            _same("kn", types, law.kn),
            _same("kt", types, law.kt),
            _same("gamman_abs", types, law.damping) + "  # N s/m, the same for every contact",
            _same("gammat_abs", types, 0.0) + "  # no tangential dashpot (the model still reads it)",
        ]
    else:
        cmds = [
            _same("LoadingStiffness", types, law.kn) + "  # k1, N/m (also the tangential and rolling spring)",
            _same("UnloadingStiffness", types, 1.0 / law.unloading_ratio) + "  # k2 / k1",
            _same("coefficientAdhesionStiffness", types, 0.0),
            _same("pullOffForce", types, 0.0),
            _same("surfaceEnergy", types, 0.0),
            "fix m_overlapExponent all property/global overlapExponent scalar 1.0  # linear branches",
            "fix m_adhesionExponent all property/global adhesionExponent scalar 1.0",
            _same("coefficientRestitution", types, 1.0) + "  # ln e = 0: no normal dashpot",
        ]
    cmds.append(_per_type_pair("coefficientFriction", types, law.friction, law.wall_friction, law.side_friction))
    if law.rolling_friction is not None:
        cmds.append(_same("coefficientRollingFriction", types, law.rolling_friction))
    return cmds
