"""Scene -> LAMMPS commands, the standalone ``in.lammps`` of a run, and its data file.

The driver (`workflow.lammps.driver`) and the input script written into the run
folder use the same command blocks, so a LAMMPS user can rerun a scene with
the plain ``lmp -in in.lammps`` and get the same physics. Every block that
writes the contact law takes the law (`lammps_law`, derived once per run
by the engine) and reads its numbers from it alone: `law_variables` opens
every simulation with them as commented ``variable`` definitions (their
keys and the scene file's comments on them, Table I's values) and the
granular model they make, once (``variable model string "hooke ${kn}
..."``); ``pair_coeff`` and every granular wall refer to it with their own
friction coefficient (``pair_coeff * * ${model} ${mu}``). They are string
variables, so ``${kn}`` gives back every digit of the value as written
(``repr``: the double itself), where an equal-style one would print 15.

Only the ingredients a scene switches on are emitted: no rolling friction
without ``[rolling]``, no gravity fix without ``[gravity]``, no side walls (x
then periodic) without ``[walls] sides``, no punch without ``[punch]``.

``[compress]`` (`workflow.scene.Compress`): after the levelling settle the
fixed side walls give way to two granular region walls (``left``,
``right``: planes) and a lid (``lid``: a block on the highest disk, or
``lid_left`` and ``lid_right`` either side of a punch's face, over which
a ``lid_centre`` block closes the lid during the compression); each is a region at the place the compression began,
displaced by the equal-style variable ``<wall>_d`` = ``<wall>_d0 +
<wall>_v (step - <wall>_s0) dt``. Before each chunk the servo
(`compress_servo`) restarts each displacement from where it is, at the
velocity of that wall's stress error; afterwards (`compress_hold`) the
velocities are 0 and a restarted run defines the same walls with
constant displacements (`held_walls`).

Contact model (``pair_style granular``, the same on the walls):
``hooke kn e_c damping coeff_restitution limit_damping`` is a linear normal
spring whose dashpot never pulls; e_c is chosen so that the rebound has the
scene's restitution e despite the clipping (`workflow.restitution`);
``rolling sds k_roll gamma mu_roll`` the rolling spring, k_roll =
K_rot / R_eff^2 (see `workflow.scene.Rolling`); ``tangential linear_history
kt x_t mu`` a tangential spring with a Coulomb slider, last, so that each
surface appends its mu (``[contact] friction`` between disks,
``wall_friction`` on the bottom and the punch, ``[walls] side_friction`` on
the side walls; LAMMPS takes the sub-models in any order). Disks: ``set
density/disc`` with density x thickness gives m = rho t pi r^2 and ``fix
nve/sphere disc`` the disk inertia m r^2 / 2. With ``[contact] model =
"matched"`` (`workflow.contact.Matched`) the model is the one LIGGGHTS expresses too
(``hooke kn gamma_n damping mass_velocity limit_damping``, no tangential or
rolling dashpot, ``rolling sds`` with k_roll = kt), the disk inertia as
LIGGGHTS' ``nve/sphere`` takes it in 2D; ``model = "viscoelastic"``
(`workflow.contact.Viscoelastic`) the one LIGGGHTS and YADE express too
(``hooke kn c_n damping velocity limit_damping``, no rolling).
``model = "walton-braun"`` is refused (`lammps_law`): no normal model of
LAMMPS 2025.7 is linear and hysteretic.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from analysis.errors import InputError
from analysis.runs.folder import snapshot_stem

from .. import script
from ..contact import DISK_INERTIA, HookeRestitution, Matched, Viscoelastic, WaltonBraun, law_of
from ..engine import depth_steps
from ..fill import fill_positions
from ..scene import Scene
from ..script import float_text, thermo_style

COMPRESS_WALLS = (("left", 1.0), ("right", -1.0), ("lid", -1.0))
"""The walls ``[compress]`` moves, each with the sign of its inward motion along its axis (x, x, y)."""
LID_HEIGHT = 4.0
"""The lid block's height, in largest disk radii (only its lower face touches disks)."""

DATA_FILE = "fill.data"
"""The fill's LAMMPS data file; the fix ID of each wall is its name in `analysis.runs.folder.WALL_IDS`."""


