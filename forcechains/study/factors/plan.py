"""What the factor study runs (``forcechains study --plan factors``): which modelling choices move Section VI's numbers.

Every factor changes one thing of one base scene (the default scene, Table I
settings) and is run with the same seeds as the base. The base runs indent to
`FactorOptions.deep_depth` (the deeper loading case is the base read there);
every other factor to `FactorOptions.depth`.

================ ============================================== ===================
factor           change from the base                           starts from
================ ============================================== ===================
base             none (LAMMPS, Hooke with restitution)           fresh fill
liggghts-matched LIGGGHTS, the engine-matched elastic law        fresh fill
                 (the reference of the contact-law factor)
walton-braun     LIGGGHTS, Table I's Walton-Braun law            fresh fill
                 (dt / `WB_DT_DIVISOR`: its k2 branch is stiff)
thickness-1m     disk thickness 1 m instead of 0.0254 m          fresh fill
rotational-222   rolling stiffness 222 N m/rad (Table I's SI     the base's
                 column taken literally) instead of 5.65;        settle_fill restart
                 dt / `ROLLING_DT_DIVISOR` (its omega dt; one
                 seed only: 6.5x the steps)
no-rolling       rolling resistance off                          settle_fill
friction-0.3,    friction between disks 0.3 / 0.5 instead of     settle_fill
friction-0.5     0.1; dt / 2 (the tangential dashpot of a disk
                 held by several sticking contacts rattles at
                 Table I's dt)
pour-frictionless no friction between disks while poured         fresh fill
                 (``[fill] friction = 0``), 0.1 from the levelling
settle-damped    viscous drag while settling only (``[settle]    fresh fill
                 damping``)
================ ============================================== ===================

A branch from ``settle_fill`` keeps the base's poured bed and re-settles it
after the levelling with the factor's setting: it isolates the setting's
effect on the force network from its effect on the packing. The factors
that make the packing (engine and law, thickness, the pour, the damping)
are filled from scratch.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from analysis.errors import InputError

from ..scenes import BASE, PlannedRun, matched, seeds, with_depths

WB_DT_DIVISOR = 3.5
"""Walton-Braun runs' dt divisor: Table I's dt is dt/t_c = 0.57 on k2 = 10 kn at 0.0254 m; /3.5 gives 0.16."""
ROLLING_DT_DIVISOR = 6.5
"""dt divisor of the 222 N m/rad rolling spring: its omega dt on the smallest disk is 10.3 at Table I's dt
(Verlet diverges at 2), 1.58 at dt / 6.5 (the base's 1.64)."""


@dataclass(frozen=True)
class FactorOptions:
    """Depths, seeds and the strength of the settle damping of the factor study.

    Attributes
    ----------
    depth : float
        Final depth of the factor runs, fraction of the bed height (Sec. II: 10%).
    deep_depth : float
        Final depth of the base runs (the deeper loading case).
    seeds : int
        Seeds per factor, from the base scene's seed on.
    settle_damping : float, kg/s
        ``[settle] damping`` of the settle-damped factor (drag time m/damping
        about 0.1 s for a mean disk of 2 g).
    factors : tuple of str
        The factors to run (the base always runs).
    wb_dt_divisor : float
        The Walton-Braun factor's dt is the base scene's over this (3.5: dt/t_c = 0.18 on its unloading branch
        at 1 in; 7: 0.09, two-disk rebounds within 1%, docs/engines/walton-braun.md).
    """

    depth: float = 0.10
    deep_depth: float = 0.20
    seeds: int = 3
    settle_damping: float = 0.02
    factors: tuple[str, ...] = ()
    wb_dt_divisor: float = WB_DT_DIVISOR


@dataclass(frozen=True)
class Factor:
    """One row of the factor study: a name, what it changes, its runs (one per seed)."""

    name: str
    label: str
    runs: tuple[PlannedRun, ...]


def _walton_braun(divisor: float):
    def change(data: dict[str, Any]) -> dict[str, Any]:
        variant = copy.deepcopy(data)
        contact = variant["contact"]
        variant["contact"] = {
            "model": "walton-braun", "kn": contact["kn"], "unloading_ratio": 0.1, "kt": contact["kn"],
            "friction": contact["friction"], "wall_friction": contact["wall_friction"],
        }
        variant["rolling"] = {"friction": data["rolling"]["friction"]}
        variant["numerics"]["timestep"] = data["numerics"]["timestep"] / divisor
        return variant
    return change


def _set(table: str, key: str, value: Any, dt_factor: float = 1.0):
    def change(data: dict[str, Any]) -> dict[str, Any]:
        variant = copy.deepcopy(data)
        variant.setdefault(table, {})[key] = value
        variant["numerics"]["timestep"] = data["numerics"]["timestep"] * dt_factor
        return variant
    return change


def _no_rolling(data: dict[str, Any]) -> dict[str, Any]:
    variant = copy.deepcopy(data)
    variant.pop("rolling", None)
    return variant


@dataclass(frozen=True)
class _Change:
    label: str
    change: Any  # scene (parsed TOML) -> its variant
    branch: str | None = None  # phase of the base run it starts from; None: a fresh fill
    engine: str = "lammps"
    cost: float = 1.0  # relative to a base run's indentation to 10%
    seeds: int | None = None  # at most this many seeds


def _changes(options: FactorOptions) -> dict[str, _Change]:
    """The factors besides the base, by name (see the module table)."""
    return {
        "liggghts-matched": _Change("LIGGGHTS, matched elastic law", matched, engine="liggghts", cost=0.7),
        "walton-braun": _Change("LIGGGHTS, Walton-Braun law" + (
                                    "" if options.wb_dt_divisor == WB_DT_DIVISOR else f" (dt / {options.wb_dt_divisor:g})"),
                                _walton_braun(options.wb_dt_divisor), engine="liggghts",
                                cost=0.7 * options.wb_dt_divisor),
        "thickness-1m": _Change("thickness 1 m", _set("particles", "thickness", 1.0), cost=1.5),
        "rotational-222": _Change("rotational stiffness 222 N m/rad (dt / 6.5)",
                                  _set("rolling", "stiffness", 222.0, 1.0 / ROLLING_DT_DIVISOR), "settle_fill",
                                  cost=0.5 * ROLLING_DT_DIVISOR, seeds=1),
        "no-rolling": _Change("rolling resistance off", _no_rolling, "settle_fill", cost=0.5),
        "friction-0.3": _Change("friction 0.3 (dt / 2)", _set("contact", "friction", 0.3, 0.5), "settle_fill"),
        "friction-0.5": _Change("friction 0.5 (dt / 2)", _set("contact", "friction", 0.5, 0.5), "settle_fill"),
        "pour-frictionless": _Change("poured without friction", _set("fill", "friction", 0.0)),
        "settle-damped": _Change(f"settle damping {options.settle_damping:g} kg/s",
                                 _set("settle", "damping", options.settle_damping)),
    }


FACTORS = ("base", *_changes(FactorOptions()))


@dataclass(frozen=True)
class FactorPlan:
    """The factors of a base scene, the base first, each with one run per seed, and the options they were made with."""

    factors: list[Factor]
    options: FactorOptions

    def runs(self) -> list[PlannedRun]:
        """Every run of the factors, the base runs first (the branches start from them)."""
        return [run for factor in self.factors for run in factor.runs]


def plan(data: dict[str, Any], options: FactorOptions = FactorOptions()) -> FactorPlan:
    """The factor study of a base scene: the factors, the base first, each with one run per seed.

    Parameters
    ----------
    data : dict
        The base scene (parsed TOML): the LAMMPS route's contact law, with
        ``[rolling]`` and a ``[punch]``.
    options : FactorOptions

    Raises
    ------
    InputError
        For a scene the factors cannot change, or an unknown factor.
    """
    for table in ("punch", "rolling", "contact"):
        if table not in data:
            raise InputError(f"the factor study needs a base scene with [{table}]")
    if data["contact"].get("model", "lammps") != "lammps":
        raise InputError("the factor study's base scene runs the LAMMPS route's law (no [contact] model)")
    changes = _changes(options)
    chosen = options.factors or tuple(changes)
    unknown = sorted(set(chosen) - set(changes) - {"base"})
    if unknown:
        raise InputError(f"unknown factor(s) {', '.join(unknown)}; choose from {', '.join(FACTORS[1:])}")

    def seeded(variant: dict[str, Any], seed: int) -> dict[str, Any]:
        variant = copy.deepcopy(variant)
        variant["scene"]["seed"] = seed
        variant["scene"]["name"] = f"{data['scene']['name']}-seed-{seed}"
        return variant

    fills = seeds(data, options.seeds)
    shallow = with_depths(data, options.depth, 0.01)
    base_runs = tuple(
        PlannedRun(f"{BASE}-seed-{seed}", seeded(with_depths(data, options.deep_depth, 0.01), seed),
            cost=1.0 + options.deep_depth / options.depth, rank=rank)
        for rank, seed in enumerate(fills)
    )
    factors = [Factor("base", "base (Table I, LAMMPS)", base_runs)]
    for name in chosen:
        if name == "base":
            continue
        c = changes[name]
        runs = tuple(
            PlannedRun(f"{name}-seed-{seed}", seeded(c.change(shallow), seed), branch=c.branch, engine=c.engine,
                parent=base.folder, cost=c.cost, rank=rank)
            for rank, (seed, base) in enumerate(zip(fills, base_runs))
            if c.seeds is None or rank < c.seeds
        )
        factors.append(Factor(name, c.label, runs))
    return FactorPlan(factors, options)
