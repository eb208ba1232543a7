"""The fast path's loops as numba JIT functions: the fallback of `analysis.lib.kernels`.

`analysis.lib.kernels` uses the C build of these loops (``_kernels*.c``, equal
bit for bit) whenever it is built, and these only where it is not, or with
``FORCECHAINS_KERNELS=numba``; see its docstring. A change here must be made
in ``_kernels*.c`` too (``python -m devtools.kernels_check`` compares them).

The first call compiles (10-30 s) and caches the result in the first
writable one of NUMBA_CACHE_DIR, ``__pycache__`` beside this file and
~/.cache/numba (numba ignores a cache folder it cannot write to, even a
complete one); where none is writable (a read-only install and home), it
compiles in every new process instead of failing at import.
"""

from __future__ import annotations

import math

import numba
import numpy as np


def _njit(**options):
    """`numba.njit` with the on-disk cache where a writable cache folder exists, without it otherwise."""

    def decorate(function):
        try:
            return numba.njit(cache=True, **options)(function)
        except RuntimeError:  # "cannot cache function ...: no locator available": nowhere to write
            return numba.njit(**options)(function)

    return decorate


@_njit(inline="always")
def _wrap(value, length):
    """Minimum image of one component on an axis of period `length` (0: not periodic)."""
    if length > 0.0:
        return value - length * np.rint(value / length)
    return value


@_njit()
def stress_sum(positions, radii, volumes, pairs, forces, points, has_points, wall_particles, wall_forces, wall_points,
               lengths):
    """Eq. (1): sym(sum_c f^c (outer) r^c) / V per particle, (N, d, d)."""
    n, d = positions.shape
    total = np.zeros((n, d * d))  # row-major [a * d + b], flat for speed
    arm_i = np.empty(d)
    arm_j = np.empty(d)
    for c in range(pairs.shape[0]):
        i, j = pairs[c, 0], pairs[c, 1]
        if has_points and not math.isnan(points[c, 0]):  # a NaN row: this point not given
            for a in range(d):
                arm_i[a] = _wrap(points[c, a] - positions[i, a], lengths[a])
                arm_j[a] = _wrap(points[c, a] - positions[j, a], lengths[a])
        else:
            dist2 = 0.0
            for a in range(d):
                arm_i[a] = _wrap(positions[j, a] - positions[i, a], lengths[a])
                dist2 += arm_i[a] * arm_i[a]
            dist = math.sqrt(dist2)
            half_overlap = 0.5 * (radii[i] + radii[j] - dist)
            scale_i = (radii[i] - half_overlap) / dist
            scale_j = -(radii[j] - half_overlap) / dist
            for a in range(d):
                arm_j[a] = arm_i[a] * scale_j
                arm_i[a] = arm_i[a] * scale_i
        for a in range(d):
            force = forces[c, a]
            for b in range(d):
                total[i, a * d + b] += force * arm_i[b]
                total[j, a * d + b] -= force * arm_j[b]
    for k in range(wall_particles.shape[0]):
        p = wall_particles[k]
        for b in range(d):
            arm_i[b] = _wrap(wall_points[k, b] - positions[p, b], lengths[b])
        for a in range(d):
            force = wall_forces[k, a]
            for b in range(d):
                total[p, a * d + b] += force * arm_i[b]
    sigma = total.reshape((n, d, d))
    for p in range(n):
        for a in range(d):
            sigma[p, a, a] /= volumes[p]
            for b in range(a + 1, d):
                symmetric = 0.5 * (sigma[p, a, b] + sigma[p, b, a]) / volumes[p]
                sigma[p, a, b] = symmetric
                sigma[p, b, a] = symmetric
    return sigma


@_njit(inline="always")
def _hypot(x, y):
    """sqrt(x^2 + y^2) without under- or overflow; faster than libm's hypot."""
    scale = max(abs(x), abs(y))
    if scale == 0.0:
        return 0.0
    x, y = x / scale, y / scale
    return scale * math.sqrt(x * x + y * y)


@_njit()
def principal_2d(sigma, isotropic_tol, axis_zero_tol):
    """Eqs. (2)-(4) per particle: sigma1, sigma3, unit v3 (sign rule applied, NaN if undefined), defined."""
    n = sigma.shape[0]
    sigma1 = np.empty(n)
    sigma3 = np.empty(n)
    direction = np.empty((n, 2))
    defined = np.empty(n, dtype=np.bool_)
    for p in range(n):
        s11, s33, s13 = sigma[p, 0, 0], sigma[p, 1, 1], sigma[p, 0, 1]
        mean = 0.5 * (s11 + s33)
        radius = _hypot(0.5 * (s11 - s33), s13)
        sigma1[p] = mean + radius
        sigma3[p] = mean - radius
        defined[p] = (sigma1[p] - sigma3[p]) > isotropic_tol * max(abs(sigma1[p]), abs(sigma3[p]))
        if not defined[p]:
            direction[p, 0] = np.nan
            direction[p, 1] = np.nan
            continue
        # Eigenvector of sigma3 (the direction of eq. 4 turned by 90 degrees), in the
        # form without cancellation: (s13, sigma3 - s11) or (sigma3 - s33, s13).
        half = 0.5 * (s11 - s33)
        if half >= 0.0:
            vx, vy = s13, -(half + radius)
        else:
            vx, vy = half - radius, s13
        norm = _hypot(vx, vy)  # >= radius > 0 here
        vx, vy = vx / norm, vy / norm
        if vx < -axis_zero_tol or (abs(vx) <= axis_zero_tol and vy < 0.0):
            vx, vy = -vx, -vy
        direction[p, 0] = vx + 0.0
        direction[p, 1] = vy + 0.0
    return sigma1, sigma3, direction, defined


