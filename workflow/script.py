"""The input language both engines read (LIGGGHTS' is LAMMPS'): the commands their scripts share.

Only what is the same text in both lives here; each engine's own commands
are in `workflow.lammps.input` and `workflow.liggghts.input`.
"""

from __future__ import annotations

from .scene import Scene


def float_text(value: float) -> str:
    """A float as input-script text, exact (repr)."""
    return repr(float(value))


def thermo_style(columns: list[str]) -> list[str]:
    """``thermo_style custom`` and the ``thermo_modify`` it resets (lost atoms are an error)."""
    return ["thermo_style custom " + " ".join(columns), "thermo_modify lost error norm no flush yes"]


def settle_loop(scene: Scene, label: str, run_command: str) -> list[str]:
    """Run in chunks (`run_command` runs one) until the mean kinetic energy per disk is low enough, or max time.

    Needs the equal-style variable ``ke_mean`` (J per disk).
    """
    s = scene.settle
    chunks = max(1, round(s.max_time / (s.chunk * scene.numerics.timestep)))
    return [
        f"variable {label} loop {chunks}",
        f"label {label}_next",
        run_command,
        f'if "${{ke_mean}} < {float_text(s.mean_ke)}" then "jump SELF {label}_done"',
        f"next {label}",
        f"jump SELF {label}_next",
        f"label {label}_done",
        f"variable {label} delete",
    ]


def level(scene: Scene, radius: str) -> list[str]:
    """Delete the disks reaching above the bed height; `radius` is the engine's per-atom radius expression."""
    return [
        f"variable above atom (y+{radius})>{float_text(scene.box.bed_height)}",
        "group above variable above",
        "delete_atoms group above compress no",
        "group above delete",
        "variable above delete",
    ]
