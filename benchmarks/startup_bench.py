"""Start-up cost of the analysis: import, first `find_force_chains`, and throughput, each in a fresh process.

    python -m benchmarks.startup_bench [--runs 5] [--large-runs 2] [--backend c|numba|both]

For each kernel build (`analysis.kernels.BACKEND`: the C extension built at
install, and the numba fallback, ``FORCECHAINS_KERNELS=numba``) it starts
fresh Python processes and reports medians:

* ``import analysis``: the whole package import (NumPy, SciPy, ...), and of
  it ``analysis.kernels`` alone (from ``-X importtime``);
* the first `find_force_chains` at 38,849 particles (the paper's size),
  cold (an empty numba cache: NUMBA_CACHE_DIR is a new empty folder) and
  warm (the cache the cold run left), and the calls after it;
* throughput at 400,000 and 2,000,000 particles (median of the calls after
  the first, one core; by wall and by CPU time, the latter steadier on a
  busy machine).

The builds alternate run by run, so that a change in the machine's load
hits both. A numba cold start compiles for 10-30 s, so it is run once
(``--runs`` applies to everything else). About 1.5 minutes on 2 busy
cores. Prints one Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

ROOT = Path(__file__).resolve().parents[1]
PAPER_SIZE = 38_849
LARGE = (400_000, 2_000_000)

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import analysis
t1 = time.perf_counter()
from analysis import find_force_chains, kernels
out = {"import": t1 - t0, "backend": kernels.BACKEND, "numba_imported": "numba" in sys.modules}
n, repeat = int(sys.argv[1]), int(sys.argv[2])
if n:
    from benchmarks.packing import synthetic_packing
    snapshot = synthetic_packing(n)
    t = time.perf_counter()
    find_force_chains(snapshot)
    out["first"] = time.perf_counter() - t
    calls, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        find_force_chains(snapshot)
        calls.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    out["steady"], out["steady_cpu"] = sorted(calls)[len(calls) // 2], sorted(cpu)[len(cpu) // 2]
print(json.dumps(out))
"""


def fresh(backend: str, cache: Path, n: int = 0, repeat: int = 0, importtime: bool = False) -> dict:
    """One fresh process: `CHILD` with the given kernels and numba cache folder."""
    env = {**os.environ, "FORCECHAINS_KERNELS": backend, "NUMBA_CACHE_DIR": str(cache),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    flags = ["-X", "importtime"] if importtime else []
    done = subprocess.run([sys.executable, *flags, "-c", CHILD, str(n), str(repeat)], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{backend}: child failed:\n{done.stderr[-2000:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if out["backend"] != backend:
        raise RuntimeError(f"asked for the {backend} kernels, got {out['backend']} (is analysis/_kernels built?)")
    if importtime:  # "import time: self [us] | cumulative | name"
        for line in done.stderr.splitlines():
            fields = [f.strip() for f in line.removeprefix("import time:").split("|")]
            if len(fields) == 3 and fields[2] == "analysis.kernels":
                out["kernels_import"] = int(fields[1]) * 1e-6
    return out


def measure(backends: tuple[str, ...], runs: int, large_runs: int, scratch: Path) -> dict:
    """Medians of the fresh-process measurements, the kernel builds interleaved run by run."""
    empty = lambda: Path(tempfile.mkdtemp(dir=scratch))  # noqa: E731
    cache = {backend: empty() for backend in backends}  # filled by the first cold run, then warm
    samples = {backend: {"import": [], "kernels_import": [], "cold": [], "warm": [], "steady": [],
                         **{n: [] for n in LARGE}} for backend in backends}
    for k in range(runs):
        for backend in backends:
            out = fresh(backend, empty(), importtime=True)
            samples[backend]["import"].append(out["import"])
            samples[backend]["kernels_import"].append(out.get("kernels_import", float("nan")))
            samples[backend]["numba_imported"] = out["numba_imported"]
            if k == 0 or backend != "numba":  # a numba cold start compiles for 10-30 s: once
                out = fresh(backend, cache[backend] if k == 0 else empty(), PAPER_SIZE, 3)
                samples[backend]["cold"].append(out["first"])
                samples[backend]["steady"].append(out["steady"])
    for _ in range(runs):
        for backend in backends:
            out = fresh(backend, cache[backend], PAPER_SIZE, 3)
            samples[backend]["warm"].append(out["first"])
            samples[backend]["steady"].append(out["steady"])
    for _ in range(large_runs):
        for n in LARGE:
            for backend in backends:
                out = fresh(backend, cache[backend], n, 3)
                samples[backend][n].append((n / out["steady"], n / out["steady_cpu"]))
    return {
        backend: {
            "import": median(r["import"]), "kernels_import": median(r["kernels_import"]),
            "numba_imported": r["numba_imported"], "cold": median(r["cold"]), "cold_runs": len(r["cold"]),
            "warm": median(r["warm"]), "steady": median(r["steady"]),
            "rates": {n: (median(w for w, _ in r[n]), median(c for _, c in r[n])) for n in LARGE},
        }
        for backend, r in samples.items()
    }


def table(results: dict, runs: int) -> list[str]:
    lines = [
        f"| kernels | import analysis s (of it kernels) | numba imported | first call at {PAPER_SIZE:,}, cold s "
        "| first call, warm s | later calls s | 400k particles/s (wall, CPU) | 2M particles/s (wall, CPU) |",
        "|---|---:|---|---:|---:|---:|---:|---:|",
    ]
    names = {"c": "C extension (built at install)", "numba": "numba JIT (fallback)"}
    for backend, r in results.items():
        cold_note = "" if r["cold_runs"] == runs else " (1 run)"
        lines.append(
            f"| {names[backend]} | {r['import']:.3f} ({r['kernels_import']:.3f}) | {'yes' if r['numba_imported'] else 'no'} "
            f"| {r['cold']:.3f}{cold_note} | {r['warm']:.3f} | {r['steady']:.4f} "
            + "".join(f"| {wall / 1e6:.2f} M, {cpu / 1e6:.2f} M " for wall, cpu in (r["rates"][n] for n in LARGE)) + "|"
        )
    return lines


def main(argv=None) -> list[str]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per measurement (median); default 5")
    parser.add_argument("--large-runs", type=int, default=2, help="fresh processes per large size; default 2")
    parser.add_argument("--backend", choices=("c", "numba", "both"), default="both")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    backends = ("c", "numba") if args.backend == "both" else (args.backend,)
    with tempfile.TemporaryDirectory(prefix="startup-bench-") as scratch:
        results = measure(backends, args.runs, args.large_runs, Path(scratch))
    lines = table(results, args.runs)
    lines += ["", f"Fresh processes, medians of {args.runs} (cold numba: 1; large sizes: {args.large_runs} processes "
              f"x 3 calls), the builds interleaved; cold = an empty numba cache; {time.perf_counter() - started:.0f} s "
              "in all."]
    print("\n".join(lines))
    return lines


if __name__ == "__main__":
    main()
