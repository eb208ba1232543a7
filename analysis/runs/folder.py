"""The run folder of `forcechains simulate`: its layout, and the readers and writers of its files.

Every name of a file or folder in a run folder is defined here, and every
file the analysis reads back is written by a function beside its reader::

    RUN/
      scene.toml                 the scene it ran (SCENE_FILE), positions.csv beside it with [fill] positions
      state.json                 where the run stands (STATE_FILE; workflow.runstate.RunState)
      simulate.log               the driver's log (LOG_FILE)
      forces.csv                 punch and wall forces every log_every steps (FORCES_FILE, read_forces)
      restart/                   restart files (RESTART_DIR)
      snapshots/depth-0.0300.npz the Snapshot at 3% depth (SNAPSHOT_DIR; write_snapshot, read_snapshot_file)
                 depth-0.0300.*.dump   the engine's own dumps of the same step
      analysis/depth-0.0300.json the analysis of that snapshot (ANALYSIS_DIR; write_analysis, read_analysis)
               summary.csv       one row per depth
      tracks/                    chains through time (TRACKS_DIR; analysis.runs.tracks): tracks.csv, events.csv,
                                 lifetimes.csv, survival.csv, particles.csv, tracking.json, age-map.png,
                                 events.png; the same for the chains under the punch in tracks/under-punch/
      report/                    figures and report.md (REPORT_DIR)

Depths are fractions of the bed height (0.03 is 3% of it), measured from the
punch's first contact with the bed. Wall contacts carry their wall's id: -1
bottom, -2 side walls, -3 punch (`WALL_IDS`, from `analysis.io.columns`). Every file is written
atomically: under a temporary name, then renamed, so that a killed run never
leaves half a file under a name a reader trusts.
"""

from __future__ import annotations

import csv
import json
import os
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np

from ..errors import InputError
from ..io.columns import WALL_IDS, WALL_NAMES
from .foreign import (
    PARTICLES_SUFFIX,
    RUN_FILE,
    foreign_scene,
    foreign_snapshot_files,
    foreign_snapshot_path,
    is_foreign,
    read_foreign_snapshot,
)
from ..snapshot import ARRAY_FIELDS, Snapshot

if TYPE_CHECKING:
    from ..finder import ForceChains

__all__ = ["SCENE_FILE", "POSITIONS_FILE", "STATE_FILE", "LOG_FILE", "FORCES_FILE", "RESTART_DIR", "SNAPSHOT_DIR",
    "ANALYSIS_DIR", "SUMMARY_FILE", "REPORT_DIR", "TRACKS_DIR", "UNDER_PUNCH_DIR", "TRACK_TABLES", "TRACKING_FILE",
    "TRACK_FIGURES", "TEMPORARY", "WRITE_CHARS", "SNAPSHOT_GLOB", "WALL_IDS", "WALL_NAMES", "ANALYSIS_KEYS",
    "depth_name", "snapshot_stem", "snapshot_path", "analysis_path", "write_atomically", "write_snapshot",
    "read_snapshot_file", "snapshot_files", "read_run", "run_thickness", "read_run_scene", "scene_file", "read_state",
    "read_forces", "write_analysis", "read_analysis", "read_run_analyses"]

SCENE_FILE = "scene.toml"
POSITIONS_FILE = "positions.csv"
"""The run folder's copy of the scene's ``[fill] positions`` file."""
STATE_FILE = "state.json"
LOG_FILE = "simulate.log"
FORCES_FILE = "forces.csv"
RESTART_DIR = "restart"
SNAPSHOT_DIR = "snapshots"
ANALYSIS_DIR = "analysis"
SUMMARY_FILE = "summary.csv"
REPORT_DIR = "report"
TRACKS_DIR = "tracks"
UNDER_PUNCH_DIR = "under-punch"
"""Inside TRACKS_DIR: the tracks of the chains under the punch."""
TRACK_TABLES = ("tracks.csv", "events.csv", "lifetimes.csv", "survival.csv", "particles.csv")
"""The tables of a tracks folder: per chain per snapshot, per transition, per track, per snapshot, per particle."""
TRACKING_FILE = "tracking.json"
"""How the tracks were made (threshold, depths, the window under the punch)."""
TRACK_FIGURES = ("age-map.png", "events.png")
TEMPORARY = ".tmp"
"""Suffix of a file being written, before its rename into place."""
WRITE_CHARS = 1 << 20
"""Characters per write of `write_atomically`."""
SNAPSHOT_GLOB = f"{SNAPSHOT_DIR}/depth-*.npz"
ANALYSIS_KEYS = ("stats", "chains", "particles")
"""Keys every analysis document has (docs/guide/run-folders.md, "Output (--json)")."""

