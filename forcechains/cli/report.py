"""Figures and a report of analysed run folders.

The paper's Section VI from run folders of `forcechains simulate` analysed by `forcechains analyze
RUN`: figures (PNG), report.md and report.html. Several RUNs (seeds of one scene) give mean +-
standard deviation and error bars.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.runs.folder import REPORT_DIR
from forcechains.cli.analyze import alpha_degrees

NAME = "report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains report``."""
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="analysed run folder(s)")
    parser.add_argument("--out", type=Path, help=f"output folder (default: RUN/{REPORT_DIR} of the first RUN)")
    parser.add_argument("--alpha", type=alpha_degrees, metavar="DEG",
                        help="the search angle the analysis must have (default: the analysis' own; the maps "
                        "redraw its chains, so another angle needs `forcechains analyze RUN --alpha DEG` first)")


def run(args: argparse.Namespace) -> int:
    from forcechains.report import build_report

    path = build_report(args.runs, args.out or args.runs[0] / REPORT_DIR, args.alpha)
    print(f"report: {path} (and {path.with_suffix('.html')})")
    return 0
