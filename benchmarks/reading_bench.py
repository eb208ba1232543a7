"""Reading LIGGGHTS dumps, finding chains and writing the JSON: time and peak memory, each in a fresh process.

    python -m benchmarks.reading_bench [--sizes 38849 400000 2000000] [--runs 3] [--root DIR ...] [--json dict]

The inputs are LIGGGHTS-format dumps of `analysis.testing.synthetic_packing`
(`liggghts_dumps`): a per-atom dump ``ITEM: ATOMS id type x y z ix iy iz vx
vy vz fx fy fz omegax omegay omegaz radius`` and a ``compute pair/gran/local
id pos delta force`` local dump (``p1x p1y p1z p2x p2y p2z id1 id2 periodic
fx fy fz overlap``), values written with ``%g`` as LIGGGHTS does (ids as
integers: at 2M particles ``%g`` ids would be refused), a box periodic in x
and y. They are written once into `CACHE` and reused.

Each measurement is one fresh process (`PROBE`) that imports the reader,
the finder and the JSON writer, runs the whole pipeline once on a small dump
(so that the kernels, pyarrow's thread pool and the allocators are warm),
takes its resident size as the baseline, then times the three phases:
``read_liggghts``, ``find_force_chains`` (alpha 45 degrees) and
``write_analysis``, resetting the peak resident size (``VmHWM``, through
``/proc/self/clear_refs``) before each. Reported per phase: wall and CPU
seconds (``time.process_time``, steadier than the wall time on a busy
machine) and the peak over the baseline; and the whole process' peak (``VmHWM`` of the
entire run, imports included). Medians over ``--runs`` processes; with
several ``--root`` checkouts the runs alternate between them, so that the
load of the machine hits each alike.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from statistics import median

from devtools.dumps import CACHE, liggghts_dumps

ROOT = Path(__file__).resolve().parents[1]
SIZES = (38_849, 400_000, 2_000_000)
WARM_UP = 1_000

PROBE = r"""
import json, sys, time
sys.path.insert(0, sys.argv[1])
from pathlib import Path
atoms, pairs, warm_atoms, warm_pairs, out, mode = sys.argv[2:8]
out = Path(out)
from devtools.procfs import reset_peak, status
import analysis
from analysis import find_force_chains
from analysis.io.liggghts import read_liggghts
from analysis.runs.folder import write_analysis
assert analysis.__file__.startswith(sys.argv[1]), analysis.__file__
def phases(atoms, pairs):
    times, cpu, peaks = {}, {}, {}
    def phase(name, work):
        reset_peak()
        start, start_cpu = time.perf_counter(), time.process_time()
        value = work()
        times[name], cpu[name] = time.perf_counter() - start, time.process_time() - start_cpu
        peaks[name] = status('VmHWM:')
        return value
    snapshot = phase('read', lambda: read_liggghts(atoms, pairs))
    result = phase('find', lambda: find_force_chains(snapshot, alpha=45.0))
    document = result if mode == 'result' else None
    phase('json', lambda: write_analysis(out, document or result.to_json()))
    return times, cpu, peaks, snapshot.n_particles, snapshot.pairs.shape[0]
phases(warm_atoms, warm_pairs)
whole_before = status('VmHWM:')
baseline = status('VmRSS:')
times, cpu, peaks, n, m = phases(atoms, pairs)
print(json.dumps({"times": times, "cpu": cpu, "peaks": {k: v - baseline for k, v in peaks.items()},
                  "baseline": baseline, "whole": max(whole_before, *peaks.values()), "n": n, "m": m}))
"""


def probe(root: Path, n_particles: int, mode: str = "result") -> dict:
    """One fresh process running `PROBE` on the dumps of `n_particles` with the checkout at `root`.

    Parameters
    ----------
    root : Path
        Checkout whose ``analysis`` package is measured (its C kernels built).
    n_particles : int
    mode : {"result", "dict"}
        ``write_analysis(path, result)`` (streamed) or ``write_analysis(path, result.to_json())``.

    Returns
    -------
    dict
        ``times`` (s) and ``peaks`` (bytes over the baseline) per phase, the
        ``baseline`` and ``whole`` process peak (bytes), ``n`` and ``m``.
    """
    atoms, pairs = liggghts_dumps(n_particles)
    warm_atoms, warm_pairs = liggghts_dumps(WARM_UP)
    out = CACHE / f"analysis-{os.getpid()}.json"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    command = [sys.executable, "-c", PROBE, str(root), str(atoms), str(pairs), str(warm_atoms), str(warm_pairs),
               str(out), mode]
    done = subprocess.run(command, cwd=root, env=env, capture_output=True, text=True)
    out.unlink(missing_ok=True)
    if done.returncode != 0:
        raise RuntimeError(f"{root}: probe failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


PHASES = ("read", "find", "json")


def table(results: dict[tuple[str, int], list[dict]]) -> list[str]:
    """Markdown rows: per checkout and size the medians of the runs (wall / CPU s, MB over the baseline, whole MB)."""
    mb = 1e-6
    lines = ["| checkout | particles | contacts | read s | find s | JSON s | read MB | find MB | JSON MB "
             "| pipeline MB over baseline | baseline MB | whole-process peak MB |", "|" + " --- |" * 12]
    for (root, n), runs in results.items():
        times = [f"{median(r['times'][k] for r in runs):.2f} / {median(r['cpu'][k] for r in runs):.2f}" for k in PHASES]
        peaks = [f"{median(r['peaks'][k] for r in runs) * mb:.0f}" for k in PHASES]
        pipeline = median(max(r["peaks"].values()) for r in runs) * mb
        lines.append(f"| {root} | {runs[0]['n']:,} | {runs[0]['m']:,} | {' | '.join(times)} | {' | '.join(peaks)} "
                     f"| {pipeline:.0f} | {median(r['baseline'] for r in runs) * mb:.0f} "
                     f"| {median(r['whole'] for r in runs) * mb:.0f} |")
    return lines


def main() -> None:
    """Measure every size with every checkout (alternating) and print the Markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--root", type=Path, nargs="+", default=[ROOT], help="checkouts to measure, alternating")
    parser.add_argument("--json", choices=("result", "dict"), nargs="+", default=["result"],
                        help="per --root: write_analysis(path, result) or (path, result.to_json())")
    args = parser.parse_args()
    modes = args.json * len(args.root) if len(args.json) == 1 else args.json
    results: dict[tuple[str, int], list[dict]] = {}
    for n in args.sizes:
        for _ in range(args.runs):
            for root, mode in zip(args.root, modes):
                results.setdefault((f"{root} ({mode})", n), []).append(probe(root, n, mode))
    print("\n".join(table(results)))


if __name__ == "__main__":
    main()
