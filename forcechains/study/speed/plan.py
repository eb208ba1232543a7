"""What the speed study runs (``forcechains study --plan speed``): the sweeps, as scene variants of one base scene.

The base scene is shortened to `SpeedOptions.final_depth` (snapshots every
1% of the bed height up to it) and run once from the fill (the *base run*).
Every other simulation of the study is a variant of it that either starts
from one of the base run's restart files (a *branch*: the same levelled
bed, so that per-particle chain membership can be compared) or runs fresh:

========== ====================================== ============= ======================
sweep      setting                                starts from   reference
========== ====================================== ============= ======================
dt         dt / t_c (t_c: two smallest disks)     settle_level  the smallest dt / t_c
stiffness  kn, kt, rolling stiffness / f,         settle_fill   f = 1 (Table I)
           dt x sqrt(f) (dt / t_c unchanged)      (re-settles)
ingredients rolling resistance, side-wall         settle_fill   all ingredients
           friction dropped                       (re-settles)
snapshots  snapshot interval (% of bed height),   settle_level  every 1%
           none
count      scene scale s (lengths x s, disks x    fresh, K      the largest scale
           s^2), K seeds each                     seeds
alpha      search angle, degrees (analysis only)  base run      45 (the paper's)
prep       the preparation: a frictionless pour,  fresh         the base run
           a settle criterion x10, x100 looser,
           dt / 2 throughout
punch      punch speed x2, x4, x8                 settle_level  Table I's speed
neighbor   neighbour-list skin x0.5, x2.5, x5     settle_level  0.2 r_min (the default)
checks     neighbour list checked every 5, 20     settle_level  every step (the default)
           steps (``neigh_modify every``)
bins       neighbour bins x0.5, x2 of LAMMPS'     settle_level  LAMMPS' own (the default)
           (half the cutoff 2 r_max + skin)
cadence    thermo every 20 and 2,000 steps        settle_level  every 200 steps, a
           (Table I: 200); a restart file every                 restart every 300 s
           5 s of wall time
engine     LIGGGHTS on the engine-matched law     fresh         LAMMPS, matched law
========== ====================================== ============= ======================

Settings that are the same simulation share one run folder: the dt sweep's
Table I step is the snapshot sweep's "every 1%" (``table-i-indent``), the
stiffness sweep's f = 1 is the ingredients sweep's reference
(``table-i-settle``), the count sweep's scale 1, first seed is the base run.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

from analysis.errors import InputError
from workflow.scene_file import parse_scene
from workflow.stability import stability

from ..scenes import BASE, PlannedRun, matched, seeds, with_depths

SWEEPS = ("dt", "stiffness", "ingredients", "snapshots", "count", "alpha", "prep", "punch", "neighbor", "checks",
          "bins", "cadence", "engine")
PARETO_SWEEPS = ("dt", "stiffness", "ingredients", "snapshots", "count", "punch", "neighbor", "checks", "bins",
                 "cadence")
"""The sweeps of the Pareto figure: simulated, and costed by their indentation."""


@dataclass(frozen=True)
class SpeedOptions:
    """The settings each sweep visits (see the module table)."""

    final_depth: float = 0.02
    dt_ratios: tuple[float, ...] = (0.01, 0.03, 0.1, 0.195)
    forced_dt_ratio: float | None = 0.25
    softening: tuple[float, ...] = (10.0, 100.0, 1000.0)
    snapshot_intervals: tuple[float, ...] = (0.0025,)
    scales: tuple[float, ...] = (0.3, 0.6, 1.0)
    seeds: int = 3
    alphas: tuple[float, ...] = (15.0, 30.0, 45.0, 60.0, 75.0)
    settle_loosening: tuple[float, ...] = (10.0, 100.0)
    punch_speedups: tuple[float, ...] = (2.0, 4.0, 8.0)
    skin_factors: tuple[float, ...] = (0.5, 2.5, 5.0)
    neigh_every: tuple[int, ...] = (5, 20)
    bin_factors: tuple[float, ...] = (0.5, 2.0)
    log_every: tuple[int, ...] = (20, 2000)
    restart_every: float = 5.0
    sweeps: tuple[str, ...] = SWEEPS


@dataclass(frozen=True)
class Setting:
    """One row of the study: a sweep's setting, its runs and the reference runs.

    ``runs`` and ``reference`` hold one run each, except in the count sweep
    (one per seed). ``value`` is the swept number, ``label`` says it for a
    reader. The alpha sweep's runs are the base run, analysed at ``value``.
    """

    sweep: str
    label: str
    value: float
    runs: tuple[PlannedRun, ...]
    reference: tuple[PlannedRun, ...]


def shortened(data: dict[str, Any], final_depth: float) -> dict[str, Any]:
    """The scene with snapshots every 1% of the bed height up to ``final_depth``."""
    return with_depths(data, final_depth, 0.01)


def dt_ratio(data: dict[str, Any]) -> float:
    """dt / t_c of a scene, t_c the collision time of its two stiffest contacts (`workflow.stability`)."""
    return stability(parse_scene(copy.deepcopy(data))).worst


def with_dt_ratio(data: dict[str, Any], ratio: float) -> dict[str, Any]:
    """The scene with its time step set to ``ratio`` x its shortest collision time."""
    variant = copy.deepcopy(data)
    variant["numerics"]["timestep"] = data["numerics"]["timestep"] * ratio / dt_ratio(data)
    return variant


def softened(data: dict[str, Any], factor: float) -> dict[str, Any]:
    """Every spring divided by ``factor`` and dt multiplied by sqrt(factor): dt / t_c unchanged.

    The normal and tangential contact springs and the rolling spring are
    softened together (softening only kn would leave the rolling spring's
    omega dt past the Verlet limit at the longer step).
    """
    variant = copy.deepcopy(data)
    variant["contact"]["kn"] = data["contact"]["kn"] / factor
    variant["contact"]["kt"] = data["contact"]["kt"] / factor
    if "rolling" in variant and "stiffness" in variant["rolling"]:
        variant["rolling"]["stiffness"] = data["rolling"]["stiffness"] / factor
    variant["numerics"]["timestep"] = data["numerics"]["timestep"] * math.sqrt(factor)
    return variant


def scaled(data: dict[str, Any], scale: float, seed: int) -> dict[str, Any]:
    """The scene at ``scale``: box, fill height and punch lengths x scale, disks x scale^2; fill ``seed``.

    Grain size, materials, punch speed and depths (fractions of the bed
    height) are kept, so the scale changes only the number of disks.
    """
    variant = copy.deepcopy(data)
    for key in ("width", "bed_height", "fill_height"):
        variant["box"][key] = data["box"][key] * scale
    variant["particles"]["count"] = max(3, round(data["particles"]["count"] * scale**2))
    for key in ("width", "height"):
        variant["punch"][key] = data["punch"][key] * scale
    variant["scene"]["seed"] = seed
    return variant


def without(data: dict[str, Any], ingredient: str) -> dict[str, Any]:
    """The scene without rolling resistance (``"rolling"``) or side-wall friction (``"side_friction"``)."""
    variant = copy.deepcopy(data)
    if ingredient == "rolling":
        variant.pop("rolling", None)
    elif ingredient == "side_friction":
        variant.setdefault("walls", {})["side_friction"] = 0.0
    else:
        raise ValueError(f"unknown ingredient {ingredient!r}")
    return variant


def changed(data: dict[str, Any], table: str, key: str, value: Any) -> dict[str, Any]:
    """The scene with ``[table] key = value``."""
    variant = copy.deepcopy(data)
    variant.setdefault(table, {})[key] = value
    return variant


def skin(data: dict[str, Any]) -> float:
    """The scene's neighbour-list skin, m (`workflow.scene.Numerics`: 0.2 r_min unless set)."""
    return parse_scene(copy.deepcopy(data)).numerics.skin


