"""The contact laws a scene can ask for (``[contact] model``), as engine-independent numbers.

A law is the force of a contact as a function of its overlap, its history
and its relative motion, the same for every engine that runs it; each
engine's input module (`workflow.lammps.commands`, `workflow.liggghts.models`,
`workflow.yade.law`) writes it in its own command language, and says which laws it can express.
`law_of` gives the law of a scene; an engine's ``law`` (`workflow.engine.Engine.law`)
takes it, refusing what the engine cannot run, once per run, and hands it on
to the stability check and to its input writer, which read every number of
the contact from the law alone. `workflow.stability` bounds the time step
from the numbers a law gives here (`ContactLaw`), once for every law.

``model = "lammps"`` (`HookeRestitution`, the default; LAMMPS only)
    Linear normal spring kn with the dashpot LAMMPS' ``damping
    coeff_restitution`` chooses for a coefficient e_c, clipped so that it
    never pulls (``limit_damping``); e_c is set so that a collision
    rebounds with the scene's ``restitution`` despite the clipping
    (`workflow.restitution`), whatever the masses: the damping ratio is the
    same for every contact. Tangential spring kt with a dashpot
    ``tangential_damping`` x the normal one, capped at friction x F_n.
    Rolling: a spring of torque stiffness ``[rolling] stiffness`` (N m/rad)
    for two disks of mean radius, a dashpot, a Coulomb limit. Disk inertia
    m r^2 / 2.

``model = "matched"`` (`Matched`; LAMMPS and LIGGGHTS)
    The law both engines express exactly:

    * normal: F_n = max(0, kn delta - gamma_n m* v_n), gamma_n in 1/s, m*
      the effective mass (m_i m_j / (m_i + m_j); m_i on a wall), gamma_n set
      so that two disks of mean radius rebound with the scene's
      ``restitution`` (the dashpot clipped as above); lighter pairs rebound
      more, heavier ones less, the damping ratio growing as sqrt(m*);
    * tangential: a spring kt on the accumulated tangential displacement,
      capped at friction x F_n, no dashpot;
    * rolling: a torsion spring kt R*^2 on the relative rotation, R* = r_i
      r_j / (r_i + r_j) (r_i on a wall), torque capped at mu_roll F_n R*,
      no dashpot;
    * inertia: the disk's, m r^2 / 2, with disk masses rho t pi r^2:
      LIGGGHTS' ``fix nve/sphere`` takes it in ``dimension 2`` (its
      ``fix_nve_sphere.cpp``: 0.5 in 2D, 0.4 in 3D, measured), LAMMPS' with
      ``disc``.

    What stays different between the engines (not expressible in the
    other): LAMMPS caps the tangential spring plus dashpot, LIGGGHTS the
    spring alone (identical without a tangential dashpot); the punch is a
    LAMMPS region wall (nearest point of the block) against a LIGGGHTS
    triangle mesh, on whose corner a disk may touch two triangles; both
    rotate the tangential history into the current tangent plane, LAMMPS
    before, LIGGGHTS after the increment, and accumulate the rolling
    history as a displacement (LAMMPS) or a torque (LIGGGHTS): round-off
    per step, so trajectories diverge as DEM does.

``model = "viscoelastic"`` (`Viscoelastic`; LAMMPS, LIGGGHTS and YADE)
    The law three engines express exactly, with no mass in it:

    * normal: F_n = max(0, kn delta + c_n v), v the approach speed, c_n in
      N s/m the same for every contact (pairs and walls), set so that two
      disks of mean radius rebound with the scene's ``restitution`` (the
      dashpot clipped: no pulling); a lighter pair then rebounds less, a
      heavier one more. LAMMPS ``hooke kn c_n damping velocity
      limit_damping``; LIGGGHTS ``hooke/stiffness`` with ``absolute_damping
      on``, ``gamman_abs`` c_n and ``limitForce on``; YADE ``ViscElMat`` with
      ``cn``, whose contact force is clipped at zero;
    * tangential: a spring kt on the accumulated tangential displacement,
      capped at friction x F_n, no dashpot;
    * no rolling resistance (YADE's only rolling term is a viscous moment,
      which neither other engine has): a ``[rolling]`` table is refused;
    * inertia: the disk's, m r^2 / 2, with disk masses rho t pi r^2 (LAMMPS
      ``nve/sphere disc``; LIGGGHTS' ``nve/sphere`` in ``dimension 2``; YADE
      per body).

    YADE combines the two bodies' ``kn``, ``ks`` and ``cn`` in series
    (1/(1/a_1 + 1/a_2)), so every material is given twice the contact's
    value, the wall materials too (`workflow.yade`). What stays different:
    the lever arm of the rotation in the tangential slip velocity (LAMMPS
    r, LIGGGHTS and YADE r - delta/2); the rotation of the tangential
    history into the current tangent plane (each engine its own rule,
    O(theta^2) per step); YADE updates a contact's history in its first
    evaluation, the other two only from the first step; YADE's leapfrog
    stores mid-step velocities. Same state, same forces at the first
    evaluation; trajectories then diverge as DEM does.

``model = "walton-braun"`` (`WaltonBraun`; LIGGGHTS only)
    Table I's "ratio of loading to unloading modulus 0.1": the normal law of
    Walton and Braun (J. Rheol. 30, 949 (1986)), linear on both branches,
    with delta_p following the overlap down inside the force-free gap (the
    rule of LIGGGHTS 3.8's ``edinburgh/stiffness``, which runs it):

    * loading along k1 = kn while delta reaches a new maximum delta_max;
    * unloading and reloading along k2 = kn / ``unloading_ratio`` from
      delta_max: F_n = k2 (delta - delta_p), delta_p = (1 - k1/k2) delta_max,
      the plastic overlap; back on the loading line where k2 (delta -
      delta_p) reaches k1 delta (at delta_max);
    * zero force, never tension, for 0 < delta <= delta_p; there delta_p
      follows delta down (delta_max = k2 / (k2 - k1) delta, Luding's rule,
      ``newDeltaMax`` in LIGGGHTS' ``src/normal_model_edinburgh_stiffness.h``),
      so that a contact re-approaching from inside the gap reloads along k2
      from the lowest overlap it reached, where the textbook law would keep
      it force-free up to the old delta_p (`walton_braun_curve`,
      ``follow_gap``);
    * a separation (delta <= 0) clears delta_max, as every DEM contact
      forgets its history;
    * no dashpot: energy is lost by the hysteresis alone, and a head-on
      collision rebounds at e = sqrt(k1 / k2) = sqrt(``unloading_ratio``)
      (0.316 for Table I), whatever the masses;
    * tangential and rolling as `Matched` (a spring kt capped at friction x
      F_n; a torsion spring kt R*^2 capped at mu_roll F_n R*; no dashpots),
      disk inertia m r^2 / 2 (LIGGGHTS' in 2D). LIGGGHTS' model makes its
      tangential spring equal to kn, so kt must equal kn there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.errors import InputError

from .restitution import damping_ratio, lammps_coefficient
from .scene import Particles, Scene

HOOKE_RESTITUTION = "lammps"
MATCHED = "matched"
WALTON_BRAUN = "walton-braun"
VISCOELASTIC = "viscoelastic"
MODELS = (HOOKE_RESTITUTION, MATCHED, WALTON_BRAUN, VISCOELASTIC)
"""The values of ``[contact] model``; each law class's ``model`` is its own."""
DISK_INERTIA = 0.5
"""I / (m r^2) of a disk (LAMMPS ``fix nve/sphere disc``; LIGGGHTS' ``fix nve/sphere`` in ``dimension 2``)."""