_FIELDS = ARRAY_FIELDS


def depth_name(depth: float) -> str:
    """The name shared by every file of one depth: ``depth-0.0300`` for 3% of the bed height."""
    return f"depth-{depth:.4f}"


def snapshot_stem(depth: float) -> str:
    """Path, relative to the run folder and without suffix, of the snapshot files at ``depth``."""
    return f"{SNAPSHOT_DIR}/{depth_name(depth)}"


def snapshot_path(folder: Path, depth: float) -> Path:
    """The NPZ file of the snapshot at ``depth`` in run ``folder`` (a foreign folder's particles CSV)."""
    if is_foreign(folder):
        return foreign_snapshot_path(folder, depth)
    return folder / f"{snapshot_stem(depth)}.npz"


def analysis_path(folder: Path, depth: float) -> Path:
    """The analysis JSON of the snapshot at ``depth`` in run ``folder``."""
    return folder / ANALYSIS_DIR / f"{depth_name(depth)}.json"


def write_atomically(path: Path, text: str | Iterable[str]) -> None:
    """Write `text` (a string, or its pieces in order) to `path` through a temporary file of this process and a rename.

    The temporary name carries the process id, so that several MPI ranks
    writing the same file never read or rename another's half-written one.
    A long string is written in slices of `WRITE_CHARS`, so that its
    encoded bytes are never all in memory at once.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f"{path.name}.{os.getpid()}{TEMPORARY}")
    pieces = (text[k : k + WRITE_CHARS] for k in range(0, len(text), WRITE_CHARS)) if isinstance(text, str) else text
    try:
        with open(temporary, "w") as stream:
            for piece in pieces:
                stream.write(piece)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    os.replace(temporary, path)


# -- snapshots --------------------------------------------------------------------------------


def write_snapshot(path: Path, snapshot: Snapshot, depth: float, step: int, time: float) -> None:
    """Write `snapshot` (its fields that are not None) and its depth, step and time (s) as NPZ, atomically."""
    fields = {name: getattr(snapshot, name) for name in _FIELDS}
    arrays = {name: value for name, value in fields.items() if value is not None}
    temporary = path.with_name(path.name + TEMPORARY)
    with open(temporary, "wb") as stream:
        np.savez(stream, depth=depth, step=step, time=time, **arrays)
    os.replace(temporary, path)


def read_snapshot_file(file: Path, thickness: float | None = None) -> tuple[float, Snapshot]:
    """One snapshot file: (depth as a fraction of the bed height, validated Snapshot with `thickness`, m).

    A foreign run folder's ``depth-D.particles.csv`` (`analysis.runs.foreign`)
    is read with its contacts file and its ``run.toml`` (thickness, box).
    """
    if file.name.endswith(PARTICLES_SUFFIX):
        return read_foreign_snapshot(file)
    try:
        with np.load(file) as data:
            fields = {name: data[name] for name in _FIELDS if name in data.files}
            depth = float(data["depth"])
    except (OSError, ValueError, KeyError) as error:
        raise InputError(f"{file}: unreadable snapshot: {error}") from None
    where = f"{file}: "
    try:
        return depth, Snapshot(**fields, thickness=thickness).validate()
    except InputError as error:
        raise InputError(where + str(error)) from None
    except TypeError as error:
        raise InputError(f"{where}missing snapshot fields: {error}") from None


def snapshot_files(path: str | Path) -> list[Path]:
    """The snapshot files of a run folder in depth order (their names sort by depth).

    Raises
    ------
    InputError
        When the folder has no snapshots.
    """
    folder = Path(path)
    if is_foreign(folder):
        return foreign_snapshot_files(folder)
    files = sorted(folder.glob(SNAPSHOT_GLOB))
    if not files and any(folder.glob(f"depth-*{PARTICLES_SUFFIX}")):
        raise InputError(f"{folder / RUN_FILE}: missing; a foreign run folder (depth-*{PARTICLES_SUFFIX} files) needs "
                         "it, with at least thickness = ... (m)")
    if not files:
        raise InputError(f"{folder}: no snapshots ({SNAPSHOT_GLOB}); is it a run folder of forcechains simulate?")
    return files


def read_run(path: str | Path) -> Iterator[tuple[float, Snapshot]]:
    """Yield ``(depth, snapshot)`` for every snapshot of a run folder, by increasing depth, lazily.

    Parameters
    ----------
    path : str or Path
        A run folder written by `forcechains simulate`, or a foreign run
        folder (``run.toml`` and CSV snapshots, `analysis.runs.foreign`).

    Yields
    ------
    depth : float
        Punch depth as a fraction of the bed height (0.1 = 10%).
    snapshot : Snapshot
        Validated; wall contacts with ids -1 (bottom), -2 (sides), -3 (punch);
        ``thickness`` the scene's disk thickness (m, ``[particles] thickness``),
        so that `analysis.find_force_chains` gives the stresses of
        ``forcechains analyze RUN`` (Pa).

    Raises
    ------
    InputError
        When the folder has no snapshots, one cannot be read, or its scene has no valid thickness.

    See Also
    --------
    forcechains.Run : the same folder as one typed object (scene, forces, analyses, tracks).

    Examples
    --------
    A run folder of ``forcechains simulate`` is read the same way; here a
    foreign run folder (another code's snapshots as CSV, and a ``run.toml``
    with the disk thickness) at two depths, 0% and 1% of the bed height:

    >>> from pathlib import Path
    >>> import numpy as np
    >>> from analysis.io.csvfile import write_csv
    >>> from analysis.testing import random_packing
    >>> folder = Path("other-code-run")
    >>> folder.mkdir()
    >>> _ = (folder / "run.toml").write_text("thickness = 0.001")
    >>> for depth, seed in ((0.0, 1), (0.01, 2)):
    ...     packing = random_packing(np.random.default_rng(seed), 8, 8, touching=True)
    ...     write_csv(packing, folder / f"depth-{depth:.4f}.particles.csv",
    ...               folder / f"depth-{depth:.4f}.contacts.csv")
    >>> import forcechains
    >>> for depth, snapshot in forcechains.read_run(folder):
    ...     result = forcechains.find_force_chains(snapshot)
    ...     print(depth, snapshot.n_particles, snapshot.thickness, result.stats["n_chains"] >= 0)
    0.0 64 0.001 True
    0.01 64 0.001 True
    """
    files = snapshot_files(path)
    thickness = run_thickness(path)
    for file in files:
        yield read_snapshot_file(file, thickness)


def run_thickness(path: str | Path) -> float | None:
    """The disk thickness (m) of a run folder's scene, ``[particles] thickness``; None without a scene or one.

    Raises
    ------
    InputError
        When the scene cannot be read or its thickness is not a positive number.
    """
    if not (Path(path) / SCENE_FILE).exists() and not is_foreign(path):
        return None
    value = read_run_scene(path).get("particles", {}).get("thickness")
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise InputError(f"{Path(path) / SCENE_FILE}: [particles] thickness must be a positive number of m, got {value!r}")
    return float(value)


# -- scene, state, forces ---------------------------------------------------------------------


def read_run_scene(path: str | Path) -> dict[str, Any]:
    """The parameters of the scene a run folder was made from (``scene.toml``), as a dict.

    A foreign run folder gives the same tables from its ``run.toml`` and
    files (`analysis.runs.foreign.foreign_scene`).

    Parameters
    ----------
    path : str or Path
        A run folder (``scene.toml``) or a foreign run folder (``run.toml``).

    Returns
    -------
    dict
        The scene's TOML tables (``particles``, ``box``, ``punch``,
        ``contact`` ...), SI units; the typed scene is
        `workflow.scene_file.read_scene` of ``scene.toml``.

    Raises
    ------
    InputError
        When the folder has no readable ``scene.toml`` (nor ``run.toml``).

    Examples
    --------
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from analysis.io.csvfile import write_csv
    >>> from analysis.testing import random_packing
    >>> folder = Path("other-code-run")
    >>> folder.mkdir()
    >>> _ = (folder / "run.toml").write_text("thickness = 0.001")
    >>> for depth, seed in ((0.0, 1), (0.01, 2)):
    ...     packing = random_packing(np.random.default_rng(seed), 8, 8, touching=True)
    ...     write_csv(packing, folder / f"depth-{depth:.4f}.particles.csv",
    ...               folder / f"depth-{depth:.4f}.contacts.csv")
    >>> from analysis import read_run_scene
    >>> read_run_scene(folder)["particles"]["thickness"]
    0.001
    """
    if is_foreign(path):
        return foreign_scene(path)
    file = Path(path) / SCENE_FILE
    try:
        return tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise InputError(f"{file}: missing; is {path} a run folder of forcechains simulate?") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{file}: not valid TOML: {error}") from None


def scene_file(path: str | Path) -> Path:
    """The file a run folder's scene comes from: ``scene.toml``, or a foreign folder's ``run.toml``."""
    return Path(path) / (RUN_FILE if is_foreign(path) else SCENE_FILE)


def read_state(path: str | Path) -> dict[str, Any] | None:
    """The run's ``state.json`` as a dict (`workflow.runstate.RunState` fields), None if it has none."""
    file = Path(path) / STATE_FILE
    return json.loads(file.read_text()) if file.exists() else None


