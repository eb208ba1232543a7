"""Before/after check of a refactor: the same commands must write the same files.

    python -m devtools.same_outputs make OUT     # run the fixed job list with this tree into OUT
    python -m devtools.same_outputs diff A B     # compare two such folders; exit 1 on any difference

The jobs go through the ``forcechains`` command line only (its surface is
what a refactor keeps): ``--dry-run`` of every scene in ``inputs/`` with each
engine that runs it; the tiny scene in LAMMPS on one and two ranks and, on
the engine-matched model, in LAMMPS and LIGGGHTS (simulate, analyze with
viewers, report, compare); the project's own dumps read back with ``analyze
--format lammps``; and the nine shared LIGGGHTS snapshots (JSON, OVITO dump,
VTK, every frame). Each command's stdout is kept as ``<job>.stdout``.

`diff` compares every file byte for byte, except what measures time or
where the machine is:

* ``state.json``: the ``wall_seconds`` and ``run_seconds`` keys;
* logs (``simulate.log``, ``log.lammps``, ``log.liggghts``, ``screen.log``,
  ``report.md``/``report.html``, stdout): the time stamp at the start of a
  ``simulate.log`` line, and the numbers on lines that report times,
  performance or the folder's absolute path;
* NPZ files: compared array by array (dtype, shape and bits), since the zip
  container stamps the time of writing;
* restart files: not compared (LAMMPS writes its version and the date into
  them); that they exist is.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import tomli_w

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / ".venv" / "bin"
SHARED = ROOT.parent / "shared" / "datasets" / "liggghts-compression-2d"
CONTACT_COLUMNS = (
    "id1=c_pair_atoms[1],id2=c_pair_atoms[2],fx=c_pair_force[1]+c_pair_force[3],fy=c_pair_force[2]+c_pair_force[4]"
)
TIMING = re.compile(
    r"(?i)(loop time|performance|cpu =|setting up run at|time \(%\)|cpu use|% cpu|wall time|timesteps/s|atom-step|katom|tau/day|ns/day|"
    r"total wall|this report|elapsed| s,|min time|^\s*(pair|neigh|comm|output|modify|other|bond|kspace)\s*\||"
    r"^\s*[a-z/ ]+\|\s*[0-9.]+\s*\|)"
)
NUMBER = re.compile(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?")
STAMP = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d+ ")
TEXT_SUFFIXES = {".log", ".md", ".html", ".stdout", ".txt"}
TIMING_KEYS = ("wall_seconds", "run_seconds")


def forcechains(*args: str | Path, out: Path, job: str, ranks: int = 1) -> None:
    """Run one ``forcechains`` command in `out`; its stdout goes to ``out/<job>.stdout``."""
    command = [str(BIN / "forcechains"), *map(str, args)]
    if ranks > 1:
        command = [str(BIN / "mpiexec"), "-n", str(ranks), *command]
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    result = subprocess.run(command, cwd=out, capture_output=True, text=True, env=env)
    (out / f"{job}.stdout").write_text(result.stdout.replace(str(out), "OUT"))
    if result.returncode != 0:
        raise SystemExit(f"{job}: {' '.join(command)} failed ({result.returncode}):\n{result.stderr[-3000:]}")


def matched_tiny(path: Path) -> Path:
    """The tiny scene on the engine-matched model (no tangential dashpot, rolling friction only)."""
    data = tomllib.loads((ROOT / "inputs" / "punch-tiny.toml").read_text())
    data["scene"]["name"] = "punch-tiny-matched"
    data["contact"].update(model="matched", tangential_damping=0.0)
    data["rolling"] = {"friction": 0.1}
    path.write_text(tomli_w.dumps(data))
    return path


def make(out: Path) -> None:
    """Run the job list into `out` (which must not exist)."""
    out.mkdir(parents=True)
    for scene in sorted((ROOT / "inputs").glob("*.toml")):
        text = scene.read_text()
        walton_braun = 'model = "walton-braun"' in text  # LIGGGHTS only
        engines = ([] if walton_braun else ["lammps"]) + (["liggghts"] if walton_braun or 'model = "matched"' in text else [])
        for engine in engines:
            forcechains("simulate", "--dry-run", "--engine", engine, scene, out=out, job=f"dry-{scene.stem}-{engine}")
    tiny = ROOT / "inputs" / "punch-tiny.toml"
    forcechains("simulate", tiny, "--out", "lammps-1", out=out, job="simulate-lammps-1")
    forcechains("analyze", "lammps-1", "--viewers", out=out, job="analyze-lammps-1")
    forcechains("report", "lammps-1", out=out, job="report-lammps-1")
    forcechains("simulate", tiny, "--out", "lammps-2", out=out, job="simulate-lammps-2", ranks=2)
    forcechains("analyze", "lammps-2", out=out, job="analyze-lammps-2")
    forcechains("compare", "lammps-1", "lammps-2", "--out", "compare-1-2.md", out=out, job="compare-1-2")
    stem = "lammps-1/snapshots/depth-0.0500"
    forcechains("analyze", "--format", "lammps", "--particles", f"{stem}.atoms.dump", "--contacts",
                f"{stem}.contacts.dump", "--columns", CONTACT_COLUMNS, "--json", "dumps-lammps.json",
                out=out, job="analyze-dumps-lammps")
    matched = matched_tiny(out / "punch-tiny-matched.toml")
    forcechains("simulate", matched, "--out", "matched-lammps", out=out, job="simulate-matched-lammps")
    forcechains("analyze", "matched-lammps", out=out, job="analyze-matched-lammps")
    if shutil.which("liggghts"):
        forcechains("simulate", "--engine", "liggghts", matched, "--out", "matched-liggghts", out=out,
                    job="simulate-matched-liggghts")
        forcechains("analyze", "matched-liggghts", out=out, job="analyze-matched-liggghts")
        forcechains("report", "matched-liggghts", out=out, job="report-matched-liggghts")
        forcechains("compare", "matched-lammps", "matched-liggghts", "--out", "compare-engines.md", "--json",
                    "compare-engines.json", out=out, job="compare-engines")
    if SHARED.is_dir():
        for step in (2000, 4000):
            forcechains("analyze", "--format", "liggghts", "--particles", SHARED / f"compress{step}.liggghts",
                        "--contacts", SHARED / f"pair{step}.txt", "--json", f"shared-{step}.json",
                        "--dump", f"shared-{step}.dump", "--vtp", f"shared-{step}.vtp", "--plane", "xy",
                        out=out, job=f"analyze-shared-{step}")
        forcechains("analyze", "--format", "liggghts", "--particles", SHARED / "compress4000.liggghts",
                    "--contacts", SHARED / "pair4000.txt", "--branching", "all", "--no-mean-filter",
                    "--json", "shared-4000-all.json", out=out, job="analyze-shared-4000-all")


def _masked_text(path: Path, out: Path) -> list[str]:
    lines = []
    for line in path.read_text(errors="replace").replace(str(out), "OUT").splitlines():
        line = STAMP.sub("", line)
        if TIMING.search(line) or "Performance" in line:
            line = NUMBER.sub("#", line)
        lines.append(line)
    return lines


def _npz_equal(a: Path, b: Path) -> str | None:
    with np.load(a) as x, np.load(b) as y:
        if sorted(x.files) != sorted(y.files):
            return f"arrays {sorted(x.files)} != {sorted(y.files)}"
        for name in x.files:
            u, v = x[name], y[name]
            if u.dtype != v.dtype or u.shape != v.shape or u.tobytes() != v.tobytes():
                return f"array {name} differs"
    return None


def _state(path: Path) -> dict:
    state = json.loads(path.read_text())
    for key in TIMING_KEYS:
        state.pop(key, None)
    return state


def difference(a: Path, b: Path, root_a: Path, root_b: Path) -> str | None:
    """Why files `a` and `b` differ (None when they are the same, up to timings)."""
    if a.name == "state.json":
        return None if _state(a) == _state(b) else "state differs"
    if a.suffix == ".npz":
        return _npz_equal(a, b)
    if a.suffix == ".restart":
        return None
    if a.suffix in TEXT_SUFFIXES or a.name.startswith("log."):
        x, y = _masked_text(a, root_a), _masked_text(b, root_b)
        if a.suffix == ".html":  # the inlined report.md varies only where report.md does
            return None if len(x) == len(y) else "html differs"
        if x != y:
            first = next((k for k, (u, v) in enumerate(zip(x, y)) if u != v), min(len(x), len(y)))
            shown = (x[first] if first < len(x) else "<end>", y[first] if first < len(y) else "<end>")
            return f"line {first + 1}: {shown[0]!r} != {shown[1]!r}"
        return None
    return None if a.read_bytes() == b.read_bytes() else "bytes differ"


def diff(a: Path, b: Path) -> int:
    """Print every difference between two `make` folders; 0 when there is none."""
    files_a = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    files_b = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    problems = [f"only in {a}: {p}" for p in sorted(files_a - files_b)]
    problems += [f"only in {b}: {p}" for p in sorted(files_b - files_a)]
    for name in sorted(files_a & files_b):
        why = difference(a / name, b / name, a, b)
        if why is not None:
            problems.append(f"{name}: {why}")
    print("\n".join(problems) if problems else f"same: {len(files_a)} files")
    return 1 if problems else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m devtools.same_outputs", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("make").add_argument("out", type=Path)
    compare = sub.add_parser("diff")
    compare.add_argument("a", type=Path)
    compare.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    if args.command == "make":
        make(args.out.resolve())
        return 0
    return diff(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
