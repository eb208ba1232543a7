"""Find force chains in a snapshot.

Particle stress (eq. 1), principal stresses (eqs. 2-4), the strong network (eq. 5) and the force
chains (eqs. 6-7, Section V) of one snapshot given as CSV (particles: id,x,y[,z],radius; contacts:
i,j,fx,fy[,fz][,cx,cy[,cz]], force on i due to j, negative j for walls), or of every snapshot of a
run folder of `forcechains simulate` (one JSON per snapshot and summary.csv, in RUN/analysis/). SI
units, tension positive.

    forcechains analyze --particles P.csv --contacts C.csv [--box X0,X1,Y0,Y1 --periodic x] --json OUT.json
    forcechains analyze RUN [--workers 2 | --scheduler tcp://host:8786] [--viewers]
    forcechains analyze --format lammps --particles P --contacts C [--walls W --wall-columns MAP ...]
                        [--timestep T | --out-dir DIR]

Engine files: each file's frame is the one with the particle frame's timestep; contact rows with zero
force that do not touch are dropped (--keep-zero-force keeps them); a dump whose z is the same for
every particle is a 2D run, analysed in the xy plane (--plane); where the per-atom file has the total
force per particle (fx fy [fz], and mass), the contacts are checked to account for it (force balance).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.errors import InputError
from analysis.finder import BRANCHING, ForceChains
from analysis.io import READERS
from analysis.io.liggghts import DEFAULT_KEYWORDS
from analysis.projection import PLANES
from analysis.readings import START, STEP3, VOLUMES
from forcechains.cli.arguments import number_between

FORMATS = tuple(READERS)
PLANE_ARGUMENTS = ("auto", *PLANES, "none")


NAME = "analyze"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains analyze``."""
    parser.add_argument("run_folder", nargs="?", type=Path, metavar="RUN", help="run folder of forcechains simulate")
    parser.add_argument("--format", choices=FORMATS, default="csv", help="file format of --particles/--contacts (default csv)")
    parser.add_argument("--particles", type=Path, metavar="P", help="particle file (CSV, or a per-atom dump)")
    parser.add_argument("--contacts", type=Path, metavar="C", help="contact file (CSV, dump local, pair/gran/local)")
    parser.add_argument("--walls", type=Path, metavar="W", action="append",
                        help="wall contact file (lammps, liggghts, mdanalysis); give it once per wall file, "
                        "or once for every --wall-columns (e.g. the per-atom dump with two wall fixes' columns)")
    parser.add_argument(
        "--columns",
        metavar="SPEC",
        help="lammps: dump local column map, e.g. 'id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[4],fy=c_pf[2]+c_pf[5]' "
        "or a TOML file (docs/guide/formats/lammps.md)",
    )
    parser.add_argument("--wall-columns", metavar="SPEC", action="append",
                        help="lammps, mdanalysis: column map of a wall source, once per wall fix; the k-th reads the "
                        "k-th --walls, one --walls serves them all, none: the per-atom file")
    parser.add_argument("--touching-tolerance", type=float, default=0.01, metavar="R",
                        help="refuse a contact whose centres are more than R x (sum of radii) beyond touching "
                        "(default 0.01; a cohesive law such as JKR holds contacts further out: e.g. 0.1)")
    parser.add_argument("--keep-zero-force", action="store_true",
                        help="keep contact rows whose force is zero and whose particles do not touch (default: "
                        "dropped, they are neighbours within the cutoff, not contacts)")
    parser.add_argument(
        "--keywords",
        type=keyword_list,
        default=DEFAULT_KEYWORDS,
        metavar="K,K,...",
        help="liggghts: the keywords of compute pair/gran/local (default id,pos,delta,force)",
    )
    parser.add_argument("--wall-keywords", type=keyword_list, metavar="K,K,...",
                        help="liggghts: the keywords each --walls dump's compute wall/gran/local was defined with, any "
                        "order (default: those of --keywords)")
    parser.add_argument("--history", type=int, default=0, metavar="N",
                        help="liggghts: number of history values per contact, where history is among the keywords "
                        "(default 0)")
    parser.add_argument("--first-wall-id", "--mesh-wall-id", dest="first_wall_id", type=int, default=-1, metavar="ID",
                        help="liggghts: wall id of mesh 0 of --walls, mesh m gets ID - m (default -1; -3 for a "
                        "run of forcechains, whose only mesh is the punch; --mesh-wall-id is its old name)")
    parser.add_argument("--timestep", type=int, metavar="T",
                        help="engine files: analyse the frame of timestep T in each file, an error naming the "
                        "timesteps there are where one has none (default: the first frame with atoms that every "
                        "file has)")
    parser.add_argument(
        "--out-dir",
        type=Path,
        metavar="DIR",
        help="engine files: analyse every frame of the files into DIR (step-N.json each, N the timestep, and "
        "summary.csv, one row per frame); not with --timestep, --json, --dump or --vtp",
    )
    parser.add_argument("--plane", choices=PLANE_ARGUMENTS,
                        help="read 3D (quasi-2D) data in this plane; auto (default for engine files): a z the same "
                        "for every particle is a 2D run, read in xy; none: keep the file's dimension")
    parser.add_argument("--box", type=box_bounds, metavar="X0,X1,Y0,Y1[,Z0,Z1]",
                        help="csv: the box (m), needed by --periodic (engine files have theirs in the header)")
    parser.add_argument("--periodic", type=periodic_axes, metavar="x[,y[,z]]",
                        help="csv: periodic axes of --box (contacts across them use the minimum image)")
    parser.add_argument("--no-force-check", dest="force_check", action="store_false",
                        help="skip the force balance (each particle's contact forces against its total force)")
    parser.add_argument("--gravity", type=vector, metavar="GX,GY[,GZ]",
                        help="force balance: the gravity acceleration in m/s^2 (default: fitted where there are masses)")
    parser.add_argument("--force-tolerance", type=float, metavar="R",
                        help="force balance: name particles whose residual exceeds this share of their summed "
                        "contact force (default: analysis.balance.TOLERANCE, 0.01)")
    parser.add_argument("--alpha", type=alpha_degrees, default=45.0, help="search angle in degrees, 0-90 (default 45)")
    parser.add_argument(
        "--thickness",
        type=float,
        help="2D disk thickness in m for V = pi r^2 t (default: the scene's for a run folder, "
        "else 1: stress per unit thickness)",
    )
    parser.add_argument(
        "--volume",
        choices=VOLUMES,
        default="auto",
        help="particle volume V of eq. 1: disk, V = pi r^2 t (t: --thickness); sphere, V = 4/3 pi r^3, also for "
        "2D data (Pa); default: disk in 2D, sphere in 3D",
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
        "--step3",
        choices=STEP3,
        default="walk",
        help="Section V step 3 (drop highly stressed particles with fewer than two highly stressed contact "
        "neighbours): walk: left to the walk's minimum length (default); literal: applied once before the walk; "
        "fixed-point: repeated until nothing drops; linked: counting only neighbours linked by eqs. 6-7 (one pass)",
    )
    parser.add_argument(
        "--start-order",
        choices=START,
        default="stress",
        help="order of the walks' start particles (step 4a): stress: |sigma3| descending, ties by id (default); "
        "id: id ascending; random: a permutation seeded by --start-seed",
    )
    parser.add_argument("--start-seed", type=non_negative_int, default=0, metavar="N",
                        help="seed of --start-order random, an integer >= 0 (default 0)")
    parser.add_argument(
        "--strong-bands",
        type=positive_int,
        default=1,
        metavar="N",
        help="take the eq. 5 mean per horizontal band: N bands of equal height in y between the lowest and "
        "highest particle (default 1: the mean over all particles)",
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


def alpha_degrees(text: str) -> float:
    """Parse --alpha: a number of degrees in [0, 90]."""
    return number_between(text, 0.0, 90.0, " degrees")


def positive_int(text: str) -> int:
    """Parse an integer >= 1 (--strong-bands)."""
    return _int_at_least(text, 1)


def non_negative_int(text: str) -> int:
    """Parse an integer >= 0 (--start-seed)."""
    return _int_at_least(text, 0)


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text}")
    return value


