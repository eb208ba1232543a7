"""Helpers of `tests/workflow/test_walton_braun.py`: Walton-Braun scenes, small LIGGGHTS runs and their pair dumps.

Scenes are the tiny one with ``inputs/punch-paper-wb.toml``'s ``[contact]``,
``[rolling]`` and thickness (`wb_data`). The runs use the project's own
LIGGGHTS blocks (`workflow.liggghts.commands`): two disks moved through a
prescribed approach-retreat cycle (`pair_cycle`), free collisions
(`rebounds`), and the bed run by `workflow.liggghts.run.simulate` with a
dump of the snapshot compute ``pairs`` added (`traced_bed`). LIGGGHTS
allows one ``compute pair/gran/local``, whose ``history`` keyword would
move the snapshot columns, so the plastic overlap of a contact is read from
its normal force instead: delta_p = delta - F / k2 (`plastic_overlap`).
"""

from __future__ import annotations

import math
import re
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from workflow.contact import WaltonBraun
from workflow.engine import Options
from workflow.engines import engine_named
from workflow.liggghts import commands as liggghts_commands
from workflow.liggghts import data as liggghts_data
from workflow.liggghts.models import liggghts_law
from workflow.liggghts.process import SCREEN_FILE
from workflow.scene_file import read_scene

from tests.support.workflow import scene_data, write_scene


TOLERANCE = 1e-9
"""Relative: the dumped normal force against the analytic curve (LIGGGHTS evaluates the same formula)."""
STEP = 1e-7
"""m: the prescribed change of overlap per step in the two-disk cycle (1/1000 of the largest overlap)."""
CYCLE = (
    ("loading", 1.0e-4),
    ("unloading", 0.95e-4),
    ("reloading, then continued loading", 1.2e-4),
    ("unloading into the gap", 1.0e-4),
    ("re-approach from inside the gap", 1.3e-4),
    ("unloading to separation", -5e-7),
    ("a new contact", 0.5e-4),
)
"""(what happens, the overlap it ends at, m) of each leg of the two-disk cycle, from an overlap of -2e-6 m."""
RADII = (2.54e-3, 1.27e-3)
COLUMN = {name: k for k, name in enumerate(liggghts_data.PAIR_COLUMNS)}
"""Columns of the project's ``compute pairs`` (the snapshot compute; LIGGGHTS allows one pair/gran/local)."""


def wb_data(drop: tuple[str, ...] = (), name: str = "punch-tiny-wb", **tables) -> dict:
    """The tiny scene with punch-paper-wb's contact law, rolling, thickness and time step; tables dropped or changed."""
    data, wb = scene_data("punch-tiny"), scene_data("punch-paper-wb")
    data["scene"]["name"] = name
    data["contact"], data["rolling"] = dict(wb["contact"]), dict(wb["rolling"])
    data["particles"]["thickness"] = wb["particles"]["thickness"]
    data["numerics"]["timestep"] = wb["numerics"]["timestep"]
    for table in drop:
        data.pop(table)
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return data


def wb_scene(path: Path, drop: tuple[str, ...] = (), **tables):
    """A `wb_data` scene written to `path` and read: ``(Scene, WaltonBraun)``."""
    scene = read_scene(write_scene(path, wb_data(drop, **tables)))
    law = liggghts_law(scene)
    assert isinstance(law, WaltonBraun)
    return scene, law


def run_liggghts(folder: Path, lines: list[str]) -> None:
    """Write `lines` as ``folder/in.liggghts`` and run it there."""
    (folder / "in.liggghts").write_text("\n".join(lines) + "\n")
    result = subprocess.run(
        ["liggghts", "-in", "in.liggghts", "-screen", SCREEN_FILE, "-log", "log.liggghts"], cwd=folder, capture_output=True
    )
    assert result.returncode == 0, (folder / SCREEN_FILE).read_text()[-2000:]


def pairs_dump(every: int, path: str) -> list[str]:
    """Every pair of the project's ``compute pairs`` (ids in stored order, force, overlap) every `every` steps."""
    count = len(liggghts_data.PAIR_COLUMNS)
    return [
        f"dump trace all local {every} {path} " + " ".join(f"c_pairs[{k}]" for k in range(1, count + 1)),
        f"dump_modify trace format \"{' '.join(['%.17g'] * count)}\"",
    ]


def local_frames(path: Path) -> Iterator[tuple[int, np.ndarray]]:
    """(step, rows) of each frame of a ``dump local`` file."""
    lines = path.read_text().splitlines()
    k = 0
    while k < len(lines):
        step, count = int(lines[k + 1]), int(lines[k + 3])
        rows = [line.split() for line in lines[k + 9 : k + 9 + count]]
        yield step, np.array(rows, dtype=np.float64).reshape(count, len(liggghts_data.PAIR_COLUMNS))
        k += 9 + count


