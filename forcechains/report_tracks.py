"""The report's "Chains through time" section, from the ``RUN/tracks/`` that `forcechains track` writes.

The paper sees the number of chains fall as the punch advances and suggests
it "could be due to existing chains breaking down as the punch compresses".
The section answers that from the tracks of each run folder of the report
that has them, whole bed and under the punch: per transition between
consecutive depths, the change in the number of chains split into the
contributions of chains ending, splitting, beginning, merging and
rearranging (they add up to it exactly); their sums over the indentation;
the survival of the first depth's chains to the last depth, the mean track
lifetime and the matching rate (share of chains continued at the next
depth); the figures of the first run; and a sentence that reads the sums.
Several run folders (seeds) give mean +- standard deviation, and the change
is judged against its seed-to-seed spread.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from analysis.runs.folder import TRACK_FIGURES, TRACKS_DIR, UNDER_PUNCH_DIR
from analysis.runs.tracks import has_tracks, pooled_matching_rate, read_track_table, read_tracking

PARTS = ((False, "whole bed"), (True, "under the punch"))
"""(under_punch, name) of the two trackings of a run."""
PLACES = {"whole bed": "In the whole bed", "under the punch": "Under the punch"}
CONTRIBUTIONS = (("from_ends", "ends"), ("from_splits", "splits"), ("from_begins", "begins"),
                 ("from_merges", "merges"), ("from_rearranges", "rearranges"))
"""events.csv column -> heading of the five contributions to the change in the number of chains."""
BREAKDOWN, FORMATION = ("from_ends", "from_splits"), ("from_begins", "from_merges")
"""Chains ending or splitting (existing chains breaking down) and chains beginning or merging."""
RATE = ("{:.2f}",) * 3
"""`_cell` formats of a share or a mean: two decimals for one run, the mean and the spread."""
PERCENT = ("{:.0f}",) * 3


def _cell(values: list[float], one: str, mean: str = "{:.1f}", spread: str = "{:.1f}") -> str:
    """One run's value in format `one`, or mean +- standard deviation over runs; ``-`` where there is none."""
    values = [v for v in values if v is not None and not np.isnan(v)]
    if not values:
        return "-"
    if len(values) == 1:
        return one.format(values[0] + 0.0)
    return f"{mean.format(np.mean(values) + 0.0)} +- {spread.format(np.std(values, ddof=1))}"


def _signed(values: list[float]) -> str:
    """A count or a change with its sign (`_cell`): ``+3``, or ``-2.7 +- 1.5`` over seeds."""
    return _cell(values, "{:+.0f}", "{:+.1f}")


def _sums(events: dict[str, np.ndarray]) -> dict[str, float]:
    """Over the indentation: each contribution, breakdown, formation, the change, ends and begins per chain."""
    sums = {key: float(np.sum(events[key])) for key, _ in CONTRIBUTIONS}
    chains = float(np.sum(events["n_chains_from"]))
    return {
        **sums,
        "breakdown": sum(sums[key] for key in BREAKDOWN),
        "formation": sum(sums[key] for key in FORMATION),
        "change": float(np.sum(events["change"])),
        "ends_share": float(np.sum(events["ends"])) / chains if chains else np.nan,
        "begins_share": float(np.sum(events["begins"])) / chains if chains else np.nan,
        **{key: float(np.sum(events[key])) for key in ("ends_leaving", "begins_entering", "ends", "begins")
           if key in events},
    }