class _LoadingSpring:
    """A law that presses contacts in along the linear spring kn: all three (the stability bounds ask for it)."""

    @property
    def loading_stiffness(self) -> float:
        """The normal stiffness of a contact being pressed in, N/m: kn (k1 of `WaltonBraun`)."""
        return self.kn


class _OneNormalBranch(_LoadingSpring):
    """A law whose normal spring kn is the same on loading and unloading: kn is its stiffest branch too."""

    stiffest_branch = None
    """Which branch `normal_stiffness` is, for the stability report (None: the law has one)."""

    @property
    def normal_stiffness(self) -> float:
        """The stiffest normal branch, N/m: kn."""
        return self.kn


class _SpringRolling:
    """The tangential and rolling law LIGGGHTS expresses: springs kt and kt R*^2, no dashpots, disk inertia."""

    inertia = DISK_INERTIA
    rolling_remedy = "lower [numerics] timestep"
    tangential_dashpot = None

    def rolling_torque_stiffness(self, radius: float) -> float | None:
        """kt R*^2, N m/rad, for a disk of `radius` on a wall (R* = r); None without rolling resistance."""
        return None if self.rolling_friction is None else self.kt * radius**2


@dataclass(frozen=True)
class HookeRestitution(_OneNormalBranch):
    """``model = "lammps"``: linear spring, restitution dashpot, tangential dashpot, free rolling spring.

    Attributes
    ----------
    kn, kt : float, N/m
    coefficient : float
        e_c given to LAMMPS' ``coeff_restitution`` (rebound e with clipping).
    tangential_damping : float
        Tangential dashpot over the normal one.
    friction, wall_friction, side_friction : float
        Between disks; on the bottom and the punch; on the side walls.
    rolling_stiffness : float or None, N m/rad
        Torque stiffness of the rolling spring for two mean disks; None without rolling resistance.
    k_roll : float or None, N/m
        The spring of LAMMPS' ``rolling sds`` that gives two mean disks that torque stiffness
        (`workflow.scene.Rolling.k_roll`); None without rolling resistance.
    rolling_damping : float, N s/m
    rolling_friction : float or None
    """

    kn: float
    kt: float
    coefficient: float
    tangential_damping: float
    friction: float
    wall_friction: float
    side_friction: float
    rolling_stiffness: float | None
    k_roll: float | None
    rolling_damping: float
    rolling_friction: float | None

    model = HOOKE_RESTITUTION
    inertia = DISK_INERTIA
    rolling_remedy = "lower [numerics] timestep or [rolling] stiffness"

    def damping_ratio(self, mass: float) -> float:
        """Normal damping ratio of a contact of effective `mass` (kg): the same for all, from e_c."""
        return damping_ratio(self.coefficient)

    def rolling_torque_stiffness(self, radius: float) -> float | None:
        """Torque stiffness, N m/rad, resisting the rolling of a disk of `radius` on a wall (None: no rolling)."""
        return self.rolling_stiffness

    @property
    def tangential_dashpot(self) -> float | None:
        """The tangential dashpot over the normal one (None without one)."""
        return self.tangential_damping or None


