"""Scene files: a punch experiment described in TOML, read into a `workflow.scene.Scene`.

`read_scene` rejects unknown keys, missing keys, wrong types and impossible
values with an `analysis.errors.InputError` naming the file, table and key.
``[fill] positions`` starts a run from the disks of a CSV file instead of
the jittered grid (`workflow.fill.read_packing`). `copy_scene` writes a run
folder's copy of a scene so that the copy reads as the scene;
`seed_variant` a copy with another fill seed; `key_comments` the comment
each key has in the file (`workflow.scene.Scene.sources`: where its value
comes from, which the input scripts quote).
"""

from __future__ import annotations

import math
import re
import shutil
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from analysis.errors import InputError
from analysis.runs.folder import POSITIONS_FILE, write_atomically

from .contact import MATCHED, MODELS, VISCOELASTIC, WALTON_BRAUN, matched_rolling_stiffness
from .fill import read_packing, read_state
from .restitution import lammps_coefficient
from .scene import (
    GRID_JITTER,
    GRID_SPACING,
    Box,
    Compress,
    Contact,
    Fill,
    Numerics,
    Packing,
    Particles,
    Punch,
    Rolling,
    Scene,
    Settle,
    Walls,
    grid_shape,
)


class _Table:
    """Typed access to one TOML table, with error messages naming file and key."""

    def __init__(self, data: dict[str, Any], name: str, where: str) -> None:
        if not isinstance(data, dict):
            raise InputError(f"{where}: [{name}] must be a table")
        self.data, self.name, self.where, self.used = data, name, where, set()

    def _get(self, key: str, default: Any, kinds: tuple[type, ...], kind_name: str) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                raise InputError(f"{self.where}: [{self.name}] is missing {key!r}")
            return default
        value = self.data[key]
        if isinstance(value, bool) and bool not in kinds or not isinstance(value, kinds):
            raise InputError(f"{self.where}: [{self.name}] {key} must be {kind_name}, got {value!r}")
        return value

    def number(self, key: str, default: Any = None, *, positive: bool = True, at_most: float | None = None) -> float:
        value = self._get(key, _REQUIRED if default is None else default, (int, float), "a number")
        value = float(value)
        if not math.isfinite(value) or (positive and value <= 0) or (not positive and value < 0):
            bound = "> 0" if positive else ">= 0"
            raise InputError(f"{self.where}: [{self.name}] {key} must be finite and {bound}, got {value!r}")
        if at_most is not None and value > at_most:
            raise InputError(f"{self.where}: [{self.name}] {key} must be <= {at_most}, got {value!r}")
        return value

    def integer(self, key: str, default: Any = None, minimum: int = 1) -> int:
        value = self._get(key, _REQUIRED if default is None else default, (int,), "an integer")
        if value < minimum:
            raise InputError(f"{self.where}: [{self.name}] {key} must be >= {minimum}, got {value!r}")
        return value

    def flag(self, key: str, default: bool) -> bool:
        return self._get(key, default, (bool,), "true or false")

    def text(self, key: str, default: Any = None) -> str:
        return self._get(key, _REQUIRED if default is None else default, (str,), "a string")

    def numbers(self, key: str) -> list[float]:
        values = self._get(key, _REQUIRED, (list,), "a list of numbers")
        if not values or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            raise InputError(f"{self.where}: [{self.name}] {key} must be a non-empty list of numbers")
        return [float(v) for v in values]

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise InputError(f"{self.where}: [{self.name}] has unknown key(s) {', '.join(unknown)}")


_REQUIRED = object()
_TABLES = ("scene", "box", "particles", "contact", "rolling", "gravity", "walls", "punch", "fill", "settle", "numerics",
           "compress")


def read_scene(path: str | Path) -> Scene:
    """Read and validate a scene file.

    Parameters
    ----------
    path : str or Path
        A TOML file (see ``inputs/punch-*.toml`` for commented examples).

    Returns
    -------
    Scene

    Raises
    ------
    InputError
        On unreadable TOML, unknown or missing keys, wrong types or values.
    """
    path = Path(path)
    try:
        text = path.read_text()
        data = tomllib.loads(text)
    except FileNotFoundError:
        raise InputError(f"{path}: no such scene file") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None
    return parse_scene(data, where=str(path), source=path, sources=key_comments(text))


