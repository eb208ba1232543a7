"""Independent, loop-based reference implementation of the force-chain finder.

This module follows Peters, Muthuswamy, Wibowo and Tordesillas, "Characterization
of force chains in granular material", Phys. Rev. E 72, 041307 (2005), one
equation per function, with plain Python loops and the `math` module. It is
deliberately independent of the vectorised path (`analysis.stress`,
`analysis.chains`, ...) and of `analysis.geometry`, so that the two can be
tested against each other; only the `Snapshot` container is shared.

Units are SI and tension is positive, so the minor principal stress
``sigma3`` is the most compressive one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..snapshot import Snapshot

Vector = list[float]
Matrix = list[list[float]]

_AXIS_EPS = 1e-12
"""A component of v3 larger than this in magnitude fixes the sign of the axis."""


@dataclass(frozen=True, eq=False)
class ReferenceResult:
    """Output of `reference_force_chains` (equality is identity: it holds arrays).

    Attributes
    ----------
    sigma : (N, d, d) float64, Pa (N/m in 2D with unit thickness)
        Symmetric part of the particle stress, eq. (1).
    sigma1, sigma3 : (N,) float64
        Major and minor (most compressive) principal stresses, eqs. (2)-(3).
    direction : (N, d) float64
        Unit axis v3 of the minor principal stress; NaN rows where undefined.
    direction_defined : (N,) bool
        False where sigma3 is not separated from the next principal stress.
    high_stress : (N,) bool
        Strong network, eq. (5).
    chain_id : (N,) int64
        Index into `chains` of the chain holding the particle, -1 for none.
    chains : list of list of int
        Particle ids of each force chain, ordered along the chain.
    stats : dict
        JSON-serialisable summary (see `_chain_stats`), with
        ``strong_network`` (`_strong_network_structure`).
    """

    sigma: np.ndarray
    sigma1: np.ndarray
    sigma3: np.ndarray
    direction: np.ndarray
    direction_defined: np.ndarray
    high_stress: np.ndarray
    chain_id: np.ndarray
    chains: list[list[int]]
    stats: dict


# --------------------------------------------------------------------------- geometry


def _minimum_image(vector: Vector, snapshot: Snapshot) -> Vector:
    """Wrap a separation vector (m) onto its nearest periodic image.

    On every axis flagged in ``snapshot.periodic`` with box length L, the
    component c becomes ``c - L * round(c / L)`` (round half to even).
    """
    out = list(vector)
    if snapshot.periodic is None:
        return out
    for axis, periodic in enumerate(snapshot.periodic.tolist()):
        if periodic:
            length = float(snapshot.box[axis, 1]) - float(snapshot.box[axis, 0])
            out[axis] = out[axis] - length * float(round(out[axis] / length))
    return out


def _difference(a: Vector, b: Vector) -> Vector:
    """Componentwise ``a - b``."""
    return [x - y for x, y in zip(a, b)]


def _dot(u: Vector, v: Vector) -> float:
    """Dot product summed left to right in axis order x, y(, z)."""
    total = 0.0
    for x, y in zip(u, v):
        total = total + x * y
    return total


def _norm(u: Vector) -> float:
    """Euclidean length, ``math.sqrt`` of the left-to-right sum of squares."""
    return math.sqrt(_dot(u, u))


# --------------------------------------------------------------------------- eq. (1)


def _particle_volumes(snapshot: Snapshot, volume: str | np.ndarray, thickness: float) -> list[float]:
    """Volume V_i of each particle for eq. (1).

    Parameters
    ----------
    snapshot : Snapshot
    volume : {"auto", "disk", "sphere"} or (N,) array, m^3 (m^2 x thickness)
        "auto" is "disk" in 2D and "sphere" in 3D; "disk" is pi r^2 t,
        "sphere" is 4/3 pi r^3; an array gives V_i directly.
    thickness : float, m
        Disk thickness; 1 gives stresses per unit thickness (N/m).
    """
    radii = snapshot.radii.tolist()
    if isinstance(volume, str):
        kind = volume
        if kind == "auto":
            kind = "disk" if snapshot.dimension == 2 else "sphere"
        if kind == "disk":
            if not (thickness > 0 and math.isfinite(thickness)):
                raise ValueError(f"thickness must be a positive finite number, got {thickness!r}")
            return [math.pi * r * r * thickness for r in radii]
        if kind == "sphere":
            return [4.0 / 3.0 * math.pi * r * r * r for r in radii]
        raise ValueError(f"volume must be 'auto', 'disk', 'sphere' or an array, got {volume!r}")
    values = np.asarray(volume, dtype=np.float64)
    if values.shape != (len(radii),):
        raise ValueError(f"volume array must have shape ({len(radii)},), got {values.shape}")
    out = values.tolist()
    for v in out:
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"particle volumes must be positive and finite, got {v!r}")
    return out


def _pair_arms_eq1(snapshot: Snapshot, x: list[Vector], radii: list[float], c: int) -> tuple[Vector, Vector]:
    """Arms r (m) from the centres of both particles of pair contact c to its point.

    With ``contact_points`` the arm is the minimum image of ``p - x``;
    without (or where its row is NaN: not given), the point lies on the
    line of centres, in the middle of the overlap delta = r_i + r_j - |l|:
    r_i = n (r_i - delta/2),
    r_j = -n (r_j - delta/2), with n = l/|l|, l = minimage(x_j - x_i).
    """
    i, j = snapshot.pairs[c].tolist()
    if snapshot.contact_points is not None and not math.isnan(snapshot.contact_points[c, 0]):
        p = snapshot.contact_points[c].tolist()
        return _minimum_image(_difference(p, x[i]), snapshot), _minimum_image(_difference(p, x[j]), snapshot)
    branch = _minimum_image(_difference(x[j], x[i]), snapshot)
    dist = _norm(branch)
    if dist == 0.0:
        raise ValueError(f"pair contact {c}: coincident centres, the contact point is undefined")
    n = [b / dist for b in branch]
    delta = radii[i] + radii[j] - dist
    arm_i = [nk * (radii[i] - delta / 2) for nk in n]
    arm_j = [-nk * (radii[j] - delta / 2) for nk in n]
    return arm_i, arm_j


def _add_dyad(s: Matrix, force: Vector, arm: Vector) -> None:
    """Accumulate the dyad f (outer) r, ``s[a][b] += f_a * r_b`` (eq. 1)."""
    for a, fa in enumerate(force):
        for b, rb in enumerate(arm):
            s[a][b] = s[a][b] + fa * rb


def _particle_stress_eq1(snapshot: Snapshot, volumes: list[float]) -> list[Matrix]:
    """Symmetric particle stress, eq. (1): sigma = sym((1/V) sum_c f^c (outer) r^c).

    Pair contacts first (force F on ``pairs[c, 0]``, -F on ``pairs[c, 1]``),
    then wall contacts, each in their array order.
    """
    d, n = snapshot.dimension, snapshot.n_particles
    x = snapshot.positions.tolist()
    radii = snapshot.radii.tolist()
    sums = [[[0.0] * d for _ in range(d)] for _ in range(n)]
    for c, (i, j) in enumerate(snapshot.pairs.tolist()):
        force = snapshot.forces[c].tolist()
        arm_i, arm_j = _pair_arms_eq1(snapshot, x, radii, c)
        _add_dyad(sums[i], force, arm_i)
        _add_dyad(sums[j], [-f for f in force], arm_j)
    for k, i in enumerate(snapshot.wall_particles.tolist()):
        arm = _minimum_image(_difference(snapshot.wall_points[k].tolist(), x[i]), snapshot)
        _add_dyad(sums[i], snapshot.wall_forces[k].tolist(), arm)
    stress = []
    for s, v in zip(sums, volumes):
        full = [[s[a][b] / v for b in range(d)] for a in range(d)]
        stress.append([[(full[a][b] + full[b][a]) / 2 for b in range(d)] for a in range(d)])
    return stress


# --------------------------------------------------------------------------- eqs. (2)-(4)


def _orient_axis(v: Vector) -> Vector:
    """Sign convention of an axis: the first component above 1e-12 in size is positive."""
    for component in v:
        if abs(component) > _AXIS_EPS:
            if component < 0:
                v = [-c for c in v]
            break
    return [c + 0.0 for c in v]  # no negative zeros


def _is_isotropic(s_mid: float, sigma1: float, sigma3: float, tol: float) -> bool:
    """True when sigma3 is not separated from the next principal stress."""
    return (s_mid - sigma3) <= tol * max(abs(sigma1), abs(sigma3))


def _principal_2d_eq2_4(s: Matrix, tol: float) -> tuple[float, float, Vector | None]:
    """Principal stresses, eqs. (2)-(3), and minor axis from eq. (4), in 2D.

    Returns sigma1, sigma3 and v3 = (-sin theta, cos theta) with theta in
    (-90, 90] degrees the major direction of eq. (4), or None for v3 when the
    stress is isotropic. cos(theta) and sin(theta) come from cos(2 theta) =
    (s_xx - s_yy) / (2R) and sin(2 theta) = s_xy / R by the half-angle
    formulas, each in its well-conditioned form, so that an axis-aligned
    stress gives an exactly axis-aligned v3 (atan2 followed by sin and cos
    would leave a 6e-17 component, which decides links at alpha = 90 deg).
    """
    a, b, c = s[0][0], s[0][1], s[1][1]
    mean = (a + c) / 2
    radius = math.hypot((a - c) / 2, b)
    sigma1, sigma3 = mean + radius, mean - radius                  # eqs. (2), (3)
    if _is_isotropic(sigma1, sigma1, sigma3, tol):
        return sigma1, sigma3, None
    cos_2theta, sin_2theta = (a - c) / (2 * radius), b / radius      # eq. (4)
    if cos_2theta >= 0:
        cos_theta = math.sqrt((1 + cos_2theta) / 2)
        sin_theta = sin_2theta / (2 * cos_theta)
    else:
        sin_theta = math.copysign(math.sqrt((1 - cos_2theta) / 2), sin_2theta)
        cos_theta = sin_2theta / (2 * sin_theta)
    return sigma1, sigma3, _orient_axis([-sin_theta, cos_theta])


def _principal_3d(s: Matrix, tol: float) -> tuple[float, float, Vector | None]:
    """3D analogue of eqs. (2)-(4): eigen-decomposition of one symmetric 3x3.

    sigma3 is the smallest eigenvalue, sigma1 the largest, v3 the
    eigenvector of sigma3 (None when sigma3 equals the middle eigenvalue).
    """
    values, vectors = np.linalg.eigh(np.array(s, dtype=np.float64))
    sigma3, s_mid, sigma1 = (float(w) for w in values)
    if _is_isotropic(s_mid, sigma1, sigma3, tol):
        return sigma1, sigma3, None
    return sigma1, sigma3, _orient_axis(vectors[:, 0].tolist())


# --------------------------------------------------------------------------- eqs. (5)-(7)


def _high_stress_eq5(sigma3: list[float]) -> tuple[list[bool], float]:
    """Strong network, eq. (5): |sigma3_j| > (1/N) sum_i |sigma3_i| (strict).

    The mean, over all N particles, is ``math.fsum`` divided by N.
    """
    mean = math.fsum(abs(s) for s in sigma3) / len(sigma3)
    return [abs(s) > mean for s in sigma3], mean


def _high_stress_bands_eq5(sigma3: list[float], y: list[float], bands: int) -> list[bool]:
    """Eq. (5) per horizontal band: |sigma3_j| > mean |sigma3| over the band of j (strict).

    The band of a particle at height y (m) is
    ``floor((y - min y) / (max y - min y) * bands)``, the highest particle in
    the last band (band 0 for all when the heights are equal); each band's
    mean is ``math.fsum`` over its members divided by their number.
    """
    low, high = min(y), max(y)
    band = []
    for height in y:
        k = 0 if high == low else min(bands - 1, math.floor((height - low) / (high - low) * bands))
        band.append(k)
    total: dict[int, list[float]] = {}
    for k, s in zip(band, sigma3):
        total.setdefault(k, []).append(abs(s))
    mean = {k: math.fsum(values) / len(values) for k, values in total.items()}
    return [abs(s) > mean[k] for k, s in zip(band, sigma3)]


def _step3_section_v(
    snapshot: Snapshot, axes: list[Vector | None], high: list[bool], cos_alpha: float, step3: str
) -> list[bool]:
    """Section V step 3 before the walk: the highly stressed particles that may still link.

    A candidate (highly stressed, defined axis) with fewer than two
    candidate neighbours through particle-particle contacts is dropped:
    once (``"literal"``), pass after pass until none drops
    (``"fixed-point"``), or, for ``"linked"``, counting only the neighbours
    linked to it by eqs. (6)-(7), in one pass. ``"walk"`` drops nothing.
    """
    kept = [h and a is not None for h, a in zip(high, axes)]
    if step3 == "walk":
        return kept
    if step3 == "linked":
        neighbours, _ = _links_eq6_7(snapshot, axes, kept, cos_alpha)
        return [k and len(neighbours[i]) >= 2 for i, k in enumerate(kept)]
    while True:
        contacts: list[set[int]] = [set() for _ in kept]
        for i, j in snapshot.pairs.tolist():
            if kept[i] and kept[j]:
                contacts[i].add(j)
                contacts[j].add(i)
        dropped = [i for i, k in enumerate(kept) if k and len(contacts[i]) < 2]
        for i in dropped:
            kept[i] = False
        if step3 == "literal" or not dropped:
            return kept


def _axis_cosine_eq6_7(branch: Vector, axis: Vector) -> float | None:
    """|cos| of the angle between a branch vector and an axis, eqs. (6)-(7).

    ``min(1, |l . v| / |l|)`` (v is a unit vector), None when |l| = 0.
    """
    length = _norm(branch)
    if length == 0.0:
        return None
    return min(1.0, abs(_dot(branch, axis)) / length)


def _cos_alpha(alpha: float) -> float:
    """cos(alpha) for the search cone, alpha in degrees in [0, 90]."""
    if not (0.0 <= alpha <= 90.0):
        raise ValueError(f"alpha must be in [0, 90] degrees, got {alpha!r}")
    return 0.0 if alpha == 90 else math.cos(math.radians(alpha))


def _links_eq6_7(
    snapshot: Snapshot, axes: list[Vector | None], high: list[bool], cos_alpha: float
) -> tuple[list[set[int]], int]:
    """Pair contacts passing the forward check (6) and the back check (7).

    A contact (i, j) links when both particles are high-stress with a
    defined axis and the branch vector lies strictly inside the cone of
    half-angle alpha about each axis. Returns the linked neighbours of every
    particle and the number of linked contacts; wall contacts never link.
    """
    x = snapshot.positions.tolist()
    neighbours: list[set[int]] = [set() for _ in range(snapshot.n_particles)]
    n_links = 0
    for i, j in snapshot.pairs.tolist():
        if not (high[i] and high[j] and axes[i] is not None and axes[j] is not None):
            continue
        branch = _minimum_image(_difference(x[j], x[i]), snapshot)
        cos_i = _axis_cosine_eq6_7(branch, axes[i])                 # eq. (6)
        cos_j = _axis_cosine_eq6_7(branch, axes[j])                 # eq. (7)
        if cos_i is not None and cos_i > cos_alpha and cos_j > cos_alpha:
            neighbours[i].add(j)
            neighbours[j].add(i)
            n_links += 1
    return neighbours, n_links


# --------------------------------------------------------------------------- Section V


def _sign(value: float) -> int:
    """-1, 0 or +1."""
    return (value > 0) - (value < 0)


def _walk_section_v(
    snapshot: Snapshot, x: list[Vector], ids: list[int], start: int, side: int, axes: list[Vector | None],
    neighbours: list[set[int]], used: set[int], in_walk: set[int],
) -> list[int]:
    """One direction of the walk of Section V step 4(b)-(e), from `start`.

    At the start the next particle D lies on side `side` of v_A
    (sign(l_AD . v_A) == side); further on, at P reached from Q, D lies on
    the side of v_P opposite to Q. D must be linked to P, unused, and not yet
    in the walk; the one best aligned with v_P wins, ties to the smallest id.
    `in_walk` is updated in place. `x` and `ids` are the particle centres
    and ids as lists. Returns the particles after `start`.
    """
    path: list[int] = []
    previous, current = None, start
    while True:
        axis = axes[current]
        if previous is None:
            wanted = side
        else:
            wanted = -_sign(_dot(_minimum_image(_difference(x[previous], x[current]), snapshot), axis))
        best, best_cos = None, -1.0
        for d in neighbours[current]:
            if d in used or d in in_walk:
                continue
            branch = _minimum_image(_difference(x[d], x[current]), snapshot)
            if _sign(_dot(branch, axis)) != wanted:
                continue
            cos = _axis_cosine_eq6_7(branch, axis)
            if best is None or cos > best_cos or (cos == best_cos and ids[d] < ids[best]):
                best, best_cos = d, cos
        if best is None:
            return path
        path.append(best)
        in_walk.add(best)
        previous, current = current, best


def _chains_section_v(
    snapshot: Snapshot, sigma3: list[float], axes: list[Vector | None],
    high: list[bool], neighbours: list[set[int]], start_rule: str = "stress", seed: int = 0,
) -> list[list[int]]:
    """Force chains of Section V step 4, as lists of particle indices.

    Starts are the high-stress particles with a defined axis, by |sigma3|
    descending then id ascending (``start_rule="stress"``), skipping those
    already in a chain. With ``"id"``, the linked ones among them by id
    ascending; with ``"random"``, that id-ascending list permuted by
    ``numpy.random.default_rng(seed).permutation`` (the one shared piece:
    the same pseudo-random numbers). A walk backward + start + forward of
    three or more particles is accepted and its particles are used up;
    shorter walks are discarded.
    """
    ids = snapshot.ids.tolist()
    x = snapshot.positions.tolist()
    starts = [i for i in range(len(ids)) if high[i] and axes[i] is not None]
    if start_rule == "stress":
        starts.sort(key=lambda i: (-abs(sigma3[i]), ids[i]))
    else:
        starts = sorted((i for i in starts if neighbours[i]), key=lambda i: ids[i])
        if start_rule == "random":
            permutation = np.random.default_rng(seed).permutation(len(starts)).tolist()
            starts = [starts[k] for k in permutation]
    used: set[int] = set()
    chains: list[list[int]] = []
    for start in starts:
        if start in used:
            continue
        in_walk = {start}
        forward = _walk_section_v(snapshot, x, ids, start, +1, axes, neighbours, used, in_walk)
        backward = _walk_section_v(snapshot, x, ids, start, -1, axes, neighbours, used, in_walk)
        walk = backward[::-1] + [start] + forward
        if len(walk) >= 3:
            chains.append(walk)
            used.update(walk)
    return chains


# --------------------------------------------------------------------------- statistics


def _exponential_fit(lengths: list[int]) -> tuple[float | None, float | None]:
    """Decay length of P(L = k) = (1 - q) q^(k - 3), k >= 3, by maximum likelihood.

    q = m / (1 + m) with m = mean(L) - 3; lambda = -1 / ln q (particles),
    SE(q) = sqrt(q (1 - q)^2 / n) from the Fisher information and
    SE(lambda) = SE(q) / (q (ln q)^2) by the delta method.
    Returns (None, None) without chains and (0.0, None) when m = 0.
    """
    n = len(lengths)
    if n == 0:
        return None, None
    m = sum(lengths) / n - 3
    if m == 0:
        return 0.0, None
    q = m / (1 + m)
    log_q = math.log(q)
    se_q = math.sqrt(q * (1 - q) ** 2 / n)
    return -1.0 / log_q, se_q / (q * log_q ** 2)


def _chain_stats(
    snapshot: Snapshot, chains: list[list[int]], high: list[bool],
    axes: list[Vector | None], n_links: int, mean_abs_sigma3: float,
) -> dict:
    """JSON-serialisable summary of the strong network and the chains."""
    n = snapshot.n_particles
    lengths = [len(c) for c in chains]
    n_high = sum(high)
    n_in = sum(lengths)
    histogram: dict[str, int] = {}
    for length in sorted(set(lengths)):
        histogram[str(length)] = lengths.count(length)
    decay, decay_se = _exponential_fit(lengths)
    return {
        "n_particles": n,
        "n_contacts": int(snapshot.pairs.shape[0]),
        "n_wall_contacts": int(snapshot.wall_particles.shape[0]),
        "n_high_stress": n_high,
        "n_undefined_direction": sum(a is None for a in axes),
        "n_links": n_links,
        "n_in_chains": n_in,
        "n_chains": len(chains),
        "mean_length": n_in / len(chains) if chains else None,
        "max_length": max(lengths, default=0),
        "length_histogram": histogram,
        "fraction_high_stress": n_high / n,
        "fraction_in_chains": n_in / n,
        "chain_fraction_of_high_stress": n_in / n_high if n_high else None,
        "mean_abs_sigma3": mean_abs_sigma3,
        "decay_length": decay,
        "decay_length_stderr": decay_se,
    }


def _strong_network_structure(snapshot: Snapshot, high: list[bool], chains: list[list[int]]) -> dict:
    """Components of the strong network, by a union-find in plain loops.

    Nodes: the highly stressed particles (eq. 5); edges: the particle-particle
    contacts with both ends highly stressed (walls never join). Returns
    ``clusters``, ``largest``, ``largest_fraction`` (largest / highly
    stressed, None without any) and ``outside_chains``: how many highly
    stressed particles in no chain have a component of 1 (``isolated``), 2
    (``pairs``) or 3 or more (``larger``) particles.
    """
    parent = list(range(snapshot.n_particles))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in snapshot.pairs.tolist():
        if high[i] and high[j]:
            a, b = root(i), root(j)
            if a != b:
                parent[max(a, b)] = min(a, b)
    size: dict[int, int] = {}
    for i in range(snapshot.n_particles):
        if high[i]:
            size[root(i)] = size.get(root(i), 0) + 1
    in_chain = {i for chain in chains for i in chain}
    outside = {"isolated": 0, "pairs": 0, "larger": 0}
    for i in range(snapshot.n_particles):
        if high[i] and i not in in_chain:
            k = size[root(i)]
            outside["isolated" if k == 1 else "pairs" if k == 2 else "larger"] += 1
    n_high = sum(high)
    largest = max(size.values(), default=0)
    return {
        "clusters": len(size),
        "largest": largest,
        "largest_fraction": largest / n_high if n_high else None,
        "outside_chains": outside,
    }


# --------------------------------------------------------------------------- public


def reference_force_chains(
    snapshot: Snapshot,
    alpha: float = 45.0,
    volume: str | np.ndarray = "auto",
    thickness: float | None = None,
    isotropic_tol: float = 1e-10,
    step3: str = "walk",
    start: str = "stress",
    start_seed: int = 0,
    strong_bands: int = 1,
) -> ReferenceResult:
    """Find force chains by the algorithm of Peters et al. (2005), slowly and plainly.

    Parameters
    ----------
    snapshot : Snapshot
        Particles, pair contacts and wall contacts in SI units (assumed valid,
        see `Snapshot.validate`), 2D or 3D.
    alpha : float, degrees
        Half-angle of the search cone of eqs. (6)-(7), in [0, 90].
    volume : {"auto", "disk", "sphere"} or (N,) array
        Particle volume V of eq. (1); see `_particle_volumes`.
    thickness : float or None, m
        Disk thickness for ``volume="disk"``; None: ``snapshot.thickness``, or 1 where that is None.
    isotropic_tol : float
        Relative gap below which sigma3 has no defined direction.
    step3 : {"walk", "literal", "fixed-point", "linked"}
        Section V step 3 before the walk (`_step3_section_v`); "walk": not applied.
    start : {"stress", "id", "random"}
        Order of the start particles (`_chains_section_v`).
    start_seed : int
        Seed of ``start="random"``.
    strong_bands : int
        Eq. (5) per horizontal band of y (`_high_stress_bands_eq5`); 1: the global mean.

    Returns
    -------
    ReferenceResult

    Raises
    ------
    ValueError
        For alpha outside [0, 90], an unknown volume, bad volumes or thickness,
        no particles, or a pair contact with coincident centres and no contact point.
    """
    cos_alpha = _cos_alpha(alpha)
    if step3 not in ("walk", "literal", "fixed-point", "linked"):
        raise ValueError(f"unknown step3 reading {step3!r}")
    if start not in ("stress", "id", "random"):
        raise ValueError(f"unknown start order {start!r}")
    if not (isinstance(start_seed, int) and start_seed >= 0):
        raise ValueError(f"start_seed must be an integer >= 0, got {start_seed!r}")
    if not (isinstance(strong_bands, int) and not isinstance(strong_bands, bool) and strong_bands >= 1):
        raise ValueError(f"strong_bands must be an integer >= 1, got {strong_bands!r}")
    n, d = snapshot.n_particles, snapshot.dimension
    if n == 0:
        raise ValueError("no particles")
    if thickness is None:
        thickness = 1.0 if snapshot.thickness is None else snapshot.thickness
    stress = _particle_stress_eq1(snapshot, _particle_volumes(snapshot, volume, thickness))
    principal = _principal_2d_eq2_4 if d == 2 else _principal_3d
    sigma1, sigma3, axes = [], [], []
    for s in stress:
        s1, s3, axis = principal(s, isotropic_tol)
        sigma1.append(s1)
        sigma3.append(s3)
        axes.append(axis)
    high, mean_abs_sigma3 = _high_stress_eq5(sigma3)
    if strong_bands > 1:
        high = _high_stress_bands_eq5(sigma3, [p[1] for p in snapshot.positions.tolist()], strong_bands)
    linking = _step3_section_v(snapshot, axes, high, cos_alpha, step3)
    neighbours, n_links = _links_eq6_7(snapshot, axes, linking, cos_alpha)
    chains = _chains_section_v(snapshot, sigma3, axes, linking, neighbours, start, start_seed)

    ids = snapshot.ids.tolist()
    chain_id = np.full(n, -1, dtype=np.int64)
    for index, chain in enumerate(chains):
        chain_id[chain] = index
    stats = _chain_stats(snapshot, chains, high, axes, n_links, mean_abs_sigma3)
    stats["strong_network"] = _strong_network_structure(snapshot, high, chains)
    if step3 != "walk":
        stats["n_step3_dropped"] = sum(h and a is not None and not k for h, a, k in zip(high, axes, linking))
    nan_row = [math.nan] * d
    return ReferenceResult(
        sigma=np.array(stress, dtype=np.float64).reshape(n, d, d),
        sigma1=np.array(sigma1, dtype=np.float64),
        sigma3=np.array(sigma3, dtype=np.float64),
        direction=np.array([a if a is not None else nan_row for a in axes], dtype=np.float64),
        direction_defined=np.array([a is not None for a in axes], dtype=bool),
        high_stress=np.array(high, dtype=bool),
        chain_id=chain_id,
        chains=[[ids[i] for i in chain] for chain in chains],
        stats=stats,
    )