def keyword_list(text: str) -> tuple[str, ...]:
    """Parse a comma-separated keyword list."""
    return tuple(k.strip() for k in text.split(",") if k.strip())


def vector(text: str) -> tuple[float, ...]:
    """Parse --gravity: two or three numbers."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers: {text!r}") from None
    if len(values) not in (2, 3):
        raise argparse.ArgumentTypeError(f"need GX,GY or GX,GY,GZ, got {text!r}")
    return values


def box_bounds(text: str) -> tuple[tuple[float, float], ...]:
    """Parse --box: x0,x1,y0,y1[,z0,z1] in m into (lower, upper) per axis."""
    lower, upper = region_bounds(text)
    return tuple(zip(lower, upper))


def periodic_axes(text: str) -> frozenset[str]:
    """Parse --periodic: axis letters, comma-separated."""
    axes = frozenset(axis.strip() for axis in text.split(",") if axis.strip())
    if not axes or not axes <= {"x", "y", "z"}:
        raise argparse.ArgumentTypeError(f"need axis letters x, y, z separated by commas, got {text!r}")
    return axes


def _plane(args: argparse.Namespace) -> str | None:
    """The readers' plane rule of --plane: auto by default, None for 'none'."""
    from analysis.io.assemble import AUTO

    return AUTO if args.plane in (None, "auto") else None if args.plane == "none" else args.plane