@dataclass(frozen=True)
class Names:
    """Compute, fix and variable names shared by the driver and the script."""

    pair_force: str = "pair_force"
    pair_atoms: str = "pair_atoms"
    ke: str = "ke"
    rot: str = "rot"
    top: str = "top"
    top_all: str = "top_all"
    model: str = "model"
    """The granular model of the law, up to its friction coefficient (`law_variables`)."""
    friction: str = "mu"
    wall_friction: str = "mu_wall"
    side_friction: str = "mu_side"
    fill_friction: str = "mu_fill"


NAMES = Names()
LammpsLaw = HookeRestitution | Matched | Viscoelastic


@dataclass(frozen=True)
class LawNumber:
    """One variable of `law_variables`: its units (None: a pure number), what it is, the scene key it comes from,
    the units that key's comment starts with, and the key's default where the scene may leave it out."""

    units: str | None
    what: str
    key: str
    key_units: str | None = None
    default: str | None = None

    def comment(self, sources: Mapping[str, str]) -> str:
        """Units, what it is, and its key with its source: its comment in the scene file (`sources`,
        `workflow.scene.Scene.sources`) to the end of its first clause, past the key's units."""
        source = sources.get(self.key)
        if source and self.key_units and source.startswith(f"{self.key_units};"):
            source = source[len(self.key_units) + 1:].strip()
        origin = self.key
        if source:
            origin += ": " + _FIRST_CLAUSE.split(source, maxsplit=1)[0]
        elif sources and source is None and self.default:
            origin += f" not given: {self.default}"
        return f"{self.units + ', ' if self.units else ''}{self.what} ({origin})"


_FIRST_CLAUSE = re.compile(r"(?<!e\.g)[;.]\s")
LAW_NUMBERS = {
    "kn": LawNumber("N/m", "normal spring", "[contact] kn", "N/m"),
    "e_c": LawNumber(None, "coeff_restitution: rebound at [contact] restitution despite limit_damping",
                     "[contact] restitution"),
    "gamma_n": LawNumber("1/s", "normal dashpot per unit effective mass, for the restitution of two mean disks",
                         "[contact] restitution"),
    "c_n": LawNumber("N s/m", "normal dashpot of every contact, for the restitution of two mean disks",
                     "[contact] restitution"),
    "kt": LawNumber("N/m", "tangential spring", "[contact] kt", "N/m"),
    "x_t": LawNumber(None, "tangential dashpot over the normal one", "[contact] tangential_damping"),
    "k_roll": LawNumber("N/m", "rolling spring: torque stiffness / (r_mean / 2)^2", "[rolling] stiffness", "N m/rad"),
    "gamma_roll": LawNumber("N s/m", "rolling dashpot", "[rolling] damping", "N s/m"),
    "mu_roll": LawNumber(None, "rolling friction", "[rolling] friction"),
    NAMES.friction: LawNumber(None, "friction between disks", "[contact] friction"),
    NAMES.wall_friction: LawNumber(None, "friction on the bottom and the punch", "[contact] wall_friction"),
    NAMES.side_friction: LawNumber(None, "friction on the side walls", "[walls] side_friction",
                                   default="[contact] wall_friction"),
    NAMES.fill_friction: LawNumber(None, "friction between disks while the bed is poured", "[fill] friction"),
}
"""Every number `law_variables` may define, by variable name."""
COMMENT_WIDTH = 120
"""Width of the commented variable lines of `law_variables`."""


def lammps_law(scene: Scene) -> LammpsLaw:
    """The law LAMMPS runs `scene` with.

    Raises
    ------
    InputError
        For ``model = "walton-braun"``: LAMMPS 2025.7's ``pair_style
        granular`` has no linear hysteretic normal model (hooke, hertz,
        hertz/material, dmt and jkr are elastic; mdr is Hertzian).
    """
    law = law_of(scene)
    if isinstance(law, WaltonBraun):
        raise InputError(
            f'{scene.source or "scene"}: LAMMPS has no linear hysteretic normal model for [contact] model = '
            '"walton-braun": run it with --engine liggghts'
        )
    return law


