"""`forcechains analyze`: find the force chains of one snapshot and write JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .finder import ForceChains, find_force_chains
from .io.csvfile import read_csv


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="find force chains in a snapshot",
        description="Particle stress (eq. 1), principal stresses (eqs. 2-4), the strong network "
        "(eq. 5) and the force chains (eqs. 6-7, Section V) of one snapshot given as CSV "
        "(particles: id,x,y[,z],radius; contacts: i,j,fx,fy[,fz][,cx,cy[,cz]], force on i due "
        "to j, negative j for walls). SI units, tension positive.",
    )
    parser.add_argument("--particles", required=True, type=Path, metavar="P.csv", help="particle file")
    parser.add_argument("--contacts", required=True, type=Path, metavar="C.csv", help="contact file")
    parser.add_argument("--alpha", type=alpha_degrees, default=45.0, help="search angle in degrees, 0-90 (default 45)")
    parser.add_argument(
        "--thickness",
        type=float,
        default=1.0,
        help="2D disk thickness in m for V = pi r^2 t (default 1: stress per unit thickness)",
    )
    parser.add_argument("--json", type=Path, metavar="OUT.json", help="write the full result here")
    parser.set_defaults(run=run)


def alpha_degrees(text: str) -> float:
    """Parse --alpha: a number of degrees in [0, 90]."""
    try:
        alpha = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= alpha <= 90.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 90 degrees, got {text}")
    return alpha


def run(args: argparse.Namespace) -> int:
    snapshot = read_csv(args.particles, args.contacts)
    result = find_force_chains(snapshot, alpha=args.alpha, thickness=args.thickness)
    if args.json:
        write_json(result, args.json)
    print(summary(result))
    return 0


def write_json(result: ForceChains, path: Path) -> None:
    """Write `result.to_json()` atomically (temporary file, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(json.dumps(result.to_json()))
    temporary.replace(path)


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
