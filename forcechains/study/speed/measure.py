"""Measure each setting of the speed study against its reference: cost and errors, one row each.

A row holds the setting, its outcome, its cost (wall time of the phases it
ran, of its indentation alone, and LAMMPS' atom-steps per second on one
core) and its errors at the deepest depth both it and its reference reached
(`analysis.runs.accuracy`). Count-sweep rows average their seeds: the errors are
of the seed means against the reference scale's, and ``*_spread`` columns
give the seed-to-seed standard deviation over the reference mean. Alpha
rows are analyses of the base run's deepest snapshot. Format rows give
what one snapshot costs on disk and to read, per file format. Prep and engine rows
(fresh beds) add what the preparation cost (`forcechains.study.factors.measure.preparation`)
and what it left in the bed at depth 0 (`settled_state`).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from analysis.runs import accuracy
from analysis.finder import find_force_chains
from analysis.io.lammps import read_lammps
from analysis.runs.folder import (
    read_forces,
    read_run_analyses,
    read_run_scene,
    read_snapshot_file,
    snapshot_files,
)
from workflow.runstate import RunState

from ...pipeline import Outcome
from ...run import Run
from ..factors.measure import bed_weight, preparation
from ..scenes import PlannedRun
from .plan import Setting, SpeedPlan

COLUMNS = (
    "sweep", "setting", "value", "status", "disks", "wall_seconds", "indent_seconds", "atom_steps_per_second",
    "punch_force_error", "contact_force_ks", "fraction_in_chains_error", "mean_length_error", "decay_length_error",
    "jaccard_in_chains", "fraction_in_chains", "mean_length", "decay_length", "fraction_in_chains_spread",
    "mean_length_spread", "decay_length_spread", "bytes_per_snapshot", "read_seconds", "preparation_wall_seconds",
    "preparation_steps", "preparation_time", "settled_mean_ke", "wall_force_per_weight", "message",
)
"""The study table's columns (CSV header), in order."""


def _deepest(documents: list[dict], reference: list[dict]) -> tuple[dict, dict] | None:
    """The analyses of the deepest depth both runs reached."""
    mine = {round(d["depth"], 6): d for d in documents}
    theirs = {round(d["depth"], 6): d for d in reference}
    common = sorted(set(mine) & set(theirs))
    return (mine[common[-1]], theirs[common[-1]]) if common else None


def _cost(folder: Path) -> dict:
    state = RunState.load(folder)
    return {
        "disks": state.particles,
        "wall_seconds": sum(state.wall_seconds.values()),
        "indent_seconds": state.wall_seconds.get("indent"),
        "atom_steps_per_second": state.atom_steps / state.run_seconds if state.run_seconds > 0 else None,
    }


def _snapshot_at(folder: Path, depth: float):
    """The run's snapshot at ``depth`` (fraction of the bed height), None when it has none."""
    snapshots = Run(folder).snapshots
    return snapshots[depth] if round(depth, 6) in snapshots else None


def _statistics(document: dict) -> dict:
    return {key: document["stats"].get(key) for key in accuracy.CHAIN_STATISTICS}


def settled_state(folder: Path) -> dict:
    """What the preparation left in the bed, from the depth-0 snapshot: ``settled_mean_ke``, the mean
    translational kinetic energy per disk (J; masses rho pi r^2 t), and ``wall_force_per_weight``, the walls'
    vertical force on the disks over their weight (1 in equilibrium before the punch touches)."""
    run = Run(folder)
    snapshot, particles = run.snapshots[0.0], run.table["particles"]
    masses = particles["density"] * np.pi * snapshot.radii**2 * particles["thickness"]
    row = {}
    if snapshot.velocities is not None:
        row["settled_mean_ke"] = float(0.5 * np.sum(masses * np.sum(snapshot.velocities**2, axis=1)) / masses.size)
    weight = bed_weight(snapshot, run.table)
    if weight > 0.0 and snapshot.wall_forces is not None:
        row["wall_force_per_weight"] = float(snapshot.wall_forces[:, 1].sum() / weight)
    return row


def measure_run(run: PlannedRun, reference: PlannedRun, work: Path) -> dict:
    """Cost of ``run`` and its errors against ``reference`` (both done)."""
    folder, ref_folder = work / run.folder, work / reference.folder
    row = _cost(folder)
    row["punch_force_error"] = accuracy.punch_curve_error(read_forces(ref_folder)[:2], read_forces(folder)[:2])
    if not run.snapshots:
        return row
    pair = _deepest(read_run_analyses(folder), read_run_analyses(ref_folder))
    if pair is None:
        return row
    mine, theirs = pair
    row.update(_statistics(mine))
    row.update(accuracy.chain_errors(theirs, mine))
    snapshots = _snapshot_at(folder, mine["depth"]), _snapshot_at(ref_folder, theirs["depth"])
    if None not in snapshots:
        row["contact_force_ks"] = accuracy.contact_force_distance(snapshots[1], snapshots[0])
    return row