def parse_scene(data: dict[str, Any], where: str = "scene", source: Path | None = None,
                sources: dict[str, str] | None = None) -> Scene:
    """Validate an already parsed scene (the dict `tomllib` returns; `sources`: its file's `key_comments`)."""
    unknown = sorted(set(data) - set(_TABLES))
    if unknown:
        raise InputError(f"{where}: unknown table(s) {', '.join(unknown)}")

    def table(name: str) -> _Table:
        return _Table(data.get(name, {}), name, where)

    scene_t = table("scene")
    name, seed = scene_t.text("name"), scene_t.integer("seed", 1, minimum=0)
    scene_t.done()

    box_t = table("box")
    box = Box(
        width=box_t.number("width"), bed_height=box_t.number("bed_height"), fill_height=box_t.number("fill_height")
    )
    box_t.done()
    if box.fill_height < box.bed_height:
        raise InputError(f"{where}: [box] fill_height must be >= bed_height")

    fill = _fill(table("fill"), box, where, source)
    particles = _particles(table("particles"), fill.positions, where)

    contact = _contact(table("contact"), where)
    spring_rolling = contact.model in (MATCHED, WALTON_BRAUN)  # the rolling spring kt R*^2, undamped
    rolling = None
    if "rolling" in data and contact.model == VISCOELASTIC:
        raise InputError(f'{where}: [rolling] is not part of model = "viscoelastic": YADE, one of its three engines, '
                         "has no rolling spring (only a viscous moment); remove the table")
    if "rolling" in data:
        rolling_t = table("rolling")
        if spring_rolling:
            for key in ("stiffness", "damping"):
                if key in rolling_t.data:
                    raise InputError(
                        f"{where}: [rolling] {key} is not a key of model = \"{contact.model}\" (its rolling spring is "
                        "kt R*^2, undamped); give only friction"
                    )
            stiffness, damping = matched_rolling_stiffness(contact.kt, particles), 0.0
        else:
            stiffness, damping = rolling_t.number("stiffness"), rolling_t.number("damping", positive=False)
        rolling = Rolling(stiffness=stiffness, friction=rolling_t.number("friction", positive=False), damping=damping)
        rolling_t.done()

    gravity = None
    if "gravity" in data:
        gravity_t = table("gravity")
        gravity = gravity_t.number("g")
        gravity_t.done()

    walls_t = table("walls")
    walls = Walls(
        bottom=walls_t.flag("bottom", True),
        sides=walls_t.flag("sides", True),
        side_friction=walls_t.number("side_friction", contact.wall_friction, positive=False),
    )
    walls_t.done()
    if not walls.sides and "side_friction" in walls_t.data:
        raise InputError(f"{where}: [walls] side_friction needs sides = true")
    if gravity is not None and not walls.bottom:
        raise InputError(f"{where}: [gravity] needs [walls] bottom = true (the disks would fall out of the box)")

    punch = None
    if "punch" in data:
        punch_t = table("punch")
        depths = tuple(punch_t.numbers("depths"))
        punch = Punch(
            width=punch_t.number("width"),
            velocity=punch_t.number("velocity"),
            height=punch_t.number("height"),
            depths=depths,
            log_every=punch_t.integer("log_every", 200),
        )
        punch_t.done()
        if any(b <= a for a, b in zip(depths, depths[1:])) or depths[0] < 0 or depths[-1] >= 1:
            raise InputError(f"{where}: [punch] depths must increase, within [0, 1) of the bed height")
        if len({f"{d:.4f}" for d in depths}) < len(depths):
            raise InputError(f"{where}: [punch] depths must differ by at least 1e-4 (they name the snapshot files)")
        if punch.width >= box.width:
            raise InputError(f"{where}: [punch] width must be smaller than the box width")
        if punch.height <= punch.final_depth * box.bed_height:
            raise InputError(f"{where}: [punch] height must exceed its final depth (disks would pass over it)")

    settle_t = table("settle")
    settle = Settle(
        mean_ke=settle_t.number("mean_ke"),
        chunk=settle_t.integer("chunk", 2000),
        max_time=settle_t.number("max_time"),
        damping=settle_t.number("damping", 0.0, positive=False),
    )
    settle_t.done()

    numerics_t = table("numerics")
    numerics = Numerics(
        timestep=numerics_t.number("timestep"),
        skin=numerics_t.number("skin", 0.2 * particles.radius_min),
        max_dt_ratio=numerics_t.number("max_dt_ratio", 0.2),
        restart_every=numerics_t.number("restart_every", 300.0),
        processors=numerics_t.text("processors", "* 1 1"),
        neigh_every=numerics_t.integer("neigh_every", 1),
        neigh_delay=numerics_t.integer("neigh_delay", 0, minimum=0),
        binsize=numerics_t.number("binsize", 0.0, positive=False),
        balance=numerics_t.integer("balance", 0, minimum=0),
    )
    numerics_t.done()

    compress = None
    if "compress" in data:
        compress = _compress(table("compress"), box, particles, contact, walls, fill, settle, numerics.timestep, where)
    scene = Scene(name, seed, box, particles, contact, rolling, gravity, walls, punch, fill, settle, numerics, source,
                  sources or {}, compress)
    if fill.positions is None:
        _check_fill_fits(scene, where)
    elif punch is not None:
        _check_punch_over_disks(scene, where)
    return scene