def model_arguments(law: LammpsLaw, number: Callable[[str, float], str]) -> str:
    """The granular model of `law` (``pair_coeff * *`` or a granular wall) without its friction coefficient.

    Each number is written as ``number(name, value)``: a `LAW_NUMBERS`
    variable and the law's value of it. The tangential model comes last,
    so that each surface appends its own coefficient.
    """
    kn = number("kn", law.kn)
    if isinstance(law, HookeRestitution):
        normal = f"hooke {kn} {number('e_c', law.coefficient)} damping coeff_restitution"
    elif isinstance(law, Matched):
        normal = f"hooke {kn} {number('gamma_n', law.gamma_n)} damping mass_velocity"
    else:
        normal = f"hooke {kn} {number('c_n', law.damping)} damping velocity"
    kt = number("kt", law.kt)
    dashpot = number("x_t", law.tangential_damping) if isinstance(law, HookeRestitution) else "0.0"
    rolling = ""
    if isinstance(law, HookeRestitution) and law.k_roll is not None:
        rolling = (f" rolling sds {number('k_roll', law.k_roll)} {number('gamma_roll', law.rolling_damping)} "
                   f"{number('mu_roll', law.rolling_friction)}")
    elif isinstance(law, Matched) and law.rolling_friction is not None:
        rolling = f" rolling sds {kt} 0.0 {number('mu_roll', law.rolling_friction)}"
    return f"{normal} limit_damping{rolling} tangential linear_history {kt} {dashpot}"


def granular_model(law: LammpsLaw, friction: float) -> str:
    """The granular model of `law` for one friction coefficient, every number written out: what LAMMPS reads
    from ``${model} ${mu}`` (`law_variables`, `on`)."""
    return f"{model_arguments(law, lambda name, value: float_text(value))} {float_text(friction)}"


def frictions(scene: Scene, law: LammpsLaw) -> dict[str, float]:
    """The friction coefficient of each surface the scene has, by variable name: disks, the bottom and the punch,
    the side walls, and the disks while the bed is poured (``[fill] friction``)."""
    n = NAMES
    surfaces = {n.friction: law.friction}
    if scene.walls.bottom or scene.punch is not None:
        surfaces[n.wall_friction] = law.wall_friction
    if scene.walls.sides:
        surfaces[n.side_friction] = law.side_friction
    if scene.fill.friction is not None:
        surfaces[n.fill_friction] = scene.fill.friction
    return surfaces


def on(friction: str) -> str:
    """The granular model on a surface of friction coefficient variable `friction` (a `frictions` name)."""
    return f"${{{NAMES.model}}} ${{{friction}}}"


def law_variables(scene: Scene, law: LammpsLaw) -> list[str]:
    """The law's numbers as commented ``variable`` definitions, then the granular model they make (``model``).

    Each number is a string variable holding ``repr`` of the law's double:
    ``${kn}`` gives that text back, which LAMMPS parses to the same double.
    Its comment says its units, what it is and its scene key, with the
    scene file's comment on that key (`workflow.scene.Scene.sources`).
    """
    values: dict[str, float] = {}

    def variable(name: str, value: float) -> str:
        values.setdefault(name, value)
        return f"${{{name}}}"

    model = model_arguments(law, variable)
    values.update(frictions(scene, law))
    name_width, value_width = max(map(len, values)), max(len(float_text(v)) for v in values.values())
    where = f" in {scene.source.name}" if scene.source is not None else ""
    lines = textwrap.wrap(
        f'The contact law (workflow.contact.{type(law).__name__}, [contact] model = "{law.model}"), SI units, each '
        f"number with its key{where} and the source its comment there gives. String variables: ${{kn}} is the text "
        "as written, the double the driver runs with (an equal-style variable would print 15 digits).",
        COMMENT_WIDTH, initial_indent="# ", subsequent_indent="# ")
    for name, value in values.items():
        head = f"variable {name:<{name_width}} string {float_text(value):<{value_width}}  # "
        comment = LAW_NUMBERS[name].comment(scene.sources).replace("&", "and")  # a last & would continue the line
        wrapped = textwrap.wrap(comment, COMMENT_WIDTH - len(head)) or [""]
        lines += [head + wrapped[0], *(" " * (len(head) - 2) + "# " + more for more in wrapped[1:])]
    return lines + [
        "# the granular model of disk pairs and walls alike, but the friction coefficient each of them appends",
        f'variable {NAMES.model} string "{model}"',
        "",
    ]


def fixed_walls(scene: Scene, compressed: bool | None = None) -> list[str]:
    """Fix IDs of the walls that exist before the punch: the bottom, and the side walls or, once the bed is
    compressed (by default: whenever the scene has a ``[compress]``), the compressed bed's walls."""
    if compressed is None:
        compressed = scene.compress is not None
    if compressed:
        sides = ["left", "right", *(fix for fix, _, _ in lid_pieces(scene))]
    else:
        sides = ["sides"] if scene.walls.sides else []
    return (["bottom"] if scene.walls.bottom else []) + sides


