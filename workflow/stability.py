"""Time-step guards: collision times and the rolling-spring period against dt.

For the linear (Hooke) normal spring with the dashpot LAMMPS' ``damping
coeff_restitution`` chooses for the coefficient it is given
(`workflow.restitution`), a contact of effective mass m and stiffness k is
a damped oscillator of damping ratio zeta and t_c = pi / (omega_0
sqrt(1 - zeta^2)), omega_0 = sqrt(k / m), is its collision time.
The stiffest cases are the two smallest disks (m = m_min / 2) and the
smallest disk on a wall (m = m_min). The rolling spring turns the smallest
disk (moment of inertia m_min r_min^2 / 2) with stiffness K_rot at
omega = sqrt(K_rot / I); velocity Verlet needs omega dt < 2.

The punch must not be faster than the bed can respond: a disk struck at
speed v by a wall is pressed in by v t_c / pi within one wall collision
time (the linear spring's amplitude v / omega), and for the smallest disk
that must stay below `MAX_OVERLAP` of its radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.errors import InputError

from .restitution import damping_ratio, lammps_coefficient
from .scene import Scene

VERLET_LIMIT = 2.0
"""omega dt beyond which velocity Verlet diverges for a harmonic spring."""
MAX_OVERLAP = 0.1
"""Largest overlap, as a fraction of the smaller radius, that a linear contact is trusted with: the
initial disks of ``[fill] positions`` may overlap no deeper, nor may the punch press the smallest
disk in one collision time."""


@dataclass(frozen=True)
class Stability:
    """dt over the fastest time scales of a scene.

    Attributes
    ----------
    pair : float
        dt / t_c for the two smallest disks.
    wall : float or None
        dt / t_c for the smallest disk on a wall (None without walls).
    rolling : float or None
        omega dt of the rolling spring on the smallest disk (None without rolling).
    punch : float or None
        v t_c / pi over r_min: the overlap the punch imposes on the smallest
        disk within one wall collision time, as a fraction of its radius
        (None without punch).
    tangential : float or None
        eta_t dt / m_t of the tangential dashpot of the two smallest disks
        (None without one): explicit integration of the dashpot needs it
        below 2 (`tangential_dashpot`).
    """

    pair: float
    wall: float | None
    rolling: float | None
    punch: float | None = None
    tangential: float | None = None

    def lines(self) -> list[str]:
        """Human-readable report, one line per time scale."""
        out = [f"dt/t_c, two smallest disks:      {self.pair:.3f}"]
        if self.wall is not None:
            out.append(f"dt/t_c, smallest disk on wall:  {self.wall:.3f}")
        if self.rolling is not None:
            out.append(
                f"rolling spring, smallest disk:  omega dt = {self.rolling:.3f} "
                f"(dt/T = {self.rolling / (2 * math.pi):.3f}; Verlet limit omega dt = {VERLET_LIMIT:g})"
            )
        if self.tangential is not None:
            out.append(
                f"tangential dashpot, smallest:   eta_t dt / m_t = {self.tangential:.3f} (explicit limit "
                f"{VERLET_LIMIT:g} for one contact; a disk held by several sticking contacts reaches it sooner)"
            )
        if self.punch is not None:
            out.append(
                f"punch overlap, smallest disk:   v t_c/pi = {self.punch:.3g} r_min in one wall collision "
                f"(bound {MAX_OVERLAP:g})"
            )
        return out

    @property
    def worst(self) -> float:
        """The largest dt / t_c over pair and wall contacts."""
        return max(self.pair, self.wall or 0.0)


def collision_time(mass: float, stiffness: float, coefficient: float) -> float:
    """pi / omega_d, s, of a linear-spring contact of effective ``mass``.

    ``coefficient`` is the restitution given to LAMMPS' ``coeff_restitution``
    damping, which sets the damping ratio.
    """
    omega0 = math.sqrt(stiffness / mass)
    return math.pi / (omega0 * math.sqrt(1.0 - damping_ratio(coefficient) ** 2))


def stability(scene: Scene) -> Stability:
    """dt against the collision times and rolling period of ``scene``."""
    dt, p, c = scene.numerics.timestep, scene.particles, scene.contact
    coefficient = lammps_coefficient(c.restitution)
    pair = dt / collision_time(0.5 * p.mass_min, c.kn, coefficient)
    wall = dt / collision_time(p.mass_min, c.kn, coefficient) if scene.walls.bottom or scene.walls.sides else None
    rolling = None
    if scene.rolling is not None:
        inertia = 0.5 * p.mass_min * p.radius_min**2
        rolling = dt * math.sqrt(scene.rolling.stiffness / inertia)
    punch = None
    if scene.punch is not None:
        punch = punch_overlap(scene, collision_time(p.mass_min, c.kn, coefficient))
    return Stability(pair, wall, rolling, punch, tangential_dashpot(scene, coefficient))


def tangential_dashpot(scene: Scene, coefficient: float) -> float | None:
    """eta_t dt / m_t for two smallest disks: their tangential dashpot against its explicit limit 2.

    LAMMPS' ``coeff_restitution`` gives the normal dashpot eta_n = 2 zeta
    sqrt(m* kn) (m* the effective mass), and ``linear_history kt x mu`` the
    tangential one eta_t = x eta_n. A tangential force F on two disks
    (I = m r^2 / 2) changes the slip velocity of their contact point at the
    rate F (1/m_i + 1/m_j)(1 + r^2 m / I) = 3 F / m*, so m_t = m* / 3 and
    eta_t dt / m_t = 3 x 2 zeta omega_0 dt, omega_0 = sqrt(kn / m*). A
    sticking contact's dashpot overshoots when this passes 2 (fewer
    contacts per disk allow less). None for a model without a tangential
    dashpot (model = "matched") or with x = 0.
    """
    if scene.contact.model == "matched" or scene.contact.tangential_damping == 0:
        return None
    reduced = 0.5 * scene.particles.mass_min
    omega0 = math.sqrt(scene.contact.kn / reduced)
    return 3.0 * scene.contact.tangential_damping * 2.0 * damping_ratio(coefficient) * omega0 * scene.numerics.timestep


def punch_overlap(scene: Scene, wall_collision_time: float) -> float:
    """v t_c / pi over r_min: the punch's overlap on the smallest disk in one wall collision time."""
    assert scene.punch is not None
    return scene.punch.velocity * wall_collision_time / math.pi / scene.particles.radius_min


