"""Track force chains from one snapshot depth to the next.

Follow every chain of an analysed run folder (RUN/analysis/, so `forcechains analyze RUN` first)
through its depths, in the whole bed and under the punch, and write RUN/tracks/ (tracks.csv,
events.csv, lifetimes.csv, survival.csv, particles.csv, age-map.png, events.png) and
RUN/tracks/under-punch/ (the same for the chains under the punch). The rules: docs/method/tracking.md.

    forcechains track RUN [RUN ...] [--min-overlap 0.5]
    forcechains track RUN --region 0.04,0.06,0.02,0.05 --follow-punch     # another window under the punch

Chains of consecutive depths are related when they share at least --min-overlap of the shorter
one's particles; a chain is under the punch at a depth when more than half of its particles'
centres lie in the window (default: the report's, three punch widths wide and deep, moving down
with the punch).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from forcechains.cli.analyze import region_bounds
from forcechains.cli.arguments import number_between

NAME = "track"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``forcechains track``."""
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="analysed run folder(s)")
    parser.add_argument("--min-overlap", type=overlap_fraction, default=0.5, metavar="F",
                        help="share of the shorter chain's particles two chains of consecutive depths must share "
                        "to be related, 0-1 (default 0.5)")
    parser.add_argument("--region", type=region_bounds, metavar="X0,X1,Y0,Y1",
                        help="the window under the punch at depth 0 (m; default: the report's, three punch widths "
                        "wide and deep, following the punch)")
    parser.add_argument("--follow-punch", action="store_true",
                        help="with --region: move the window down with the punch (depth x bed height)")
    parser.add_argument("--age-depth", type=float, metavar="D",
                        help="depth of the age maps, a fraction of the bed height (default: the deepest)")


def overlap_fraction(text: str) -> float:
    """Parse --min-overlap: a number in [0, 1]."""
    return number_between(text, 0.0, 1.0)


def run(args: argparse.Namespace) -> int:
    from analysis.runs.tracks import track_run, write_run_tracks
    from forcechains.figures.tracks import draw_run_tracks

    if args.follow_punch and args.region is None:
        args.parser.error("--follow-punch needs a --region (the default window follows the punch already)")
    follow = args.follow_punch or args.region is None
    for folder in args.runs:
        tracks = track_run(folder, args.min_overlap, args.region, follow)
        out = write_run_tracks(tracks)
        draw_run_tracks(tracks, args.age_depth)
        print(summary(tracks))
        print(f"{folder}: tracks of {tracks.whole.labels.shape[0]} depths in {out} (under the punch: "
              f"{out.name}/under-punch)")
    return 0


def summary(tracks) -> str:
    """Two lines, whole bed and under the punch: chains, tracks, matching rate, the change and its parts."""
    from analysis.runs.tracks import pooled_matching_rate

    lines = []
    for where, result in (("whole bed", tracks.whole), ("under the punch", tracks.under)):
        events = result.events
        rate = pooled_matching_rate(events)
        rate_text = "-" if rate is None else f"{rate:.2f}"
        parts = ", ".join(f"{name.removeprefix('from_')} {int(events[name].sum()):+d}"
                          for name in ("from_ends", "from_splits", "from_begins", "from_merges", "from_rearranges"))
        lines.append(f"{where}: {result.rows['step'].shape[0]} chains in {result.lifetimes['track'].shape[0]} tracks, "
                     f"matching rate {rate_text}; chains {int(events['n_chains_from'][0])} -> {int(events['n_chains_to'][-1])} "
                     f"({int(events['change'].sum()):+d} = {parts})")
    return "\n".join(lines)
