"""A closed box as an ASCII STL file: the punch mesh of the LIGGGHTS route."""

from __future__ import annotations

from pathlib import Path

import numpy as np

# Corners of each face (indices into the 8 corners, bit 0 = x, 1 = y, 2 = z), counter-clockwise seen from outside.
_FACES = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5))


def box_triangles(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The 12 triangles of the box [lower, upper], outward-oriented.

    Returns
    -------
    (12, 3, 3) float64, m
        Triangle, vertex, coordinate.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    corners = np.array([[(upper if k >> axis & 1 else lower)[axis] for axis in range(3)] for k in range(8)])
    return np.array([corners[[a, b, c]] for a, b, c, d in _FACES for a, b, c in ((a, b, c), (a, c, d))])


def write_box_stl(path: Path, lower: np.ndarray, upper: np.ndarray, name: str = "box") -> None:
    """Write the closed box [lower, upper] (three coordinates each, m) as ASCII STL."""
    lines = [f"solid {name}"]
    for triangle in box_triangles(lower, upper):
        normal = np.cross(triangle[1] - triangle[0], triangle[2] - triangle[0])
        normal /= np.linalg.norm(normal)
        lines += [f"  facet normal {normal[0]:.1f} {normal[1]:.1f} {normal[2]:.1f}", "    outer loop"]
        lines += [f"      vertex {x!r} {y!r} {z!r}" for x, y, z in triangle.tolist()]
        lines += ["    endloop", "  endfacet"]
    lines.append(f"endsolid {name}")
    path.write_text("\n".join(lines) + "\n")
