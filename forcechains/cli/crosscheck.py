"""The same scene in two or more engines: do the statistics agree? Or one state in each: the same forces?

Simulate and analyse SCENE in each engine (--engines, default lammps,liggghts; the scene's [contact] model
one they all run: "matched" for LAMMPS and LIGGGHTS, "viscoelastic" with YADE too) for each seed, compare
them depth by depth and write OUT/crosscheck.md and OUT/crosscheck.json. With --same-state RUN: load the
bed of RUN's snapshot at --depth into each engine at rest and compare the forces of the first evaluation
and after one step (same-state.json, same-state.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "crosscheck"


def engine_list(text: str) -> tuple[str, ...]:
    """Parse --engines: comma-separated engine names."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if len(names) < 2 or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"need two or more different engines, e.g. lammps,yade; got {text!r}")
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains crosscheck``."""
    parser.add_argument("scene", type=Path, nargs="?", help="scene file whose [contact] model every engine runs")
    parser.add_argument("--engines", type=engine_list, default=("lammps", "liggghts"), metavar="A,B[,C]",
                        help="engines to compare, the first the reference (default lammps,liggghts)")
    parser.add_argument("--out", type=Path, help="folder of the runs and the summary (default runs/crosscheck; "
                        "with --same-state RUN/same-state)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="fill-grid seeds (default 1 2 3)")
    parser.add_argument("--ranks", type=int, default=1, help="MPI ranks of the LIGGGHTS runs")
    parser.add_argument("--same-state", type=Path, metavar="RUN",
                        help="compare the forces of RUN's bed in each engine instead (forcechains.same_state)")
    parser.add_argument("--depth", type=float, default=0.0, help="--same-state: the snapshot depth (default 0)")


def run(args: argparse.Namespace) -> int:
    if args.same_state is not None:
        if args.scene is not None:
            args.parser.error("give SCENE or --same-state RUN, not both")
        from forcechains.same_state import same_state

        out = args.out or args.same_state / "same-state"
        same_state(args.same_state, list(args.engines), args.depth, out)
        print((out / "same-state.md").read_text(), end="")
        return 0
    if args.scene is None:
        args.parser.error("give a SCENE file, or --same-state RUN")
    from forcechains.crosscheck import crosscheck

    out = args.out or Path("runs/crosscheck")
    crosscheck(args.scene, out, args.seeds, args.ranks, args.engines)
    print((out / "crosscheck.md").read_text(), end="")
    return 0