def pair_table(rows: np.ndarray) -> dict[tuple[int, int], tuple[bool, float, float]]:
    """(lower id, higher id) -> (stored lower id first, normal force N, overlap m) of each listed pair.

    The normal force is the force on the first disk projected on the line of centres (repulsion positive).
    """
    out = {}
    centre = lambda p: [COLUMN[f"{p}{axis}"] for axis in "xyz"]
    for row in rows:
        i, j = int(row[COLUMN["id1"]]), int(row[COLUMN["id2"]])
        branch = row[centre("p1")] - row[centre("p2")]
        normal = float(np.dot(row[[COLUMN["fx"], COLUMN["fy"], COLUMN["fz"]]], branch) / np.linalg.norm(branch))
        out[(min(i, j), max(i, j))] = (i < j, normal, float(row[COLUMN["delta"]]))
    return out


# -- two disks, a prescribed cycle --------------------------------------------------------------


def pair_cycle(folder: Path, sort_after: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, WaltonBraun]:
    """Two disks of Table I's radii driven through `CYCLE` along x, one step at a time; the force every step.

    The large disk (id 1, first in the data file) is at rest on the right;
    the small one (id 2) moves `STEP` per step. The script is the
    project's for this law (header with sorting off, pair style,
    properties), without integrator, walls or gravity. With `sort_after`
    (a leg of `CYCLE`), spatial sorting is switched on after that leg and
    the neighbour list rebuilt every step: the sort puts id 2 first.

    Returns
    -------
    overlaps, forces : (steps,) float64, m and N (0 where the pair is not listed)
    order : (steps,) bool
        True where LIGGGHTS stores the pair as (1, 2).
    law : WaltonBraun
    """
    folder.mkdir(parents=True, exist_ok=True)
    scene, law = wb_scene(folder / "scene.toml", drop=("gravity", "punch"), walls={"bottom": False, "sides": False})
    dt = scene.numerics.timestep
    start = -2e-6
    centres = np.array([[0.05 + RADII[0] + RADII[1] - start, 0.05], [0.05, 0.05]])
    liggghts_data.write_data_file(folder / liggghts_data.DATA_FILE, scene, centres, np.array(RADII))
    lines = [*liggghts_commands.fresh(scene, law), "unfix integrate", "group mover id 2"]
    lines += pairs_dump(1, "cycle.dump")
    overlap = start
    for leg, (_, target) in enumerate(CYCLE):
        steps = round(abs(target - overlap) / STEP)
        velocity = math.copysign(STEP / dt, target - overlap)
        lines += [f"fix push mover move linear {velocity!r} 0.0 0.0", f"run {steps}", "unfix push"]
        if leg == sort_after:
            lines += ["atom_modify sort 1 0.001", "neigh_modify every 1 delay 0 check no"]
        overlap = target
    run_liggghts(folder, lines)
    total = sum(1 for _ in local_frames(folder / "cycle.dump"))
    overlaps, forces, order = np.zeros(total), np.zeros(total), np.ones(total, bool)
    for n, (_, rows) in enumerate(local_frames(folder / "cycle.dump")):
        if len(rows):
            (row,) = rows
            fx, fy, fz = row[[COLUMN["fx"], COLUMN["fy"], COLUMN["fz"]]]
            assert abs(fy) + abs(fz) <= 1e-12 * max(abs(fx), 1.0)  # along the line of centres only
            overlaps[n], forces[n], order[n] = row[COLUMN["delta"]], abs(fx), row[COLUMN["id1"]] == 1
    return overlaps, forces, order, law


