"""A foreign run folder: another DEM code's run, as CSV snapshots, read like a run folder of ours.

Layout (the CSV interchange of `analysis.io.csvfile`, one pair of files per depth)::

    FOREIGN/
      run.toml                        what the files do not say (RUN_FILE)
      depth-0.0000.particles.csv      id,x,y[,z],radius[,fx,fy[,fz],mass]
      depth-0.0000.contacts.csv       i,j,fx,fy[,fz][,cx,cy[,cz]]: force on i due to j, negative j a wall
      depth-0.0100.particles.csv      ...

``run.toml`` keys (SI units; ``units = "SI"`` is the only unit system):

=================  ========  =======================================================
key                needed    meaning
=================  ========  =======================================================
``thickness``      yes       disk thickness of eq. (1)'s volumes, m (2D)
``bed_height``     no        the bed's height at depth 0, m (default: the top of the
                             depth-0 particles above the lowest particle bottom)
``box``            no        ``[x0, x1, y0, y1(, z0, z1)]``, m (default: the
                             particles' extent at depth 0)
``periodic``       no        periodic axes of ``box``, e.g. ``["x"]``
``punch_width``    no        m, for the window under the punch (default: a fifth
                             of the box width)
``engine``         no        the code that ran it (for the report)
``name``           no        the run's name (for the report)
``units``          no        ``"SI"``
=================  ========  =======================================================

Depths are fractions of the bed height, written with 4 decimals as this
project's snapshot names are. `read_foreign_snapshot` reads one depth;
`foreign_scene` gives the scene-like table the analyses read from a run of
ours (``[particles] thickness``, ``[box] width, bed_height``, ``[punch]
width, depths``), so that ``forcechains analyze``, ``track``, ``report``
and ``compare`` take a foreign folder as they take ours.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.csvfile import read_csv
from ..snapshot import Snapshot

RUN_FILE = "run.toml"
PARTICLES_SUFFIX = ".particles.csv"
CONTACTS_SUFFIX = ".contacts.csv"
NAME = re.compile(r"^depth-(\d+\.\d{4})$")
KEYS = {"thickness", "bed_height", "box", "periodic", "punch_width", "engine", "name", "units"}


def is_foreign(folder: str | Path) -> bool:
    """Whether `folder` is a foreign run folder (it has ``run.toml``)."""
    return (Path(folder) / RUN_FILE).is_file()


def read_manifest(folder: str | Path) -> dict[str, Any]:
    """The checked contents of a foreign folder's ``run.toml``.

    Raises
    ------
    InputError
        For a missing or invalid file, an unknown key, a missing or
        non-positive thickness, units other than SI, a malformed box.
    """
    file = Path(folder) / RUN_FILE
    try:
        manifest = tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise InputError(f"{file}: missing; a foreign run folder needs it (at least thickness = ..., in m)") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{file}: not valid TOML: {error}") from None
    unknown = sorted(set(manifest) - KEYS)
    if unknown:
        raise InputError(f"{file}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(KEYS))})")
    if manifest.get("units", "SI") != "SI":
        raise InputError(f"{file}: units = {manifest['units']!r}: only SI (m, N, kg, s) is read; convert the files")
    for key in ("thickness", "bed_height", "punch_width"):
        value = manifest.get(key)
        if (key == "thickness" or value is not None) and not _positive(value):
            raise InputError(f"{file}: {key} must be a positive number of m, got {value!r}")
    box = manifest.get("box")
    if box is not None and (not isinstance(box, list) or len(box) not in (4, 6) or not all(map(_number, box))
                            or any(hi <= lo for lo, hi in zip(box[::2], box[1::2]))):
        raise InputError(f"{file}: box must be [x0, x1, y0, y1] or [x0, x1, y0, y1, z0, z1] with each upper "
                         f"bound above its lower, got {box!r}")
    periodic = manifest.get("periodic", [])
    if periodic and (box is None or not set(periodic) <= set("xyz"[: len(box) // 2])):
        raise InputError(f"{file}: periodic = {periodic!r} needs a box with those axes")
    return manifest


def _number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)


def _positive(value: object) -> bool:
    return _number(value) and value > 0


def foreign_snapshot_files(folder: str | Path) -> list[Path]:
    """The particle files of a foreign folder, by depth (their names sort by it).

    Raises
    ------
    InputError
        When there are none, or a depth has one of its two files only, or a name is not ``depth-D.<kind>.csv``.
    """
    folder = Path(folder)
    particles = {path.name[: -len(PARTICLES_SUFFIX)]: path for path in folder.glob(f"depth-*{PARTICLES_SUFFIX}")}
    contacts = {path.name[: -len(CONTACTS_SUFFIX)]: path for path in folder.glob(f"depth-*{CONTACTS_SUFFIX}")}
    for stem in sorted(set(particles) ^ set(contacts)):
        have, lack = (particles, CONTACTS_SUFFIX) if stem in particles else (contacts, PARTICLES_SUFFIX)
        raise InputError(f"{have[stem]}: its depth has no {stem}{lack} beside it (every depth needs both files)")
    for stem in sorted(particles):
        if not NAME.match(stem):
            raise InputError(f"{particles[stem]}: name the files depth-D{PARTICLES_SUFFIX}, D the depth as a "
                             "fraction of the bed height with 4 decimals (depth-0.0300 for 3%)")
    if not particles:
        raise InputError(f"{folder}: no depth-*{PARTICLES_SUFFIX} with its {CONTACTS_SUFFIX} (a foreign run folder)")
    return [particles[stem] for stem in sorted(particles)]


def foreign_snapshot_path(folder: str | Path, depth: float) -> Path:
    """The particle file of the snapshot at `depth` in a foreign folder."""
    return Path(folder) / f"depth-{depth:.4f}{PARTICLES_SUFFIX}"


def read_foreign_snapshot(file: Path, manifest: dict[str, Any] | None = None) -> tuple[float, Snapshot]:
    """One depth of a foreign folder: (depth, validated Snapshot with the run's thickness and box).

    Parameters
    ----------
    file : Path
        Its ``depth-D.particles.csv`` (the contacts file beside it).
    manifest : dict, optional
        `read_manifest` of its folder (read when not given).

    Raises
    ------
    InputError
        As `analysis.io.csvfile.read_csv` (an id of the contacts file not
        in the particles file names its line), or for a radius larger than
        half the box (a unit is wrong), naming the file.
    """
    manifest = read_manifest(file.parent) if manifest is None else manifest
    stem = file.name[: -len(PARTICLES_SUFFIX)]
    depth = float(NAME.match(stem).group(1))
    box = manifest.get("box")
    bounds = None if box is None else np.asarray(box, dtype=np.float64).reshape(-1, 2)
    periodic = None if bounds is None else ["xyz"[axis] in manifest.get("periodic", []) for axis in range(len(bounds))]
    snapshot = read_csv(file, file.with_name(stem + CONTACTS_SUFFIX), box=bounds, periodic=periodic)
    snapshot.thickness = float(manifest["thickness"])
    extent = (snapshot.positions.max(axis=0) - snapshot.positions.min(axis=0)) if bounds is None else \
        bounds[:, 1] - bounds[:, 0]
    too_large = np.flatnonzero(snapshot.radii > 0.5 * extent.max()) if snapshot.n_particles > 1 else []
    if len(too_large):
        k = int(too_large[0])
        raise InputError(f"{file}: particle {snapshot.ids[k]} has radius {snapshot.radii[k]:g} m, larger than half "
                         f"the {'box' if bounds is not None else 'bed'} ({extent.max():g} m across): is a unit wrong "
                         "(the files must be in m)?")
    return depth, snapshot


def foreign_scene(folder: str | Path) -> dict[str, Any]:
    """The scene-like table of a foreign folder: what the analyses read from a scene of ours.

    ``[scene] name, engine``; ``[particles] thickness``; ``[box] width,
    bed_height, x0, y0`` (from ``run.toml``, else from the depth-0 particles);
    ``[punch] width, depths`` (the depths of the files).
    """
    manifest = read_manifest(folder)
    files = foreign_snapshot_files(folder)
    depths = [float(NAME.match(file.name[: -len(PARTICLES_SUFFIX)]).group(1)) for file in files]
    box, bed = manifest.get("box"), manifest.get("bed_height")
    if box is None or bed is None:
        _, first = read_foreign_snapshot(files[0], manifest)
        low = (first.positions - first.radii[:, None]).min(axis=0)
        high = (first.positions + first.radii[:, None]).max(axis=0)
        corner = (float(low[0]), float(low[1])) if box is None else (float(box[0]), float(box[2]))
        width = float(high[0] - low[0]) if box is None else float(box[1] - box[0])
        bed = float(high[1] - corner[1]) if bed is None else bed
    else:
        corner, width = (float(box[0]), float(box[2])), float(box[1] - box[0])
    scene = {
        "scene": {"name": manifest.get("name", Path(folder).resolve().name), "engine": manifest.get("engine", "foreign")},
        "particles": {"thickness": float(manifest["thickness"])},
        "box": {"width": width, "bed_height": float(bed), "x0": corner[0], "y0": corner[1]},
        "punch": {"depths": depths},
    }
    if "punch_width" in manifest:
        scene["punch"]["width"] = float(manifest["punch_width"])
    return scene