def header(scene: Scene) -> list[str]:
    """Settings needed before the box exists."""
    x_boundary = "f" if scene.walls.sides else "p"
    return [
        "units si",
        "dimension 2",
        f"boundary {x_boundary} f p",
        "atom_style sphere",
        f"processors {scene.numerics.processors}",
        "comm_modify vel yes",
    ]


def create(scene: Scene) -> list[str]:
    """Read the initial disks and give them disk masses."""
    areal = scene.particles.density * scene.particles.thickness
    return [
        f"read_data {DATA_FILE}",
        f"set group all density/disc {float_text(areal)}  # rho x thickness, kg/m^2",
    ]


def resume(scene: Scene, restart: str) -> list[str]:
    """Settings before, and the reading of, a restart file."""
    return [f"processors {scene.numerics.processors}", f"read_restart {restart}", "comm_modify vel yes"]


def fresh(scene: Scene, law: LammpsLaw) -> list[str]:
    """A new simulation: the law's variables, the box and the disks of the data file, the interactions."""
    return [*law_variables(scene, law), *header(scene), *create(scene), *interactions(scene, law)]


def restarted(scene: Scene, law: LammpsLaw, restart: str, walls: Mapping[str, list[float]] | None = None) -> list[str]:
    """A simulation from restart file `restart`: the law's variables (a restart holds none), the interactions;
    after a compression, with its walls where they are (`workflow.runstate.RunState.walls`)."""
    return [*law_variables(scene, law), *resume(scene, restart), *interactions(scene, law, walls)]


def interactions(scene: Scene, law: LammpsLaw, walls: Mapping[str, list[float]] | None = None) -> list[str]:
    """Pair style, integrator, walls, gravity and the computes snapshots read (after `law_variables`).

    `walls`: a compressed bed's walls (`workflow.runstate.RunState.walls`), held where the compression left
    them (`held_walls`), in place of the side walls; gravity then only if ``[compress] gravity``.
    """
    n = NAMES
    cmds = [
        "pair_style granular",
        f"pair_coeff * * {on(n.friction)}",
        f"neighbor {float_text(scene.numerics.skin)} bin",
        scene.numerics.neigh_modify(),
        f"timestep {float_text(scene.numerics.timestep)}",
        "fix integrate all nve/sphere" + (" disc" if law.inertia == DISK_INERTIA else ""),
    ]
    if scene.numerics.balance:
        cmds.append(f"fix balance all balance {scene.numerics.balance} 1.05 shift {scene.numerics.balance_axes()} 10 1.05")
    if scene.gravity is not None and (walls is None or scene.compress.gravity):
        cmds.append(f"fix gravity all gravity {float_text(scene.gravity)} vector 0 -1 0")
    if scene.walls.bottom:
        cmds.append(f"fix bottom all wall/gran granular {on(n.wall_friction)} yplane 0 NULL contacts")
    if scene.walls.sides and walls is None:
        cmds.append(f"fix sides all wall/gran granular {on(n.side_friction)} xplane 0 {float_text(scene.box.width)} "
                    "contacts")
    if walls is not None:
        cmds += held_walls(scene, walls)
    cmds += [
        "fix planar all enforce2d",
        f"compute {n.ke} all ke",
        f"compute {n.rot} all erotate/sphere",
        f"variable ke_mean equal (c_{n.ke}+c_{n.rot})/atoms",
        f"compute {n.pair_force} all pair/local fx fy p1 p2 cutoff radius",
        f"compute {n.pair_atoms} all property/local patom1 patom2 cutoff radius",
    ]
    thermo = ["step", "time", "atoms", f"c_{n.ke}", f"c_{n.rot}", "v_ke_mean"]
    for wall in fixed_walls(scene, compressed=walls is not None):
        if walls is None or wall == "bottom":  # the compressed walls' computes come with them (`wall_fixes`)
            cmds.append(force_compute(wall))
        thermo += [f"c_{wall}_force[1]", f"c_{wall}_force[2]"]
    if scene.punch is not None:
        half = 0.5 * scene.punch.width
        centre = 0.5 * scene.box.width
        cmds += [
            f"variable {n.top} atom (abs(x-{float_text(centre)})<({float_text(half)}+radius))*(y+radius)",
            f"compute {n.top} all reduce max v_{n.top}",
        ]
        thermo.append(f"c_{n.top}")
    return cmds + [f"thermo {scene.settle.chunk}", *thermo_style(thermo)]


def force_compute(wall: str) -> str:
    """``compute <wall>_force``: the sum of the wall's forces on the disks (x, y), N; minus the bed's on the wall."""
    return f"compute {wall}_force all reduce sum f_{wall}[2] f_{wall}[3]"


