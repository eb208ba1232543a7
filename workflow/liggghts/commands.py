"""Scene -> LIGGGHTS commands: the ``in.liggghts`` of a run folder (its data file and mesh: `workflow.liggghts.data`).

The script runs the whole scene on its own (``liggghts -in in.liggghts`` in
the run folder): fill, settle, level, settle, indent, with a snapshot (three
dumps) at each indentation depth. `workflow.liggghts.run` starts it as a
subprocess and follows its log. Only the ingredients the scene switches on
are emitted, as in `workflow.lammps.commands`. The indent is a new simulation
(``clear``, then the ``settle_level`` restart file): ``compute
wall/gran/local`` must be defined, after its mesh wall, before a
simulation's first run.

Contact model: the engine-matched one (`workflow.contact.Matched`), the
three engines' (`workflow.contact.Viscoelastic`) or Walton-Braun
(`workflow.contact.WaltonBraun`), as `workflow.liggghts.models`
writes them (``pair_style gran``, ``fix wall/gran``, ``fix property/global
... peratomtypepair N``; a Walton-Braun run also switches atom sorting off
in every header). True 2D: ``dimension 2``, ``fix enforce2d``;
``read_data`` gives a disk mass pi r^2 x (density column), so the data file
carries the areal density rho x thickness.

Walls: bottom and sides are primitive walls (``fix wall/gran ... primitive
yplane``/``xplane``, exact planes as in the LAMMPS route) with ``store_force
yes``: the force of each wall on each disk is a per-atom property
(``f_force_bottom[1..3]``, dumped with the atoms); a disk touches a plane
exactly when its overlap r - distance is positive, which the snapshot
reader evaluates from the same dumped numbers. The punch is a closed box
mesh (``punch.stl``, +-0.05 m in z) with ``fix mesh/surface/stress`` (its
total force is the fix's global vector), ``fix wall/gran ... mesh`` and
``fix move/mesh linear``; its contacts come from ``compute
wall/gran/local``, which covers mesh walls only.

Snapshot dumps (``snapshots/depth-0.0300.*``): ``atoms.dump`` (per atom: id,
type, radius, mass, x, y, vx, vy, omegaz and, for each primitive wall, its
contact flag ``v_touch_<wall>`` and force ``f_force_<wall>[1..3]``),
``pairs.dump`` (``compute pair/gran/local id pos force contactPoint
delta``) and ``walls.dump`` (``compute wall/gran/local id pos force
delta``), all at full precision (``%.17g``). LIGGGHTS writes the local
columns in a fixed order whatever the keyword order (`PAIR_COLUMNS`,
`WALL_COLUMNS`). The two computes re-evaluate their forces when dumped,
from the step's positions and full-step velocities; the planes' stored
forces are those applied in the step (half-step velocities), so their
normal dashpot part differs by O(dt) in a moving bed. No set-up (``run
0``) precedes the dumps: LIGGGHTS' set-up evaluates the moving punch mesh
as if at rest (measured: 0.056 N instead of 0.451 N on a disk that follows
the punch), and each ``run`` chunk's own set-up does so for one step.

Markers: the script prints ``forcechains: <event> <values>`` lines
(`MARKER`) that the driver parses from the log: phase ends (after their
restart file), the punch start, each snapshot.
"""

from __future__ import annotations

from analysis.runs.folder import RESTART_DIR, snapshot_stem

from .. import script
from ..contact import WaltonBraun, law_of
from ..engine import depth_steps
from ..scene import Scene
from ..script import float_text, thermo_style
from .data import (
    DATA_FILE,
    FINAL_DUMP,
    MARKER,
    PAIR_COLUMNS,
    PAIR_KEYWORDS,
    PRIMITIVE_WALLS,
    PUNCH_STL,
    WALL_COLUMNS,
    WALL_KEYWORDS,
    WALL_TYPE,
    primitive_walls,
    wall_type,
)
from .models import LiggghtsLaw, header_comments, header_settings, model, properties, settings


PARKED = "parked"
"""The group of the disks a Walton-Braun levelling parks (`level`)."""


def bed_group(scene: Scene) -> str:
    """The group of the bed's disks after the levelling: ``bed`` on the Walton-Braun law, whose levelling
    parks the disks above the bed height instead of deleting them (`level`), ``all`` otherwise."""
    return "bed" if isinstance(law_of(scene), WaltonBraun) else "all"


def header(scene: Scene, law: LiggghtsLaw) -> list[str]:
    """Settings before the box exists."""
    x_boundary = "f" if scene.walls.sides else "p"
    return [
        "units si",
        "dimension 2",
        "atom_style granular",
        header_settings(law),
        f"boundary {x_boundary} f p",
        "newton off",
        "communicate single vel yes",
        f"processors {scene.numerics.processors}",
    ]


