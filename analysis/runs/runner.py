"""The multi-frame analysis: every snapshot of a run folder, or every frame of engine files, into JSON files.

In the manner of MDAnalysis' ``AnalysisBase``: `ChainAnalysis` is given
its options and an output folder, `ChainAnalysis.run` takes the frames (a
reader: `run_folder_frames`, or `engine_frames` around a lazy frame iterator
of `analysis.io`) and does the three steps, with a progress bar, serially,
in local processes or on a Dask cluster (`analysis.lib.parallel.map_frames`):

* prepare: the output folder;
* one frame (`analyze_frame`, a module-level function so that it can run in
  a worker): `find_force_chains` with the options, ``STEM.json`` (the
  analysis JSON plus the frame's label, `analysis.runs.folder.write_analysis`)
  and, with ``viewers``, ``STEM.dump`` (OVITO) and ``STEM.vtp`` (ParaView);
  its row of the summary;
* conclude: ``summary.csv``, one row per frame (the label, then `SUMMARY_KEYS`).

The files are the same whatever the parallel backend.
"""

from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Callable, Iterable, Iterator, Mapping, Sized
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..finder import ForceChains, find_force_chains
from ..lib.parallel import map_frames
from ..region import box_region, lowered
from .folder import (
    ANALYSIS_DIR,
    SUMMARY_FILE,
    depth_name,
    read_run_scene,
    read_snapshot_file,
    run_thickness,
    snapshot_files,
    write_analysis,
    write_atomically,
)
from ..snapshot import Snapshot
from ..stats import STRONG_NETWORK_COLUMNS, flat_statistics
from ..viewers import write_chains_vtp, write_ovito_dump

DOCUMENT_KEYS = {"alpha": "alpha", "step3": "step3", "start": "start", "start_seed": "start_seed",
                 "strong_bands": "strong_bands", "branching": "branching", "mean_filter": "mean_filter",
                 "volume": "volume"}
"""Keys of an analysis document (``alpha`` and `ForceChains.readings`) and the `AnalysisOptions` field of each."""
SUMMARY_KEYS = (
    "n_particles", "n_contacts", "n_wall_contacts", "n_high_stress", "n_in_chains", "n_chains",
    "fraction_high_stress", "fraction_in_chains", "chain_fraction_of_high_stress", "mean_length",
    "max_length", "decay_length", "decay_length_stderr", "mean_abs_sigma3",
    *(name for name, _ in STRONG_NETWORK_COLUMNS),
)
"""The statistics of each row of ``summary.csv`` (`analysis.stats.chain_statistics`, then the strong
network's structure under its flat names, `analysis.stats.flat_statistics`)."""


