"""Restitution of LAMMPS' damped Hooke contact when the dashpot may not pull.

``damping coeff_restitution`` sets the dashpot of a linear contact so that a
free collision has the given coefficient e_c: damping ratio
zeta = -ln e_c / sqrt(pi^2 + ln^2 e_c). ``limit_damping`` then clips the
force at zero instead of letting the dashpot pull at the end of the
collision; the disks part earlier and faster, so the rebound is livelier
than e_c. In continuous time, with theta = omega_d t, the repulsion
k delta + eta delta' vanishes at tan(theta*) = -2 zeta sqrt(1 - zeta^2) /
(1 - 2 zeta^2), after which the disks separate at constant speed:

    e = -exp(-zeta theta* / sqrt(1 - zeta^2)) (cos theta* - zeta / sqrt(1 - zeta^2) sin theta*).

The relation does not depend on mass or stiffness, so one coefficient serves
every pair and wall contact. `lammps_coefficient` inverts it: the value to
give LAMMPS for the restitution a scene asks for (sqrt(0.1) -> 0.1879).
"""

from __future__ import annotations

import math

MIN_RESTITUTION = math.exp(-0.5 * math.pi)
"""Rebound of a clipped dashpot at zeta = 1/sqrt(2), the end of the formula's range."""


def damping_ratio(coefficient: float) -> float:
    """zeta of the dashpot LAMMPS' ``coeff_restitution`` chooses for ``coefficient``."""
    if coefficient >= 1.0:
        return 0.0
    log_e = math.log(coefficient)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)


def clipped_restitution(coefficient: float) -> float:
    """Restitution of a collision with ``coeff_restitution`` and ``limit_damping``."""
    zeta = damping_ratio(coefficient)
    if zeta == 0.0:
        return 1.0
    if zeta >= math.sqrt(0.5):
        raise ValueError(f"coefficient {coefficient} damps beyond zeta = 1/sqrt(2): no rebound formula")
    root = math.sqrt(1.0 - zeta**2)
    theta = math.pi - math.atan2(2.0 * zeta * root, 1.0 - 2.0 * zeta**2)
    return -math.exp(-zeta * theta / root) * (math.cos(theta) - zeta / root * math.sin(theta))


def lammps_coefficient(restitution: float) -> float:
    """The ``coeff_restitution`` value whose clipped collision rebounds with ``restitution``.

    Raises
    ------
    ValueError
        For restitutions below what a clipped, underdamped-enough dashpot
        (zeta < 1/sqrt(2)) reaches: exp(-pi/2) = 0.208.
    """
    if restitution >= 1.0:
        return 1.0
    low, high = math.exp(-math.pi) * (1 + 1e-12), restitution  # zeta < 1/sqrt(2) <=> e_c > exp(-pi)
    if clipped_restitution(low) > restitution:
        raise ValueError(
            f"restitution {restitution} is below {MIN_RESTITUTION:.3f}, the least a clipped dashpot reaches"
        )
    for _ in range(200):
        middle = 0.5 * (low + high)
        if clipped_restitution(middle) < restitution:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)