def interactions(scene: Scene, law: LiggghtsLaw, bed: str = "all") -> list[str]:
    """Pair style, properties, integrator, walls, gravity, computes and thermo, of the disks of group `bed`."""
    cmds = [
        f"neighbor {float_text(scene.numerics.skin)} bin",
        scene.numerics.neigh_modify(),
        f"pair_style gran {model(law)} {settings(law)}",
        "pair_coeff * *",
        *properties(scene, law),
        f"timestep {float_text(scene.numerics.timestep)}",
        f"fix integrate {bed} nve/sphere  # disk inertia m r^2 / 2: LIGGGHTS 3.8 takes it in dimension 2",
    ]
    if scene.gravity is not None:
        cmds.append(f"fix gravity {bed} gravity {float_text(scene.gravity)} vector 0 -1 0")
    cmds += [
        "compute radius all property/atom radius  # atom variables of LIGGGHTS 3.8 know no 'radius'",
        "compute radius_max all reduce max c_radius  # in thermo: keeps c_radius current between runs",
    ]
    for name, position in primitive_walls(scene).items():
        style = PRIMITIVE_WALLS[name][0]
        cmds += [
            f"fix {name} {bed} wall/gran {model(law)} primitive type {wall_type(scene, name)} {style} "
            f"{float_text(position)} store_force yes {settings(law)}",
            f"compute {name}_force {bed} reduce sum f_force_{name}[1] f_force_{name}[2]",
            f"variable touch_{name} atom (c_radius-abs({'x' if style == 'xplane' else 'y'}-{float_text(position)}))>0",
        ]
    cmds += [
        "fix planar all enforce2d",
        f"compute ke {bed} ke",
        f"compute rot {bed} erotate/sphere",
        f"variable ke_mean equal (c_ke+c_rot)/count({bed})",
        f"compute pairs {bed} pair/gran/local {' '.join(PAIR_KEYWORDS)}",
    ]
    if bed != "all":
        cmds.append(f"variable disks equal count({bed})")
    if scene.punch is not None:
        half, centre = 0.5 * scene.punch.width, 0.5 * scene.box.width
        cmds += [
            f"variable top atom (abs(x-{float_text(centre)})<({float_text(half)}+c_radius))*(y+c_radius)",
            f"compute top {bed} reduce max v_top",
        ]
    return cmds + [f"thermo {scene.settle.chunk}", *thermo_style(thermo_columns(scene, indent=False, bed=bed))]


def thermo_columns(scene: Scene, indent: bool, bed: str = "all") -> list[str]:
    """Thermo columns of the settle phases, or of the indent phase, of the disks of group `bed` (their count:
    ``atoms``, or ``v_disks`` when some disks are parked)."""
    walls = [f"c_{name}_force[{k}]" for name in primitive_walls(scene) for k in (1, 2)]
    common = ["step", "atoms" if bed == "all" else "v_disks", "c_ke", "c_rot", "v_ke_mean", "c_radius_max"]
    if indent:
        return [*common, "f_punchmesh[1]", "f_punchmesh[2]", *walls]
    return [*common, *walls] + (["c_top"] if scene.punch else [])


def marker(event: str, *variables: str) -> str:
    """A ``print`` of ``forcechains: event v1 v2 ...`` (variables by name) for the driver."""
    return f'print "{MARKER} {event}' + "".join(f" ${{{v}}}" for v in variables) + '"'


def settle_loop(scene: Scene, label: str) -> list[str]:
    """Run in chunks until the mean kinetic energy per disk is below the threshold (or max time)."""
    return script.settle_loop(scene, label, f"run {scene.settle.chunk}")


def end_phase(phase: str) -> list[str]:
    """Write the phase's restart file, then tell the driver."""
    return [
        f"write_restart {RESTART_DIR}/{phase}.restart",
        "variable now equal step",
        marker(f"phase {phase} done", "now"),
    ]


def level(scene: Scene) -> list[str]:
    """Delete the disks reaching above the bed height (LIGGGHTS' atom variables know the radius as ``c_radius``);
    on the Walton-Braun law, park them.

    ``delete_atoms`` fills each hole with the last atom, and a pair whose
    atoms swap storage order there is stored the other way round from then
    on: LIGGGHTS negates its deltaMax and it restarts on the loading line
    (`workflow.liggghts.models`). A parked disk stays in storage and in
    place, in group `PARKED`; the next simulation (`restarted`) leaves it out
    of every neighbour list and of group ``bed``, which every fix, compute
    and dump takes: not integrated, no gravity, no walls, not in the
    snapshots. So no atom moves in storage and no contact is reversed.
    """
    if bed_group(scene) == "all":
        return script.level(scene, "c_radius")
    return [
        f"variable above atom (y+c_radius)>{float_text(scene.box.bed_height)}",
        f"group {PARKED} variable above",
        "variable above delete",
    ]