@dataclass(frozen=True)
class Matched(_OneNormalBranch, _SpringRolling):
    """``model = "matched"``: the law LAMMPS and LIGGGHTS both express exactly.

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

    model = MATCHED

    def damping_ratio(self, mass: float) -> float:
        """gamma_n sqrt(m*) / (2 sqrt(kn)) for a contact of effective `mass` (kg)."""
        return self.gamma_n * math.sqrt(mass) / (2.0 * math.sqrt(self.kn))


@dataclass(frozen=True)
class WaltonBraun(_LoadingSpring, _SpringRolling):
    """``model = "walton-braun"``: the hysteretic linear law of Table I (see the module docstring).

    Attributes
    ----------
    kn : float, N/m
        k1, the loading stiffness.
    unloading_ratio : float
        k1 / k2, in (0, 1): Table I's "ratio of loading to unloading modulus" (0.1).
    kt : float, N/m
        Tangential and rolling spring (LIGGGHTS: kt = kn).
    friction, wall_friction, side_friction : float
    rolling_friction : float or None
        mu_roll; None without rolling resistance.
    """

    kn: float
    unloading_ratio: float
    kt: float
    friction: float
    wall_friction: float
    side_friction: float
    rolling_friction: float | None

    model = WALTON_BRAUN

    @property
    def unloading_stiffness(self) -> float:
        """k2 = kn / unloading_ratio, N/m."""
        return self.kn / self.unloading_ratio

    normal_stiffness = unloading_stiffness
    """The stiffest normal branch, N/m: k2, the unloading one."""

    @property
    def stiffest_branch(self) -> str:
        """The branch that bounds the time step, for the stability report."""
        return f"unloading branch k2 = {1.0 / self.unloading_ratio:.4g} kn"

    @property
    def restitution(self) -> float:
        """Rebound of a head-on collision, sqrt(k1 / k2) (the hysteresis, no dashpot)."""
        return math.sqrt(self.unloading_ratio)

    def damping_ratio(self, mass: float) -> float:
        """0: no dashpot."""
        return 0.0


@dataclass(frozen=True)
class Viscoelastic(_OneNormalBranch):
    """``model = "viscoelastic"``: the law LAMMPS, LIGGGHTS and YADE all express exactly (module docstring).

    Attributes
    ----------
    kn, kt : float, N/m
    damping : float, N s/m
        c_n, the normal dashpot of every contact (mass-independent).
    friction, wall_friction, side_friction : float
    """

    kn: float
    kt: float
    damping: float
    friction: float
    wall_friction: float
    side_friction: float

    model = VISCOELASTIC
    inertia = DISK_INERTIA
    rolling_friction = None
    rolling_remedy = "lower [numerics] timestep"
    tangential_dashpot = None

    def damping_ratio(self, mass: float) -> float:
        """c_n / (2 sqrt(kn m*)) for a contact of effective `mass` (kg)."""
        return self.damping / (2.0 * math.sqrt(self.kn * mass))

    def rolling_torque_stiffness(self, radius: float) -> float | None:
        """None: no rolling resistance."""
        return None


ContactLaw = HookeRestitution | Matched | WaltonBraun | Viscoelastic


def walton_braun_force(delta: np.ndarray, delta_max: np.ndarray, k1: float, k2: float) -> np.ndarray:
    """F_n, N, of Walton-Braun contacts at overlaps `delta` whose largest overlap is `delta_max` (m, >= delta).

    k1 delta on the loading line (delta = delta_max); else max(0, k2 (delta -
    delta_max) + k1 delta_max), the un/reloading branch down to zero at the
    plastic overlap (1 - k1/k2) delta_max, in the order LIGGGHTS evaluates it.
    """
    delta, delta_max = np.asarray(delta, dtype=float), np.asarray(delta_max, dtype=float)
    branch = k2 * (delta - delta_max) + k1 * delta_max
    return np.where(branch >= k1 * delta, k1 * delta, np.maximum(branch, 0.0))


def walton_braun_curve(
    overlaps: np.ndarray, k1: float, k2: float, follow_gap: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The normal force of one contact driven through `overlaps` (m, one per step), from no history.

    Each step first raises delta_max to delta, then evaluates
    `walton_braun_force`; delta <= 0 clears delta_max (separation). With
    `follow_gap` (the project's law, LIGGGHTS' ``edinburgh/stiffness``), a
    step in the force-free gap (0 < delta, force 0) lowers delta_max to k2 /
    (k2 - k1) delta, so that delta_p follows delta down; without it
    delta_max stays, the textbook law.

    Returns
    -------
    forces : (n,) float64, N
    delta_max : (n,) float64, m
        After each step.
    """
    forces, maxima, delta_max = np.zeros(len(overlaps)), np.zeros(len(overlaps)), 0.0
    for n, delta in enumerate(np.asarray(overlaps, dtype=float)):
        if delta <= 0.0:
            delta_max = 0.0
            continue
        delta_max = max(delta_max, delta)
        forces[n] = walton_braun_force(delta, delta_max, k1, k2)
        if follow_gap and forces[n] == 0.0:
            delta_max = k2 / (k2 - k1) * delta
        maxima[n] = delta_max
    return forces, maxima