def lid_pieces(scene: Scene, centre: bool = False) -> list[tuple[str, str, str]]:
    """The lid's blocks as (fix ID, x from, x to): the whole width (``lid``), or, with a punch, both sides of
    its face (``lid_left``, ``lid_right``) and, during the compression only (`centre`), the piece over it
    (``lid_centre``), which the punch replaces."""
    if scene.punch is None:
        return [("lid", "INF", "INF")]
    middle, half = 0.5 * scene.box.width, 0.5 * scene.punch.width
    left, right = float_text(middle - half), float_text(middle + half)
    return [("lid_left", "INF", left), ("lid_right", right, "INF")] + ([("lid_centre", left, right)] if centre else [])


def wall_fixes(scene: Scene, origin: Mapping[str, float | None], centre: bool) -> list[str]:
    """The compressed bed's walls as granular region walls, each at its `origin` (m: ``left``, ``right`` x,
    ``lid`` y, where the compression began; a lid origin None: the variable ``lid_y0``), displaced by
    ``v_<wall>_d``, each with its force compute; `centre`: the lid's piece over a punch's face too
    (`lid_pieces`)."""
    n = NAMES
    height = LID_HEIGHT * scene.particles.radius_max
    if origin["lid"] is None:
        y0, y1 = "$(v_lid_y0)", f"$(v_lid_y0+{float_text(height)})"
    else:
        y0, y1 = float_text(origin["lid"]), float_text(origin["lid"] + height)
    regions = [
        ("left", f"plane {float_text(origin['left'])} 0 0 1 0 0 side in move v_left_d NULL NULL", n.side_friction),
        ("right", f"plane {float_text(origin['right'])} 0 0 -1 0 0 side in move v_right_d NULL NULL", n.side_friction),
        *((fix, f"block {lo} {hi} {y0} {y1} INF INF side out move NULL v_lid_d NULL", n.wall_friction)
          for fix, lo, hi in lid_pieces(scene, centre)),
    ]
    cmds = []
    for fix, region, friction in regions:
        cmds += [f"region {fix}_wall {region} units box",
                 f"fix {fix} all wall/gran/region granular {on(friction)} region {fix}_wall contacts", force_compute(fix)]
    return cmds


def held_walls(scene: Scene, walls: Mapping[str, list[float]]) -> list[str]:
    """A compressed bed's walls where the compression left them: `wall_fixes` at constant displacements
    (`workflow.runstate.RunState.walls`: each wall's origin and displacement, m)."""
    displacements = [f"variable {wall}_d equal {float_text(walls[wall][1])}" for wall, _ in COMPRESS_WALLS]
    return displacements + wall_fixes(scene, {wall: walls[wall][0] for wall, _ in COMPRESS_WALLS}, centre=False)


def compress_stresses(scene: Scene) -> list[str]:
    """Each moved wall's normal stress (Pa, compressive positive: the force of the bed on it over its length
    and the disk thickness) as ``v_sigma_<wall>``, its relative error ``v_<wall>_error`` = 1 - sigma /
    target, and ``v_compressed``: 1 when every error is within the tolerance and the mean kinetic energy
    per disk below ``[settle] mean_ke``."""
    c, t, width = scene.compress, float_text(scene.particles.thickness), float_text(scene.box.width)
    assert c is not None
    lid = "+".join(f"c_{fix}_force[2]" for fix, _, _ in lid_pieces(scene, centre=True))
    p, tolerance = float_text(c.pressure), float_text(c.tolerance)
    within = "&&".join(f"(abs(v_{wall}_error)<{tolerance})" for wall, _ in COMPRESS_WALLS)
    errors = [f"variable {wall}_error equal 1-v_sigma_{wall}/{p}" for wall, _ in COMPRESS_WALLS]
    return [
        f"variable bed_width equal ({width}+v_right_d)-(0.0+v_left_d)",
        "variable bed_height equal v_lid_y0+v_lid_d",
        f"variable sigma_left equal c_left_force[1]/(v_bed_height*{t})",
        f"variable sigma_right equal -c_right_force[1]/(v_bed_height*{t})",
        f"variable sigma_lid equal -({lid})/(v_bed_width*{t})",
        *errors,
        f"variable compressed equal {within}&&(v_ke_mean<{float_text(c.mean_ke)})",
    ]


