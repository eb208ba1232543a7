"""Where a result was made: the versions of the software, the machine (for reports and studies)."""

from __future__ import annotations

import importlib.metadata
import platform

SOFTWARE = ("forcechains", "lammps", "numpy", "scipy", "numba", "matplotlib")
"""The packages whose versions a report names."""


def installed_versions(packages: tuple[str, ...] = SOFTWARE) -> list[str]:
    """``"name version"`` of each installed package of ``packages``, in order; missing ones left out."""
    versions = []
    for package in packages:
        try:
            versions.append(f"{package} {importlib.metadata.version(package)}")
        except importlib.metadata.PackageNotFoundError:
            pass
    return versions


def python_and_machine() -> str:
    """``Python 3.11.7 on x86_64``."""
    return f"Python {platform.python_version()} on {platform.machine()}"