def _transition_table(runs: list[dict[str, np.ndarray]], crossings: bool) -> list[str]:
    """Markdown rows: one per transition (keyed by its depths), the runs that have it averaged."""
    extra = (("ends_leaving", "ends leaving"), ("begins_entering", "begins entering")) if crossings else ()
    columns = (*CONTRIBUTIONS, ("change", "change"), *extra)
    lines = ["| depth % | chains | " + " | ".join(name for _, name in columns) + " | matching rate |",
             "|---|---:|" + "---:|" * (len(columns) + 1)]
    keys = sorted({(round(a, 6), round(b, 6)) for events in runs for a, b in zip(events["label_from"], events["label_to"])})
    for key in keys:
        rows = [{name: events[name][k] for name in events}
                for events in runs for k in np.flatnonzero((np.round(events["label_from"], 6) == key[0])
                                                           & (np.round(events["label_to"], 6) == key[1]))]
        chains = (_cell([row["n_chains_from"] for row in rows], "{:.0f}") + " -> "
                  + _cell([row["n_chains_to"] for row in rows], "{:.0f}"))
        cells = [_signed([row[name] for row in rows]) if name.startswith("from_") or name == "change"
                 else _cell([row[name] for row in rows], "{:.0f}") for name, _ in columns]
        rate = _cell([row["matching_rate"] for row in rows], *RATE)
        lines.append(f"| {100 * key[0]:g}-{100 * key[1]:g} | {chains} | " + " | ".join(cells) + f" | {rate} |")
    return lines


def _answer(where: str, sums: list[dict[str, float]]) -> str:
    """The sentence that reads the sums of one part (whole bed or under the punch) against the conjecture."""
    net = [s["change"] for s in sums]
    spread = np.std(net, ddof=1) if len(net) > 1 else None
    mean = float(np.mean(net))
    if spread is not None and abs(mean) <= spread:
        trend, falls = f"does not change beyond the seed spread ({_signed(net)})", False
    elif mean < 0:
        trend, falls = f"falls ({_signed(net)})", True
    else:
        trend, falls = f"{'rises' if mean > 0 else 'does not change'} ({_signed(net)})", False
    breakdown, formation = [s["breakdown"] for s in sums], [s["formation"] for s in sums]
    text = (f"{PLACES[where]}, the number of chains {trend} over the indentation: chains ending or "
            f"splitting change it by {_signed(breakdown)}, chains beginning or merging by {_signed(formation)}, "
            f"rearrangements by {_signed([s['from_rearranges'] for s in sums])}; from one depth to the next, "
            f"{_cell([100 * s['ends_share'] for s in sums], *PERCENT)}% of the chains end and new ones amounting to "
            f"{_cell([100 * s['begins_share'] for s in sums], *PERCENT)}% of them begin. ")
    if falls and np.mean(breakdown) < 0 and np.mean(breakdown) <= mean:
        text += ("So the fall comes from existing chains breaking down faster than new ones form, as the paper "
                 "suggests.")
    elif falls:
        text += ("So the fall is not carried by chains breaking down alone: beginning, merging and rearranging "
                 "lower the count too.")
    else:
        text += ("So there is no fall to explain: chains break down all along, but at least as many form, and "
                 "these numbers do not support the paper's conjecture here.")
    if "ends_leaving" in sums[0]:
        text += (f" Of the ends under the punch ({_cell([s['ends'] for s in sums], '{:.0f}')}), "
                 f"{_cell([s['ends_leaving'] for s in sums], '{:.0f}')} are chains leaving the window (their chain "
                 f"goes on in the bed), and of the begins ({_cell([s['begins'] for s in sums], '{:.0f}')}), "
                 f"{_cell([s['begins_entering'] for s in sums], '{:.0f}')} are chains entering it.")
    if len(sums) == 1:
        text += " (One run: no seed spread to judge the change by.)"
    return text