def compress_start(scene: Scene) -> list[str]:
    """The start of the compression: the lid on the highest disk (``v_lid_y0``), the side walls where the fixed
    ones were; these walls replace those, at rest; gravity off where ``[compress] gravity = false``."""
    n, c = NAMES, scene.compress
    assert c is not None
    cmds = [
        f"variable {n.top_all} atom y+radius",
        f"compute {n.top_all} all reduce max v_{n.top_all}",
        *thermo_style(["step", f"c_{n.top_all}"]),
        run_command(0, pre=True),
        f"variable lid_y0 equal $(c_{n.top_all})",
        "unfix sides",
        "uncompute sides_force",
    ]
    if scene.gravity is not None and not c.gravity:
        cmds.append("unfix gravity")
    for wall, _ in COMPRESS_WALLS:
        cmds += [f"variable {wall}_d0 equal 0.0", f"variable {wall}_v equal 0.0", f"variable {wall}_s0 equal $(step)",
                 f"variable {wall}_d equal v_{wall}_d0+v_{wall}_v*(step-v_{wall}_s0)*dt"]
    cmds += wall_fixes(scene, {"left": 0.0, "right": scene.box.width, "lid": None}, centre=True)
    cmds += ["unfix planar", "fix planar all enforce2d", *compress_stresses(scene)]
    walls = ["bottom", "left", "right", *(fix for fix, _, _ in lid_pieces(scene, centre=True))]
    thermo = ["step", "time", "atoms", f"c_{n.ke}", f"c_{n.rot}", "v_ke_mean",
              *(f"c_{wall}_force[{k}]" for wall in walls for k in (1, 2)),
              *(f"v_sigma_{wall}" for wall, _ in COMPRESS_WALLS), "v_compressed"]
    return [*cmds, f"thermo {scene.settle.chunk}", *thermo_style(thermo), run_command(0, pre=True)]


def compress_servo(scene: Scene) -> list[str]:
    """Before a chunk: each wall's displacement restarts from where it is, inward at ``[compress] speed`` x
    (target - sigma) / target, clipped to +-speed (m/s)."""
    c = scene.compress
    assert c is not None
    speed = float_text(c.speed)
    cmds = []
    for wall, inward in COMPRESS_WALLS:
        error = f"v_{wall}_error"
        clipped = f"ternary({error}>1,1,ternary({error}<-1,-1,{error}))"
        cmds += [f"variable {wall}_d0 equal $(v_{wall}_d)", f"variable {wall}_s0 equal $(step)",
                 f"variable {wall}_v equal $({float_text(inward)}*{speed}*{clipped})"]
    return cmds


def compress_hold(scene: Scene) -> list[str]:
    """After the compression: the walls stop where they are; over a punch's face, the lid's centre piece goes
    (the punch takes its place)."""
    cmds = []
    for wall, _ in COMPRESS_WALLS:
        cmds += [f"variable {wall}_d0 equal $(v_{wall}_d)", f"variable {wall}_s0 equal $(step)",
                 f"variable {wall}_v equal 0.0"]
    if scene.punch is not None:
        cmds += ["unfix lid_centre", "uncompute lid_centre_force"]
    n = NAMES
    thermo = ["step", "time", "atoms", f"c_{n.ke}", f"c_{n.rot}", "v_ke_mean",
              *(f"c_{wall}_force[{k}]" for wall in fixed_walls(scene, compressed=True) for k in (1, 2))]
    return cmds + thermo_style(thermo)


def compress_loop(scene: Scene) -> list[str]:
    """The compression in the input script: servo, chunk, until ``v_compressed`` or ``[compress] max_time``."""
    c = scene.compress
    assert c is not None
    chunks = max(1, round(c.max_time / (scene.settle.chunk * scene.numerics.timestep)))
    return [
        *compress_start(scene),
        f"variable compress loop {chunks}",
        "label compress_next",
        *compress_servo(scene),
        run_command(scene.settle.chunk, pre=True),
        'if "${compressed} > 0" then "jump SELF compress_done"',
        "next compress",
        "jump SELF compress_next",
        "label compress_done",
        "variable compress delete",
        *compress_hold(scene),
    ]


def level(scene: Scene) -> list[str]:
    """Delete the disks reaching above the bed height.

    The box keeps its fill height: shrinking it would save nothing (the
    domain is split along x) and LAMMPS refuses ``change_box`` after
    ``read_restart``, which a resumed run would need.
    """
    return script.level(scene, "radius")


