"""Same state, same forces: one bed of a run folder loaded into several engines, their forces compared.

    forcechains crosscheck --same-state RUN [--depth D] --engines lammps,yade [--out DIR]

The disks of RUN's snapshot at depth D (default 0) are loaded into each
engine at rest (zero velocities), with RUN's scene (its law, walls and
gravity) and the punch face where it was at that depth, and each engine's
forces are taken at its first evaluation (step 0) and after one step
(`workflow.engine.Engine.evaluate_state`). Against the first engine of the
list, per other engine and step:

* the pair lists (contacts keyed by their two ids): ``n_pairs`` per engine,
  ``pairs_only_in`` (the pairs one engine has and the first has not, or the
  reverse), ``n_walls`` and ``walls_only_in`` alike for (disk, wall);
* ``max_rel_normal`` and ``max_rel_tangential``: over the pairs both have,
  the largest difference of the force's component along the line of centres
  (normal) or across it (tangential), relative to the magnitude of the first
  engine's force on that contact; ``max_abs_pair`` the largest |difference|
  (N) and ``mean_pair_force`` the first engine's mean |force| (N), the scale
  a nearly unloaded contact's relative difference is better read against;
  ``max_rel_wall``: over the wall contacts both have, the largest
  |difference| relative to the first engine's force.

Written into DIR (default ``RUN/same-state/``): ``same-state.json`` and
``same-state.md`` (a table), the engines' own files in ``DIR/<engine>-<steps>/``.
SI units, forces on the lower-id disk of a pair.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.runs.folder import SCENE_FILE, read_snapshot_file, read_state, snapshot_path
from analysis.snapshot import Snapshot
from workflow.engine import punch_face
from workflow.engines import engine_named
from workflow.scene_file import read_scene

STEPS = (0, 1)
"""The evaluations compared: the first (at rest) and after one step."""


def keyed_pairs(snapshot: Snapshot) -> dict[tuple[int, int], np.ndarray]:
    """Pair contact (lower id, higher id) -> force on the lower-id disk, N."""
    out = {}
    for (a, b), force in zip(snapshot.ids[snapshot.pairs], snapshot.forces):
        out[(int(a), int(b)) if a < b else (int(b), int(a))] = force if a < b else -force
    return out


def keyed_walls(snapshot: Snapshot) -> dict[tuple[int, int], np.ndarray]:
    """Wall contact (disk id, wall id) -> force on the disk, N (summed over a mesh's triangles)."""
    out: dict[tuple[int, int], np.ndarray] = {}
    for particle, wall, force in zip(snapshot.ids[snapshot.wall_particles], snapshot.wall_ids, snapshot.wall_forces):
        out[(int(particle), int(wall))] = out.get((int(particle), int(wall)), 0.0) + force
    return out


def pair_differences(reference: Snapshot, other: Snapshot) -> dict:
    """The pair lists and the normal and tangential force differences of two snapshots of one bed (module docstring)."""
    a, b = keyed_pairs(reference), keyed_pairs(other)
    common = sorted(set(a) & set(b))
    index = {int(i): k for k, i in enumerate(reference.ids)}
    normal = tangential = largest = 0.0
    for key in common:
        branch = reference.positions[index[key[1]]] - reference.positions[index[key[0]]]
        unit = branch / np.linalg.norm(branch)
        difference, size = b[key] - a[key], np.linalg.norm(a[key])
        largest = max(largest, float(np.linalg.norm(difference)))
        if size == 0.0:
            continue
        along = float(np.dot(difference, unit))
        normal = max(normal, abs(along) / size)
        tangential = max(tangential, float(np.linalg.norm(difference - along * unit)) / size)
    mean = float(np.mean([np.linalg.norm(a[key]) for key in common])) if common else 0.0
    return {"n_pairs": [len(a), len(b)], "only_in_first": sorted(set(a) - set(b)), "only_in_other": sorted(set(b) - set(a)),
            "max_rel_normal": normal, "max_rel_tangential": tangential, "max_abs_pair": largest, "mean_pair_force": mean}


def wall_differences(reference: Snapshot, other: Snapshot) -> dict:
    """The wall contact lists and their largest relative force difference."""
    a, b = keyed_walls(reference), keyed_walls(other)
    common = [key for key in sorted(set(a) & set(b)) if np.linalg.norm(a[key]) > 0]
    largest = max((float(np.linalg.norm(b[key] - a[key]) / np.linalg.norm(a[key])) for key in common), default=0.0)
    return {"n_walls": [len(a), len(b)], "walls_only_in_first": sorted(set(a) - set(b)),
            "walls_only_in_other": sorted(set(b) - set(a)), "max_rel_wall": largest}


def same_state(run: Path, engines: list[str], depth: float = 0.0, out: Path | None = None) -> dict:
    """Load RUN's bed at `depth` into each of `engines` and compare their forces (module docstring).

    Returns
    -------
    dict
        The contents of ``same-state.json``.

    Raises
    ------
    InputError
        For fewer than two engines, a run without a snapshot at `depth`, or
        an engine that cannot run the run's scene (its law).
    """
    if len(engines) < 2:
        raise InputError(f"--engines needs two engines or more, got {','.join(engines)}")
    run = Path(run)
    scene = read_scene(run / SCENE_FILE)
    file = snapshot_path(run, depth)
    if not file.exists():
        raise InputError(f"{run}: no snapshot at depth {depth:g} ({file.name})")
    _, bed = read_snapshot_file(file)
    punch_y = None
    if scene.punch is not None:
        state = read_state(run) or {}
        if state.get("punch_y0") is None:
            raise InputError(f"{run}: state.json has no punch start; is the run finished?")
        punch_y = punch_face(scene, float(state["punch_y0"]), int(state["punch_step0"]), int(np.load(file)["step"]))
    out = run / "same-state" if out is None else Path(out)
    chosen = [engine_named(name) for name in engines]
    for engine in chosen:
        engine.law(scene)  # refuses a law the engine cannot express, in one line
    snapshots = {steps: [engine.evaluate_state(scene, out / f"{engine.name}-{steps}", bed.positions, bed.radii,
                                               punch_y, steps) for engine in chosen] for steps in STEPS}
    result = {"run": str(run), "depth": depth, "engines": engines, "steps": {}}
    for steps, (first, *others) in snapshots.items():
        rows = {}
        for name, other in zip(engines[1:], others):
            rows[name] = pair_differences(first, other) | wall_differences(first, other)
        result["steps"][str(steps)] = {"reference": engines[0], "against": rows}
    out.mkdir(parents=True, exist_ok=True)
    (out / "same-state.json").write_text(json.dumps(result, indent=2, default=_plain) + "\n")
    (out / "same-state.md").write_text(markdown(result))
    return result


def _plain(value):
    """JSON of the tuples and NumPy numbers in the result."""
    return value.tolist() if hasattr(value, "tolist") else list(value)


def markdown(result: dict) -> str:
    """The comparison as a Markdown table: one row per engine against the first, per step."""
    first = result["engines"][0]
    lines = [f"# Same state, same forces: {result['run']} at depth {result['depth']:g}", "",
             f"Each engine against {first}: pair and wall contacts, and the largest force difference relative to "
             f"{first}'s force on that contact.", "",
             "| step | engine | pairs | pairs only in one | normal | tangential | largest / mean force | wall contacts | "
             "walls only in one | wall |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for steps, block in result["steps"].items():
        for name, row in block["against"].items():
            lines.append(
                f"| {steps} | {name} | {row['n_pairs'][0]} / {row['n_pairs'][1]} | "
                f"{len(row['only_in_first'])} / {len(row['only_in_other'])} | {row['max_rel_normal']:.3g} | "
                f"{row['max_rel_tangential']:.3g} | {row['max_abs_pair'] / (row['mean_pair_force'] or 1.0):.3g} | "
                f"{row['n_walls'][0]} / {row['n_walls'][1]} | "
                f"{len(row['walls_only_in_first'])} / {len(row['walls_only_in_other'])} | {row['max_rel_wall']:.3g} |")
    return "\n".join(lines) + "\n"