def _check_file_options(args: argparse.Namespace) -> None:
    """Refuse options that the chosen --format does not take, in one line."""
    if args.format == "csv" and (args.walls or args.wall_columns or args.columns or args.timestep is not None):
        args.parser.error("--walls, --wall-columns, --columns and --timestep are for engine files (--format "
                          "lammps, liggghts, mdanalysis); the CSV contacts file has walls as rows with negative j")
    if args.format != "csv" and (args.box is not None or args.periodic is not None):
        args.parser.error("--box and --periodic are for --format csv: an engine file's box and periodic axes are "
                          "in its header")
    if args.periodic is not None and args.box is None:
        args.parser.error("--periodic needs --box X0,X1,Y0,Y1[,Z0,Z1]")
    if args.format == "liggghts" and args.wall_columns:
        args.parser.error("--wall-columns is for lammps and mdanalysis; LIGGGHTS wall dumps are read by --wall-keywords")


def _reader_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of the engine readers (`analysis.io`) that --format takes."""
    common = {"plane": _plane(args), "keep_zero_force": args.keep_zero_force,
              "touching_tolerance": args.touching_tolerance}
    if args.format == "liggghts":
        return common | {"walls": args.walls, "keywords": args.keywords,
                         "wall_keywords": args.wall_keywords or args.keywords, "history": args.history,
                         "first_wall_id": args.first_wall_id}
    return common | {"columns": args.columns, "walls": args.walls, "wall_columns": args.wall_columns}


def frames_from_arguments(args: argparse.Namespace, timesteps=None):
    """The frames of the engine files named by --format, --particles, --contacts and their options.

    Returns an iterator of ``(timestep, snapshot)`` (`analysis.io.assemble.Frame`), lazily.
    """
    reader = READERS[args.format]
    return reader.frames(args.particles, args.contacts, timesteps=timesteps, **_reader_options(args))


def snapshot_from_arguments(args: argparse.Namespace):
    """The snapshot named by --format, --particles, --contacts and their options."""
    _check_file_options(args)
    reader = READERS[args.format]
    if args.format == "csv":
        from analysis.projection import project_to_plane

        box = args.box
        periodic = None if args.periodic is None else [axis in args.periodic for axis in "xyz"[: len(box)]]
        snapshot = reader.read(args.particles, args.contacts, box=box, periodic=periodic,
                               keep_zero_force=args.keep_zero_force, touching_tolerance=args.touching_tolerance)
        return project_to_plane(snapshot, args.plane) if args.plane in PLANES else snapshot
    return reader.read(args.particles, args.contacts, timestep=args.timestep, **_reader_options(args))


def file_labels(snapshot, args: argparse.Namespace) -> tuple[dict, list[str]]:
    """A file route's document keys before the analysis, and the summary's lines about the reading.

    The keys: ``reading`` (the snapshot's `Provenance`, where it says
    anything) and ``force_balance`` (where the check ran). The lines: the
    reading's notes, the 2D unit, the force balance (or why it could not run).
    """
    labels, lines = {}, []
    if snapshot.provenance is not None:
        if snapshot.provenance.to_json():
            labels["reading"] = snapshot.provenance.to_json()
        if snapshot.provenance.timestep is not None:
            lines.append(f"read: timestep {snapshot.provenance.timestep} of {args.particles}")
        lines += [f"note: {note}" for note in snapshot.provenance.notes]
    if snapshot.dimension == 2 and args.thickness is None:
        lines.append("2D: stresses per unit thickness (N/m, disks 1 m thick); --thickness T gives Pa")
    balance = checked_balance(snapshot, args)
    if balance is not None:
        if balance.checked:
            labels["force_balance"] = balance.to_json()
        lines.append(balance.summary())
    return labels, lines


def checked_balance(snapshot, args: argparse.Namespace):
    """The force balance of `snapshot` (`analysis.balance.force_balance`), None with --no-force-check."""
    if not args.force_check:
        return None
    from analysis.balance import TOLERANCE, force_balance

    if args.gravity is not None and len(args.gravity) != snapshot.dimension:
        raise InputError(f"--gravity has {len(args.gravity)} components, the snapshot is {snapshot.dimension}D")
    try:
        return force_balance(snapshot, args.gravity, TOLERANCE if args.force_tolerance is None else args.force_tolerance)
    except ValueError as error:
        raise InputError(f"force balance: {error}") from None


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
    from analysis.runs.runner import AnalysisOptions

    options = AnalysisOptions(alpha=args.alpha, thickness=args.thickness, branching=args.branching,
                              region=args.region, follow_punch=args.follow_punch, viewers=args.viewers,
                              mean_filter=args.mean_filter, step3=args.step3, start=args.start_order,
                              start_seed=args.start_seed, strong_bands=args.strong_bands, volume=args.volume)
    if args.follow_punch and (args.run_folder is None or args.region is None):
        args.parser.error("--follow-punch needs a RUN folder and a --region")
    if args.run_folder is not None:
        if args.particles or args.contacts or args.json or args.dump or args.vtp:
            args.parser.error("give either RUN or --particles/--contacts [--json/--dump/--vtp], not both")
        return _analyze_run(args.run_folder, options, args.workers, args.scheduler)
    if not (args.particles and args.contacts):
        args.parser.error("give a RUN folder, or both --particles and --contacts")
    if args.out_dir is not None:
        if args.format == "csv" or args.json or args.dump or args.vtp or args.timestep is not None:
            args.parser.error("--out-dir (every frame) needs an engine --format (lammps, liggghts, mdanalysis), "
                              "without --json/--dump/--vtp/--timestep")
        return _analyze_frames(args, options)
    return _analyze_one(args, options)


def _analyze_one(args: argparse.Namespace, options) -> int:
    """One snapshot: print its summary, write what --json, --dump and --vtp ask for."""
    from analysis.runs.folder import write_analysis
    from analysis.viewers import write_chains_vtp, write_ovito_dump

    snapshot = snapshot_from_arguments(args)
    labels, lines = file_labels(snapshot, args)
    result = options.analyze(snapshot, args.thickness)
    if args.json:
        write_analysis(args.json, result, labels)  # streamed: the document is never built in memory
    if args.dump:
        write_ovito_dump(args.dump, snapshot, result)
    if args.vtp:
        write_chains_vtp(args.vtp, snapshot, result)
    print(summary(result))
    for line in lines:
        print(line)
    return 0


def _analyze_run(folder: Path, options, workers: int, scheduler: str | None) -> int:
    """Every snapshot of a run folder into RUN/analysis/."""
    from analysis.runs.folder import ANALYSIS_DIR
    from analysis.runs.runner import analyze_run

    rows = analyze_run(folder, options, workers, scheduler)
    _print_rows(rows, folder / ANALYSIS_DIR)
    return 0


def _analyze_frames(args: argparse.Namespace, options) -> int:
    """Every frame of multi-frame engine files into --out-dir (read lazily, 2 x workers frames at a time)."""
    from analysis.runs.runner import ChainAnalysis, engine_frames

    _check_file_options(args)
    frames = frames_from_arguments(args)
    thickness = 1.0 if options.thickness is None else options.thickness
    analysis = ChainAnalysis(options, thickness, args.out_dir)
    labelled = engine_frames(frames, lambda snapshot: file_labels(snapshot, args)[0])
    rows = analysis.run(labelled, args.workers, args.scheduler, batch=max(1, 2 * args.workers))
    _print_rows(rows, args.out_dir)
    for note in getattr(frames, "notes", ()):
        print(f"note: {note}")
    return 0


def _print_rows(rows: list[dict], out: Path) -> None:
    """One line per analysed frame, and where the summary is."""
    from analysis.runs.folder import SUMMARY_FILE

    for row in rows:
        where = f"depth {row['depth_percent']:5.1f}%" if "depth_percent" in row else f"step {row['timestep']}"
        mean = "-" if row["mean_length"] is None else f"{row['mean_length']:.2f}"
        print(f"{where}: highly stressed {100 * row['fraction_high_stress']:.1f}%, "
              f"in chains {100 * row['fraction_in_chains']:.1f}%, {row['n_chains']} chains, mean length {mean}")
    print(f"{len(rows)} snapshots analysed: one JSON each and {SUMMARY_FILE} in {out}")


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