def punch(scene: Scene, y0: str, step0: str, lead: float = 0.0) -> list[str]:
    """The punch: a block region moving down at constant speed, as a granular wall.

    Parameters
    ----------
    y0, step0 : str
        Height of the punch face at first contact, m, and the step it starts
        at: literal numbers, or LAMMPS immediate variables in the script.
    lead : float, m
        Raise the region by `lead` and lower its displacement by as much:
        the face stays where it is, but a region restored from a restart
        file (which remembers the displacement it had) sees itself move by
        -`lead` at the first set-up. LAMMPS takes a moving region's velocity
        from its displacement since the last step, which is zero at a
        set-up (`run 0` treats the punch as at rest, and its dashpot force
        is lost); the snapshot probe passes lead = V dt so that its set-up
        sees the punch's velocity -V.
    """
    p = scene.punch
    assert p is not None
    centre, half = 0.5 * scene.box.width, 0.5 * p.width
    shifted = f"+{float_text(lead)}" if lead else ""
    return [
        f"variable punch_y0 equal {y0}{shifted}",
        f"variable punch_step0 equal {step0}",
        f"variable punch_dy equal -{float_text(p.velocity)}*(step-v_punch_step0)*dt" + (f"-{float_text(lead)}" if lead else ""),
        f"variable depth equal -(v_punch_dy{shifted})/{float_text(scene.box.bed_height)}",
        f"region punch block {float_text(centre - half)} {float_text(centre + half)} ${{punch_y0}} $(v_punch_y0+{float_text(p.height)}) "
        "INF INF side out move NULL v_punch_dy NULL units box",
        f"fix punch all wall/gran/region granular {on(NAMES.wall_friction)} region punch contacts",
        "unfix planar",
        "fix planar all enforce2d",
        "compute punch_force all reduce sum f_punch[2] f_punch[3]",
        f"thermo {p.log_every}",
        *thermo_style(
            ["step", "time", "atoms", "c_ke", "c_rot", "v_ke_mean", "v_depth", "c_punch_force[1]", "c_punch_force[2]"]
            + [f"c_{w}_force[{k}]" for w in fixed_walls(scene) for k in (1, 2)]
        ),
    ]


def dumps(scene: Scene, stem: str) -> list[str]:
    """LAMMPS' own per-atom and contact dumps of the current step."""
    n = NAMES
    walls = fixed_walls(scene) + (["punch"] if scene.punch is not None else [])
    wall_columns = "".join(f" f_{w}[1] f_{w}[2] f_{w}[3] f_{w}[5] f_{w}[6]" for w in walls)
    return [
        f"write_dump all custom {stem}.atoms.dump id type radius mass x y vx vy omegaz fx fy{wall_columns} "
        "modify sort id format float %.17g",  # positions to the last bit, as in the NPZ
        f"write_dump all local {stem}.contacts.dump c_{n.pair_atoms}[1] c_{n.pair_atoms}[2] "
        f"c_{n.pair_force}[1] c_{n.pair_force}[2] c_{n.pair_force}[3] c_{n.pair_force}[4] "
        "modify format float %.17g",  # the default %g would round atom ids above 999,999
    ]


def run_command(steps: int, pre: bool) -> str:
    """A ``run`` command; ``pre no`` skips the setup (never after a new fix)."""
    return f"run {steps} pre {'yes' if pre else 'no'} post no"


def settle_loop(scene: Scene, label: str) -> list[str]:
    """Run in chunks of ``run N pre yes post no`` until the mean kinetic energy is low enough (or max time)."""
    return script.settle_loop(scene, label, run_command(scene.settle.chunk, pre=True))


def settle_start(scene: Scene, phase: str) -> list[str]:
    """What holds during a settle phase only: ``[settle] damping`` (``fix viscous``) and, while the bed
    is poured (``settle_fill``), ``[fill] friction`` between disks."""
    cmds = [f"fix settle_damping all viscous {float_text(scene.settle.damping)}"] if scene.settle.damping > 0 else []
    if phase == "settle_fill" and scene.fill.friction is not None:
        cmds.append(f"pair_coeff * * {on(NAMES.fill_friction)}")
    return cmds


def settle_end(scene: Scene, phase: str) -> list[str]:
    """Undo `settle_start`: the scene's own interactions again."""
    cmds = ["unfix settle_damping"] if scene.settle.damping > 0 else []
    if phase == "settle_fill" and scene.fill.friction is not None:
        cmds.append(f"pair_coeff * * {on(NAMES.friction)}")
    return cmds