def _contact(contact_t: _Table, where: str) -> Contact:
    """``[contact]``: the model and its numbers.

    ``"walton-braun"`` takes ``unloading_ratio`` (k1 / k2, below 1) instead
    of ``restitution`` and ``tangential_damping``: it has no dashpot, and
    its rebound sqrt(``unloading_ratio``) becomes `Contact.restitution`.
    """
    model = contact_t.text("model", "lammps")
    if model not in MODELS:
        raise InputError(f"{where}: [contact] model must be one of {', '.join(map(repr, MODELS))}, got {model!r}")
    matched, ratio = model in (MATCHED, VISCOELASTIC), None
    kn, kt = contact_t.number("kn"), contact_t.number("kt")
    if model == WALTON_BRAUN:
        for key in ("restitution", "tangential_damping"):
            if key in contact_t.data:
                raise InputError(
                    f'{where}: [contact] {key} is not a key of model = "walton-braun" (no dashpot: a collision '
                    "rebounds at sqrt(unloading_ratio), by the hysteresis alone)"
                )
        ratio = contact_t.number("unloading_ratio", at_most=1.0)
        if ratio == 1.0:
            raise InputError(f"{where}: [contact] unloading_ratio (k1 / k2) must be below 1 (1 leaves no hysteresis)")
        restitution, tangential = math.sqrt(ratio), 0.0
    else:
        restitution = contact_t.number("restitution", at_most=1.0)
        tangential = contact_t.number("tangential_damping", 0.0 if matched else None, positive=False)
    contact = Contact(
        kn=kn,
        kt=kt,
        restitution=restitution,
        tangential_damping=tangential,
        friction=contact_t.number("friction", positive=False),
        wall_friction=contact_t.number("wall_friction", positive=False),
        model=model,
        unloading_ratio=ratio,
    )
    contact_t.done()
    if matched and contact.tangential_damping != 0:
        raise InputError(f"{where}: [contact] tangential_damping must be 0 (or absent) with model = \"{model}\"")
    try:
        lammps_coefficient(contact.restitution)
    except ValueError as error:
        raise InputError(f"{where}: [contact] {error}") from None
    return contact


SERVO_GAIN = 0.25
"""The default ``[compress] speed`` closes this share of a wall's stress error per chunk (a bed of modulus kn / t)."""


def _compress(compress_t: _Table, box: Box, particles: Particles, contact: Contact, walls: Walls, fill: Fill,
              settle: Settle, timestep: float, where: str) -> Compress:
    """``[compress]``: its keys, and the walls it moves (the bottom, both sides; a lid of its own).

    The default ``speed`` (m/s) makes the servo close `SERVO_GAIN` of the error per chunk on a bed of
    height ``bed_height`` and modulus kn / thickness: speed = gain H p t / (kn chunk dt); faster servos
    overshoot, and one of gain 2 or more diverges.
    """
    pressure = compress_t.number("pressure")
    default_speed = SERVO_GAIN * box.bed_height * pressure * particles.thickness / (
        contact.kn * settle.chunk * timestep)
    compress = Compress(
        pressure=pressure,
        gravity=compress_t.flag("gravity", True),
        speed=compress_t.number("speed", default_speed),
        tolerance=compress_t.number("tolerance", 0.01, at_most=0.5),
        mean_ke=compress_t.number("mean_ke", settle.mean_ke),
        max_time=compress_t.number("max_time", settle.max_time),
    )
    compress_t.done()
    if not (walls.bottom and walls.sides):
        raise InputError(f"{where}: [compress] needs [walls] bottom = true and sides = true (it moves the side walls "
                         "and closes a lid against the bottom)")
    if fill.positions is not None and fill.positions.is_state:
        raise InputError(f"{where}: [compress] and [fill] state: an exported bed continues from the indent, "
                         "after any compression; drop one of them")
    return compress