def resume(restart: str) -> list[str]:
    """Read a restart file (box, atoms, velocities, contact histories)."""
    return [f"read_restart {restart}"]


def restarted(scene: Scene, law: LiggghtsLaw, restart: str) -> list[str]:
    """A new simulation from a restart file of this run, on the bed's disks (`bed_group`).

    On the Walton-Braun law the parked disks (`level`) leave the neighbour
    lists and group ``bed`` is the others (a restart keeps the groups, not
    the neighbour settings; ``group`` adds to a group that exists, so this
    is the same group again after the next restart).
    """
    bed = bed_group(scene)
    parked = [] if bed == "all" else [f"group {bed} subtract all {PARKED}", f"neigh_modify exclude group {PARKED} all"]
    return [*header(scene, law), *resume(restart), *parked, *interactions(scene, law, bed)]


def punch_start() -> list[str]:
    """Find the first contact height (the top of the highest disk under the face) and the step."""
    return [
        "run 0",
        "variable top_now equal c_top",
        "variable punch_y0 equal ${top_now}",
        "variable now equal step",
        "variable punch_step0 equal ${now}",
        marker("punch", "punch_y0", "punch_step0"),
    ]


def punch(scene: Scene, law: LiggghtsLaw, y0: str) -> list[str]:
    """The punch mesh at height `y0` (a number, or ``${punch_y0}``), its wall and its motion.

    A resumed run moves the mesh by the travel already done (`y0` lower).
    """
    p = scene.punch
    assert p is not None
    return [
        f"fix punchmesh {bed_group(scene)} mesh/surface/stress file {PUNCH_STL} type {WALL_TYPE} move 0.0 {y0} 0.0",
        f"fix punch {bed_group(scene)} wall/gran {model(law)} mesh n_meshes 1 meshes punchmesh {settings(law)}",
        f"fix punchmove all move/mesh mesh punchmesh linear 0.0 -{float_text(p.velocity)} 0.0",
        f"compute walls {bed_group(scene)} wall/gran/local {' '.join(WALL_KEYWORDS)}",
        "unfix planar",
        "fix planar all enforce2d",
        f"thermo {p.log_every}",
        *thermo_style(thermo_columns(scene, indent=True, bed=bed_group(scene))),
    ]


def dumps(scene: Scene, stem: str, bed: str = "all") -> list[str]:
    """The three dumps of a snapshot of the disks of group `bed` at the current step, full precision."""
    walls = "".join(f" v_touch_{name} f_force_{name}[1] f_force_{name}[2] f_force_{name}[3]" for name in primitive_walls(scene))
    atom_columns = f"id type radius mass x y vx vy omegaz{walls}"
    atom_format = "%d %d" + " %.17g" * (len(atom_columns.split()) - 2)
    cmds = [
        f"write_dump {bed} custom {stem}.atoms.dump {atom_columns} modify sort id format \"{atom_format}\"",
        f"write_dump {bed} local {stem}.pairs.dump {_local_columns('pairs', len(PAIR_COLUMNS))} "
        f"modify format \"{' '.join(['%.17g'] * len(PAIR_COLUMNS))}\"",
    ]
    if scene.punch is not None:
        cmds.append(
            f"write_dump {bed} local {stem}.walls.dump {_local_columns('walls', len(WALL_COLUMNS))} "
            f"modify format \"{' '.join(['%.17g'] * len(WALL_COLUMNS))}\""
        )
    return cmds


def _local_columns(compute: str, count: int) -> str:
    return " ".join(f"c_{compute}[{k}]" for k in range(1, count + 1))


def indent(scene: Scene, done: set[float] = frozenset()) -> list[str]:
    """Runs to each depth and its snapshot; depths in `done` only advance (resume)."""
    assert scene.punch is not None
    lines, previous = [], 0
    for depth, step in zip(scene.punch.depths, depth_steps(scene)):
        lines.append(f"run {step - previous}")
        if depth not in done:
            lines += [*dumps(scene, snapshot_stem(depth), bed_group(scene)), marker(f"snapshot {depth!r}", "now")]
        previous = step
    return lines


def fresh(scene: Scene, law: LiggghtsLaw) -> list[str]:
    """The start of a fresh run: header, fill, interactions (on the Walton-Braun law, with an empty group of
    parked disks, `level`)."""
    parked = [] if bed_group(scene) == "all" else [f"group {PARKED} id 0  # none yet: the levelling parks disks"]
    return [*header(scene, law), f"read_data {DATA_FILE}", *parked, *interactions(scene, law)]