def reference_mass(particles: Particles) -> float:
    """Effective mass, kg, of two disks of mean radius (the pair `Matched.gamma_n` is set for)."""
    return 0.5 * particles.density * particles.thickness * math.pi * particles.radius_mean**2


def gamma_n_for(scene: Scene) -> float:
    """gamma_n, 1/s, giving two mean disks the scene's restitution with a clipped dashpot."""
    zeta = damping_ratio(lammps_coefficient(scene.contact.restitution))
    return 2.0 * zeta * math.sqrt(scene.contact.kn / reference_mass(scene.particles))


def matched_rolling_stiffness(kt: float, particles: Particles) -> float:
    """The torque stiffness of two mean disks under the matched rolling spring kt R*^2, R* = r_mean / 2, N m/rad.

    It makes `workflow.scene.Rolling.k_roll` equal kt, the spring LAMMPS' ``rolling sds`` needs.
    """
    return kt * (0.5 * particles.radius_mean) ** 2


def law_of(scene: Scene) -> ContactLaw:
    """The contact law of a scene's ``[contact]`` (and ``[rolling]``, ``[walls]``) tables.

    Parameters
    ----------
    scene : workflow.scene.Scene
        As `workflow.scene_file.read_scene` gives it (validated).

    Returns
    -------
    ContactLaw
        `WaltonBraun`, `Matched` or `Viscoelastic` for ``[contact] model =
        "walton-braun"``, ``"matched"`` or ``"viscoelastic"``, else
        `HookeRestitution`; stiffnesses in N/m, damping in kg/s, friction
        coefficients dimensionless. An engine's ``law`` takes it, or
        refuses it (`workflow.engine.Engine.law`).

    Examples
    --------
    >>> from workflow.contact import law_of
    >>> from workflow.scene_file import read_scene
    >>> type(law_of(read_scene("inputs/punch-tiny-three.toml"))).__name__
    'Viscoelastic'
    """
    c, rolling = scene.contact, scene.rolling
    springs_and_friction = dict(
        kn=c.kn,
        kt=c.kt,
        friction=c.friction,
        wall_friction=c.wall_friction,
        side_friction=scene.walls.side_friction,
        rolling_friction=None if rolling is None else rolling.friction,
    )
    if c.model == WALTON_BRAUN:
        assert c.unloading_ratio is not None
        return WaltonBraun(unloading_ratio=c.unloading_ratio, **springs_and_friction)
    if c.model == MATCHED:
        return Matched(gamma_n=gamma_n_for(scene), **springs_and_friction)
    if c.model == VISCOELASTIC:
        del springs_and_friction["rolling_friction"]
        return Viscoelastic(damping=gamma_n_for(scene) * reference_mass(scene.particles), **springs_and_friction)
    return HookeRestitution(
        coefficient=lammps_coefficient(c.restitution),
        tangential_damping=c.tangential_damping,
        rolling_stiffness=None if rolling is None else rolling.stiffness,
        k_roll=None if rolling is None else rolling.k_roll(scene.particles),
        rolling_damping=0.0 if rolling is None else rolling.damping,
        **springs_and_friction,
    )


def matched_model(scene: Scene, where: str | None = None) -> Matched:
    """The engine-matched law of a scene (the one LAMMPS and LIGGGHTS both run exactly).

    Raises
    ------
    InputError
        When the scene's ``[contact] model`` is not ``"matched"``.
    """
    if scene.contact.model != MATCHED:
        raise InputError(
            f"{where or scene.source or 'scene'}: this needs the engine-matched contact model; add "
            f'model = "matched" to [contact] (got {scene.contact.model!r}): its dashpot is gamma_n m* (restitution '
            "then holds for two mean disks), it has no tangential dashpot and its rolling spring is kt R*^2 "
            "(see workflow.contact)"
        )
    law = law_of(scene)
    assert isinstance(law, Matched)
    return law