@dataclass(frozen=True)
class AnalysisOptions:
    """How to analyse each snapshot (picklable: sent to worker processes).

    Attributes
    ----------
    alpha : float, degrees
    thickness : float or None, m
        Disk thickness of eq. (1)'s volumes; None: the scene's (run folders) or 1.
    branching : {"paper", "all"}
    region : (lower, upper) corners in m, or None for all particles.
    follow_punch : bool
        Shift the region down by the punch displacement (depth x bed height)
        of each snapshot of a run folder.
    viewers : bool
        Write an OVITO dump and a VTK file beside each JSON.
    mean_filter : bool
        Only highly stressed particles link (eq. 5; False: the Force-Chain Finder's practice).
    step3 : {"walk", "literal", "fixed-point", "linked"}
        Reading of Section V step 3 (`find_force_chains`; default "walk").
    start : {"stress", "id", "random"}
        Start order of Section V step 4(a) (`find_force_chains`; ``--start-order``; default "stress").
    start_seed : int
        Seed of ``start="random"``.
    strong_bands : int
        Horizontal bands of the eq. (5) mean (1: over all particles).
    volume : {"auto", "disk", "sphere"}
        Volume rule of eq. (1) (`find_force_chains`; "auto": disk in 2D, sphere in 3D).
    """

    alpha: float = 45.0
    thickness: float | None = None
    branching: str = "paper"
    region: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    follow_punch: bool = False
    viewers: bool = False
    mean_filter: bool = True
    step3: str = "walk"
    start: str = "stress"
    start_seed: int = 0
    strong_bands: int = 1
    volume: str = "auto"

    def region_label(self) -> dict:
        """``{"region": {"lower": [...], "upper": [...], "follow_punch": bool}}`` (m, at depth 0), or {} without one.

        Run folders' analysis documents carry it, so that what reads them
        back (``forcechains track``, the report) knows the chains are a region's.
        """
        if self.region is None:
            return {}
        lower, upper = self.region
        return {"region": {"lower": list(lower), "upper": list(upper), "follow_punch": self.follow_punch}}

    @classmethod
    def from_document(cls, document: Mapping[str, Any]) -> AnalysisOptions:
        """The options an analysis document was made with: every one that changes the chains.

        Reads ``alpha``, the keys of `ForceChains.readings` (absent: the
        default) and a run folder's ``region`` (`region_label`);
        ``thickness`` stays None and ``viewers`` False.

        Parameters
        ----------
        document : mapping
            An analysis document (`analysis.runs.folder.read_analysis`).

        Returns
        -------
        AnalysisOptions
        """
        options = {field: document[key] for key, field in DOCUMENT_KEYS.items() if key in document}
        if "region" in document:
            region = document["region"]
            options["region"] = (tuple(region["lower"]), tuple(region["upper"]))
            options["follow_punch"] = region["follow_punch"]
        return cls(**options)

    def analyze(self, snapshot: Snapshot, thickness: float, shift: float = 0.0) -> ForceChains:
        """`find_force_chains` with these options; `shift` moves the region down by that many m."""
        mask = None
        if self.region is not None:
            mask = box_region(snapshot, *lowered(self.region, shift))
        return find_force_chains(snapshot, alpha=self.alpha, thickness=thickness, branching=self.branching, region=mask,
                                 mean_filter=self.mean_filter, step3=self.step3, start=self.start,
                                 start_seed=self.start_seed, strong_bands=self.strong_bands, volume=self.volume)


@dataclass(frozen=True)
class Frame:
    """One frame to analyse: its snapshot (or the NPZ file holding it), its label, its output stem.

    Attributes
    ----------
    stem : str
        Output file name without suffix (``depth-0.0300``, ``step-4000``).
    key : str
        Name of the label: ``depth_percent`` (run folders) or ``timestep``.
    label : float or int
        Its value in ``summary.csv``.
    snapshot : Snapshot or None
        The snapshot (engine files), or None to read `file` in the worker.
    file : Path or None
        A run folder's snapshot file.
    bed_height : float, m
        Region shift per unit depth (``follow_punch``), 0 otherwise.
    labels : dict
        Further keys of the frame's document, after its label (engine
        files: ``reading``, ``force_balance``).
    """

    stem: str
    key: str
    label: float | int
    snapshot: Snapshot | None = None
    file: Path | None = None
    bed_height: float = 0.0
    labels: dict = field(default_factory=dict)


def run_folder_frames(folder: Path, options: AnalysisOptions) -> tuple[list[Frame], float]:
    """The snapshots of a run folder as frames (read in the workers), and the disk thickness to use, m.

    The thickness is ``options.thickness``, else the run's (`analysis.runs.folder.run_thickness`: the
    scene's ``[particles] thickness``, a foreign run's ``thickness``), else the snapshot's rule
    (`analysis.stress.disk_thickness`).
    """
    scene = read_run_scene(folder)
    thickness = options.thickness if options.thickness is not None else run_thickness(folder)
    bed_height = float(scene["box"]["bed_height"]) if options.follow_punch else 0.0
    frames = [Frame("", "depth_percent", 0.0, file=file, bed_height=bed_height) for file in snapshot_files(folder)]
    return frames, thickness


def engine_frames(frames: Iterable[tuple[int, Snapshot]],
                  labels: Callable[[Snapshot], dict] | None = None) -> Iterator[Frame]:
    """Frames of ``(timestep, snapshot)`` pairs, as the lazy frame iterators of `analysis.io` yield them.

    `labels` gives each frame's further document keys from its snapshot (`Frame.labels`).
    """
    for step, snapshot in frames:
        yield Frame(f"step-{step}", "timestep", step, snapshot=snapshot, labels=labels(snapshot) if labels else {})