def phases(scene: Scene, law: LiggghtsLaw, start: str, done: set[float] = frozenset()) -> list[str]:
    """The phases from `start` (``settle_fill`` or ``settle_level``) to the end, in one script.

    The punch start is found at the end of ``settle_level``; the indent then
    runs after ``clear`` from that phase's restart file (`indent_block`).
    """
    lines = []
    if start == "settle_fill":
        lines += ["", "# fill and settle", *settle_loop(scene, "settle_fill"), *level(scene)]
        lines += [*end_phase("settle_fill")]
        if bed_group(scene) != "all":
            lines += ["", "# without the parked disks, from the restart file", "clear",
                      *restarted(scene, law, f"{RESTART_DIR}/settle_fill.restart")]
    lines += ["", "# settle again after levelling", *settle_loop(scene, "settle_level")]
    if scene.punch is not None:
        lines += ["# the punch will start on the highest disk under its face", *punch_start()]
    lines += [*end_phase("settle_level")]
    if scene.punch is not None:
        lines += ["", "clear", *indent_block(scene, law, done)]
    return lines


def indent_block(scene: Scene, law: LiggghtsLaw, done: set[float] = frozenset()) -> list[str]:
    """The indent phase from the ``settle_level`` restart file; needs ``punch_y0`` and ``punch_step0``.

    It starts a new simulation (after ``clear``, or in a new process)
    because ``compute wall/gran/local`` must be defined, after its mesh
    wall, before the first run. Snapshot depths in `done` are run through
    without dumps (a resumed run).
    """
    return [
        "# indent: the punch starts on the highest disk under its face (new simulation from the restart file:",
        "# compute wall/gran/local must be defined, after the punch mesh wall, before the first run)",
        *restarted(scene, law, f"{RESTART_DIR}/settle_level.restart"),
        *punch(scene, law, "${punch_y0}"),
        "variable now equal step-v_punch_step0",
        *indent(scene, done),
        f'write_dump {bed_group(scene)} custom {FINAL_DUMP} id radius x y vx vy modify sort id format "%d %.17g %.17g %.17g %.17g %.17g"',
        *end_phase("indent"),
    ]


def input_script(scene: Scene, law: LiggghtsLaw, *, done: set[float] = frozenset()) -> str:
    """The whole run of `scene` under `law` as one LIGGGHTS input: fill, settle, level, settle, indent.

    Snapshot depths in `done` are run through without snapshots.
    """
    lines = [
        f"# forcechains scene '{scene.name}': 2D flat punch after Peters et al., PRE 72, 041307 (2005).",
        "# Generated by `forcechains simulate --engine liggghts`; run it in the run folder:",
        "#   liggghts -in in.liggghts -screen screen.log     (-screen none crashes on reading an STL)",
        *header_comments(scene, law),
        "",
        *fresh(scene, law),
        *(state_start(scene, law, done) if _is_state(scene) else phases(scene, law, "settle_fill", done)),
        "",
    ]
    return "\n".join(lines)


def _is_state(scene: Scene) -> bool:
    return scene.fill.positions is not None and scene.fill.positions.is_state


def state_start(scene: Scene, law: LiggghtsLaw, done: set[float] = frozenset()) -> list[str]:
    """A ``[fill] state`` run: no pour, no settle: both settle phases end at once, then the indent.

    The punch face is the state's (or, without one, on the highest disk under it).
    """
    lines = ["", "# the exported bed continues: no pour, no settle", *end_phase("settle_fill"), *end_phase("settle_level")]
    if scene.punch is None:
        return lines
    face = scene.fill.positions.punch_face
    if face is None:
        lines += punch_start()
    else:
        lines += [f"variable punch_y0 equal {face!r}", "variable now equal step", "variable punch_step0 equal ${now}",
                  marker("punch", "punch_y0", "punch_step0")]
    return lines + ["", "clear", *indent_block(scene, law, done)]


def resume_script(
    scene: Scene, law: LiggghtsLaw, state_phase: str, punch_start: tuple[float, int] | None, done: set[float]
) -> str:
    """Continue a run at `state_phase` from the restart file of the phase before.

    Parameters
    ----------
    state_phase : str
        ``settle_level`` (from the ``settle_fill`` restart) or ``indent``.
    punch_start : (float, int) or None
        Height of the punch face at first contact, m, and its step (indent).
    done : set of float
        Snapshot depths already written.
    """
    lines = ["# forcechains: resumed run", ""]
    if state_phase == "settle_level":
        lines += restarted(scene, law, f"{RESTART_DIR}/settle_fill.restart")
        lines += phases(scene, law, "settle_level", done)
    else:
        assert punch_start is not None
        lines += [f"variable punch_y0 equal {punch_start[0]!r}", f"variable punch_step0 equal {punch_start[1]}"]
        lines += indent_block(scene, law, done)
    return "\n".join(lines + [""])