def tracks_section(folders: list[Path], out: Path) -> tuple[list[str], list[Path]]:
    """The section's Markdown lines and its figures (copied into `out`); nothing when no folder has tracks.

    Parameters
    ----------
    folders : list of Path
        The report's run folders; those with ``RUN/tracks/events.csv`` count.
    out : Path
        The report folder: the first tracked run's figures are copied there
        as ``tracks-age-map.png``, ``tracks-events.png``,
        ``tracks-under-punch-age-map.png`` and ``tracks-under-punch-events.png``.
    """
    tracked = [folder for folder in folders if has_tracks(folder)]
    if not tracked:
        return [], []
    settings = read_tracking(tracked[0])
    window = settings["window"]
    lines = ["## Chains through time", "",
             f"Tracks of {len(tracked)} run folder{'s' if len(tracked) > 1 else ''} (`forcechains track`; "
             f"docs/method/tracking.md): chains of consecutive depths are related when they share at least "
             f"{settings['min_overlap']:g} of the shorter one's particles; {window['rule']} ("
             + ("the report's window" if window["default"] else "a window given with --region")
             + (", moving down with the punch" if window["follow_punch"] else ", fixed") + ")."
             + (" The chains are those of a region analysis (`forcechains analyze --region`)."
                if settings.get("analysis_region") else ""), ""]
    missing = [folder for folder in folders if folder not in tracked]
    if missing:
        lines += ["**Missing:** no tracks in " + ", ".join(f"`{f}`" for f in missing)
                  + f" (`forcechains track RUN` makes them); the section shows {len(tracked)} run(s).", ""]
    summary = ["| | survival to the last depth | mean lifetime (snapshots) | tracks | matching rate |",
               "|---|---:|---:|---:|---:|"]
    totals = ["| | " + " | ".join(name for _, name in CONTRIBUTIONS)
              + " | ending or splitting | beginning or merging | change |", "|---|" + "---:|" * 8]
    answers = []
    for under, where in PARTS:
        events = [read_track_table(folder, "events.csv", under) for folder in tracked]
        lifetimes = [read_track_table(folder, "lifetimes.csv", under) for folder in tracked]
        survival = [read_track_table(folder, "survival.csv", under)["survival"][-1] for folder in tracked]
        sums = [_sums(run) for run in events]
        lines += [f"### Change in the number of chains, {where}", ""] + _transition_table(events, under) + [""]
        totals.append(f"| {where} | " + " | ".join(_signed([s[key] for s in sums]) for key, _ in CONTRIBUTIONS) + " | "
                      + " | ".join(_signed([s[key] for s in sums]) for key in ("breakdown", "formation", "change"))
                      + " |")
        rates = [pooled_matching_rate(run) for run in events]
        mean_lifetimes = [float(np.mean(t["lifetime"])) if t["lifetime"].size else np.nan for t in lifetimes]
        summary.append(f"| {where} | " + " | ".join((
            _cell(survival, *RATE), _cell(mean_lifetimes, *RATE), _cell([t["track"].size for t in lifetimes], "{:.0f}"),
            _cell([np.nan if rate is None else rate for rate in rates], *RATE))) + " |")
        answers.append(_answer(where, sums))
    lines += ["### Over the indentation", "", "Sums over every transition (they add up to the change in the number "
              "of chains from the first depth to the last):", ""] + totals + [""] + summary + [""]
    lines += ["Survival: the share of the first depth's tracks still present at the last depth. Lifetime: the "
              "snapshots a track spans (tracks reaching the last depth are cut there, so the mean is a lower "
              "bound). Matching rate: the share of chains continued at the next depth; it depends on the snapshot "
              "spacing (docs/method/tracking.md).", ""]
    lines += ["**The paper's conjecture** (the number of chains falls 'due to existing chains breaking down as the "
              "punch compresses'):", ""] + [f"* {answer}" for answer in answers] + [""]
    figures = []
    for under, _ in PARTS:
        source = tracked[0] / TRACKS_DIR / (UNDER_PUNCH_DIR if under else "")
        for name in TRACK_FIGURES:
            target = out / f"tracks-{UNDER_PUNCH_DIR + '-' if under else ''}{name}"
            shutil.copyfile(source / name, target)
            figures.append(target)
    lines += [f"![{figure.stem}]({figure.name})" for figure in figures] + [""]
    return lines, figures
