"""Compiled loops of the fast path: one pass over contacts or particles each.

Every kernel here has a NumPy-level caller in `stress` or `chains` that
documents its equation, units and conventions; the kernels take plain arrays.
Periodic axes are given as ``lengths`` (d,) with 0 for a non-periodic axis.

Two builds of the same loops exist, equal bit for bit:

* ``analysis.lib._kernels`` (``_kernels*.c``), a C extension compiled once at
  install (``pip install``, ``make setup``; see ``setup.py``): nothing is
  compiled at run time, importing it takes about a millisecond (numba is
  not imported), and it needs no writable folder, so a read-only shared
  install runs at full speed from its first call. Used whenever it is built.
* ``analysis.lib._kernels_numba``, the numba originals: used only where the C
  module is missing (a source tree that was never built, a failed build),
  with a warning, or on request (``FORCECHAINS_KERNELS=numba``). Their first
  call in a fresh cache compiles for 10-30 s; `analysis.lib.selftest.warm_up` fills the cache.

``FORCECHAINS_KERNELS`` = ``auto`` (default: C, else numba), ``c`` (C or an
ImportError) or ``numba``. `BACKEND` names the build in use,
`analysis.lib.selftest.describe` says it (``make setup`` prints it). ``python -m devtools.kernels_check``
compares the two builds bit for bit on packings.
"""

from __future__ import annotations

import importlib
import os
import warnings

import numpy as np

__all__ = ["BACKEND", "components", "exact_sum", "link_contacts", "principal_2d", "sort_links", "stress_sum",
           "walk_kernel"]


def _load_c():
    """The C module, or None with the reason."""
    try:
        return importlib.import_module(f"{__package__}._kernels"), None
    except ImportError as error:
        return None, error


def _choose():
    choice = os.environ.get("FORCECHAINS_KERNELS", "auto").strip().lower() or "auto"
    if choice not in ("auto", "c", "numba"):
        raise ValueError(f"FORCECHAINS_KERNELS must be 'auto', 'c' or 'numba', got {choice!r}")
    compiled, error = _load_c()
    if choice != "numba":
        if compiled is not None:
            return "c", compiled, compiled
        if choice == "c":
            raise error
        warnings.warn(
            f"forcechains: the compiled kernels (analysis/lib/_kernels*.c) are not built ({error}); falling back to "
            "numba, whose first call compiles for 10-30 s. Build them with `pip install -e .` (or `make setup`), "
            "or in place with `python setup.py build_ext --inplace`.",
            RuntimeWarning,
            stacklevel=3,
        )
    return "numba", importlib.import_module(f"{__package__}._kernels_numba"), compiled


BACKEND, _module, _C = _choose()
"""The build in use ("c" or "numba"), its module, and the C module (None if not built)."""
BUILD_FILE = getattr(_module, "__file__", "?")
"""Where the build in use was loaded from."""


def _f8(array) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=np.float64)


def _i8(array) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=np.int64)


def _c_stress_sum(positions, radii, volumes, pairs, forces, points, has_points, wall_particles, wall_forces,
                  wall_points, lengths):
    """Eq. (1): sym(sum_c f^c (outer) r^c) / V per particle, (N, d, d)."""
    positions = _f8(positions)
    n, d = positions.shape
    pairs, wall_particles = _i8(pairs), _i8(wall_particles)
    total = np.zeros((n, d, d))
    _C.stress_sum(positions, _f8(radii), _f8(volumes), pairs, _f8(forces), _f8(points), bool(has_points),
                       wall_particles, _f8(wall_forces), _f8(wall_points), _f8(lengths), n, d, pairs.shape[0],
                       wall_particles.shape[0], total)
    return total


def _c_principal_2d(sigma, isotropic_tol, axis_zero_tol):
    """Eqs. (2)-(4) per particle: sigma1, sigma3, unit v3 (sign rule applied, NaN if undefined), defined."""
    sigma = _f8(sigma)
    if sigma.ndim != 3 or sigma.shape[1:] != (2, 2):
        raise ValueError(f"principal_2d needs (N, 2, 2) tensors, got shape {sigma.shape}")
    n = sigma.shape[0]
    sigma1, sigma3 = np.empty(n), np.empty(n)
    direction = np.empty((n, 2))
    defined = np.empty(n, dtype=np.bool_)
    _C.principal_2d(sigma, n, float(isotropic_tol), float(axis_zero_tol), sigma1, sigma3, direction, defined)
    return sigma1, sigma3, direction, defined


