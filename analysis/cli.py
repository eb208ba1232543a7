"""`forcechains analyze`: find the force chains of one snapshot, or of every snapshot of a run."""

from __future__ import annotations

import argparse
import csv
import io
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .finder import BRANCHING, ForceChains, find_force_chains
from .io.csvfile import read_csv
from .io.lammps import iter_lammps_frames, read_lammps
from .io.liggghts import DEFAULT_KEYWORDS, iter_liggghts_frames, read_liggghts
from .parallel import map_frames
from .projection import PLANES, project_to_plane
from .region import box_region
from .run_folder import (
    ANALYSIS_DIR,
    SUMMARY_FILE,
    depth_name,
    read_run_scene,
    read_snapshot_file,
    snapshot_files,
    write_analysis,
    write_atomically,
)
from .viewers import write_chains_vtp, write_ovito_dump

FORMATS = ("csv", "lammps", "liggghts")
SUMMARY_KEYS = (
    "n_particles", "n_contacts", "n_wall_contacts", "n_high_stress", "n_in_chains", "n_chains",
    "fraction_high_stress", "fraction_in_chains", "chain_fraction_of_high_stress", "mean_length",
    "max_length", "decay_length", "decay_length_stderr", "mean_abs_sigma3",
)


@dataclass(frozen=True)
class Options:
    """How to analyse each snapshot (picklable: sent to worker processes).

    region : (lower, upper) corners in m, or None for all particles.
    follow_punch : shift the region down by the punch displacement (depth x
        bed height) of each snapshot of a run folder.
    """

    alpha: float = 45.0
    thickness: float | None = None
    branching: str = "paper"
    region: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    follow_punch: bool = False
    viewers: bool = False
    mean_filter: bool = True

    def analyse(self, snapshot, thickness: float, shift: float = 0.0) -> ForceChains:
        """`find_force_chains` with these options; `shift` moves the region down by that many m."""
        mask = None
        if self.region is not None:
            lower, upper = (np.array(corner, dtype=float) for corner in self.region)
            lower[1] -= shift
            upper[1] -= shift
            mask = box_region(snapshot, lower, upper)
        return find_force_chains(snapshot, alpha=self.alpha, thickness=thickness, branching=self.branching, region=mask,
                                 mean_filter=self.mean_filter)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="find force chains in a snapshot",
        description="Particle stress (eq. 1), principal stresses (eqs. 2-4), the strong network "
        "(eq. 5) and the force chains (eqs. 6-7, Section V) of one snapshot given as CSV "
        "(particles: id,x,y[,z],radius; contacts: i,j,fx,fy[,fz][,cx,cy[,cz]], force on i due "
        "to j, negative j for walls), or of every snapshot of a run folder of `forcechains "
        "simulate` (one JSON per snapshot and summary.csv, in RUN/analysis/). SI units, tension positive.",
    )
    parser.add_argument("run_folder", nargs="?", type=Path, metavar="RUN", help="run folder of forcechains simulate")
    parser.add_argument("--format", choices=FORMATS, default="csv", help="file format of --particles/--contacts (default csv)")
    parser.add_argument("--particles", type=Path, metavar="P", help="particle file (CSV, or a per-atom dump)")
    parser.add_argument("--contacts", type=Path, metavar="C", help="contact file (CSV, dump local, pair/gran/local)")
    parser.add_argument("--walls", type=Path, metavar="W", help="wall contact dump (lammps, liggghts)")
    parser.add_argument(
        "--columns",
        metavar="SPEC",
        help="lammps: dump local column map, e.g. 'id1=c_pa[1],id2=c_pa[2],fx=c_pf[1]+c_pf[3],fy=c_pf[2]+c_pf[4]' "
        "or a TOML file (README, 'Reading engine files')",
    )
    parser.add_argument("--wall-columns", metavar="SPEC", help="lammps: column map of --walls")
    parser.add_argument(
        "--keywords",
        type=keyword_list,
        default=DEFAULT_KEYWORDS,
        metavar="K,K,...",
        help="liggghts: the keywords of compute pair/gran/local (default id,pos,delta,force)",
    )
    parser.add_argument("--wall-keywords", type=keyword_list, metavar="K,K,...",
                        help="liggghts: the keywords of compute wall/gran/local (default: --keywords)")
    parser.add_argument("--history", type=int, default=0, help="liggghts: number of history values per contact")
    parser.add_argument("--mesh-wall-id", type=int, default=-1, metavar="ID",
                        help="liggghts: wall id of mesh 0 of --walls, mesh m gets ID - m (default -1; -3 for a "
                        "run of forcechains, whose only mesh is the punch)")
    parser.add_argument("--timestep", type=int, help="lammps, liggghts: analyse the frame of this timestep (default: the first)")
    parser.add_argument(
        "--out-dir",
        type=Path,
        metavar="DIR",
        help="lammps, liggghts: analyse every frame of the files into DIR (step-N.json each, summary.csv)",
    )
    parser.add_argument("--plane", choices=list(PLANES), help="project 3D (quasi-2D) data onto this plane first")
    parser.add_argument("--alpha", type=alpha_degrees, default=45.0, help="search angle in degrees, 0-90 (default 45)")
    parser.add_argument(
        "--thickness",
        type=float,
        help="2D disk thickness in m for V = pi r^2 t (default: the scene's for a run folder, "
        "else 1: stress per unit thickness)",
    )
    parser.add_argument(
        "--branching",
        choices=BRANCHING,
        default="paper",
        help="paper: one branch per chain, the walks of Section V (default); all: every connected "
        "cluster of linked particles is one chain, branches included",
    )
    parser.add_argument(
        "--no-mean-filter",
        dest="mean_filter",
        action="store_false",
        help="let every particle with a defined sigma3 direction link, not only the highly stressed "
        "ones (to reproduce the Force-Chain Finder; not the paper's method)",
    )
    parser.add_argument(
        "--region",
        type=region_bounds,
        metavar="X0,X1,Y0,Y1[,Z0,Z1]",
        help="analyse only the particles whose centres lie in this box (m); the eq. 5 mean is then "
        "taken over the region",
    )
    parser.add_argument(
        "--follow-punch",
        action="store_true",
        help="with RUN and --region: move the region down with the punch (depth x bed height)",
    )
    parser.add_argument("--json", type=Path, metavar="OUT.json", help="write the full result here (CSV input)")
    parser.add_argument("--dump", type=Path, metavar="OUT.dump", help="per-particle results as a LAMMPS dump for OVITO")
    parser.add_argument("--vtp", type=Path, metavar="OUT.vtp", help="chains as VTK PolyData for ParaView (needs vtk)")
    parser.add_argument(
        "--viewers", action="store_true", help="RUN or --out-dir: write a .dump and a .vtp beside each JSON"
    )
    parser.add_argument("--workers", type=int, default=1, help="RUN or --out-dir: local processes analysing frames (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="RUN or --out-dir: a running dask.distributed scheduler to use")
    parser.set_defaults(run=run, parser=parser)


def alpha_degrees(text: str) -> float:
    """Parse --alpha: a number of degrees in [0, 90]."""
    try:
        alpha = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= alpha <= 90.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 90 degrees, got {text}")
    return alpha


def keyword_list(text: str) -> tuple[str, ...]:
    """Parse a comma-separated keyword list."""
    return tuple(k.strip() for k in text.split(",") if k.strip())


def read_snapshot(args: argparse.Namespace):
    """The snapshot named by --format, --particles, --contacts and their options."""
    if args.format == "csv":
        snapshot = read_csv(args.particles, args.contacts)
    elif args.format == "lammps":
        snapshot = read_lammps(args.particles, args.contacts, columns=args.columns, walls=args.walls,
                               wall_columns=args.wall_columns, timestep=args.timestep)
    else:
        snapshot = read_liggghts(args.particles, args.contacts, walls=args.walls, keywords=args.keywords,
                                 wall_keywords=args.wall_keywords or args.keywords, history=args.history,
                                 timestep=args.timestep, first_wall_id=args.mesh_wall_id)
    return project_to_plane(snapshot, args.plane) if args.plane else snapshot


def region_bounds(text: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Parse --region: x0,x1,y0,y1[,z0,z1] in m into (lower, upper) corners."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers: {text!r}") from None
    if len(values) not in (4, 6) or any(hi <= lo for lo, hi in zip(values[::2], values[1::2])):
        raise argparse.ArgumentTypeError(f"need x0,x1,y0,y1[,z0,z1] with each upper bound above its lower, got {text!r}")
    return tuple(values[::2]), tuple(values[1::2])


def run(args: argparse.Namespace) -> int:
    options = Options(alpha=args.alpha, thickness=args.thickness, branching=args.branching, region=args.region,
                      follow_punch=args.follow_punch, viewers=args.viewers, mean_filter=args.mean_filter)
    if args.follow_punch and (args.run_folder is None or args.region is None):
        args.parser.error("--follow-punch needs a RUN folder and a --region")
    if args.run_folder is not None:
        if args.particles or args.contacts or args.json or args.dump or args.vtp:
            args.parser.error("give either RUN or --particles/--contacts [--json/--dump/--vtp], not both")
        return analyze_run(args.run_folder, options, args.workers, args.scheduler)
    if not (args.particles and args.contacts):
        args.parser.error("give a RUN folder, or both --particles and --contacts")
    if args.out_dir is not None:
        if args.format == "csv" or args.json or args.dump or args.vtp or args.timestep is not None:
            args.parser.error("--out-dir (every frame) needs --format lammps or liggghts, without --json/--dump/--vtp/--timestep")
        return analyze_frames(args, options)
    snapshot = read_snapshot(args)
    result = options.analyse(snapshot, 1.0 if args.thickness is None else args.thickness)
    if args.json:
        write_analysis(args.json, result.to_json())
    if args.dump:
        write_ovito_dump(args.dump, snapshot, result)
    if args.vtp:
        write_chains_vtp(args.vtp, snapshot, result)
    print(summary(result))
    return 0


def analyze_run(folder: Path, options: Options = Options(), workers: int = 1, scheduler: str | None = None) -> int:
    """Analyse every snapshot of a run folder into ``RUN/analysis/``.

    Writes ``depth-0.0300.json`` per snapshot (the JSON of the CSV route plus
    ``depth``, a fraction of the bed height) and ``summary.csv``, one row per
    depth (``depth_percent`` and the scalar statistics); with
    ``options.viewers``, also ``depth-0.0300.dump`` (OVITO) and
    ``depth-0.0300.vtp`` (ParaView). Snapshots are analysed by `workers`
    local processes, or on the Dask cluster at `scheduler`; the files are the
    same as a serial run's. The disk thickness is the scene's unless
    ``options.thickness`` is set.
    """
    scene = read_run_scene(folder)
    thickness = options.thickness if options.thickness is not None else float(scene["particles"]["thickness"])
    bed_height = float(scene["box"]["bed_height"]) if options.follow_punch else 0.0
    out = folder / ANALYSIS_DIR
    jobs = [(file, options, thickness, bed_height, out) for file in snapshot_files(folder)]
    _write_summary(out, "depth_percent", map_frames(_analyze_snapshot_file, jobs, workers, scheduler, "analyse"))
    return 0


def analyze_frames(args: argparse.Namespace, options: Options) -> int:
    """Every frame of multi-frame engine files into ``--out-dir``: ``step-N.json`` each and summary.csv.

    Frames are read lazily and analysed `args.workers` at a time in parallel
    (or on the Dask cluster at `args.scheduler`).
    """
    if args.format == "lammps":
        frames = iter_lammps_frames(args.particles, args.contacts, columns=args.columns, walls=args.walls,
                                    wall_columns=args.wall_columns)
    else:
        frames = iter_liggghts_frames(args.particles, args.contacts, walls=args.walls, keywords=args.keywords,
                                      wall_keywords=args.wall_keywords or args.keywords, history=args.history,
                                      first_wall_id=args.mesh_wall_id)
    thickness = 1.0 if options.thickness is None else options.thickness
    rows, batch = [], max(1, 2 * args.workers)
    while chunk := [(step, project_to_plane(snap, args.plane) if args.plane else snap, options, thickness, args.out_dir)
                    for step, snap in itertools.islice(frames, batch)]:
        rows += map_frames(_analyze_frame, chunk, args.workers, args.scheduler, f"analyse (frames {len(rows) + 1}-)")
    _write_summary(args.out_dir, "timestep", rows)
    return 0


def _analyze_snapshot_file(job: tuple) -> dict:
    """Analyse one snapshot file of a run folder and write its outputs; return its summary row."""
    file, options, thickness, bed_height, out = job
    depth, snapshot = read_snapshot_file(file)
    result = options.analyse(snapshot, thickness, shift=depth * bed_height)
    _write_result(out / depth_name(depth), {"depth": depth}, snapshot, result, options.viewers)
    return {"depth_percent": round(100 * depth, 6), **{key: result.stats[key] for key in SUMMARY_KEYS}}


def _analyze_frame(job: tuple) -> dict:
    """Analyse one frame of an engine file and write its outputs; return its summary row."""
    step, snapshot, options, thickness, out = job
    result = options.analyse(snapshot, thickness)
    _write_result(out / f"step-{step}", {"timestep": step}, snapshot, result, options.viewers)
    return {"timestep": step, **{key: result.stats[key] for key in SUMMARY_KEYS}}


def _write_result(stem: Path, label: dict, snapshot, result: ForceChains, viewers: bool) -> None:
    """STEM.json (the analysis JSON plus `label`), and STEM.dump and STEM.vtp with `viewers`."""
    write_analysis(stem.parent / f"{stem.name}.json", {**label, **result.to_json()})
    if viewers:
        write_ovito_dump(stem.parent / f"{stem.name}.dump", snapshot, result)
        write_chains_vtp(stem.parent / f"{stem.name}.vtp", snapshot, result)


def _write_summary(out: Path, key: str, rows: list[dict]) -> None:
    """summary.csv of the rows (the first column `key`), and one printed line per row."""
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=[key, *SUMMARY_KEYS], lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomically(out / SUMMARY_FILE, table.getvalue())
    for row in rows:
        mean = "-" if row["mean_length"] is None else f"{row['mean_length']:.2f}"
        print(f"{key} {row[key]:>8}: highly stressed {100 * row['fraction_high_stress']:.1f}%, "
              f"in chains {100 * row['fraction_in_chains']:.1f}%, {row['n_chains']} chains, mean length {mean}")
    print(f"{len(rows)} snapshots analysed: {out}/{SUMMARY_FILE}")


def summary(result: ForceChains) -> str:
    """A few human-readable lines about one analysis."""
    s = result.stats
    mean = "-" if s["mean_length"] is None else f"{s['mean_length']:.2f}"
    decay = "-" if s["decay_length"] is None else f"{s['decay_length']:.2f}"
    if s["decay_length_stderr"] is not None:
        decay += f" +- {s['decay_length_stderr']:.2f}"
    return (
        f"particles {s['n_particles']}, contacts {s['n_contacts']} (+{s['n_wall_contacts']} wall)\n"
        f"highly stressed {s['n_high_stress']} ({100 * s['fraction_high_stress']:.1f}%), "
        f"in chains {s['n_in_chains']} ({100 * s['fraction_in_chains']:.1f}%)\n"
        f"chains {s['n_chains']}, mean length {mean}, longest {s['max_length']}, "
        f"decay length {decay} particles (alpha = {result.alpha:g} deg)"
    )
