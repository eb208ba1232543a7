"""``forcechains analyze`` end to end on LIGGGHTS dumps: wall time and peak memory of fresh processes.

    python -m forcechains analyze --format liggghts --particles ATOMS --contacts PAIRS --json OUT

run in this tree on the dumps of `devtools.dumps`: wall time from start to exit and the peak
resident memory (read, find and the JSON included), both taken by the small process that starts
it (`benchmarks.processes.WRAPPER`). Measured:

* warm: as a second run, the tree's bytecode compiled (by the untimed ``-X importtime`` run
  below, first) and the dumps in the OS file cache (read through once); the sizes taken in
  turn, round after round;
* cold, at 38,849 particles: the first run after ``make setup``, i.e. in a fresh copy of the
  packages (no ``__pycache__``) after the one command of ``make setup`` that imports them
  (``kernels.describe()``). The C kernels were built at install: nothing compiles at the first
  call; what a first run pays is the compiling of the Python sources to bytecode. The OS file
  cache stays warm (it cannot be emptied without disturbing the rest of the machine);
* the numba fallback's cold start, once: ``FORCECHAINS_KERNELS=numba`` with an empty
  ``NUMBA_CACHE_DIR`` (it compiles every kernel, tens of seconds);
* which modules a run at 38,849 imports, and their import time (``-X importtime``).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from benchmarks import processes
from devtools.dumps import liggghts_dumps
from benchmarks.startup_bench import FORBIDDEN, forbidden_imports
from benchmarks.table import Row

PAPER_SIZE = 38_849
SIZES = (PAPER_SIZE, 400_000, 2_000_000)
PACKAGES = ("analysis", "forcechains", "workflow")
SETUP_CHECK = "from analysis.lib.selftest import describe; print(describe())"
"""What ``make setup`` runs after installing: the first import of the packages."""


def analyze(n_particles: int, out: Path) -> list[str]:
    """The arguments after ``python`` of ``forcechains analyze`` on the dumps of `n_particles`."""
    atoms, pairs = liggghts_dumps(n_particles)
    return ["-m", "forcechains", "analyze", "--format", "liggghts", "--particles", str(atoms), "--contacts", str(pairs),
            "--json", str(out)]


def into_file_cache(paths: tuple[Path, ...], chunk: int = 1 << 24) -> None:
    """Read `paths` through once, so that the runs after find them in the OS file cache."""
    for path in paths:
        with open(path, "rb") as handle:
            while handle.read(chunk):
                pass


def fresh_install(folder: Path) -> Path:
    """A copy of this tree's packages without bytecode in `folder`, after ``make setup``'s import of them."""
    for package in PACKAGES:
        shutil.copytree(processes.ROOT / package, folder / package, ignore=shutil.ignore_patterns("__pycache__"))
    described = processes.run(["-c", SETUP_CHECK], folder).stdout
    if str(folder) not in described:
        raise RuntimeError(f"the copy in {folder} did not load its own kernels: {described}")
    return folder


def measure(runs: dict[int, int], cold_runs: int = 5) -> list[Row]:
    """Rows of the end-to-end runs.

    Parameters
    ----------
    runs : dict
        Warm runs per particle count (median).
    cold_runs : int
        Cold runs at 38,849 particles (each in a new copy of the packages).
    """
    with tempfile.TemporaryDirectory(prefix="forcechains-cli-bench-") as scratch:
        out = Path(scratch) / "analysis.json"
        importing = processes.run(["-X", "importtime", *analyze(PAPER_SIZE, out)])  # also compiles the bytecode
        for n in runs:
            into_file_cache(liggghts_dumps(n))
        warm: dict[int, list] = {n: [] for n in runs}
        cold = []
        for k in range(max([*runs.values(), cold_runs])):
            if k < cold_runs:
                cold.append(processes.run(analyze(PAPER_SIZE, out), fresh_install(Path(tempfile.mkdtemp(dir=scratch)))))
            for n, count in runs.items():
                if k < count:
                    warm[n].append(processes.run(analyze(n, out)))
        numba = processes.run(["-X", "importtime", *analyze(PAPER_SIZE, out)], FORCECHAINS_KERNELS="numba",
                              NUMBA_CACHE_DIR=tempfile.mkdtemp(dir=scratch))
    if "numba" not in {name for _, _, name in processes.imports(numba.stderr)}:
        raise RuntimeError("FORCECHAINS_KERNELS=numba did not import numba")
    rows = [
        Row("analyze.38849.cold.wall", f"`analyze` {PAPER_SIZE:,}, cold (first run after `make setup`; C kernels: "
            "nothing compiles), wall", "s", [r.wall for r in cold], target=1.0),
        Row("analyze.38849.cold.numba", f"`analyze` {PAPER_SIZE:,}, cold, numba fallback (empty NUMBA_CACHE_DIR, "
            "1 run), wall", "s", [numba.wall]),
    ]
    targets = {PAPER_SIZE: (0.5, 100e6), 400_000: (None, 200e6), 2_000_000: (None, 1e9)}
    for n, finished in warm.items():
        wall, memory = targets[n]
        rows += [Row(f"analyze.{n}.warm.wall", f"`analyze` {n:,}, warm, wall", "s", [r.wall for r in finished],
                     target=wall),
                 Row(f"analyze.{n}.warm.rss", f"`analyze` {n:,}, warm, peak RSS", "B", [r.peak_rss for r in finished],
                     target=memory)]
    rows += [
        Row("analyze.38849.imports", f"`analyze` {PAPER_SIZE:,}: import time of the run (-X importtime)", "s",
            [processes.import_seconds(importing.stderr)]),
        Row("analyze.38849.forbidden", f"`forcechains analyze` loads any of {', '.join(FORBIDDEN)}?",
            text=forbidden_imports(importing.stderr), target_text="none"),
        Row("analyze.38849.numba", "`forcechains analyze` (C kernels) loads numba?",
            text="yes" if "numba" in {name for _, _, name in processes.imports(importing.stderr)} else "no",
            target_text="no"),
    ]
    return rows