def _c_exact_sum(values):
    """Correctly rounded sum of float64 values (Shewchuk's algorithm, as `math.fsum`)."""
    values = _f8(values)
    if values.ndim != 1:
        raise ValueError(f"exact_sum needs a 1-D array, got shape {values.shape}")
    return _C.exact_sum(values, values.shape[0])


def _c_link_contacts(positions, pairs, direction, candidate, cos_alpha, lengths):
    """Eqs. (6)-(7) over all contacts, as CSR by source particle (each link both ways).

    Returns start (N+1,), target, cosine |cos(l_PD, v_P)|, side sign(l_PD . v_P),
    back_side sign(l_DP . v_D), and the number of links.
    """
    positions, pairs = _f8(positions), _i8(pairs)
    n, d = positions.shape
    m = pairs.shape[0]
    linked = np.empty(m, dtype=np.bool_)
    cos_a, cos_b = np.empty(m), np.empty(m)
    side_a, side_b = np.empty(m, dtype=np.int8), np.empty(m, dtype=np.int8)
    degree = np.zeros(n + 1, dtype=np.int64)
    _C.link_mark(positions, pairs, _f8(direction), np.ascontiguousarray(candidate, dtype=np.bool_),
                      float(cos_alpha), _f8(lengths), n, d, m, linked, cos_a, cos_b, side_a, side_b, degree)
    start = np.cumsum(degree)
    total = int(start[n])
    target = np.empty(total, dtype=np.int64)
    cosine = np.empty(total)
    side, back_side = np.empty(total, dtype=np.int8), np.empty(total, dtype=np.int8)
    _C.link_fill(pairs, linked, cos_a, cos_b, side_a, side_b, start, n, m, total, target, cosine, side,
                      back_side)
    return start, target, cosine, side, back_side, total // 2


def _c_sort_links(start, target, cosine, side, back_side, ids):
    """Sort each particle's links best-first per side; return the sorted arrays and `middle`.

    Within the links of P: side -1 first, then side +1, each by |cos|
    descending, ties by target id ascending, so that the first available
    link of a side is the walk's choice (Section V, branch rule).
    ``middle[P]`` is the first link of P on side +1.
    """
    start, target = _i8(start), _i8(target)
    n, total = start.shape[0] - 1, target.shape[0]
    out_target = np.empty(total, dtype=np.int64)
    out_cosine = np.empty(total)
    out_side, out_back_side = np.empty(total, dtype=np.int8), np.empty(total, dtype=np.int8)
    middle = np.empty(n, dtype=np.int64)
    _C.sort_links(start, target, _f8(cosine), np.ascontiguousarray(side, dtype=np.int8),
                       np.ascontiguousarray(back_side, dtype=np.int8), _i8(ids), n, total, out_target, out_cosine,
                       out_side, out_back_side, middle)
    return out_target, out_cosine, out_side, out_back_side, middle


def _c_walk_kernel(start, middle, target, back_side, order, min_length):
    """Section V step 4 for every start in `order`: chain_id, members, offsets, number of chains.

    The links must be sorted by `sort_links`.
    """
    start, order = _i8(start), _i8(order)
    n = start.shape[0] - 1
    target = _i8(target)
    chain_id = np.empty(n, dtype=np.int64)
    members = np.empty(n, dtype=np.int64)
    offsets = np.empty(n + 1, dtype=np.int64)
    n_chains, n_members = _C.walk(start, _i8(middle), target, np.ascontiguousarray(back_side, dtype=np.int8),
                                       order, n, order.shape[0], target.shape[0], int(min_length), chain_id,
                                       members, offsets)
    return chain_id, members[:n_members].copy(), offsets, n_chains


def _c_components(pairs, strong):
    """Connected components of the strong particles joined by their contacts: component (N,) int64, count."""
    pairs, strong = _i8(pairs).reshape(-1, 2), np.ascontiguousarray(strong, dtype=np.bool_)
    component = np.empty(strong.shape[0], dtype=np.int64)
    count = _C.components(pairs, strong, strong.shape[0], pairs.shape[0], component)
    return component, count


if BACKEND == "c":
    stress_sum = _c_stress_sum
    principal_2d = _c_principal_2d
    exact_sum = _c_exact_sum
    link_contacts = _c_link_contacts
    sort_links = _c_sort_links
    walk_kernel = _c_walk_kernel
    components = _c_components
else:
    stress_sum = _module.stress_sum
    principal_2d = _module.principal_2d
    exact_sum = _module.exact_sum
    link_contacts = _module.link_contacts
    sort_links = _module.sort_links
    walk_kernel = _module.walk_kernel
    components = _module.components