@_njit()
def exact_sum(values):
    """Correctly rounded sum of float64 values (Shewchuk's algorithm, as `math.fsum`)."""
    partials = np.empty(2112)  # >= 2098 + 1: non-overlapping partials, one per binary exponent at most
    count = 0
    for x in values:
        i = 0
        for k in range(count):
            y = partials[k]
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo != 0.0:
                partials[i] = lo
                i += 1
            x = hi
        partials[i] = x
        count = i + 1
    # Round the expansion to the nearest double, half to even, as CPython's fsum.
    if count == 0:
        return 0.0
    count -= 1
    hi = partials[count]
    lo = 0.0
    while count > 0:
        x = hi
        count -= 1
        y = partials[count]
        hi = x + y
        yr = hi - x
        lo = y - yr
        if lo != 0.0:
            break
    if count > 0 and ((lo < 0.0 and partials[count - 1] < 0.0) or (lo > 0.0 and partials[count - 1] > 0.0)):
        y = lo * 2.0
        x = hi + y
        yr = x - hi
        if y == yr:
            hi = x
    return hi


@_njit()
def link_contacts(positions, pairs, direction, candidate, cos_alpha, lengths):
    """Eqs. (6)-(7) over all contacts, as CSR by source particle (each link both ways).

    Returns start (N+1,), target, cosine |cos(l_PD, v_P)|, side sign(l_PD . v_P),
    back_side sign(l_DP . v_D), and the number of links.
    """
    n, d = positions.shape
    m = pairs.shape[0]
    linked = np.zeros(m, dtype=np.bool_)
    cos_a = np.empty(m)
    cos_b = np.empty(m)
    side_a = np.empty(m, dtype=np.int8)
    side_b = np.empty(m, dtype=np.int8)
    degree = np.zeros(n + 1, dtype=np.int64)
    branch = np.empty(d)
    for c in range(m):
        a, b = pairs[c, 0], pairs[c, 1]
        if not (candidate[a] and candidate[b]):
            continue
        length2 = 0.0
        dot_a = 0.0
        dot_b = 0.0
        for k in range(d):
            branch[k] = _wrap(positions[b, k] - positions[a, k], lengths[k])
            length2 += branch[k] * branch[k]
            dot_a += branch[k] * direction[a, k]
            dot_b += branch[k] * direction[b, k]
        length = math.sqrt(length2)
        ca = min(abs(dot_a) / length, 1.0)
        cb = min(abs(dot_b) / length, 1.0)
        if ca > cos_alpha and cb > cos_alpha:
            linked[c] = True
            cos_a[c], cos_b[c] = ca, cb
            side_a[c] = 1 if dot_a > 0.0 else -1
            side_b[c] = -1 if dot_b > 0.0 else 1  # l_BA . v_B = -(l_AB . v_B)
            degree[a + 1] += 1
            degree[b + 1] += 1
    start = np.cumsum(degree)
    fill = start[:-1].copy()
    total = start[n]
    target = np.empty(total, dtype=np.int64)
    cosine = np.empty(total)
    side = np.empty(total, dtype=np.int8)
    back_side = np.empty(total, dtype=np.int8)
    for c in range(m):
        if not linked[c]:
            continue
        a, b = pairs[c, 0], pairs[c, 1]
        k = fill[a]
        target[k], cosine[k], side[k], back_side[k] = b, cos_a[c], side_a[c], side_b[c]
        fill[a] += 1
        k = fill[b]
        target[k], cosine[k], side[k], back_side[k] = a, cos_b[c], side_b[c], side_a[c]
        fill[b] += 1
    return start, target, cosine, side, back_side, total // 2


@_njit(inline="always")
def _before(k, j, side, cosine, key):
    """Link k sorts before link j: backward side first, then larger |cos|, then smaller id."""
    if side[k] != side[j]:
        return side[k] < side[j]
    if cosine[k] != cosine[j]:
        return cosine[k] > cosine[j]
    return key[k] < key[j]