def lammps_binsize(data: dict[str, Any]) -> float:
    """LAMMPS' own bin size for this scene, m: half the neighbour cutoff, the largest diameter plus the skin."""
    scene = parse_scene(copy.deepcopy(data))
    return 0.5 * (2.0 * scene.particles.radius_max + scene.numerics.skin)


def inertial_number(data: dict[str, Any]) -> float:
    """I = (v / H) d sqrt(rho / p) of the scene's punch: v its speed, H the bed height, d the mean diameter,
    rho the disks' density and p = rho g H / 2 the mean lithostatic pressure of a solid column (an upper
    bound on the bed's, so I is a lower bound)."""
    scene = parse_scene(copy.deepcopy(data))
    diameter = scene.particles.radius_min + scene.particles.radius_max
    pressure = 0.5 * scene.particles.density * (scene.gravity or 0.0) * scene.box.bed_height
    if pressure <= 0.0:
        return math.inf
    return scene.punch.velocity / scene.box.bed_height * diameter * math.sqrt(scene.particles.density / pressure)


@dataclass(frozen=True)
class SpeedPlan:
    """The base run and every setting of the chosen sweeps, in the order of `SWEEPS`."""

    base: PlannedRun
    settings: list[Setting]

    def runs(self) -> list[PlannedRun]:
        """The distinct simulations, the base run first (every branch starts from it)."""
        seen = {self.base.folder: self.base}
        for setting in self.settings:
            for run in setting.runs + setting.reference:
                seen.setdefault(run.folder, run)
        return list(seen.values())


