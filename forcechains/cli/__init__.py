"""The `forcechains` command line: one entry point, one module per subcommand.

Each subcommand module has its name (``NAME``), its help (the module
docstring: the first line for ``forcechains --help``, the rest for
``forcechains NAME --help``), ``add_arguments(parser)`` and ``run(args)``,
which returns an exit status. A subcommand module imports at its top only
what its parser needs, so that ``forcechains --help`` and each subcommand
start fast; its handler imports the rest. Bad input (`analysis.InputError`)
ends with one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from analysis.errors import InputError

from . import analyze, compare, crosscheck, export, pipeline, report, simulate, study, track

SUBCOMMANDS = (analyze, simulate, pipeline, track, compare, report, study, crosscheck, export)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="forcechains",
        description="Granular punch simulations (LAMMPS, LIGGGHTS, YADE) and the force-chain "
        "finder of Peters et al., Phys. Rev. E 72, 041307 (2005).",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in SUBCOMMANDS:
        summary, _, description = module.__doc__.partition("\n")
        command = subparsers.add_parser(module.NAME, help=summary[:1].lower() + summary[1:].rstrip("."), description=description.strip(),
                                        formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(command)
        command.set_defaults(run=module.run, parser=command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except InputError as error:
        print(f"forcechains {args.command}: error: {error}", file=sys.stderr)
        return 2
