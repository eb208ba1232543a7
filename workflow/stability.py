"""Time-step guards: collision times and the rolling-spring period against dt, for any contact law.

A contact law (`workflow.contact`) gives its stiffest normal branch k
(Walton-Braun: the unloading branch k2, sqrt(k2 / k1) times faster than
loading) and the damping ratio zeta of a contact of effective mass m; the
contact is then a damped oscillator with collision time t_c = pi / (omega_0
sqrt(1 - zeta^2)), omega_0 = sqrt(k / m) (on a Walton-Braun contact the
time spent on each branch). The stiffest cases are the two smallest
disks (m = m_min / 2) and the smallest disk on a wall (m = m_min); an
overdamped contact (zeta >= 1) has no collision to resolve. The rolling
spring turns the smallest disk (moment of inertia c m_min r_min^2, c the
law's inertia factor) with torque stiffness K at omega = sqrt(K / I);
velocity Verlet needs omega dt < 2. A tangential dashpot must stay below
its explicit limit (`tangential_dashpot_ratio`).

The punch must not be faster than the bed can respond: a disk struck at
speed v by a wall is pressed in by v t_c / pi within one wall collision
time (the linear spring's amplitude v / omega), and for the smallest disk
that must stay below `MAX_OVERLAP` of its radius, on the loading branch
(the softer one, where a contact is pressed in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.errors import InputError

from .contact import ContactLaw, law_of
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
        below 2 (`tangential_dashpot_ratio`).
    branch : str or None
        The normal branch the collision times are taken on, for a law with
        several (`workflow.contact.WaltonBraun`: the stiff unloading one).
    """

    pair: float
    wall: float | None
    rolling: float | None
    punch: float | None = None
    tangential: float | None = None
    branch: str | None = None

    def lines(self) -> list[str]:
        """Human-readable report, one line per time scale."""
        on = f" ({self.branch})" if self.branch else ""
        out = [f"dt/t_c, two smallest disks:      {self.pair:.3f}{on}"]
        if self.wall is not None:
            out.append(f"dt/t_c, smallest disk on wall:  {self.wall:.3f}{on}")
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


def collision_time(law: ContactLaw, mass: float, stiffness: float | None = None) -> float | None:
    """pi / omega_d, s, of a contact of effective `mass` (kg); None if overdamped.

    On the law's stiffest normal branch, or on `stiffness` (N/m) when given.
    """
    zeta = law.damping_ratio(mass)
    if zeta >= 1.0:
        return None
    omega0 = math.sqrt((stiffness or law.normal_stiffness) / mass)
    return math.pi / (omega0 * math.sqrt(1.0 - zeta**2))


def _ratio(dt: float, law: ContactLaw, mass: float) -> float:
    """dt / t_c of a contact of effective `mass`: 0 when it is overdamped (nothing faster than undamped)."""
    period = collision_time(law, mass)
    return 0.0 if period is None else dt / period


def stability(scene: Scene, law: ContactLaw | None = None) -> Stability:
    """dt against the collision times and rolling period of ``scene`` under its contact law (or `law`)."""
    law = law or law_of(scene)
    dt, p = scene.numerics.timestep, scene.particles
    walls = scene.walls.bottom or scene.walls.sides or scene.punch is not None
    pair = _ratio(dt, law, 0.5 * p.mass_min)
    wall = _ratio(dt, law, p.mass_min) if walls else None
    rolling = None
    torque_stiffness = law.rolling_torque_stiffness(p.radius_min)
    if torque_stiffness is not None:
        rolling = dt * math.sqrt(torque_stiffness / (law.inertia * p.mass_min * p.radius_min**2))
    punch = None
    if scene.punch is not None:
        strike = collision_time(law, p.mass_min, law.loading_stiffness) or math.pi / math.sqrt(
            law.loading_stiffness / p.mass_min
        )
        punch = punch_overlap(scene, strike)
    return Stability(pair, wall, rolling, punch, tangential_dashpot_ratio(scene, law), law.stiffest_branch)


def tangential_dashpot_ratio(scene: Scene, law: ContactLaw) -> float | None:
    """eta_t dt / m_t for two smallest disks: their tangential dashpot against its explicit limit 2.

    The normal dashpot is eta_n = 2 zeta sqrt(m* kn) (m* the effective
    mass), and LAMMPS' ``linear_history kt x mu`` makes the tangential one
    eta_t = x eta_n. A tangential force F on two disks (I = m r^2 / 2)
    changes the slip velocity of their contact point at the rate F (1/m_i +
    1/m_j)(1 + r^2 m / I) = 3 F / m*, so m_t = m* / 3 and eta_t dt / m_t = 3
    x 2 zeta omega_0 dt, omega_0 = sqrt(kn / m*). A sticking contact's
    dashpot overshoots when this passes 2 (fewer contacts per disk allow
    less). None for a law without a tangential dashpot.
    """
    if law.tangential_dashpot is None:
        return None
    reduced = 0.5 * scene.particles.mass_min
    omega0 = math.sqrt(law.normal_stiffness / reduced)
    return 3.0 * law.tangential_dashpot * 2.0 * law.damping_ratio(reduced) * omega0 * scene.numerics.timestep


def punch_overlap(scene: Scene, wall_collision_time: float) -> float:
    """v t_c / pi over r_min: the punch's overlap on the smallest disk in one wall collision time."""
    assert scene.punch is not None
    return scene.punch.velocity * wall_collision_time / math.pi / scene.particles.radius_min


def check_stability(scene: Scene, max_ratio: float | None = None, law: ContactLaw | None = None) -> Stability:
    """Refuse a time step or punch too fast for the scene's contact law (or `law`); return the report otherwise.

    dt / t_c must stay below `max_ratio`, else the scene's ``[numerics]
    max_dt_ratio``; the rolling spring below the Verlet limit; the
    tangential dashpot below 2 (`tangential_dashpot_ratio`), unless `max_ratio`
    overrides the time-step bounds (it scales with dt / t_c: 1.79 at
    0.179); the punch's overlap in one collision time below `MAX_OVERLAP` of
    the smallest radius.

    Raises
    ------
    InputError
        At any of these bounds, with the numbers and what to change.
    """
    law = law or law_of(scene)
    report = stability(scene, law)
    bound = scene.numerics.max_dt_ratio if max_ratio is None else max_ratio
    if report.worst >= bound:
        on = f" (on the {report.branch})" if report.branch else ""
        raise InputError(
            f"time step {scene.numerics.timestep:.4g} s is {report.worst:.3f} of the shortest collision "
            f"time{on}, at or above the safe bound {bound:g}: lower [numerics] timestep, raise [particles] "
            f"thickness or density, or override with --max-dt-ratio ({'; '.join(report.lines())})"
        )
    if report.rolling is not None and report.rolling >= VERLET_LIMIT:
        raise InputError(
            f"rolling spring on the smallest disk has omega dt = {report.rolling:.3f} >= {VERLET_LIMIT:g} "
            f"(velocity Verlet diverges): {law.rolling_remedy}"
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
