"""What the factor study measures in each run: Section VI's numbers, the bed, the alignment, the readings.

`measure` measures every finished run of a plan once (the row is kept beside
the run as ``WORK/<run>.measured.json``, so a re-run measures only new runs).
For one finished run folder (`measure_factor_run`), from its snapshots:

* the chain statistics of Section VI (in chains / highly stressed, mean
  length, number of chains) at depth 0, at the study depth (10%) and, for
  the base runs, at the deeper depth (20%), over the whole bed and over the
  column under the punch (`under_punch_column`: three punch widths wide,
  the whole bed deep; the eq. 5 mean is then the column's);
* the bed after levelling: packing fraction (disk area over the levelling
  box, width x bed height) and mean coordination number (2 x disk-disk
  contacts + wall contacts, over the disks);
* the alignment of sigma3 with the contacts (`alignment`): |cos(l, v3)| over
  the contacts between highly stressed particles, both ends, and the
  axial spread of the sigma3 directions of the highly stressed particles;
* the search angle at which our statistics equal the paper's
  (`equivalent_alpha`): in chains / highly stressed = 1/2 ("approximately
  half", Sec. VI) and mean length = 4.65 (the middle of 4.55-4.75);
* the analysis readings of Section V (`READINGS`: step 3 literal,
  to a fixed point, alpha-compatible neighbours; start in id or random
  order; the eq. 5 threshold per ten height bands) at depth 0 and 10%;
* the punch force at each depth (N, for the run's thickness, positive
  upwards; and over the bed's weight) and the preparation's cost (steps, simulated time and wall time
  of the two settle phases).

Stresses follow the paper's sign convention (tension positive); lengths in m.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from analysis.finder import ForceChains, find_force_chains
from analysis.region import box_mask
from analysis.runs.folder import read_forces, write_atomically
from analysis.snapshot import Snapshot
from workflow.runstate import RunState

from ...pipeline import DONE, Outcome
from ...run import Run
from .plan import Factor, FactorOptions, FactorPlan

PAPER_FRACTION = 0.5
"""In chains / highly stressed, Sec. VI: "only approximately half"."""
PAPER_MEAN_LENGTH = 4.65
"""Mean chain length, particles: the middle of Sec. VI's 4.55-4.75."""
PAPER_LENGTH_RANGE = (4.55, 4.75)
EQUIVALENT_ALPHAS = tuple(np.arange(20.0, 47.6, 2.5))
"""Search angles (degrees) at which `equivalent_alpha` evaluates the statistics."""
READINGS: dict[str, dict] = {
    "step 3 literal": {"step3": "literal"},
    "step 3 fixed point": {"step3": "fixed-point"},
    "step 3 linked": {"step3": "linked"},
    "start in id order": {"start": "id"},
    "start in random order": {"start": "random", "start_seed": 1},
    "threshold per 10 bands": {"strong_bands": 10},
}
"""The analysis readings of Section V (`analysis.find_force_chains` keywords), besides the filed rules."""
MEASURED_SUFFIX = ".measured.json"
"""A run's measurement row is kept in ``WORK/<run.folder><MEASURED_SUFFIX>``."""
SETTLE_PHASES = ("settle_fill", "settle_level")
DEPTH_TOLERANCE = 1e-4
"""Fraction of the bed height by which the last ``forces.csv`` row may fall short of a depth (step rounding)."""


def under_punch_column(snapshot: Snapshot, scene: dict) -> np.ndarray:
    """(N,) bool: disks whose centres lie within 1.5 punch widths of the box centre, at any height."""
    centre, half = 0.5 * scene["box"]["width"], 1.5 * scene["punch"]["width"]
    return box_mask(snapshot.positions, (centre - half, -math.inf), (centre + half, math.inf))


def section_vi(result: ForceChains) -> dict:
    """The three Section VI numbers of one analysis: in chains / highly stressed, mean length, chains."""
    stats = result.stats
    return {"in_chains_of_high": stats["chain_fraction_of_high_stress"], "mean_length": stats["mean_length"],
            "chains": stats["n_chains"]}


def disk_area(snapshot: Snapshot) -> float:
    """Total area of the disks, m^2."""
    return float(np.sum(np.pi * snapshot.radii**2))


def bed_weight(snapshot: Snapshot, scene: dict) -> float:
    """The disks' weight, N: their area x density x thickness x g (0 without gravity)."""
    particles = scene["particles"]
    return disk_area(snapshot) * particles["density"] * particles["thickness"] * scene.get("gravity", {}).get("g", 0.0)


def bed(snapshot: Snapshot, scene: dict) -> dict:
    """Packing fraction in the levelling box (width x bed height) and mean coordination number."""
    box = scene["box"]
    area = disk_area(snapshot)
    walls = 0 if snapshot.wall_particles is None else snapshot.wall_particles.shape[0]
    return {"packing_fraction": area / (box["width"] * box["bed_height"]),
            "coordination": (2 * snapshot.pairs.shape[0] + walls) / snapshot.n_particles}