def check_stability(scene: Scene, max_ratio: float | None = None) -> Stability:
    """Refuse a time step that is too large; return the report otherwise.

    Parameters
    ----------
    scene : Scene
    max_ratio : float, optional
        Bound on dt / t_c; the scene's ``[numerics] max_dt_ratio`` by default.

    Raises
    ------
    InputError
        When dt / t_c reaches the bound, the rolling spring the Verlet
        limit, or the punch's overlap in one collision time `MAX_OVERLAP`,
        with the numbers and what to change.
    """
    if scene.contact.model == "matched":
        from . import liggghts_model  # it imports this module

        return liggghts_model.check_stability(scene, liggghts_model.matched_model(scene), max_ratio)
    return refuse_unstable(scene, stability(scene), max_ratio, "lower [numerics] timestep or [rolling] stiffness")


def refuse_unstable(scene: Scene, report: Stability, max_ratio: float | None, rolling_remedy: str) -> Stability:
    """Return `report`, or raise InputError when dt / t_c, the rolling spring or the punch is at or past its bound.

    dt / t_c must stay below `max_ratio`, else the scene's ``[numerics]
    max_dt_ratio``; the rolling spring below the Verlet limit
    (`rolling_remedy` says what to change); the tangential dashpot below
    2 (`tangential_dashpot`), unless `max_ratio` overrides the time-step
    bounds (it scales with dt / t_c: 1.79 at 0.179); the punch's overlap in one collision time
    below `MAX_OVERLAP` of the smallest radius.
    """
    bound = scene.numerics.max_dt_ratio if max_ratio is None else max_ratio
    if report.worst >= bound:
        raise InputError(
            f"time step {scene.numerics.timestep:.4g} s is {report.worst:.3f} of the shortest collision "
            f"time, at or above the safe bound {bound:g}: lower [numerics] timestep, raise [particles] "
            f"thickness or density, or override with --max-dt-ratio ({'; '.join(report.lines())})"
        )
    if report.rolling is not None and report.rolling >= VERLET_LIMIT:
        raise InputError(
            f"rolling spring on the smallest disk has omega dt = {report.rolling:.3f} >= {VERLET_LIMIT:g} "
            f"(velocity Verlet diverges): {rolling_remedy}"
        )
    if max_ratio is None and report.tangential is not None and report.tangential >= VERLET_LIMIT:
        raise InputError(
            f"the tangential dashpot of the two smallest disks has eta_t dt / m_t = {report.tangential:.3f} >= "
            f"{VERLET_LIMIT:g} (its explicit integration overshoots): lower [numerics] timestep or [contact] "
            "tangential_damping, or override with --max-dt-ratio"
        )
    if report.punch is not None and report.punch >= MAX_OVERLAP:
        assert scene.punch is not None
        limit = scene.punch.velocity * MAX_OVERLAP / report.punch
        raise InputError(
            f"[punch] velocity {scene.punch.velocity:.4g} m/s presses the smallest disk in by {report.punch:.3g} of "
            f"its radius within one wall collision time (v t_c/pi), at or above {MAX_OVERLAP:g}: the bed cannot "
            f"respond; lower [punch] velocity below {limit:.4g} m/s, or raise [contact] kn"
        )
    return report