def read_forces(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The punch force curve of a run folder, from its ``forces.csv``.

    Returns
    -------
    depth, force, time : (M,) ndarray
        Depth (fraction of the bed height), vertical force of the bed on the
        punch (N, positive upwards: the bed pushes the punch back) and time
        (s), one row per logged step; empty arrays when the run has no
        ``forces.csv`` (no punch, or not started).
    """
    file = Path(path) / FORCES_FILE
    if not file.exists():
        return np.zeros(0), np.zeros(0), np.zeros(0)
    with open(file, newline="") as stream:
        rows = list(csv.DictReader(stream))
    try:
        columns = [np.array([float(row[key]) for row in rows]) for key in ("depth", "punch_force_y", "time")]
    except (KeyError, TypeError, ValueError) as error:
        raise InputError(f"{file}: not a forces.csv of forcechains simulate ({error})") from None
    return columns[0], columns[1], columns[2]


# -- analyses ---------------------------------------------------------------------------------


def write_analysis(
    path: Path, document: Mapping[str, Any] | ForceChains, labels: Mapping[str, Any] | None = None
) -> None:

    """Write an analysis as JSON, atomically: the text of ``json.dumps({**labels, **document})``.

    Parameters
    ----------
    path : Path
    document : dict or ForceChains
        ``ForceChains.to_json()`` (plus labels such as ``depth``), or the
        `ForceChains` itself, which is streamed (`ForceChains.iter_json`):
        the same bytes without the document in memory, what a large
        snapshot needs.
    labels : mapping, optional
        Keys put before the analysis' (``{"depth": 0.03}``).
    """
    if hasattr(document, "iter_json"):
        write_atomically(path, document.iter_json(labels))
    else:
        write_atomically(path, json.dumps({**labels, **document} if labels else document))


def read_analysis(file: Path) -> dict[str, Any]:
    """An analysis document written by `write_analysis` (``forcechains analyze --json`` or ``RUN``).

    Raises
    ------
    InputError
        When the file cannot be read, is not JSON, or lacks `ANALYSIS_KEYS`.
    """
    try:
        document = json.loads(file.read_text())
    except OSError as error:
        raise InputError(f"{file}: cannot read: {error.strerror}") from None
    except json.JSONDecodeError as error:
        raise InputError(f"{file}: not JSON: {error}") from None
    if not isinstance(document, dict) or not set(ANALYSIS_KEYS) <= set(document):
        raise InputError(f"{file}: not an analysis of forcechains analyze (needs {', '.join(ANALYSIS_KEYS)})")
    return document


def read_run_analyses(folder: Path) -> list[dict[str, Any]]:
    """The documents of ``RUN/analysis/depth-*.json`` in depth order (`forcechains analyze RUN`).

    Raises
    ------
    InputError
        When the run has not been analysed, or a file is not an analysis.
    """
    files = sorted((folder / ANALYSIS_DIR).glob("depth-*.json"))
    if not files:
        raise InputError(f"{folder}: no {ANALYSIS_DIR}/depth-*.json; run `forcechains analyze {folder}` first")
    return [read_analysis(file) for file in files]