def alignment(snapshot: Snapshot, result: ForceChains) -> dict:
    """How sigma3 lines up with the contacts of the strong network.

    Returns
    -------
    dict
        ``mean_abs_cos``: mean |cos(l, v3)| over the contacts whose two ends
        are highly stressed with a defined direction, at both ends (l the
        branch vector, v3 the end's sigma3 axis); ``within_45``: the share of
        those with |cos| > cos 45 deg (what eqs. 6-7 ask at alpha = 45);
        ``direction_spread_deg``: the axial circular standard deviation of the
        sigma3 axes of the highly stressed particles, sqrt(-2 ln R) / 2 with R
        the length of the mean of exp(2 i theta), in degrees; ``tilt_deg``:
        their mean axis from the vertical (ill-defined when the spread is
        large); ``lateral_ratio``: sigma_xx / sigma_yy of the bed's mean
        particle stress (eq. 1; 1 is isotropic, a bed loaded by its weight
        alone has it below 1); ``deviator_ratio``: the median over the highly
        stressed particles of (sigma1 - sigma3) / -(sigma1 + sigma3) (eqs.
        2-4, tension positive; 0 isotropic, 1 uniaxial), how much of a
        particle's stress has a direction at all.
    """
    usable = result.high_stress & result.direction_defined
    pairs = snapshot.pairs[usable[snapshot.pairs].all(axis=1)]
    branch = snapshot.positions[pairs[:, 1]] - snapshot.positions[pairs[:, 0]]
    branch /= np.linalg.norm(branch, axis=1)[:, None]
    cosines = np.abs(np.concatenate([np.sum(branch * result.direction[pairs[:, k]], axis=1) for k in (0, 1)]))
    theta = np.arctan2(result.direction[usable, 1], result.direction[usable, 0])
    mean = np.mean(np.exp(2j * theta)) if theta.size else 0.0
    length = min(abs(mean), 1.0)
    mean_sigma = result.sigma.mean(axis=0)
    deviator = (result.sigma1[usable] - result.sigma3[usable]) / -(result.sigma1[usable] + result.sigma3[usable])
    return {
        "lateral_ratio": float(mean_sigma[0, 0] / mean_sigma[1, 1]) if mean_sigma[1, 1] != 0 else None,
        "deviator_ratio": float(np.median(deviator)) if deviator.size else None,
        "mean_abs_cos": float(cosines.mean()) if cosines.size else None,
        "within_45": float(np.mean(cosines > math.cos(math.radians(45.0)))) if cosines.size else None,
        "direction_spread_deg": math.degrees(math.sqrt(-2.0 * math.log(length)) / 2.0) if length > 0 else None,
        "tilt_deg": 90.0 - abs(math.degrees(np.angle(mean) / 2.0)) if theta.size else None,
    }


def _crossing(alphas: np.ndarray, values: np.ndarray, target: float) -> float | None:
    """The alpha at which the (rising) values pass `target`, by linear interpolation; None outside."""
    above = np.flatnonzero(values >= target)
    if values.size == 0 or above.size == 0 or above[0] == 0:
        return None
    k = above[0]
    a0, a1, v0, v1 = alphas[k - 1], alphas[k], values[k - 1], values[k]
    return float(a0 + (target - v0) * (a1 - a0) / (v1 - v0)) if v1 != v0 else float(a1)


def equivalent_alpha(snapshot: Snapshot, alphas=EQUIVALENT_ALPHAS) -> dict:
    """The search angles (degrees) at which the chain statistics equal the paper's.

    ``alpha_fraction``: in chains / highly stressed = `PAPER_FRACTION`;
    ``alpha_length``: mean length = `PAPER_MEAN_LENGTH`; None when the
    statistic does not cross the value within `alphas` (both grow with alpha).
    """
    grid = np.asarray(alphas, dtype=float)
    fractions, lengths = [], []
    for alpha in grid:
        stats = find_force_chains(snapshot, alpha=float(alpha)).stats
        fractions.append(stats["chain_fraction_of_high_stress"] or 0.0)
        lengths.append(stats["mean_length"] or 0.0)
    return {"alpha_fraction": _crossing(grid, np.array(fractions), PAPER_FRACTION),
            "alpha_length": _crossing(grid, np.array(lengths), PAPER_MEAN_LENGTH)}


