"""`forcechains report RUN [RUN ...]`: the paper's figures and tables of analysed run folders (`forcechains.report`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from analysis.run_folder import REPORT_DIR


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="figures and a report of analysed run folders",
        description="The paper's Section VI from run folders of `forcechains simulate` analysed by "
        "`forcechains analyze RUN`: figures (PNG), report.md and report.html. Several RUNs (seeds of one "
        "scene) give mean +- standard deviation and error bars.",
    )
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="analysed run folder(s)")
    parser.add_argument("--out", type=Path, help=f"output folder (default: RUN/{REPORT_DIR} of the first RUN)")
    parser.add_argument("--alpha", type=float, default=45.0, help="search angle for the maps, degrees (default 45)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from forcechains.report import build_report

    path = build_report(args.runs, args.out or args.runs[0] / REPORT_DIR, args.alpha)
    print(f"report: {path} (and {path.with_suffix('.html')})")
    return 0
