"""Compare two analyses side by side.

Compare two analyses of the same scene (run folders analysed by `forcechains analyze RUN`, or JSON
files of `forcechains analyze --json`): chain statistics side by side, a two-sample test of the
chain lengths, and the per-particle Jaccard agreement where ids match.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

NAME = "compare"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains compare``."""
    parser.add_argument("a", type=Path, metavar="A", help="run folder or analysis JSON")
    parser.add_argument("b", type=Path, metavar="B", help="run folder or analysis JSON")
    parser.add_argument("--out", type=Path, default=Path("compare.md"), help="Markdown report (default compare.md)")
    parser.add_argument("--plot", type=Path, help="PNG plot (default: the --out name with .png)")
    parser.add_argument("--json", type=Path, help="the comparison as JSON, for machines")


def run(args: argparse.Namespace) -> int:
    from analysis.runs.compare import compare, markdown
    from forcechains.figures.compare import plot

    comparison = compare(args.a, args.b)
    text = markdown(comparison)
    args.out.write_text(text)
    plot(comparison, args.plot or args.out.with_suffix(".png"))
    if args.json:
        args.json.write_text(json.dumps(comparison, indent=1))
    print(text)
    return 0