def preparation(folder: Path, scene: dict) -> dict:
    """The cost of making the bed, from the run's state and its `scene` (parsed): steps, simulated time (s), wall time (s).

    A run filled from scratch has both settle phases: ``preparation_steps``
    and ``preparation_time`` (simulated, s) to the end of the second,
    ``preparation_wall_seconds`` of both. A branch (it starts from another
    run's poured bed) has only ``resettle_wall_seconds``, which every run
    has: the wall time of the settle after the levelling. Wall times depend
    on the machine's load; steps and simulated time do not.
    """
    state = RunState.load(folder)
    row = {"wall_seconds": sum(state.wall_seconds.values()), "disks": state.particles,
           "resettle_wall_seconds": state.wall_seconds.get("settle_level")}
    if "settle_fill" in state.phase_ends and "settle_level" in state.phase_ends:
        end = state.phase_ends["settle_level"]["step"]
        row.update(preparation_steps=end, preparation_time=end * scene["numerics"]["timestep"],
                   preparation_wall_seconds=sum(state.wall_seconds.get(phase, 0.0) for phase in SETTLE_PHASES))
    return row


def punch_force(folder: Path, depth: float) -> float | None:
    """Force of the bed on the punch at `depth` (fraction of the bed height), N, positive upwards."""
    depths, force, _ = read_forces(folder)
    if depths.size == 0 or depths[-1] < depth - DEPTH_TOLERANCE:
        return None
    return float(np.interp(depth, depths, force))


def _at_depth(snapshot: Snapshot, scene: dict, tag: str, readings: bool) -> dict:
    row: dict = {}
    whole = find_force_chains(snapshot)
    column = find_force_chains(snapshot, region=under_punch_column(snapshot, scene))
    for name, result in (("bed", whole), ("punch", column)):
        row.update({f"{key}_{name}_{tag}": value for key, value in section_vi(result).items()})
    row.update({f"{key}_{tag}": value for key, value in alignment(snapshot, whole).items()})
    row.update({f"{key}_{tag}": value for key, value in equivalent_alpha(snapshot).items()})
    if readings:
        for name, keywords in READINGS.items():
            stats = section_vi(find_force_chains(snapshot, **keywords))
            slug = name.replace(" ", "_")
            row[f"reading_{slug}_in_chains_of_high_{tag}"] = stats["in_chains_of_high"]
            row[f"reading_{slug}_mean_length_{tag}"] = stats["mean_length"]
    return row


def depth_tag(depth: float) -> str:
    """A depth (fraction of the bed height) as a column suffix: ``0``, ``10``, ``20`` (percent)."""
    return f"{100 * depth:g}"


def measure_factor_run(folder: Path, depths: tuple[float, ...]) -> dict:
    """Every measurement of one finished run folder at the given depths (the first is 0).

    Columns are suffixed with the depth in percent (`depth_tag`); a depth
    the run has no snapshot of is left out.
    """
    run = Run(folder)
    scene = run.table
    row = preparation(folder, scene)
    for depth in depths:
        if round(depth, 6) not in run.snapshots:
            continue
        snapshot = run.snapshots[depth]
        tag = depth_tag(depth)
        if depth == 0.0:
            row.update(bed(snapshot, scene))
        row.update(_at_depth(snapshot, scene, tag, readings=depth <= 0.10 + 1e-9))
        if depth > 0.0:
            force = punch_force(folder, depth)
            row[f"punch_force_{tag}"] = force
            weight = bed_weight(snapshot, scene)
            row[f"punch_force_per_weight_{tag}"] = force / weight if force is not None and weight > 0 else None
    return row


def measured(work: Path, factor: Factor, options: FactorOptions, outcomes: dict[str, Outcome]) -> list[dict]:
    """The measurement rows of the factor's finished runs (measured once, then read back)."""
    rows = []
    depths = (0.0, options.depth, options.deep_depth) if factor.name == "base" else (0.0, options.depth)
    for run in factor.runs:
        outcome = outcomes.get(run.folder)
        if outcome is None or outcome.status != DONE:
            continue
        cache = work / f"{run.folder}{MEASURED_SUFFIX}"
        if cache.exists():
            row = json.loads(cache.read_text())
        else:
            row = measure_factor_run(work / run.folder, depths)
            write_atomically(cache, json.dumps(row) + "\n")
        rows.append({"factor": factor.name, "label": factor.label, "folder": run.folder,
                     "seed": run.data["scene"]["seed"], **row})
    return rows


def measure(plan: FactorPlan, work: Path, outcomes: dict[str, Outcome]) -> dict:
    """The rows of every factor's finished runs, and what the tables say of the plan.

    ``outcomes`` holds the runs that have ended, by folder (a run without
    one, or not done, is left out).

    Returns
    -------
    dict
        ``factors``: factor name -> the rows of its finished runs (`measured`),
        in the plan's order; ``planned``: the number of runs of the plan;
        ``options``: the plan's `FactorOptions`.
    """
    return {"factors": {factor.name: measured(work, factor, plan.options, outcomes) for factor in plan.factors},
            "planned": len(plan.runs()), "options": plan.options}