def _pressure_curve(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(depth, punch force / (punch width x thickness), Pa): comparable across scales."""
    scene = read_run_scene(folder)
    depth, force, _ = read_forces(folder)
    return depth, force / (scene["punch"]["width"] * scene["particles"]["thickness"])


def _mean_curve(folders: list[Path]) -> tuple[np.ndarray, np.ndarray]:
    curves = [_pressure_curve(folder) for folder in folders]
    depth = min((c[0] for c in curves), key=lambda d: d[-1] if len(d) else 0.0)
    return depth, np.mean([np.interp(depth, d, p) for d, p in curves], axis=0)


def measure_seeds(runs: tuple[PlannedRun, ...], reference: tuple[PlannedRun, ...], work: Path) -> dict:
    """Seed means and spreads of a count-sweep setting against the reference scale's seed means."""
    folders, ref_folders = [work / r.folder for r in runs], [work / r.folder for r in reference]
    costs = [_cost(folder) for folder in folders]
    row = {key: statistics.fmean(c[key] for c in costs) for key in ("disks", "wall_seconds", "indent_seconds")}
    rates = [c["atom_steps_per_second"] for c in costs if c["atom_steps_per_second"]]
    row["atom_steps_per_second"] = statistics.fmean(rates) if rates else None
    row["punch_force_error"] = accuracy.punch_curve_error(_mean_curve(ref_folders), _mean_curve(folders))

    def finals(group: list[Path]) -> list[dict]:
        return [_statistics(read_run_analyses(folder)[-1]) for folder in group]

    mine, theirs = finals(folders), finals(ref_folders)
    for key in accuracy.CHAIN_STATISTICS:
        values = [s[key] for s in mine if s[key] is not None]
        ref_values = [s[key] for s in theirs if s[key] is not None]
        if not values or not ref_values:
            continue
        mean, ref_mean = statistics.fmean(values), statistics.fmean(ref_values)
        row[key] = mean
        row[f"{key}_error"] = accuracy.relative_error(mean, ref_mean)
        if len(values) > 1 and ref_mean:
            row[f"{key}_spread"] = statistics.stdev(values) / abs(ref_mean)
    return row


def measure_alphas(settings: list[Setting], work: Path, reference_alpha: float = 45.0) -> list[dict]:
    """The alpha sweep: the base run's deepest snapshot analysed at each alpha, against ``reference_alpha``."""
    if not settings:
        return []
    folder = work / settings[0].runs[0].folder
    run = Run(folder)
    depth = run.depths[-1]
    snapshot, thickness = run.snapshots[depth], run.thickness
    documents, seconds = {}, {}
    find_force_chains(snapshot, thickness=thickness)  # compiles the kernels: not part of any timing
    for alpha in sorted({s.value for s in settings} | {reference_alpha}):
        started = time.perf_counter()
        result = find_force_chains(snapshot, alpha=alpha, thickness=thickness)
        seconds[alpha] = time.perf_counter() - started
        documents[alpha] = result.to_json()
    rows = []
    for setting in settings:
        document = documents[setting.value]
        row = {"disks": snapshot.n_particles, "wall_seconds": seconds[setting.value], **_statistics(document)}
        row.update(accuracy.chain_errors(documents[reference_alpha], document))
        rows.append(_row(setting, Outcome("done"), row))
    return rows


def measure_formats(run: PlannedRun, work: Path) -> list[dict]:
    """Bytes on disk and read time of one snapshot of ``run``, as NPZ and as LAMMPS dumps (atoms + contacts)."""
    folder = work / run.folder
    npz = snapshot_files(folder)
    dumps = [(f.with_name(f.stem + ".atoms.dump"), f.with_name(f.stem + ".contacts.dump")) for f in npz]
    readers = {
        "NPZ (analysis.read_run)": (lambda k: read_snapshot_file(npz[k]), [[f] for f in npz]),
        "LAMMPS dumps (atoms + contacts, %.17g)": (
            lambda k: read_lammps(dumps[k][0], dumps[k][1]),
            [list(pair) for pair in dumps],
        ),
    }
    rows = []
    for number, (label, (read, files)) in enumerate(readers.items()):
        started = time.perf_counter()
        for k in range(len(npz)):
            read(k)
        row = {
            "disks": RunState.load(folder).particles,
            "bytes_per_snapshot": statistics.fmean(sum(f.stat().st_size for f in group) for group in files),
            "read_seconds": (time.perf_counter() - started) / len(npz),
        }
        rows.append(_row(Setting("format", label, float(number), (run,), (run,)), Outcome("done"), row))
    return rows


def _row(setting: Setting, outcome: Outcome, values: dict) -> dict:
    row = dict.fromkeys(COLUMNS)
    row.update(sweep=setting.sweep, setting=setting.label, value=setting.value, status=outcome.status)
    row["message"] = outcome.message
    row.update({key: value for key, value in values.items() if key in row})
    return row


def measure(plan: SpeedPlan, work: Path, outcomes: dict[str, Outcome]) -> list[dict]:
    """One row per setting of the plan (alpha and format rows included), in the plan's order.

    ``outcomes`` holds every run of the plan, by folder (`forcechains.study.runner.run_all`).
    """
    settings = plan.settings
    rows = []
    for setting in settings:
        if setting.sweep == "alpha":
            continue
        runs = setting.runs + setting.reference
        failed = next((outcomes[r.folder] for r in runs if outcomes[r.folder].status != "done"), None)
        if failed is not None:
            mine = next((outcomes[r.folder] for r in setting.runs if outcomes[r.folder].status != "done"), None)
            outcome = mine or Outcome("failed", f"reference: {failed.message}")
            rows.append(_row(setting, outcome, {}))
        elif setting.sweep == "count":
            rows.append(_row(setting, Outcome("done"), measure_seeds(setting.runs, setting.reference, work)))
        else:
            row = measure_run(setting.runs[0], setting.reference[0], work)
            if setting.sweep in ("prep", "engine"):
                folder = work / setting.runs[0].folder
                row.update(preparation(folder, Run(folder).table), **settled_state(folder))
            rows.append(_row(setting, Outcome("done"), row))
        if setting.sweep == "snapshots" and setting.runs == setting.reference and rows[-1]["status"] == "done":
            rows += measure_formats(setting.runs[0], work)
    alphas = [s for s in settings if s.sweep == "alpha"]
    if alphas and outcomes[alphas[0].runs[0].folder].status == "done":
        rows += measure_alphas(alphas, work)
    return rows
