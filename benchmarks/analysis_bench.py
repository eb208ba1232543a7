"""Analysis benchmarks: fast path against the reference, throughput, memory, CSV reading.

Every figure is measured in this one run on this machine, and the headline
numbers are ratios (fast / reference) or rates; nothing is asserted.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

import numpy as np

from analysis import find_force_chains, read_csv
from analysis.reference import reference_force_chains
from benchmarks.packing import synthetic_packing

SIZES = (38_849, 400_000, 2_000_000)
PAPER_SIZE = 38_849

MEMORY_PROBE = """
import sys, numpy as np
from analysis import Snapshot, find_force_chains
data = np.load(sys.argv[1])
snapshot = Snapshot(**{k: data[k] for k in data.files}).validate()
find_force_chains(snapshot)  # load the compiled kernels before measuring
def status(key):
    for line in open('/proc/self/status'):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
before = status('VmRSS:')
open('/proc/self/clear_refs', 'w').write('5')  # reset the peak (VmHWM) to the current RSS
find_force_chains(snapshot)
print(status('VmHWM:') - before)
"""


def timed(function, repeat: int = 3) -> tuple[float, float]:
    """Median wall and CPU seconds of `function()` over `repeat` calls."""
    wall, cpu = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        function()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return median(wall), median(cpu)


def peak_memory(snapshot, folder: Path) -> int:
    """Peak resident memory added by `find_force_chains`, in bytes, in a fresh process."""
    path = folder / "snapshot.npz"
    fields = ("ids", "positions", "radii", "pairs", "forces", "wall_particles", "wall_ids", "wall_forces", "wall_points")
    np.savez(path, **{name: getattr(snapshot, name) for name in fields})
    done = subprocess.run([sys.executable, "-c", MEMORY_PROBE, str(path)], capture_output=True, text=True, check=True)
    return int(done.stdout.strip().splitlines()[-1])


def write_csv(snapshot, folder: Path) -> tuple[Path, Path]:
    particles, contacts = folder / "particles.csv", folder / "contacts.csv"
    table = np.column_stack([snapshot.ids, snapshot.positions, snapshot.radii])
    np.savetxt(particles, table, fmt=["%d", "%.17g", "%.17g", "%.17g"], delimiter=",", header="id,x,y,radius", comments="")
    ids = snapshot.ids
    rows = np.column_stack([ids[snapshot.pairs[:, 0]], ids[snapshot.pairs[:, 1]], snapshot.forces])
    walls = np.column_stack([ids[snapshot.wall_particles], snapshot.wall_ids, snapshot.wall_forces, snapshot.wall_points])
    midpoints = 0.5 * (snapshot.positions[snapshot.pairs[:, 0]] + snapshot.positions[snapshot.pairs[:, 1]])
    with open(contacts, "w") as handle:
        handle.write("i,j,fx,fy,cx,cy\n")
        np.savetxt(handle, np.column_stack([rows, midpoints]), fmt=["%d", "%d"] + ["%.17g"] * 4, delimiter=",")
        np.savetxt(handle, walls, fmt=["%d", "%d"] + ["%.17g"] * 4, delimiter=",")
    return particles, contacts


def run() -> list[str]:
    """Run every analysis benchmark; return Markdown lines."""
    lines = ["## Analysis", ""]
    small = synthetic_packing(200)
    find_force_chains(small)  # compile (or load the numba cache) outside the timings

    paper = synthetic_packing(PAPER_SIZE)
    fast_wall, _ = timed(lambda: find_force_chains(paper))
    ref_wall, _ = timed(lambda: reference_force_chains(paper), repeat=1)
    lines += [
        f"Fast path against the reference at {PAPER_SIZE:,} particles: {ref_wall:.2f} s / {fast_wall:.4f} s = "
        f"**{ref_wall / fast_wall:.0f}x** (target >= 50x).",
        "",
        "| particles | contacts | wall s | CPU s | particles/s (wall) | particles/s (CPU) | peak bytes/particle | CSV read s | CSV read particles/s |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        for n in SIZES:
            snapshot = paper if n == PAPER_SIZE else synthetic_packing(n)
            wall, cpu = timed(lambda: find_force_chains(snapshot))
            memory = peak_memory(snapshot, folder)
            particles, contacts = write_csv(snapshot, folder)
            read_wall, _ = timed(lambda: read_csv(particles, contacts), repeat=1)
            lines.append(
                f"| {n:,} | {snapshot.pairs.shape[0]:,} | {wall:.3f} | {cpu:.3f} | {n / wall / 1e6:.2f} M | "
                f"{n / cpu / 1e6:.2f} M | {memory / n:.0f} | {read_wall:.2f} | {n / read_wall / 1e6:.2f} M |"
            )
            print(lines[-1], flush=True)
    lines += [
        "",
        "Throughput covers stress (eq. 1), principal stresses (eqs. 2-4), strong network, links and chains "
        "(one core; targets: >= 3 M particles/s, < 300 bytes/particle). Peak memory is the resident-set "
        "growth during `find_force_chains` in a fresh process, input excluded.",
    ]
    return lines
