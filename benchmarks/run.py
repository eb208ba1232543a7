"""`make bench`: one Markdown table of this commit's numbers against the previous commit's.

    python -m benchmarks.run [--save-baseline] [--runs 5] [--large-runs 3]

Prints the table and writes it to ``build/bench.md``. Its rows: start-up
(`benchmarks.startup_bench`), ``forcechains analyze`` end to end (`benchmarks.cli_bench`), the
peer's fixed numbers and ours against them, read and find in process (`benchmarks.analysis_bench`)
and the workflow driver against plain LAMMPS (`benchmarks.workflow_bench`, on
``BENCH_SCENE``, default ``inputs/punch-tiny.toml``). The inputs are LIGGGHTS dumps of synthetic
packings (`devtools.dumps`), written on the first run (about a minute), then reused.

``--save-baseline`` also writes the numbers to ``benchmarks/baseline.json``: commit it with the
change measured, and the next commit's ``make bench`` compares against it. About 6-8 minutes with
one of the two cores busy. ``benchmarks/README.md`` says how to read the table.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import time
from pathlib import Path

from benchmarks import analysis_bench, cli_bench, processes, startup_bench, workflow_bench
from devtools.dumps import liggghts_dumps
from benchmarks.table import Row, load_baseline, markdown, save_baseline

OUTPUT = processes.ROOT / "build" / "bench.md"
BASELINE = processes.ROOT / "benchmarks" / "baseline.json"
PEER = {38_849: (0.61, 26e6), 400_000: (5.5, 229e6), 2_000_000: (32.0, 1.13e9)}
"""The C++ Force-Chain Finder's wall seconds and peak RSS bytes (LIGGGHTS dumps, alpha 45), measured elsewhere."""
PEER_TARGET = {2_000_000: 3.0}
"""Throughput against the peer, end to end (the issue's goal 4)."""


def peer_rows(end_to_end: list[Row]) -> list[Row]:
    """The peer's fixed numbers, and its wall time over ours (warm) at each size."""
    walls = {row.key: row.samples for row in end_to_end}
    rows = []
    for n, (wall, memory) in PEER.items():
        rows += [Row(f"peer.{n}", f"peer (C++ Force-Chain Finder) {n:,}: wall / peak RSS (fixed)",
                     text=f"{wall:g} s / {memory / 1e6:.0f} MB"),
                 Row(f"peer.{n}.speedup", f"`analyze` {n:,}, warm, against the peer (peer wall / ours)", "x",
                     [wall / ours for ours in walls[f"analyze.{n}.warm.wall"]], better="higher", target=PEER_TARGET.get(n))]
    return rows


def about() -> dict[str, str]:
    """The commit (``+dirty`` with uncommitted changes but the baseline), date, machine and load."""
    git = lambda *words: subprocess.run(["git", *words], cwd=processes.ROOT, capture_output=True,  # noqa: E731
                                        text=True).stdout.strip()
    changed = [line for line in git("status", "--porcelain").splitlines() if not line.endswith(BASELINE.name)]
    return {"commit": git("rev-parse", "--short", "HEAD") + ("+dirty" if changed else ""),
            "date": time.strftime("%Y-%m-%d %H:%M"), "machine": f"{platform.node()}, {os.cpu_count()} cores",
            "load": " ".join(f"{value:.1f}" for value in os.getloadavg())}


def previous(baseline: dict) -> str:
    """The line that says what the previous column is."""
    if "commit" not in baseline:
        return f"Previous: none ({BASELINE.relative_to(processes.ROOT)} not found)."
    return (f"Previous: {baseline['commit']}, {baseline['date']}, load average {baseline['load']} at the start, from "
            f"{BASELINE.relative_to(processes.ROOT)}.")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.run", description=__doc__.splitlines()[0])
    parser.add_argument("--save-baseline", action="store_true", help=f"also write the numbers to {BASELINE.name}")
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per small measurement; default 5")
    parser.add_argument("--large-runs", type=int, default=3, help="fresh processes at 400k and 2M; default 3")
    args = parser.parse_args(argv)
    started, before = time.perf_counter(), about()
    processes.check_tree()
    runs = {cli_bench.PAPER_SIZE: args.runs, 400_000: args.large_runs, 2_000_000: args.large_runs}
    for n in (analysis_bench.WARM_UP, *runs):
        liggghts_dumps(n)
    end_to_end = cli_bench.measure(runs, args.runs)
    sections = [
        ("start-up", startup_bench.measure(args.runs)),
        ("`forcechains analyze` end to end", end_to_end),
        ("against the peer", peer_rows(end_to_end)),
        ("in process", analysis_bench.measure(runs)),
        ("workflow", workflow_bench.rows(Path(os.environ.get("BENCH_SCENE", "inputs/punch-tiny.toml")))),
    ]
    baseline = load_baseline(BASELINE)
    after = about()
    lines = [f"# Benchmarks: {before['commit']}, {before['date']}, {before['machine']}, load average "
             f"{before['load']} at the start, {after['load']} at the end, {time.perf_counter() - started:.0f} s",
             "", previous(baseline) + " How to read it: benchmarks/README.md.", ""]
    lines += markdown(sections, baseline["rows"])
    OUTPUT.parent.mkdir(exist_ok=True)
    OUTPUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    if args.save_baseline:
        save_baseline(BASELINE, [row for _, rows in sections for row in rows], {**before, "load_end": after["load"]})
        print(f"\nbaseline written to {BASELINE}")


if __name__ == "__main__":
    main()
