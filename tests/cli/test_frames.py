"""`forcechains analyze --format liggghts --out-dir`: every frame of multi-frame dumps, in parallel."""

import csv
import json
import subprocess
import sys

STEPS = (0, 2000, 4000)


def forcechains(*args):
    return subprocess.run([sys.executable, "-m", "forcechains", "analyze", *args], capture_output=True, text=True)


def test_every_frame_in_parallel_equals_each_frame_alone(tmp_path, shared_data):
    atoms, pairs = tmp_path / "atoms.dump", tmp_path / "pairs.dump"
    atoms.write_text("".join((shared_data / f"compress{s}.liggghts").read_text() for s in STEPS))
    pairs.write_text("".join((shared_data / f"pair{s}.txt").read_text() for s in STEPS))
    out = tmp_path / "frames"
    done = forcechains("--format", "liggghts", "--particles", str(atoms), "--contacts", str(pairs),
                       "--out-dir", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [int(r["timestep"]) for r in rows] == list(STEPS)
    assert rows[0]["n_chains"] == "0"  # snapshot 0: no contacts, no chains, no error
    for step in STEPS:
        alone = tmp_path / f"alone-{step}.json"
        single = forcechains("--format", "liggghts", "--particles", str(atoms), "--contacts", str(pairs),
                             "--timestep", str(step), "--json", str(alone))
        assert single.returncode == 0, single.stderr
        framed = json.loads((out / f"step-{step}.json").read_text())
        assert framed.pop("timestep") == step
        assert framed == json.loads(alone.read_text())


def test_out_dir_needs_an_engine_format(tmp_path):
    done = forcechains("--particles", "p.csv", "--contacts", "c.csv", "--out-dir", str(tmp_path))
    assert done.returncode == 2 and "--out-dir" in done.stderr


def test_first_wall_id_and_its_old_name():
    from forcechains.cli import build_parser

    for flag in ("--first-wall-id", "--mesh-wall-id"):
        args = build_parser().parse_args(["analyze", "--format", "liggghts", flag, "-3"])
        assert args.first_wall_id == -3