def _check_punch_over_disks(scene: Scene, where: str) -> None:
    """Refuse a punch whose face is over no disk of ``[fill] positions`` (it would start at y = 0, pressing nothing).

    A disk is under the face when its centre is within the face's half width plus its radius of the box
    centre, the rule by which the punch finds its start (`workflow.lammps.commands.interactions`).
    """
    packing, punch = scene.fill.positions, scene.punch
    assert packing is not None and punch is not None
    centre, half = 0.5 * scene.box.width, 0.5 * punch.width
    if not np.any(np.abs(packing.centres[:, 0] - centre) < half + packing.radii):
        raise InputError(
            f"{where}: [punch] face (x from {centre - half:.4g} to {centre + half:.4g} m) is over no disk of "
            f"[fill] positions {packing.path}: widen [punch] width or put disks under it"
        )


def _fill(fill_t: _Table, box: Box, where: str, source: Path | None) -> Fill:
    """``[fill]``: the grid's spacing and jitter, or ``positions``, a CSV file relative to the scene file; ``friction``.

    Or ``state``, a folder of ``forcechains export`` relative to the scene file
    (`workflow.fill.read_state`): the run continues that bed from the indent,
    so no other ``[fill]`` key applies.
    """
    if "state" in fill_t.data:
        others = sorted(set(fill_t.data) - {"state"})
        if others:
            raise InputError(f"{where}: [fill] {others[0]} does not apply with state (the run continues the exported "
                             "bed from the indent: no pour, no settle)")
        path = Path(fill_t.text("state"))
        fill_t.done()
        if not path.is_absolute() and source is not None:
            path = source.parent / path
        return Fill(spacing=GRID_SPACING, jitter=GRID_JITTER, positions=read_state(path, box, where))
    friction = fill_t.number("friction", positive=False) if "friction" in fill_t.data else None
    if "positions" not in fill_t.data:
        jitter = fill_t.number("jitter", GRID_JITTER, positive=False, at_most=1.0)
        fill = Fill(spacing=fill_t.number("spacing", GRID_SPACING), jitter=jitter, friction=friction)
        fill_t.done()
        if fill.spacing <= 1.0:
            raise InputError(f"{where}: [fill] spacing must be > 1 (grid pitch over the largest diameter)")
        return fill
    for key in ("spacing", "jitter"):
        if key in fill_t.data:
            raise InputError(f"{where}: [fill] {key} shapes the grid fill; it does not apply with positions")
    path = Path(fill_t.text("positions"))
    fill_t.done()
    if not path.is_absolute() and source is not None:
        path = source.parent / path
    return Fill(spacing=GRID_SPACING, jitter=GRID_JITTER, positions=read_packing(path, box, where), friction=friction)


def _particles(particles_t: _Table, packing: Packing | None, where: str) -> Particles:
    """``[particles]``; with a packing, its count and radius range (the scene's, if given, must agree)."""
    if packing is None:
        count, radius_min, radius_max = (
            particles_t.integer("count"),
            particles_t.number("radius_min"),
            particles_t.number("radius_max"),
        )
    else:
        count, (radius_min, radius_max) = len(packing.radii), packing.radius_range or (float(packing.radii.min()),
                                                                                       float(packing.radii.max()))
        for key, value in (("count", count), ("radius_min", radius_min), ("radius_max", radius_max)):
            if key in particles_t.data:
                given = particles_t.integer(key) if key == "count" else particles_t.number(key)
                if given != value:
                    raise InputError(
                        f"{where}: [particles] {key} = {given!r} disagrees with [fill] positions "
                        f"{packing.path} ({value!r}); leave it out or make it agree"
                    )
    particles = Particles(
        count=count,
        radius_min=radius_min,
        radius_max=radius_max,
        density=particles_t.number("density"),
        thickness=particles_t.number("thickness"),
    )
    particles_t.done()
    if particles.radius_max < particles.radius_min:
        raise InputError(f"{where}: [particles] radius_max must be >= radius_min")
    return particles


