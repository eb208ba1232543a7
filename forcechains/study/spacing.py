"""Snapshot spacing and chain tracking: how often a chain is followed, and what finer snapshots cost the trajectory.

    python -m forcechains.study.spacing --work runs/spacing --out docs/tracking-spacing      # default scene, 3 seeds
    python -m forcechains.study.spacing --scene inputs/punch-tiny.toml --seeds 1 --final-depth 0.03 \\
        --fine 0.01,0.02,0.002 --spacings 0.002,0.01 --work /tmp/spacing --out /tmp/spacing/out   # a quick check

For each seed s (the scene's seed, then the next ones) three runs, in ``WORK/seed-s/``
(`forcechains.study.runner`: one core each, ``--workers`` at a time, resumable):

* ``base``: the scene from the fill to the settled, levelled bed (one snapshot, at depth 0);
* ``coarse``: a branch of it from its ``settle_level`` restart (the same bed), snapshots every
  ``--coarse-step`` (1%) of the bed height to ``--final-depth`` (10%);
* ``fine``: the same branch with snapshots every ``--fine`` step (0.1%) between its two bounds
  (4% and 6%) added: 18 more LAMMPS set-ups (each depth gets one, README "Simulating the punch").

Both branches are analysed and tracked (``RUN/tracks/``). Then (`forcechains.study.spacing_measure`):

* **matching rate against spacing**: the fine run's snapshots between the bounds sub-sampled at
  each of ``--spacings`` (0.1%, 0.2%, 0.5%, 1%, 2%) and tracked, whole bed and under the punch;
  also both runs over the whole indentation at the spacings that are multiples of the coarse step;
* **what the added set-ups do**: the chain statistics of the fine run against the coarse run at
  every coarse depth, the difference of the seed means against the seed-to-seed spread (the
  larger standard deviation of the two), and the per-disk chain membership (Jaccard).

Writes ``spacing.md``, ``matching.csv``, ``setups.csv`` and ``matching.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from analysis.errors import InputError
from workflow.scene_file import parse_scene

from ..pipeline import Outcome
from .plan import BASE, Run, with_depths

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


def seed_runs(data: dict, seed: int, options: SpacingOptions) -> list[Run]:
    """The three runs of one seed (module docstring), their scenes checked as `forcechains simulate` checks them.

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
    return [Run(BASE, base, cost=8.0), Run(COARSE, coarse, "settle_level"), Run(FINE, fine, "settle_level", cost=extra)]


def seeds_of(data: dict, options: SpacingOptions) -> list[int]:
    """The fill seeds: the scene's, then the next ones."""
    first = int(data.get("scene", {}).get("seed", 1))
    return list(range(first, first + options.seeds))


def run_seeds(data: dict, work: Path, options: SpacingOptions, workers: int = 1) -> dict[int, dict[str, Outcome]]:
    """Run (or resume) every seed's runs, then track its two branches; the outcomes by seed and run folder."""
    from analysis.run_tracks import track_run, write_run_tracks

    from .runner import run_all

    outcomes = {}
    for seed in seeds_of(data, options):
        folder = work / f"seed-{seed}"
        outcomes[seed] = run_all(seed_runs(data, seed, options), folder, workers)
        for name in (COARSE, FINE):
            if outcomes[seed][name].status == "done":
                write_run_tracks(track_run(folder / name, options.min_overlap))
    return outcomes


def _fractions(text: str) -> tuple[float, ...]:
    """Parse comma-separated fractions of the bed height, each in [0, 1)."""
    try:
        values = tuple(float(value) for value in text.split(",") if value.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(0.0 <= value < 1.0 for value in values):
        raise argparse.ArgumentTypeError(f"expected fractions of the bed height in [0, 1), got {text!r}")
    return values


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m forcechains.study.spacing``."""
    defaults = SpacingOptions()
    parser = argparse.ArgumentParser(prog="python -m forcechains.study.spacing", description=__doc__.split("\n")[0],
                                     epilog="Depths and steps are fractions of the bed height.")
    parser.add_argument("--scene", type=Path, default=Path("inputs/punch-default.toml"), help="scene (TOML, with a [punch])")
    parser.add_argument("--work", type=Path, default=Path("runs/spacing"), help="run folders (default runs/spacing)")
    parser.add_argument("--out", type=Path, default=Path("docs/tracking-spacing"), help="tables and figure")
    parser.add_argument("--seeds", type=int, default=defaults.seeds, help=f"fill seeds (default {defaults.seeds})")
    parser.add_argument("--workers", type=int, default=1, help="runs at a time, one core each (default 1)")
    parser.add_argument("--final-depth", type=float, default=defaults.final_depth, help="default 0.10")
    parser.add_argument("--coarse-step", type=float, default=defaults.coarse_step, help="default 0.01")
    parser.add_argument("--fine", type=_fractions, default=(defaults.fine_from, defaults.fine_to, defaults.fine_step),
                        metavar="FROM,TO,STEP", help="the finer snapshots (default 0.04,0.06,0.001)")
    parser.add_argument("--spacings", type=_fractions, default=defaults.spacings, metavar="H,H,...",
                        help="spacings to sub-sample (default 0.001,0.002,0.005,0.01,0.02)")
    parser.add_argument("--min-overlap", type=float, default=defaults.min_overlap, help="tracking threshold (default 0.5)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run, measure and write the spacing study; bad input is one line on stderr and exit status 2."""
    from .spacing_measure import measure, publish

    args = build_parser().parse_args(argv)
    try:
        if len(args.fine) != 3 or args.seeds < 1 or args.workers < 1:
            raise InputError("--fine takes FROM,TO,STEP; --seeds and --workers must be >= 1")
        options = SpacingOptions(seeds=args.seeds, final_depth=args.final_depth, coarse_step=args.coarse_step,
                                 fine_from=args.fine[0], fine_to=args.fine[1], fine_step=args.fine[2],
                                 spacings=args.spacings, min_overlap=args.min_overlap)
        try:
            data = tomllib.loads(args.scene.read_text())
        except (FileNotFoundError, tomllib.TOMLDecodeError) as error:
            raise InputError(f"{args.scene}: {error}") from None
        for seed in seeds_of(data, options):
            seed_runs(data, seed, options)  # every scene checked before the first run
        started = time.monotonic()
        outcomes = run_seeds(data, args.work, options, args.workers)
        failed = [f"seed {seed} {name}: {outcome.status}: {outcome.message}" for seed, runs in outcomes.items()
                  for name, outcome in runs.items() if outcome.status != "done"]
        if failed:
            raise InputError("; ".join(failed))
        results = measure(args.work, seeds_of(data, options), options)
        command = "python -m forcechains.study.spacing " + " ".join(sys.argv[1:] if argv is None else argv)
        files = publish(args.out, results, args.scene, command, time.monotonic() - started, args.workers)
    except InputError as error:
        print(f"spacing: error: {error}", file=sys.stderr)
        return 2
    print(f"spacing: {', '.join(map(str, files))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