def analyze_frame(job: tuple[Frame, AnalysisOptions, float, Path]) -> dict:
    """Analyse one frame and write its files; return its summary row (in a worker, or here)."""
    frame, options, thickness, out = job
    if frame.file is not None:
        depth, snapshot = read_snapshot_file(frame.file)
        stem, label, shift = depth_name(depth), {"depth": depth, **options.region_label()}, depth * frame.bed_height
        row_label = round(100 * depth, 6)
    else:
        snapshot, stem, shift, row_label = frame.snapshot, frame.stem, 0.0, frame.label
        label = {frame.key: frame.label, **frame.labels}
    result = options.analyze(snapshot, thickness, shift=shift)
    write_analysis(out / f"{stem}.json", result, label)
    if options.viewers:
        write_ovito_dump(out / f"{stem}.dump", snapshot, result)
        write_chains_vtp(out / f"{stem}.vtp", snapshot, result)
    stats = flat_statistics(result.stats)
    return {frame.key: row_label, **{key: stats[key] for key in SUMMARY_KEYS}}


class ChainAnalysis:
    """Force chains of many frames into one folder: one JSON each (and viewer files), and ``summary.csv``.

    Parameters
    ----------
    options : AnalysisOptions
    thickness : float, m
        Disk thickness of eq. (1)'s volumes.
    out : Path
        Output folder (created).
    """

    def __init__(self, options: AnalysisOptions, thickness: float, out: Path) -> None:
        self.options, self.thickness, self.out = options, thickness, out
        self.rows: list[dict] = []

    def run(self, frames: Iterable[Frame], workers: int = 1, scheduler: str | None = None,
            batch: int | None = None, progress: bool | None = None) -> list[dict]:
        """Analyse every frame; return the summary rows (also in ``summary.csv``).

        One progress bar counts the frames of the whole run, whatever the
        batches; its total is known when `frames` has a length (a list). It
        is drawn where `progress` says: None (default) on a terminal only,
        as ``forcechains simulate`` draws its own.

        Parameters
        ----------
        frames : iterable of Frame
            Read lazily, `batch` at a time (default: all at once, for frames
            that only name their files; ``2 x workers`` suits snapshots in memory).
        workers : int
            Local processes; 1 analyses here.
        scheduler : str, optional
            Address of a running ``dask.distributed`` scheduler (overrides `workers`).
        batch : int, optional
            Frames read and analysed at a time (None: all).
        progress : bool, optional
            Draw the progress bar (None: where stderr is a terminal).
        """
        from tqdm import tqdm

        self._prepare()
        total = len(frames) if isinstance(frames, Sized) else None
        with tqdm(total=total, desc="analyze", unit="frame", disable=None if progress is None else not progress) as bar:
            frames = iter(frames)
            while chunk := list(itertools.islice(frames, batch)):
                jobs = [(frame, self.options, self.thickness, self.out) for frame in chunk]
                self.rows += map_frames(analyze_frame, jobs, workers, scheduler, bar)
        self._conclude()
        return self.rows

    def _prepare(self) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        self.rows = []

    def _conclude(self) -> None:
        if not self.rows:
            return
        key = next(iter(self.rows[0]))
        table = io.StringIO()
        writer = csv.DictWriter(table, fieldnames=[key, *SUMMARY_KEYS], lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.rows)
        write_atomically(self.out / SUMMARY_FILE, table.getvalue())


def analyze_run(folder: Path, options: AnalysisOptions = AnalysisOptions(), workers: int = 1,
                scheduler: str | None = None) -> list[dict]:
    """Analyse every snapshot of a run folder into ``RUN/analysis/``; return the summary rows.

    Writes ``depth-0.0300.json`` per snapshot (the JSON of the CSV route plus
    ``depth``, a fraction of the bed height) and ``summary.csv``, one row per
    depth (``depth_percent`` and the scalar statistics); with
    ``options.viewers``, also ``depth-0.0300.dump`` (OVITO) and
    ``depth-0.0300.vtp`` (ParaView). The disk thickness is the scene's
    unless ``options.thickness`` is set.
    """
    frames, thickness = run_folder_frames(folder, options)
    return ChainAnalysis(options, thickness, folder / ANALYSIS_DIR).run(frames, workers, scheduler)
