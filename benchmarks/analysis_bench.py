"""Reading and finding separately, in process: time and peak memory per particle, and the reference.

    python -m benchmarks.analysis_bench [--runs 3]

Each run is a fresh process of this tree (`PROBE`) that reads and analyses a 1,000-particle dump
first (kernels loaded, pyarrow's threads and the allocator warm), takes its resident size as the
baseline, then times ``read_liggghts`` on the dumps of `devtools.dumps` and
``find_force_chains`` (alpha 45 degrees; the median of `CALLS` calls) on what it read. Memory is
the peak resident size (``VmHWM``, reset through ``/proc/self/clear_refs``) during the read over the
baseline, and during the first find over the size before it (its input excluded), per particle.
At 38,849 particles the same process also times `analysis.reference.reference_force_chains` on
the same snapshot, once: the fast path against it is a ratio. The sizes are taken in turn, round
after round; medians over the processes.
"""

from __future__ import annotations

import argparse
import json

from benchmarks import processes
from devtools.dumps import liggghts_dumps
from benchmarks.table import Row, markdown

PAPER_SIZE = 38_849
SIZES = (PAPER_SIZE, 400_000, 2_000_000)
WARM_UP = 1_000
CALLS = 3

PROBE = r"""
import json, sys, time
from analysis import find_force_chains
from analysis.io.liggghts import read_liggghts
from analysis.reference import reference_force_chains

from devtools.procfs import reset_peak, status

def timed(work):
    reset_peak()
    start = time.perf_counter()
    value = work()
    return value, time.perf_counter() - start, status('VmHWM:')

atoms, pairs, warm_atoms, warm_pairs, calls, reference = sys.argv[1:7]
find_force_chains(read_liggghts(warm_atoms, warm_pairs), alpha=45.0)
baseline = status('VmRSS:')
snapshot, read, read_peak = timed(lambda: read_liggghts(atoms, pairs))
before = status('VmRSS:')
finds = [timed(lambda: find_force_chains(snapshot, alpha=45.0)) for _ in range(int(calls))]
out = {"n": snapshot.n_particles, "read": read, "read_peak": read_peak - baseline,
       "find": sorted(t for _, t, _ in finds)[len(finds) // 2], "find_peak": finds[0][2] - before}
if reference == "yes":
    out["reference"] = timed(lambda: reference_force_chains(snapshot, alpha=45.0))[1]
print(json.dumps(out))
"""


def probe(n_particles: int, reference: bool = False) -> dict:
    """One fresh `PROBE` process on the dumps of `n_particles`; its JSON (seconds, bytes)."""
    atoms, pairs = liggghts_dumps(n_particles)
    warm_atoms, warm_pairs = liggghts_dumps(WARM_UP)
    arguments = [str(atoms), str(pairs), str(warm_atoms), str(warm_pairs), str(CALLS), "yes" if reference else "no"]
    return json.loads(processes.run(["-c", PROBE, *arguments]).stdout.splitlines()[-1])


def measure(runs: dict[int, int]) -> list[Row]:
    """Rows: read and find seconds and bytes per particle at each size, the fast path against the reference.

    Parameters
    ----------
    runs : dict
        Fresh processes per particle count (median); the reference runs at `PAPER_SIZE` when it is there.
    """
    results: dict[int, list[dict]] = {n: [] for n in runs}
    for k in range(max(runs.values())):
        for n, count in runs.items():
            if k < count:
                results[n].append(probe(n, reference=n == PAPER_SIZE))
    rows = []
    for n, found in results.items():
        rows += [
            Row(f"inprocess.{n}.read", f"in process {n:,}: read (`read_liggghts`)", "s", [r["read"] for r in found],
                target=2.0 if n == 2_000_000 else None),
            Row(f"inprocess.{n}.find", f"in process {n:,}: find (`find_force_chains`)", "s", [r["find"] for r in found]),
            Row(f"inprocess.{n}.find_rate", f"in process {n:,}: find, particles per second", "M particles/s",
                [r["n"] / r["find"] / 1e6 for r in found], better="higher", target=3.0 if n == 400_000 else None),
            Row(f"inprocess.{n}.read_peak", f"in process {n:,}: read, peak memory per particle", "B/particle",
                [r["read_peak"] / r["n"] for r in found]),
            Row(f"inprocess.{n}.find_peak", f"in process {n:,}: find, peak memory per particle (input excluded)",
                "B/particle", [r["find_peak"] / r["n"] for r in found]),
        ]
    if PAPER_SIZE in results:
        rows.append(Row("inprocess.38849.reference", f"fast path against the reference at {PAPER_SIZE:,} "
                        "(reference s / find s)", "x", [r["reference"] / r["find"] for r in results[PAPER_SIZE]],
                        better="higher"))
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.analysis_bench", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="fresh processes per size (median); default 3")
    args = parser.parse_args(argv)
    print("\n".join(markdown([("in process", measure(dict.fromkeys(SIZES, args.runs)))], {})))


if __name__ == "__main__":
    main()