def settle_phase(scene: Scene, phase: str) -> list[str]:
    """One settle phase of the input script, with its settings (`settle_start`, `settle_end`)."""
    return [*settle_start(scene, phase), *settle_loop(scene, phase), *settle_end(scene, phase)]


def input_script(scene: Scene, law: LammpsLaw) -> str:
    """The whole run of `scene` under `law` as one LAMMPS input: fill, settle, level, settle, indent."""
    lines = [
        f"# forcechains scene '{scene.name}': 2D flat punch after Peters et al., PRE 72, 041307 (2005).",
        "# Generated by `forcechains simulate`; run it in the run folder: lmp -in in.lammps",
        "",
        *fresh(scene, law),
    ]
    packing = scene.fill.positions
    state = packing is not None and packing.is_state
    if not state:
        lines += [
            "",
            "# fill and settle under gravity",
            *settle_phase(scene, "settle_fill"),
            "",
            "# level the surface, settle again",
            *level(scene),
            *settle_phase(scene, "settle_level"),
            "write_restart settled.restart",
        ]
    if scene.compress is not None:
        lines += ["", "# [compress]: a lid on the highest disk, lid and side walls under a servo to the target stress",
                  *compress_loop(scene)]
        if scene.punch is None:
            lines += ["# the compressed bed: run 0 evaluates all forces for the dumps", run_command(0, pre=True),
                      *dumps(scene, snapshot_stem(0.0))]
    if scene.punch is not None:
        if scene.compress is not None:
            start = ["", "# indent: the punch starts at the lid's face, through its opening",
                     *punch(scene, "$(v_lid_y0+v_lid_d)", "$(step)")]
        elif state and packing.punch_face is not None:
            start = ["", f"# indent: the exported bed of {packing.path.name} continues, the punch face where it was",
                     *punch(scene, repr(packing.punch_face), "$(step)")]
        else:
            start = ["", "# indent: the punch starts on the highest disk under its face",
                     *thermo_style(["step", f"c_{NAMES.top}"]), run_command(0, pre=True),
                     *punch(scene, f"$(c_{NAMES.top})", "$(step)")]
        lines += [
            *start,
            "# each depth: run there, then run 0 evaluates all forces of that state for the dumps",
            "# (forcechains simulate reads pair contacts from a copy: compute pair/local alters sliding contacts)",
        ]
        done = 0
        for depth, step in zip(scene.punch.depths, depth_steps(scene)):
            lines += [run_command(step - done, pre=True), run_command(0, pre=True), *dumps(scene, snapshot_stem(depth))]
            done = step
    lines.append("")
    return "\n".join(lines)


def write_data_file(path: Path, scene: Scene, centres=None, radii=None) -> int:
    """Write the initial disks (`fill_positions`, or the given ones) as a LAMMPS ``atom_style sphere`` data file.

    The per-atom density column is the material density; the input script
    then sets disk masses with ``set density/disc`` (density x thickness). A
    ``[fill] state`` keeps its ids and gets a ``Velocities`` section.

    Parameters
    ----------
    path : Path
    scene : Scene
    centres, radii : (N, 2) and (N,) float64, m, optional
        The disks; by default the scene's fill.

    Returns
    -------
    int
        The number of disks written.
    """
    packing = scene.fill.positions
    state = centres is None and packing is not None and packing.is_state
    if centres is None:
        centres, radii = fill_positions(scene)
    ids = packing.ids if state else range(1, len(radii) + 1)
    half_z = scene.particles.radius_max
    origin = f"disks of {scene.fill.positions.path.name}" if scene.fill.positions else f"seed {scene.seed}"
    lines = [
        f"forcechains fill of scene {scene.name} ({origin})",
        "",
        f"{len(radii)} atoms",
        "1 atom types",
        "",
        f"0 {scene.box.width!r} xlo xhi",
        f"0 {scene.box.fill_height!r} ylo yhi",
        f"{-half_z!r} {half_z!r} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    density = scene.particles.density
    lines += [f"{i} 1 {2 * r:.17g} {density:.17g} {x:.17g} {y:.17g} 0" for i, r, (x, y) in zip(ids, radii, centres)]
    if state:  # the exported velocities and spins: LAMMPS' Velocities of atom_style sphere, vx vy vz wx wy wz
        lines += ["", "Velocities", ""]
        lines += [f"{i} {vx:.17g} {vy:.17g} 0 0 0 {w:.17g}" for i, (vx, vy), w in zip(ids, packing.velocities, packing.spins)]
    path.write_text("\n".join(lines) + "\n")
    return len(radii)