@_njit()
def sort_links(start, target, cosine, side, back_side, ids):
    """Sort each particle's links best-first per side; return the sorted arrays and `middle`.

    Within the links of P: side -1 first, then side +1, each by |cos|
    descending, ties by target id ascending, so that the first available
    link of a side is the walk's choice (Section V, branch rule).
    ``middle[P]`` is the first link of P on side +1.
    """
    n = start.shape[0] - 1
    key = ids[target]
    order = np.arange(target.shape[0])
    middle = np.empty(n, dtype=np.int64)
    for p in range(n):
        lo, hi = start[p], start[p + 1]
        if hi - lo <= 32:
            for a in range(lo + 1, hi):  # insertion sort: degrees are small
                k = order[a]
                b = a - 1
                while b >= lo and _before(k, order[b], side, cosine, key):
                    order[b + 1] = order[b]
                    b -= 1
                order[b + 1] = k
        else:  # a hub: three stable sorts, last key first
            segment = order[lo:hi]
            segment = segment[np.argsort(key[segment], kind="mergesort")]
            segment = segment[np.argsort(-cosine[segment], kind="mergesort")]
            order[lo:hi] = segment[np.argsort(side[segment], kind="mergesort")]
        middle[p] = hi
        for a in range(lo, hi):
            if side[order[a]] > 0:
                middle[p] = a
                break
    return target[order], cosine[order], side[order], back_side[order], middle


@_njit()
def extend_walk(p, side, start, middle, target, back_side, chain_id, stamp, walk, free, buffer, length):
    """Append to `buffer` the particles walked from p, leaving p towards `side`.

    The links of each side are sorted best-first (`sort_links`), so the
    first one whose particle is neither in a chain nor in this walk is the
    choice. ``free[0 or 1, P]`` skips, for good, the leading links of P
    whose particles are in accepted chains, so that a hub with many links
    is not rescanned by every walk that reaches it.
    """
    while True:
        s = 0 if side < 0 else 1
        hi = middle[p] if side < 0 else start[p + 1]
        k = free[s, p]
        while k < hi and chain_id[target[k]] >= 0:
            k += 1
        free[s, p] = k
        best = -1
        while k < hi:
            q = target[k]
            if chain_id[q] < 0 and stamp[q] != walk:
                best = k
                break
            k += 1
        if best < 0:
            return length
        q = target[best]
        stamp[q] = walk
        buffer[length] = q
        length += 1
        p = q
        side = -back_side[best]


@_njit()
def walk_kernel(start, middle, target, back_side, order, min_length):
    """Section V step 4 for every start in `order`: chain_id, members, offsets, number of chains.

    The links must be sorted by `sort_links`.
    """
    n = start.shape[0] - 1
    chain_id = np.full(n, -1, dtype=np.int64)
    stamp = np.full(n, -1, dtype=np.int64)
    forward = np.empty(n, dtype=np.int64)
    backward = np.empty(n, dtype=np.int64)
    members = np.empty(n, dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    free = np.empty((2, n), dtype=np.int64)
    free[0] = start[:-1]
    free[1] = middle
    n_chains = 0
    n_members = 0
    for walk in range(order.shape[0]):
        a = order[walk]
        if chain_id[a] >= 0 or start[a] == start[a + 1]:
            continue
        stamp[a] = walk
        n_forward = extend_walk(a, 1, start, middle, target, back_side, chain_id, stamp, walk, free, forward, 0)
        n_backward = extend_walk(a, -1, start, middle, target, back_side, chain_id, stamp, walk, free, backward, 0)
        if n_forward + n_backward + 1 < min_length:
            continue
        for k in range(n_backward - 1, -1, -1):
            members[n_members] = backward[k]
            n_members += 1
        members[n_members] = a
        n_members += 1
        for k in range(n_forward):
            members[n_members] = forward[k]
            n_members += 1
        for k in range(offsets[n_chains], n_members):
            chain_id[members[k]] = n_chains
        n_chains += 1
        offsets[n_chains] = n_members
    return chain_id, members[:n_members].copy(), offsets, n_chains


@_njit(inline="always")
def _find_root(parent, p):
    """The root of p, halving the path on the way."""
    while parent[p] != p:
        parent[p] = parent[parent[p]]
        p = parent[p]
    return p


@_njit()
def components(pairs, strong):
    """Connected components of the strong particles joined by their contacts (union-find, the smaller root stays).

    Returns component (N,) int64 (-1: not strong; else numbered in the order of each's lowest particle index)
    and the number of components.
    """
    n = strong.shape[0]
    parent = np.arange(n)
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        if not strong[a] or not strong[b]:
            continue
        ra, rb = _find_root(parent, a), _find_root(parent, b)
        if ra < rb:
            parent[rb] = ra
        elif rb < ra:
            parent[ra] = rb
    label = np.full(n, -1, dtype=np.int64)
    component = np.empty(n, dtype=np.int64)
    count = 0
    for i in range(n):
        if not strong[i]:
            component[i] = -1
            continue
        root = _find_root(parent, i)
        if label[root] < 0:
            label[root] = count
            count += 1
        component[i] = label[root]
    return component, count
