"""The engine-matched contact model (``model = "matched"``): one law both LAMMPS and LIGGGHTS express exactly.

A scene asks for it in its ``[contact]`` table::

    [contact]
    model = "matched"
    kn = 5.25e5            # N/m, normal spring
    kt = 5.25e5            # N/m, tangential spring (and the rolling spring, below)
    restitution = 0.316    # rebound of two disks of mean radius (sets gamma_n)
    friction = 0.1
    wall_friction = 0.1
    # tangential_damping: absent or 0 (the matched model has no tangential dashpot)

    [rolling]              # optional
    friction = 0.1         # mu_roll; no stiffness, no damping key (see below)

The law, per contact of overlap delta, normal speed v_n and effective mass
m* (m_i m_j / (m_i + m_j); m_i on a wall):

* normal: F_n = max(0, kn delta - gamma_n m* v_n), gamma_n in 1/s (LIGGGHTS
  ``hooke/stiffness`` with ``gamman`` and ``limitForce on``; LAMMPS ``hooke
  kn gamma_n damping mass_velocity limit_damping``);
* tangential: a spring kt on the accumulated tangential displacement,
  capped at friction x F_n, no dashpot (LIGGGHTS ``tangential history``
  with ``gammat`` 0; LAMMPS ``tangential linear_history kt 0 mu``);
* rolling: a torsion spring kt R*^2 on the relative rotation, R* = r_i r_j
  / (r_i + r_j) (r_i on a wall), torque capped at mu_roll F_n R*, no
  dashpot (LIGGGHTS ``rolling_friction epsd2``; LAMMPS ``rolling sds kt 0
  mu_roll``, whose spring acts on R* x rotation);
* inertia: LIGGGHTS' ``fix nve/sphere`` has no disk option, so both
  engines use the sphere moment of inertia 2/5 m r^2 (LAMMPS ``fix
  nve/sphere`` without ``disc``); masses are disk masses rho t pi r^2 in both.

gamma_n is chosen so that two disks of mean radius rebound with the
scene's ``restitution`` (the dashpot clipped as in `workflow.restitution`);
lighter pairs rebound more, heavier ones less: with damping proportional
to m*, the damping ratio grows as sqrt(m*).

Differences that remain (not expressible in the other engine):

* LAMMPS caps the tangential spring plus dashpot, LIGGGHTS the spring
  alone: identical here, where the tangential dashpot is zero;
* the punch: a LAMMPS region wall (nearest point of the block) against a
  LIGGGHTS triangle mesh, on whose corner a disk may touch two triangles
  (two wall contacts);
* history bookkeeping: both rotate the tangential history into the current
  tangent plane, LAMMPS before, LIGGGHTS after the increment; the rolling
  torque is accumulated as a torque (LIGGGHTS) or a displacement (LAMMPS).
  These differ at round-off per step, so trajectories diverge as DEM does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.errors import InputError

from .restitution import damping_ratio, lammps_coefficient
from .scene import Scene, parse_scene, read_scene
from .stability import Stability, punch_overlap, refuse_unstable

MATCHED = "matched"
SPHERE_INERTIA = 0.4
"""I / (m r^2) of LIGGGHTS' ``fix nve/sphere`` (and LAMMPS' without ``disc``)."""


@dataclass(frozen=True)
class Matched:
    """Parameters of the matched model.

    Attributes
    ----------
    kn, kt : float, N/m
    gamma_n : float, 1/s
        Normal dashpot per unit effective mass.
    friction, wall_friction : float
    rolling_friction : float or None
        mu_roll; None without rolling resistance.
    side_friction : float
        Friction of the side walls (``[walls] side_friction``, by default ``wall_friction``).
    """

    kn: float
    kt: float
    gamma_n: float
    friction: float
    wall_friction: float
    rolling_friction: float | None
    side_friction: float


def reference_mass(scene: Scene) -> float:
    """Effective mass, kg, of two disks of mean radius (the pair `Matched.gamma_n` is set for)."""
    p = scene.particles
    return 0.5 * p.density * p.thickness * math.pi * p.radius_mean**2


def gamma_n_for(scene: Scene) -> float:
    """gamma_n, 1/s, giving two mean disks the scene's restitution with a clipped dashpot."""
    zeta = damping_ratio(lammps_coefficient(scene.contact.restitution))
    return 2.0 * zeta * math.sqrt(scene.contact.kn / reference_mass(scene))


