"""What the spacing study runs (``forcechains study --plan spacing``): one bed per seed, followed at two snapshot spacings.

For each seed s (the scene's seed, then the next ones) three runs, in ``WORK/seed-s/``
(`forcechains.study.runner`: one core each, ``--workers`` at a time, a seed's runs before the next
seed's where they can start, resumable):

* ``base``: the scene from the fill to the settled, levelled bed (one snapshot, at depth 0);
* ``coarse``: a branch of it from its ``settle_level`` restart (the same bed), snapshots every
  ``--coarse-step`` (1%) of the bed height to ``--final-depth`` (10%);
* ``fine``: the same branch with snapshots every ``--fine`` step (0.1%) between its two bounds
  (4% and 6%) added: 18 more LAMMPS set-ups (each depth gets one, docs/guide/scenes.md, "Finer snapshots").

Both branches are analysed and tracked (``RUN/tracks/``); `forcechains.study.spacing.measure`
says what the depths chosen here are for.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

from analysis.errors import InputError
from workflow.scene_file import parse_scene

from ..scenes import BASE, PlannedRun, seeds, with_depths

COARSE, FINE = "coarse", "fine"
"""The two branched runs of a seed."""


@dataclass(frozen=True)
class SpacingOptions:
    """What the spacing study runs and measures; depths and steps are fractions of the bed height."""

    seeds: int = 3
    final_depth: float = 0.10
    coarse_step: float = 0.01
    fine_from: float = 0.04
    fine_to: float = 0.06
    fine_step: float = 0.001
    spacings: tuple[float, ...] = (0.001, 0.002, 0.005, 0.01, 0.02)
    min_overlap: float = 0.5

    def coarse_depths(self) -> list[float]:
        """0, coarse step, ... final depth."""
        return _steps(0.0, self.final_depth, self.coarse_step)

    def fine_depths(self) -> list[float]:
        """The coarse depths and every fine step between the fine bounds, ascending."""
        return sorted(set(self.coarse_depths()) | set(_steps(self.fine_from, self.fine_to, self.fine_step)))

    def window_depths(self, spacing: float) -> list[float] | None:
        """The fine run's depths between the bounds at `spacing`; None if it does not fit them."""
        return _steps(self.fine_from, self.fine_to, spacing, strict=False)

    def whole_depths(self, spacing: float) -> list[float] | None:
        """The coarse depths at `spacing` over the whole indentation; None if it is not a multiple of the coarse step."""
        ratio = spacing / self.coarse_step
        if ratio < 1 - 1e-9 or not math.isclose(ratio, round(ratio), rel_tol=1e-9):
            return None
        return _steps(0.0, self.final_depth, spacing, strict=False)


def _steps(start: float, stop: float, step: float, strict: bool = True) -> list[float] | None:
    """start, start + step, ... stop, rounded to 1e-10; InputError (strict) or None when step does not divide."""
    count = round((stop - start) / step)
    if count < 1 or not math.isclose(start + count * step, stop, rel_tol=1e-9, abs_tol=1e-12):
        if strict:
            raise InputError(f"{stop:g} - {start:g} is not a multiple of the step {step:g}")
        return None
    return [round(start + k * step, 10) for k in range(count + 1)]


def folder(seed: int, run: str) -> str:
    """The folder of one seed's run under the work directory: ``seed-S/RUN``."""
    return f"seed-{seed}/{run}"


def seed_runs(data: dict, seed: int, options: SpacingOptions, rank: int = 0) -> list[PlannedRun]:
    """The three runs of one seed (module docstring), their scenes checked as `forcechains simulate` checks them.

    ``rank`` orders the seeds (`forcechains.study.runner.run_all`: a seed's runs before the next seed's).

    Raises
    ------
    InputError
        A scene without a ``[punch]``, depths that do not fit, or a scene
        the scene parser refuses (depths closer than 1e-4, say).
    """
    if "punch" not in data:
        raise InputError("the spacing study needs a scene with a [punch]")
    seeded = copy.deepcopy(data)
    seeded["scene"]["seed"] = seed
    base = copy.deepcopy(seeded)
    base["punch"]["depths"] = [0.0]
    coarse = with_depths(seeded, options.final_depth, options.coarse_step)
    fine = copy.deepcopy(coarse)
    fine["punch"]["depths"] = options.fine_depths()
    for scene in (base, coarse, fine):
        parse_scene(copy.deepcopy(scene))
    extra = len(fine["punch"]["depths"]) / len(coarse["punch"]["depths"])
    parent = folder(seed, BASE)
    return [PlannedRun(parent, base, cost=8.0, rank=rank),
            PlannedRun(folder(seed, COARSE), coarse, "settle_level", parent=parent, rank=rank),
            PlannedRun(folder(seed, FINE), fine, "settle_level", cost=extra, parent=parent, rank=rank)]


@dataclass(frozen=True)
class SpacingPlan:
    """The runs of every seed, seed by seed, and the options they were made with."""

    seeds: tuple[int, ...]
    options: SpacingOptions
    by_seed: dict[int, list[PlannedRun]]

    def runs(self) -> list[PlannedRun]:
        """Every run, seed by seed: each seed's base first (its branches start from it)."""
        return [run for seed in self.seeds for run in self.by_seed[seed]]


def plan(data: dict, options: SpacingOptions = SpacingOptions()) -> SpacingPlan:
    """The spacing study of a base scene: every seed's runs, every scene checked before the first run.

    Raises
    ------
    InputError
        As `seed_runs`.
    """
    fills = tuple(seeds(data, options.seeds))
    return SpacingPlan(fills, options, {seed: seed_runs(data, seed, options, rank) for rank, seed in enumerate(fills)})