def plan(data: dict[str, Any], options: SpeedOptions = SpeedOptions()) -> SpeedPlan:
    """The speed study of a base scene.

    Parameters
    ----------
    data : dict
        The base scene (parsed TOML); it needs a ``[punch]``.
    options : SpeedOptions

    Returns
    -------
    SpeedPlan

    Raises
    ------
    InputError
        When the scene has no punch, a sweep is unknown or a setting is impossible.
    """
    unknown = sorted(set(options.sweeps) - set(SWEEPS))
    if unknown:
        raise InputError(f"unknown sweep(s) {', '.join(unknown)}; choose from {', '.join(SWEEPS)}")
    if "punch" not in data:
        raise InputError("the study needs a scene with a [punch]")
    short = shortened(data, options.final_depth)
    base = PlannedRun(BASE, short, cost=8.0)  # fill and first settling: about 7 indentations
    settings: list[Setting] = []
    table_ratio = dt_ratio(short)
    indent = PlannedRun("table-i-indent", short, "settle_level")  # the base run's indentation, branched
    full = PlannedRun("table-i-settle", short, "settle_fill", cost=1.5)  # ... and its second settling too

    if "dt" in options.sweeps:
        ratios = sorted({*options.dt_ratios, table_ratio})
        runs = {
            r: indent if r == table_ratio else PlannedRun(f"dt-{r:.4f}", with_dt_ratio(short, r), "settle_level", cost=table_ratio / r)
            for r in ratios
        }
        if options.forced_dt_ratio is not None:
            r = options.forced_dt_ratio
            runs[r] = PlannedRun(f"dt-{r:.4f}-forced", with_dt_ratio(short, r), "settle_level", max_dt_ratio=10.0, cost=0.5)
        reference = runs[ratios[0]]
        for r, run in sorted(runs.items()):
            note = " (Table I)" if r == table_ratio else " (forced past the guard)" if run.max_dt_ratio else ""
            settings.append(Setting("dt", f"dt/t_c = {r:.3g}{note}", r, (run,), (reference,)))

    if "stiffness" in options.sweeps:
        settings.append(Setting("stiffness", "kn (Table I)", 1.0, (full,), (full,)))
        for f in options.softening:
            run = PlannedRun(f"soft-{f:g}", softened(short, f), "settle_fill", cost=1.5 / math.sqrt(f))
            settings.append(Setting("stiffness", f"kn / {f:g}", f, (run,), (full,)))

    if "ingredients" in options.sweeps:
        settings.append(Setting("ingredients", "all (Table I)", 0.0, (full,), (full,)))
        cases = [("rolling",), ("side_friction",), ("rolling", "side_friction")]
        for number, dropped in enumerate(cases, start=1):
            variant = short
            for ingredient in dropped:
                variant = without(variant, ingredient)
            names = {"rolling": "rolling resistance", "side_friction": "side-wall friction"}
            label = "without " + " and ".join(names[i] for i in dropped)
            run = PlannedRun("no-" + "-".join(d.replace("_", "-") for d in dropped), variant, "settle_fill", cost=1.5)
            settings.append(Setting("ingredients", label, float(number), (run,), (full,)))

    if "snapshots" in options.sweeps:
        settings.append(Setting("snapshots", "every 1%", 0.01, (indent,), (indent,)))
        for interval in options.snapshot_intervals:
            variant = with_depths(data, options.final_depth, interval)
            run = PlannedRun(f"snap-{100 * interval:g}pct", variant, "settle_level")
            settings.append(Setting("snapshots", f"every {100 * interval:g}%", interval, (run,), (indent,)))
        none = PlannedRun("snap-none", short, "settle_level", snapshots=False)
        settings.append(Setting("snapshots", "none (set-ups kept)", 0.0, (none,), (indent,)))

    if "count" in options.sweeps:
        fills = seeds(data, options.seeds)
        first, largest = fills.start, max(options.scales)

        def seed_runs(scale: float) -> tuple[PlannedRun, ...]:
            return tuple(
                base if scale == 1.0 and seed == first
                else PlannedRun(f"scale-{scale:g}-seed-{seed}", scaled(short, scale, seed), cost=8.0 * scale**2.5)
                for seed in fills
            )

        for scale in sorted(options.scales):
            settings.append(Setting("count", f"scale {scale:g}", scale, seed_runs(scale), seed_runs(largest)))

    if "alpha" in options.sweeps:
        for alpha in options.alphas:
            settings.append(Setting("alpha", f"alpha = {alpha:g} deg", alpha, (base,), (base,)))

    if "prep" in options.sweeps:
        settings.append(Setting("prep", "Table I (settle below 1e-9 J per disk)", 0.0, (base,), (base,)))
        variants = [("pour-frictionless", "a frictionless pour", changed(short, "fill", "friction", 0.0))]
        energy = parse_scene(copy.deepcopy(short)).settle.mean_ke
        variants += [(f"settle-x{f:g}", f"settle below {energy * f:g} J per disk",
                      changed(short, "settle", "mean_ke", energy * f)) for f in options.settle_loosening]
        variants.append(("dt-half", "dt / 2 throughout",
                         changed(short, "numerics", "timestep", 0.5 * short["numerics"]["timestep"])))
        for number, (folder, label, variant) in enumerate(variants, start=1):
            settings.append(Setting("prep", label, float(number), (PlannedRun(folder, variant, cost=8.0),), (base,)))

    if "punch" in options.sweeps:
        speed = short["punch"]["velocity"]
        settings.append(Setting("punch", f"Table I speed (I = {inertial_number(short):.2g})", 1.0, (indent,), (indent,)))
        for f in options.punch_speedups:
            variant = changed(short, "punch", "velocity", speed * f)
            run = PlannedRun(f"punch-x{f:g}", variant, "settle_level", cost=1.0 / f)
            label = f"speed x{f:g} (I = {inertial_number(variant):.2g})"
            settings.append(Setting("punch", label, f, (run,), (indent,)))

    def scaled_length(sweep: str, key: str, name: str, default: float, note: str, factors: tuple[float, ...]):
        """A ``[numerics]`` length `key` at `factors` x its `default`, each run branched from the settled bed."""
        settings.append(Setting(sweep, f"{name} {default:.3g} m ({note})", 1.0, (indent,), (indent,)))
        for f in factors:
            run = PlannedRun(f"{name}-x{f:g}", changed(short, "numerics", key, default * f), "settle_level")
            settings.append(Setting(sweep, f"{name} {default * f:.3g} m (x{f:g})", f, (run,), (indent,)))

    if "neighbor" in options.sweeps:
        scaled_length("neighbor", "skin", "skin", skin(short), "default", options.skin_factors)

    if "checks" in options.sweeps:
        settings.append(Setting("checks", "checked every step (default)", 1.0, (indent,), (indent,)))
        for every in options.neigh_every:
            run = PlannedRun(f"neigh-every-{every}", changed(short, "numerics", "neigh_every", every), "settle_level")
            settings.append(Setting("checks", f"checked every {every} steps", float(every), (run,), (indent,)))

    if "bins" in options.sweeps:
        scaled_length("bins", "binsize", "bins", lammps_binsize(short), "LAMMPS' own", options.bin_factors)

    if "cadence" in options.sweeps:
        scene = parse_scene(copy.deepcopy(short))
        settings.append(Setting("cadence", f"thermo every {scene.punch.log_every} steps, restarts every "
                                f"{scene.numerics.restart_every:g} s (default)", 0.0, (indent,), (indent,)))
        for every in options.log_every:
            run = PlannedRun(f"thermo-{every}", changed(short, "punch", "log_every", every), "settle_level")
            settings.append(Setting("cadence", f"thermo every {every} steps", float(every), (run,), (indent,)))
        seconds = options.restart_every
        run = PlannedRun(f"restart-{seconds:g}s", changed(short, "numerics", "restart_every", seconds), "settle_level")
        settings.append(Setting("cadence", f"a restart file every {seconds:g} s", seconds, (run,), (indent,)))

    if "engine" in options.sweeps:
        reference = PlannedRun("lammps-matched", matched(short), cost=8.0)
        settings.append(Setting("engine", "LAMMPS, matched law", 0.0, (reference,), (reference,)))
        run = PlannedRun("liggghts-matched", matched(short), engine="liggghts", cost=5.0)
        settings.append(Setting("engine", "LIGGGHTS, matched law", 1.0, (run,), (reference,)))
    return SpeedPlan(base, settings)