_POSITIONS_KEY = re.compile(r"""(?m)^(\s*positions\s*=\s*)("[^"\n]*"|'[^'\n]*')""")
_STATE_KEY = re.compile(r"""(?m)^(\s*state\s*=\s*)("[^"\n]*"|'[^'\n]*')""")
STATE_DIR = "state"
"""The run folder's copy of a ``[fill] state`` folder."""


def copy_scene(scene: Scene, path: Path) -> None:
    """Copy the scene file to `path` (a run folder's ``scene.toml``) so that the copy reads as the scene.

    With ``[fill] positions`` the CSV file is copied beside it as
    `POSITIONS_FILE` and the copy's ``positions`` names that copy, so that
    the run folder holds everything a resumed run reads.

    Raises
    ------
    InputError
        When the ``positions`` line cannot be rewritten (a form other than
        ``positions = "file.csv"`` on a line of its own in ``[fill]``).
    """
    assert scene.source is not None
    packing = scene.fill.positions
    if packing is None:
        shutil.copyfile(scene.source, path)
        return
    key, pattern, copied = ("state", _STATE_KEY, STATE_DIR) if packing.is_state else \
        ("positions", _POSITIONS_KEY, POSITIONS_FILE)
    if packing.is_state:
        shutil.copytree(packing.path, path.parent / STATE_DIR, dirs_exist_ok=True)
    else:
        shutil.copyfile(packing.path, path.parent / POSITIONS_FILE)
    text, count = pattern.subn(lambda m: f'{m.group(1)}"{copied}"', scene.source.read_text())
    path.write_text(text)
    copy = read_scene(path).fill.positions if count == 1 else None
    if copy is None or copy.path != path.parent / copied:
        raise InputError(
            f"{scene.source}: [fill] {key} must be written {key} = \"...\" on a line of its own "
            "(the run folder's copy of the scene points it at its copy)"
        )


def _check_fill_fits(scene: Scene, where: str) -> None:
    columns, rows, pitch = grid_shape(scene)
    if columns < 1 or rows * pitch > scene.box.fill_height:
        raise InputError(
            f"{where}: {scene.particles.count} disks on a grid of pitch {pitch:.4g} m need a box of "
            f"{rows * pitch:.4g} m, more than [box] fill_height = {scene.box.fill_height:.4g} m"
        )


def seed_variant(scene_file: Path, seed: int, path: Path) -> Path:
    """Write a copy of `scene_file` with ``[scene] seed = seed`` (comments kept) to `path`."""
    text = scene_file.read_text()
    variant, count = re.subn(r"(?m)^(\s*seed\s*=\s*)\d+", lambda m: f"{m.group(1)}{seed}", text, count=1)
    if count != 1:
        raise InputError(f"{scene_file}: no 'seed = N' line in [scene] to vary")
    write_atomically(path, variant)  # every MPI rank writes it, each through a file of its own
    return path


_TABLE_LINE = re.compile(r"^\s*\[([A-Za-z0-9_-]+)\]")
_KEY_LINE = re.compile(r"^\s*([A-Za-z0-9_-]+)\s*=")
_CONTINUED = re.compile(r"^\s+#(.*)$")


def key_comments(text: str) -> dict[str, str]:
    """The comment of each key of a scene file's `text`, by ``"[table] key"``: the text after its ``#``, with the
    indented comment lines under it, in one line (a key without one: "")."""
    comments: dict[str, str] = {}
    table, key = None, None
    for line in text.splitlines():
        continued = _CONTINUED.match(line)
        if continued and key is not None:
            comments[key] = " ".join(filter(None, [comments[key], " ".join(continued.group(1).split())]))
            continue
        key = None
        if heading := _TABLE_LINE.match(line):
            table = heading.group(1)
        elif (entry := _KEY_LINE.match(line)) and table is not None:
            key = f"[{table}] {entry.group(1)}"
            comments[key] = " ".join(_comment(line).split())
    return comments


def _comment(line: str) -> str:
    """The text after the first ``#`` outside a string on a TOML line ("" without one)."""
    quote = None
    for k, char in enumerate(line):
        if quote is None and char == "#":
            return line[k + 1:]
        if char in "\"'" and quote in (None, char):
            quote = None if quote == char else char
    return ""
