"""``[compress]``: a lid and the side walls under a servo bring the tiny bed to a target stress (LAMMPS).

The compressed bed's wall stresses (force of the bed on the wall over its length and the disk thickness,
compressive positive) are read from the run's own depth-0 snapshot and must be within 1% of the target;
the walls' forces balance the bed's weight (or each other, without gravity); the punch indents through the
lid's opening; the generated in.lammps, run by plain LAMMPS, moves the walls to the same places bit for
bit; a run killed during the compression resumes to the same bed; bad input is one line each.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.io.columns import LID_ID, WALL_IDS
import forcechains
from analysis.runs.folder import STATE_FILE, read_run, snapshot_path, snapshot_stem
from workflow.engine import Options
from workflow.engines import engine_named
from workflow.lammps.run import simulate
from workflow.runstate import RunState
from workflow.scene_file import parse_scene, read_scene

from tests.support import INPUTS
from tests.support.workflow import scene_data, variant, write_scene

pytestmark = pytest.mark.engine("lammps")

SCENE = INPUTS / "compress-tiny.toml"
TOLERANCE = 0.01


def no_punch(path: Path, **compress) -> Path:
    """compress-tiny without its punch (the compressed bed is the run's one snapshot), `compress` keys changed."""
    data = scene_data("compress-tiny")
    data.pop("punch")
    data["compress"].update(compress)
    return write_scene(path, data)


@pytest.fixture(scope="module")
def punched(tmp_path_factory) -> Path:
    """compress-tiny: gravity kept, compressed to 100 rho g H, then indented to 10% through the lid's opening."""
    folder = tmp_path_factory.mktemp("compress") / "run"
    simulate(read_scene(SCENE), folder, options=Options(progress=False))
    return folder


@pytest.fixture(scope="module")
def weightless(tmp_path_factory) -> Path:
    """compress-tiny without the punch, gravity off from the compression on."""
    base = tmp_path_factory.mktemp("weightless")
    simulate(read_scene(no_punch(base / "scene.toml", gravity=False)), base / "run", options=Options(progress=False))
    return base / "run"


def wall_stresses(folder: Path) -> dict[str, float]:
    """Each compressed wall's normal stress in the depth-0 snapshot, Pa (compressive positive), and the walls."""
    walls = {wall: sum(place) for wall, place in RunState.load(folder).walls.items()}
    _, snapshot = next(iter(read_run(folder)))
    width, height, t = walls["right"] - walls["left"], walls["lid"], snapshot.thickness
    lid = np.isin(snapshot.wall_ids, (LID_ID, WALL_IDS["punch"]))
    sides = snapshot.wall_ids == WALL_IDS["sides"]
    left = sides & (snapshot.wall_points[:, 0] < 0.5 * (walls["left"] + walls["right"]))
    return {
        "lid": -snapshot.wall_forces[lid, 1].sum() / (width * t),
        "left": snapshot.wall_forces[left, 0].sum() / (height * t),
        "right": -snapshot.wall_forces[sides & ~left, 0].sum() / (height * t),
    }


def weight(folder: Path, snapshot) -> float:
    scene = read_scene(folder / "scene.toml")
    p = scene.particles
    return float(np.sum(p.density * p.thickness * math.pi * snapshot.radii**2)) * scene.gravity


def test_every_wall_carries_the_target_and_the_walls_balance_the_weight(punched):
    target = read_scene(SCENE).compress.pressure
    for wall, sigma in wall_stresses(punched).items():
        assert sigma == pytest.approx(target, rel=TOLERANCE), wall
    _, snapshot = next(iter(read_run(punched)))
    total = snapshot.wall_forces.sum(axis=0)  # on the disks, N
    lid = -snapshot.wall_forces[np.isin(snapshot.wall_ids, (LID_ID, WALL_IDS["punch"])), 1].sum()
    assert abs(total[1] - weight(punched, snapshot)) < 0.005 * lid  # the bottom carries the lid and the weight
    assert abs(total[0]) < 0.02 * lid


def test_the_punch_indents_through_the_lids_opening(punched):
    state = RunState.load(punched)
    assert state.phase == "done" and set(state.phase_ends) == {"settle_fill", "settle_level", "compress", "indent"}
    assert state.punch_y0 == pytest.approx(sum(state.walls["lid"]), abs=0)  # the punch starts at the lid's face
    depths = [depth for depth, _ in read_run(punched)]
    assert depths == list(read_scene(SCENE).punch.depths)
    _, deepest = list(read_run(punched))[-1]
    assert {LID_ID, WALL_IDS["punch"], WALL_IDS["sides"], WALL_IDS["bottom"]} <= set(deepest.wall_ids.tolist())
    header = (punched / "forces.csv").read_text().splitlines()[0]
    assert header.startswith("step,time,depth,punch_force_x,punch_force_y,bottom_force_x")
    assert "lid_left_force_y" in header and "lid_right_force_y" in header and "sides" not in header


def test_without_gravity_the_walls_balance_each_other(weightless):
    target = read_scene(weightless / "scene.toml").compress.pressure
    for wall, sigma in wall_stresses(weightless).items():
        assert sigma == pytest.approx(target, rel=TOLERANCE), wall
    runs = list(read_run(weightless))
    assert [depth for depth, _ in runs] == [0.0]
    snapshot = runs[0][1]
    lid = -snapshot.wall_forces[snapshot.wall_ids == LID_ID, 1].sum()
    assert np.all(np.abs(snapshot.wall_forces.sum(axis=0)) < 0.005 * lid)  # the side walls' friction included
    compression = (weightless / "in.lammps").read_text().split("# [compress]")[1]
    assert "unfix gravity" in compression and "fix gravity all" not in compression


def test_in_lammps_run_by_plain_lammps_moves_the_walls_to_the_same_places(weightless, tmp_path):
    for name in ("in.lammps", "fill.data"):
        shutil.copy(weightless / name, tmp_path / name)
    (tmp_path / "snapshots").mkdir()
    lmp = forcechains.lammps(cmdargs=["-log", str(tmp_path / "log.plain"), "-screen", "none"])
    try:
        cwd = Path.cwd()
        os.chdir(tmp_path)
        try:
            lmp.file("in.lammps")
        finally:
            os.chdir(cwd)
        walls = RunState.load(weightless).walls
        assert {wall: lmp.extract_variable(f"{wall}_d") for wall in walls} == {w: d for w, (_, d) in walls.items()}
    finally:
        lmp.close()
    ours = np.loadtxt(weightless / f"{snapshot_stem(0.0)}.atoms.dump", skiprows=9)
    plain = np.loadtxt(tmp_path / f"{snapshot_stem(0.0)}.atoms.dump", skiprows=9)
    np.testing.assert_array_equal(plain[:, :9], ours[:, :9])  # ids, radii, masses, positions, velocities, spin
    np.testing.assert_allclose(plain[:, 9:], ours[:, 9:], rtol=1e-9, atol=1e-9 * np.abs(ours[:, 9:]).max())


def test_a_run_killed_in_the_compression_resumes_to_the_same_bed(weightless, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(weightless, folder)
    state = json.loads((folder / STATE_FILE).read_text())
    state.update(phase="compress", restart="restart/settle_level.restart", walls=None,
                 step=state["phase_ends"]["settle_level"]["step"])
    (folder / STATE_FILE).write_text(json.dumps(state))
    snapshot_path(folder, 0.0).unlink()
    simulate(read_scene(folder / "scene.toml"), folder, resume=True, options=Options(progress=False))
    assert RunState.load(folder).walls == RunState.load(weightless).walls
    _, again = next(iter(read_run(folder)))
    _, first = next(iter(read_run(weightless)))
    np.testing.assert_array_equal(again.positions, first.positions)


@pytest.mark.parametrize("change, message", [
    ({"compress": {"pressure": -1.0}}, r"\[compress\] pressure must be finite and > 0, got -1.0"),
    ({"compress": {"pressure": 0.0}}, r"\[compress\] pressure must be finite and > 0, got 0.0"),
    ({"compress": {"pressure": math.inf}}, r"\[compress\] pressure must be finite and > 0, got inf"),
    ({"compress": {"pressure": 1e5, "tolerance": 0.9}}, r"\[compress\] tolerance must be <= 0.5"),
    ({"compress": {"pressure": 1e5, "stroke": 1.0}}, r"\[compress\] has unknown key\(s\) stroke"),
    ({"compress": {"pressure": 1e5}, "walls": {"sides": False}}, r"\[compress\] needs \[walls\] bottom = true and sides"),
])
def test_bad_compress_tables_are_one_line(change, message):
    data = scene_data("punch-tiny")
    for table, values in change.items():
        data.setdefault(table, {}).update(values)
    with pytest.raises(InputError, match=message) as error:
        parse_scene(data)
    assert "\n" not in str(error.value)


def test_an_engine_that_cannot_compress_says_so_in_one_line(tmp_path):
    matched = variant(tmp_path / "matched.toml", base="compress-tiny", contact={"model": "matched", "tangential_damping": 0.0},
                      drop=("rolling",))
    with pytest.raises(InputError, match=r"\[compress\] run in LAMMPS only") as error:
        engine_named("liggghts").law(read_scene(matched))
    assert "\n" not in str(error.value)
    three = scene_data("punch-tiny-three")
    three["compress"] = {"pressure": 1e5}
    with pytest.raises(InputError, match=r"YADE does not run \[compress\] \(LAMMPS only\)"):
        engine_named("yade").law(parse_scene(three))
