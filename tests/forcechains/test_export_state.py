"""The bed for another code (`forcechains export`) and a scene started from it (``[fill] state``): a round trip."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.runs.folder import read_snapshot_file
from tests.support import INPUTS
from forcechains.same_state import pair_differences
from workflow.scene_file import read_scene

pytestmark = pytest.mark.engine("lammps")


def forcechains(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *map(str, args)], capture_output=True, text=True)


def state_scene(path: Path, state: Path) -> Path:
    """punch-tiny-three started from `state`: its [fill] replaced, the disk count and radii left to the state."""
    text = (INPUTS / "punch-tiny-three.toml").read_text()
    text = re.sub(r"(?m)^(count|radius_min|radius_max) = .*\n", "", text)
    text = re.sub(r"(?s)\[fill\].*?\n(?=\[)", f'[fill]\nstate = "{state}"\n\n', text)
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    done = forcechains("simulate", INPUTS / "punch-tiny-three.toml", "--out", root / "first")
    assert done.returncode == 0, done.stderr[-2000:]
    assert forcechains("export", root / "first", "--depth", "0.05", "--out", root / "bed").returncode == 0
    done = forcechains("simulate", state_scene(root / "state.toml", root / "bed"), "--out", root / "second")
    assert done.returncode == 0, done.stderr[-2000:]
    assert forcechains("export", root / "second", "--depth", "0", "--out", root / "again").returncode == 0
    return root


def without_source(path: Path) -> dict:
    document = json.loads(path.read_text())
    document.pop("source")
    return document


def test_export_writes_the_state_with_units(round_trip):
    bed = json.loads((round_trip / "bed" / "bed.json").read_text())
    assert bed["units"]["length"] == "m" and bed["contact"]["model"] == "viscoelastic"
    assert bed["source"]["depth"] == 0.05 and bed["punch"]["face_y"] > 0
    header = (round_trip / "bed" / "particles.csv").read_text().splitlines()[0]
    assert header == "id,x,y,radius,mass,inertia,vx,vy,omegaz"
    assert (round_trip / "bed" / "contacts.csv").read_text().splitlines()[0] == "i,j,fx,fy,cx,cy,overlap"


def test_exported_punch_face_is_where_the_punch_touches(round_trip):
    """face_y is the face at the snapshot's step (a depth is reached at the nearest whole step, up to V dt / 2
    from the depth's exact height): the punch contacts' points lie on it to round-off."""
    bed = json.loads((round_trip / "bed" / "bed.json").read_text())
    _, snapshot = read_snapshot_file(round_trip / "first" / "snapshots" / "depth-0.0500.npz")
    on_punch = snapshot.wall_ids == bed["punch"]["id"]
    assert on_punch.any()
    np.testing.assert_allclose(snapshot.wall_points[on_punch, 1], bed["punch"]["face_y"], rtol=0, atol=1e-14)


def test_export_start_export_is_exact(round_trip):
    """The disks, their velocities and spins, the walls, punch and law: byte for byte. Contact forces: the normal
    parts to round-off; the tangential springs start relaxed (the engines' dumps do not hold them)."""
    first, again = round_trip / "bed", round_trip / "again"
    assert (first / "particles.csv").read_bytes() == (again / "particles.csv").read_bytes()
    assert without_source(first / "bed.json") == without_source(again / "bed.json")
    _, exported = read_snapshot_file(round_trip / "first" / "snapshots" / "depth-0.0500.npz")
    _, started = read_snapshot_file(round_trip / "second" / "snapshots" / "depth-0.0000.npz")
    differences = pair_differences(exported, started)
    assert not differences["only_in_first"] and not differences["only_in_other"]
    assert differences["max_rel_normal"] < 1e-10


def test_the_continued_run_starts_from_the_indent(round_trip):
    log = (round_trip / "second" / "simulate.log").read_text()
    assert "from the indent" in log and "settle_fill" not in log.split("from the indent")[1]
    script = (round_trip / "second" / "in.lammps").read_text()
    assert "Velocities" in (round_trip / "second" / "fill.data").read_text()
    assert "# fill and settle" not in script and "the exported bed of bed continues" in script


def test_bad_state_folders_and_engines_are_refused(round_trip, tmp_path):
    bed = round_trip / "bed"
    with pytest.raises(InputError, match="no particles.csv"):
        read_scene(state_scene(tmp_path / "a.toml", tmp_path))
    other = tmp_path / "other"
    other.mkdir()
    (other / "particles.csv").write_bytes((bed / "particles.csv").read_bytes())
    document = json.loads((bed / "bed.json").read_text())
    document["box"]["width"] = 1.0
    (other / "bed.json").write_text(json.dumps(document))
    with pytest.raises(InputError, match=r"the state's box is 1.0 m wide, the scene's \[box\] width 0.1016 m"):
        read_scene(state_scene(tmp_path / "b.toml", other))
    other.joinpath("bed.json").write_text((bed / "bed.json").read_text())
    lines = (bed / "particles.csv").read_text().splitlines(keepends=True)
    (other / "particles.csv").write_text("".join(lines[:1] + [lines[1].replace(lines[1].split(",")[2], "-1.0", 1)]
                                                 + lines[2:]))
    with pytest.raises(InputError, match=r"particles.csv: line 2: the disk at .* reaches the bottom y = 0"):
        read_scene(state_scene(tmp_path / "c.toml", other))


@pytest.mark.engine("liggghts")
def test_liggghts_continues_the_same_bed(round_trip, tmp_path):
    done = forcechains("simulate", "--engine", "liggghts", state_scene(tmp_path / "state.toml", round_trip / "bed"),
                       "--out", tmp_path / "liggghts")
    assert done.returncode == 0, done.stderr[-2000:]
    assert forcechains("export", tmp_path / "liggghts", "--depth", "0", "--out", tmp_path / "again").returncode == 0
    assert (round_trip / "bed" / "particles.csv").read_bytes() == (tmp_path / "again" / "particles.csv").read_bytes()
    _, exported = read_snapshot_file(round_trip / "first" / "snapshots" / "depth-0.0500.npz")
    _, started = read_snapshot_file(tmp_path / "liggghts" / "snapshots" / "depth-0.0000.npz")
    differences = pair_differences(exported, started)
    assert not differences["only_in_first"] and not differences["only_in_other"]
    assert differences["max_rel_normal"] < 1e-10


@pytest.mark.engine("yade")
def test_yade_continues_the_same_bed(round_trip, tmp_path):
    from workflow.engine import Options
    from workflow.yade import ENGINE

    ENGINE.simulate(read_scene(state_scene(tmp_path / "state.toml", round_trip / "bed")), tmp_path / "yade",
                    options=Options(progress=False))
    _, exported = read_snapshot_file(round_trip / "first" / "snapshots" / "depth-0.0500.npz")
    _, started = read_snapshot_file(tmp_path / "yade" / "snapshots" / "depth-0.0000.npz")
    mine, theirs = np.argsort(exported.ids), np.argsort(started.ids)
    np.testing.assert_array_equal(started.ids[theirs], exported.ids[mine])  # the state's ids, kept
    np.testing.assert_array_equal(started.positions[theirs], exported.positions[mine])
    differences = pair_differences(exported, started)
    assert not differences["only_in_first"] and not differences["only_in_other"]
    assert differences["max_rel_normal"] < 1e-10