def read_matched_scene(path: str | Path) -> tuple[Scene, Matched]:
    """Read a scene file whose ``[contact]`` says ``model = "matched"``.

    `workflow.scene.parse_scene` validates it (and gives ``[rolling]`` the
    stiffness kt (r_mean / 2)^2 of two mean disks, so that
    `workflow.scene.Rolling.k_roll` is kt, what LAMMPS' ``rolling sds`` needs).

    Raises
    ------
    InputError
        For a scene without ``model = "matched"`` (LIGGGHTS cannot express
        the LAMMPS-route model: restitution-based dashpot, tangential
        dashpot, free rolling stiffness), or matched-model keys that
        contradict it.
    """
    scene = read_scene(path)
    return scene, matched_model(scene, str(path))


def parse_matched(data: dict[str, Any], where: str = "scene", source: Path | None = None) -> tuple[Scene, Matched]:
    """`read_matched_scene` of an already parsed TOML dict."""
    scene = parse_scene(data, where=where, source=source)
    return scene, matched_model(scene, where)


def matched_model(scene: Scene, where: str | None = None) -> Matched:
    """The matched-model parameters of a scene.

    Raises
    ------
    InputError
        When the scene's ``[contact] model`` is not ``"matched"``.
    """
    c = scene.contact
    if c.model != MATCHED:
        raise InputError(
            f"{where or scene.source or 'scene'}: LIGGGHTS runs only the engine-matched contact model; add "
            f'model = "matched" to [contact] (got {c.model!r}): its dashpot is gamma_n m* (restitution then '
            "holds for two mean disks), it has no tangential dashpot and its rolling spring is kt R*^2 "
            "(see workflow.liggghts_model)"
        )
    return Matched(
        kn=c.kn,
        kt=c.kt,
        gamma_n=gamma_n_for(scene),
        friction=c.friction,
        wall_friction=c.wall_friction,
        rolling_friction=None if scene.rolling is None else scene.rolling.friction,
        side_friction=scene.walls.side_friction,
    )


def stability(scene: Scene, matched: Matched) -> Stability:
    """dt against the fastest time scales of the matched model (cf. `workflow.stability`).

    The damping ratio of a contact of effective mass m* is gamma_n sqrt(m*)
    / (2 sqrt(kn)); the stiffest rolling mode is the smallest disk on a
    wall: omega^2 = kt r^2 / I = kt / (0.4 m). The punch's overlap in one
    collision time is v / omega_d on the smallest disk (v / omega_0 if that
    contact is overdamped, an upper bound).
    """
    p, dt = scene.particles, scene.numerics.timestep

    def omega(mass: float) -> float | None:
        """Damped angular frequency of a contact of effective `mass`, None if overdamped."""
        zeta = matched.gamma_n * math.sqrt(mass) / (2.0 * math.sqrt(matched.kn))
        return math.sqrt(matched.kn / mass) * math.sqrt(1.0 - zeta**2) if zeta < 1.0 else None

    def ratio(mass: float) -> float:
        damped = omega(mass)
        return 0.0 if damped is None else dt * damped / math.pi  # overdamped: nothing faster than undamped

    walls = scene.walls.bottom or scene.walls.sides or scene.punch is not None
    rolling = None
    if matched.rolling_friction is not None:
        rolling = dt * math.sqrt(matched.kt / (SPHERE_INERTIA * p.mass_min))
    punch = None
    if scene.punch is not None:
        punch = punch_overlap(scene, math.pi / (omega(p.mass_min) or math.sqrt(matched.kn / p.mass_min)))
    return Stability(ratio(0.5 * p.mass_min), ratio(p.mass_min) if walls else None, rolling, punch)


def check_stability(scene: Scene, matched: Matched, max_ratio: float | None = None) -> Stability:
    """Refuse an unsafe time step or punch, as `workflow.stability.check_stability` does.

    Raises
    ------
    InputError
        When dt / t_c reaches the bound, the rolling spring the Verlet limit,
        or the punch's overlap in one collision time `workflow.stability.MAX_OVERLAP`.
    """
    return refuse_unstable(scene, stability(scene, matched), max_ratio, "lower [numerics] timestep")


def lammps_model(matched: Matched, friction: float) -> str:
    """The matched model as arguments of LAMMPS' ``pair_coeff * *`` (or a granular wall)."""
    model = (
        f"hooke {matched.kn!r} {matched.gamma_n!r} damping mass_velocity limit_damping "
        f"tangential linear_history {matched.kt!r} 0.0 {friction!r}"
    )
    if matched.rolling_friction is not None:
        model += f" rolling sds {matched.kt!r} 0.0 {matched.rolling_friction!r}"
    return model