def branches(overlaps: np.ndarray, delta_max: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Per step: loading, unloading, gap, reloading, continued loading (past an earlier maximum) or apart."""
    names = np.full(overlaps.size, "apart", dtype=object)
    previous_max, seen_unloading = 0.0, False
    for n, delta in enumerate(overlaps):
        if delta <= 0:
            names[n], seen_unloading = "apart", False
        elif forces[n] == 0:
            names[n] = "gap"
        elif delta >= delta_max[n]:
            names[n] = "continued loading" if seen_unloading and delta > previous_max else "loading"
        else:
            names[n] = "unloading" if n and delta < overlaps[n - 1] else "reloading"
            seen_unloading, previous_max = True, max(previous_max, delta_max[n])
    return names


def relative_errors(forces: np.ndarray, expected: np.ndarray, scale: float) -> np.ndarray:
    """|F - F_WB| / F_WB, or / `scale` (N) where the law gives 0."""
    return np.abs(forces - expected) / np.where(expected > 0, expected, scale)


# -- free collisions ----------------------------------------------------------------------------

SPEED = 0.1
"""m/s: impact speed (the smallest pair presses in by 1.4% of its radius)."""
PHASES = 8
"""Impact phases per case: the initial gaps differ by 1/PHASES of the distance covered in one step."""
COLLISIONS = {
    "two smallest disks": (RADII[1], RADII[1]),
    "two largest disks": (RADII[0], RADII[0]),
    "smallest on largest": (RADII[1], RADII[0]),
    "smallest disk on the floor": (RADII[1], None),
    "largest disk on the floor": (RADII[0], None),
}
"""Case -> (radius of the moving disk, radius of the disk at rest or None for the floor), m."""


def rebounds(folder: Path, **tables) -> dict[str, np.ndarray]:
    """Restitution of each `COLLISIONS` case at `PHASES` impact phases, all in one LIGGGHTS run without gravity.

    Each case is a row of disks at its own height, `PHASES` collisions side
    by side, far enough apart not to meet; a moving disk approaches at
    `SPEED` from a gap of 10 steps plus its phase. e is minus the relative
    normal velocity after the contact over the one before.
    """
    folder.mkdir(parents=True, exist_ok=True)
    scene, law = wb_scene(folder / "scene.toml", drop=("gravity", "punch"), walls={"sides": False},
                          box={"width": 0.02 * PHASES}, **tables)
    step = SPEED * scene.numerics.timestep
    centres, radii, moving_ids = [], [], []
    for row, (moving, resting) in enumerate(COLLISIONS.values()):
        for phase in range(PHASES):  # the two floor rows sit side by side (x shifted by every other row)
            x, gap = 0.005 + 0.02 * phase + 0.01 * (row % 2), (10 + phase / PHASES) * step
            if resting is None:
                centres.append((x, moving + gap))
                radii.append(moving)
            else:
                y = 0.02 * (row + 1)
                centres += [(x, y), (x, y + resting + moving + gap)]
                radii += [resting, moving]
            moving_ids.append(len(radii))
    liggghts_data.write_data_file(folder / liggghts_data.DATA_FILE, scene, np.array(centres), np.array(radii))
    lines = [*liggghts_commands.fresh(scene, law), *(f"set atom {k} vy {-SPEED!r}" for k in moving_ids)]
    largest = scene.particles.density * scene.particles.thickness * math.pi * RADII[0] ** 2
    duration = 20 * math.pi * math.sqrt(largest / law.kn)  # 20 times the longest loading half-period
    lines += [f"run {math.ceil(duration / scene.numerics.timestep)}", *liggghts_commands.dumps(scene, "after")]
    run_liggghts(folder, lines)
    atoms = np.loadtxt(folder / "after.atoms.dump", skiprows=9, ndmin=2)
    vy = atoms[np.argsort(atoms[:, 0]), 7]
    out, k = {}, 0
    for name, (_, resting) in COLLISIONS.items():
        values = []
        for _ in range(PHASES):
            if resting is None:
                values.append(vy[k] / SPEED)
                k += 1
            else:  # the upper disk came down at SPEED onto the lower one
                values.append((vy[k + 1] - vy[k]) / SPEED)
                k += 2
        out[name] = np.array(values)
    return out


# -- a bed through every phase ------------------------------------------------------------------

TRACE_EVERY = 500
"""Steps between the pair dumps added to the bed run (a divisor of the settle chunk)."""


def traced_script(original):
    """`workflow.liggghts.commands.input_script` with a pair dump every `TRACE_EVERY` steps in each simulation.

    It also writes the atom ids in storage order (a dump without ``sort``)
    before the levelling, ``order-before.dump``, and at the start of the
    simulation after it, ``order-after.dump``: a pair whose two atoms swap
    order in between (as ``delete_atoms`` would, moving the last atom into
    each hole) is stored the other way round from then on
    (`levelling_reversals`).
    """

    def script(scene, law, *, done=frozenset()):
        lines, simulations = [], 0
        for line in original(scene, law, done=done).splitlines():
            if line.startswith("variable above atom"):  # the levelling's first line
                lines.append("write_dump all custom order-before.dump id")
            lines.append(line)
            if line.startswith("compute pairs "):
                simulations += 1
                lines += pairs_dump(TRACE_EVERY, f"trace-{simulations}.dump")
                if simulations == 2:  # the settle after the levelling, from its restart file
                    lines.append("write_dump all custom order-after.dump id")
        return "\n".join(lines) + "\n"

    return script


def levelling_reversals(folder: Path, before: dict) -> tuple[list[tuple[int, int]], int]:
    """The contacts of `before` (a `pair_table` just before the levelling) that the levelling reverses.

    Returns them and the number of contacts whose two disks both remain.
    """
    order = {}
    for name in ("before", "after"):
        ids = np.loadtxt(folder / f"order-{name}.dump", skiprows=9, ndmin=1).astype(int)
        order[name] = {atom: k for k, atom in enumerate(ids)}
    kept = [key for key, entry in before.items() if entry[2] > 0 and key[0] in order["after"] and key[1] in order["after"]]
    first = {name: lambda key, o=o: o[key[0]] < o[key[1]] for name, o in order.items()}
    return [key for key in kept if first["before"](key) != first["after"](key)], len(kept)


def traced_bed(root: Path) -> tuple[Path, object, WaltonBraun, dict[str, list]]:
    """The tiny Walton-Braun scene run by the project (fill, settle, level, settle, restart, indent), pairs traced.

    `workflow.liggghts.run.simulate` runs the script of `traced_script`.
    Returns the run folder, the scene, its law and the frames (step,
    `pair_table`) of the pair dumps by phase: ``settle_fill`` (the first
    simulation, to the levelling), ``settle_level`` (the simulation after
    the levelling, from its restart file) and ``indent`` (the last, from the
    restart file of the settle).
    """
    scene, law = wb_scene(root / "scene.toml")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(liggghts_commands, "input_script", traced_script(liggghts_commands.input_script))
        engine_named("liggghts").simulate(scene, root / "run", options=Options(progress=False))
    folder = root / "run"
    ends = dict(re.findall(r"INFO (\w+) done at step (\d+)", (folder / "simulate.log").read_text()))
    level = int(ends["settle_fill"])
    traces = sorted(folder.glob("trace-*.dump"), key=lambda path: int(path.stem.split("-")[1]))
    *settles, indent = [[(step, pair_table(rows)) for step, rows in local_frames(trace)] for trace in traces]
    phases = {
        "settle_fill": [frame for frame in settles[0] if frame[0] <= level],
        "settle_level": [frame for frame in settles[0] if frame[0] > level] + [f for t in settles[1:] for f in t],
        "indent": indent,
    }
    return folder, scene, law, phases


def thermo_rows(folder: Path, scene) -> dict[int, dict[str, float]]:
    """The settle phases' thermo rows of ``log.liggghts``, by step (`workflow.liggghts.commands.thermo_columns`)."""
    columns = liggghts_commands.thermo_columns(scene, indent=False)
    rows = {}
    for line in (folder / "log.liggghts").read_text().splitlines():
        words = line.split()
        if len(words) == len(columns) and all(re.fullmatch(r"[-+0-9.eE]+", word) for word in words):
            rows[int(float(words[0]))] = dict(zip(columns, map(float, words)))
    return rows


def reversed_pairs(before: dict, after: dict) -> list[tuple[int, int]]:
    """Contacts (overlap > 0 in both frames) stored the other way round in `after`."""
    return [k for k in before if k in after and before[k][2] > 0 and after[k][2] > 0 and before[k][0] != after[k][0]]


def plastic_overlap(entry: tuple[bool, float, float], law: WaltonBraun) -> float:
    """delta_p = delta - F / k2, m: the plastic overlap of a contact (0.9 delta on the loading line, delta in the gap)."""
    return entry[2] - entry[1] / law.unloading_stiffness


def gap_reloads(frames: list, law: WaltonBraun) -> dict[str, float]:
    """How much of a phase the gap rule touches: contacts whose plastic overlap fell while they lasted.

    Only a step in the force-free gap lowers delta_p (`workflow.contact`);
    the textbook law never does. A contact counts from the first dump it is
    listed in to the first it is missing from (separated; a separation and
    a new contact between two dumps counts as a fall). Returns the contacts
    seen, those whose delta_p fell at least once, and at the last dump the
    contacts whose delta_p is below the largest recorded and their share
    of the total normal force.
    """
    best: dict = {}
    seen, touched = set(), set()
    for _, table in frames:
        current = {}
        for key, entry in table.items():
            if entry[2] <= 0:
                continue
            plastic, largest = plastic_overlap(entry, law), best.get(key, 0.0)
            seen.add(key)
            if plastic < largest * (1 - 1e-9):
                touched.add(key)
            current[key] = max(largest, plastic)
        best = current
    last = {key: entry for key, entry in frames[-1][1].items() if entry[2] > 0}
    below = [key for key, entry in last.items() if plastic_overlap(entry, law) < best[key] * (1 - 1e-9)]
    return {
        "contacts": len(seen),
        "fell": len(touched),
        "last contacts": len(last),
        "last below": len(below),
        "last force share": sum(last[key][1] for key in below) / sum(entry[1] for entry in last.values()),
    }
