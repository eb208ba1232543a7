"""The YADE route: the law against the analytic force, a tiny run through every phase, kill and resume, refusals,
errors (README, "YADE, the third engine")."""

from __future__ import annotations

import ast
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis import find_force_chains, force_balance
from analysis.errors import InputError
from analysis.io.csvfile import read_csv, write_csv
from analysis.runs.folder import FORCES_FILE, read_run, snapshot_stem
from analysis.snapshot import ARRAY_FIELDS
from forcechains.pipeline import DONE, run_pipeline
from workflow.engine import Options, SimulationError, depth_steps
from workflow.fill import fill_positions
from workflow.runstate import RunState
from workflow.scene_file import read_scene
from workflow.yade import ENGINE, commands
from workflow.yade.data import FILL_FILE
from workflow.yade.law import Materials, friction_angle, material_value, series
from workflow.yade.process import environment, yade_python
from workflow.yade.snapshots import read_snapshot, snapshot_files

from tests.support import INPUTS, ROOT
from tests.support.workflow import variant

TINY = INPUTS / "punch-tiny-three.toml"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """The tiny viscoelastic scene run once by YADE, through every phase."""
    folder = tmp_path_factory.mktemp("yade-tiny") / "run"
    started = time.monotonic()
    ENGINE.simulate(read_scene(TINY), folder, options=Options(progress=False))
    state = RunState.load(folder)
    print(f"\ntiny YADE run: {time.monotonic() - started:.1f} s wall, {state.atom_steps / state.run_seconds:.3g} "
          f"atom-steps/s ({state.atom_steps} atom-steps)")
    return folder


# -- the law and the script, no engine -------------------------------------------------------------------


def test_material_values_give_the_contact_values_in_series():
    for value in (525000.0, 21.44524571573218, 0.1 + 2**-50, 1.0, 3.7e6):
        material = material_value(value)
        assert abs(series(material, material) - value) <= math.ulp(value)
    assert series(material_value(525000.0), material_value(525000.0)) == 525000.0
    for mu in (0.0, 0.1, 0.3, 0.5, 1.0):
        assert abs(math.tan(friction_angle(mu)) - mu) <= math.ulp(mu)
    assert math.tan(friction_angle(0.1)) == 0.1


def test_script_numbers_read_back_exactly():
    """The script's scene block: Python literals, each the scene's (or the law's) number to the last bit."""
    scene = read_scene(TINY)
    law = ENGINE.law(scene)
    text = commands.input_script(scene, law, modules="/usr/lib/yade/py")
    tree = ast.parse(text)
    numbers = {node.targets[0].id: ast.literal_eval(node.value) for node in tree.body
               if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name)
               and isinstance(node.value, (ast.Constant, ast.List))}
    materials = Materials.of(law)
    assert (numbers["KN"], numbers["KT"], numbers["CN"]) == (law.kn, law.kt, law.damping)
    assert series(numbers["MATERIAL_KN"], numbers["MATERIAL_KN"]) == law.kn
    assert series(numbers["MATERIAL_CN"], numbers["MATERIAL_CN"]) == law.damping
    assert numbers["DISK_ANGLE"] == materials.disk_angle and math.tan(numbers["DISK_ANGLE"]) == law.friction
    assert numbers["TIMESTEP"] == scene.numerics.timestep and numbers["WIDTH"] == scene.box.width
    assert [steps for _, steps, _ in numbers["SNAPSHOTS"]] == depth_steps(scene)
    assert [stem for _, _, stem in numbers["SNAPSHOTS"]] == [snapshot_stem(d) for d in scene.punch.depths]
    assert text.endswith("main(sys.argv[1:])\n") and "sys.path.insert(0, '/usr/lib/yade/py')" in text


@pytest.mark.parametrize("tables, named", [
    ({}, 'model = "viscoelastic" (got \'lammps\')'),
    ({"fill": {"friction": 0.0}}, "[fill] friction"),
    ({"settle": {"damping": 0.02}}, "[settle] damping"),
    ({"walls": {"sides": False}}, "[walls] sides = false"),
])
def test_other_scenes_are_refused_in_one_line(tmp_path, tables, named):
    path = INPUTS / "punch-tiny.toml" if not tables else variant(tmp_path / "s.toml", base="punch-tiny-three", **tables)
    with pytest.raises(InputError) as error:
        ENGINE.law(read_scene(path))
    assert named in str(error.value) and "\n" not in str(error.value)


def test_refusal_on_the_command_line_is_one_line():
    done = subprocess.run([sys.executable, "-m", "forcechains", "simulate", "--engine", "yade", "--dry-run",
                           str(INPUTS / "punch-tiny.toml")], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and 'model = "viscoelastic"' in done.stderr


# -- the law in YADE ------------------------------------------------------------------------------------------

R, DELTA, SPEED, SLIDE = 1.91e-3, 1.0e-5, 0.05, 100.0
"""Radius and overlap (m), approach speed (m/s) and a tangential speed whose first spring force exceeds the cap."""
CASES = {
    # name: the bodies of one first evaluation (disks at (x, y) with velocity (vx, vy)), and the walls or not
    "pair": ([(0.05, 0.05, SPEED / 2, 0.0), (0.05 + 2 * R - DELTA, 0.05, -SPEED / 2, 0.0)], False),
    "pair-slide": ([(0.05, 0.05, SPEED / 2, -SLIDE / 2), (0.05 + 2 * R - DELTA, 0.05, -SPEED / 2, SLIDE / 2)], False),
    "bottom": ([(0.05, R - DELTA, 0.0, -SPEED)], True),
    "bottom-slide": ([(0.05, R - DELTA, SLIDE, -SPEED)], True),
    "side-slide": ([(R - DELTA, 0.05, -SPEED, SLIDE)], True),
}


@pytest.fixture(scope="module")
def first_evaluations(tmp_path_factory) -> tuple[object, dict]:
    """Each case of `CASES` evaluated once by the script's own code (materials, engines, disks, walls, probe)."""
    folder = tmp_path_factory.mktemp("yade-law")
    scene = read_scene(variant(folder / "s.toml", base="punch-tiny-three", contact={"wall_friction": 0.3},
                               walls={"side_friction": 0.2}))
    law = ENGINE.law(scene)
    lines = ["LOG_STREAM.append(open('log.yade', 'w'))"]
    for name, (disks, walls) in CASES.items():
        lines += ["new_simulation()", *(["add_walls()"] if walls else [])]
        for x, y, vx, vy in disks:
            lines.append(f"O.bodies[add_disk({x!r}, {y!r}, {R!r})].state.vel = ({vx!r}, {vy!r}, 0.0)")
        lines.append(f"write_snapshot({name!r}, observe())")
    (folder / "law.py").write_text(commands.program(scene, law) + "\n" + "\n".join(lines) + "\n")
    done = subprocess.run([yade_python()[0], "law.py"], cwd=folder, env=environment(), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    contacts = {name: read_csv(folder / f"{name}.particles.csv", folder / f"{name}.contacts.csv") for name in CASES}
    return law, contacts


def _normal(case: str) -> tuple[float, float]:
    """The overlap (m) of a case's contact, from the same float positions, and its approach speed (m/s)."""
    disks, _ = CASES[case]
    if len(disks) == 2:
        return 2 * R - (disks[1][0] - disks[0][0]), SPEED
    x, y, _, _ = disks[0]
    return R - min(x, y), SPEED


@pytest.mark.engine("yade")
@pytest.mark.parametrize("case", ["pair", "bottom"])
def test_first_force_is_spring_plus_dashpot(first_evaluations, case):
    law, contacts = first_evaluations
    snapshot = contacts[case]
    force = snapshot.forces if case == "pair" else snapshot.wall_forces
    assert force.shape == (1, 2)
    delta, speed = _normal(case)
    expected = law.kn * delta + law.damping * speed
    normal = abs(force[0, 0]) if case == "pair" else force[0, 1]
    assert normal == pytest.approx(expected, rel=1e-12)
    assert force[0, 1 if case == "pair" else 0] == 0.0
    if case == "bottom":
        assert snapshot.wall_ids.tolist() == [-1]
        assert snapshot.wall_points[0, 1] == pytest.approx(-delta / 2, rel=1e-9)  # mid-overlap: lever arm r - delta/2


@pytest.mark.engine("yade")
@pytest.mark.parametrize("case, wall, friction", [("pair-slide", None, "friction"), ("bottom-slide", -1, "wall_friction"),
                                                  ("side-slide", -2, "side_friction")])
def test_friction_of_each_pair_of_materials(first_evaluations, case, wall, friction):
    """A sliding first contact is capped at its own pair's coefficient (the MatchMaker)."""
    law, contacts = first_evaluations
    snapshot = contacts[case]
    force = snapshot.forces[0] if wall is None else snapshot.wall_forces[0]
    normal_axis = 0 if case in ("pair-slide", "side-slide") else 1
    delta, speed = _normal(case)
    assert abs(force[normal_axis]) == pytest.approx(law.kn * delta + law.damping * speed, rel=1e-12)
    assert abs(force[1 - normal_axis]) == pytest.approx(getattr(law, friction) * abs(force[normal_axis]), rel=1e-12)
    if wall is not None:
        assert snapshot.wall_ids.tolist() == [wall]


# -- a tiny run through every phase -------------------------------------------------------------------------


@pytest.mark.engine("yade")
def test_run_folder_reads_like_the_other_engines(tiny_run):
    scene = read_scene(tiny_run / "scene.toml")
    snapshots = list(read_run(tiny_run))
    assert [depth for depth, _ in snapshots] == list(scene.punch.depths)
    state = RunState.load(tiny_run)
    assert state.phase == "done"
    for depth, target in zip(scene.punch.depths, depth_steps(scene)):
        with np.load(tiny_run / f"{snapshot_stem(depth)}.npz") as data:
            assert int(data["step"]) == state.punch_step0 + target
    assert {int(w) for _, snapshot in snapshots for w in snapshot.wall_ids} == {-1, -2, -3}
    assert list(state.phase_ends) == ["settle_fill", "settle_level", "indent"]
    assert state.phase_ends["settle_level"]["step"] == state.punch_step0
    assert all(state.wall_seconds[phase] > 0 for phase in state.phase_ends)
    assert state.atom_steps > 0 and state.run_seconds > 0 and state.particles == snapshots[0][1].n_particles
    centres, radii = fill_positions(scene)
    fill = np.loadtxt(tiny_run / FILL_FILE, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(fill, np.column_stack([centres, radii]))  # the other engines' disks
    assert "atom-steps/s" in (tiny_run / "simulate.log").read_text()


@pytest.mark.engine("yade")
def test_snapshots_equal_their_csv(tiny_run):
    """The NPZ is the CSV read back, and the CSV is what write_csv writes of it, byte for byte."""
    scene = read_scene(tiny_run / "scene.toml")
    for depth, snapshot in read_run(tiny_run):
        again = read_snapshot(scene, tiny_run, depth)
        for name in ARRAY_FIELDS:
            ours, theirs = getattr(snapshot, name), getattr(again, name)
            assert (ours is None and theirs is None) or np.array_equal(ours, theirs), name
        particles, contacts = snapshot_files(tiny_run, depth)
        write_csv(snapshot, particles.with_suffix(".again"), contacts.with_suffix(".again"))
        assert particles.with_suffix(".again").read_bytes() == particles.read_bytes()
        assert contacts.with_suffix(".again").read_bytes() == contacts.read_bytes()


@pytest.mark.engine("yade")
def test_settled_bed_is_carried_by_the_walls(tiny_run):
    scene = read_scene(tiny_run / "scene.toml")
    _, snapshot = next(read_run(tiny_run))
    p = scene.particles
    weight = p.density * p.thickness * math.pi * snapshot.radii**2 * scene.gravity
    assert snapshot.wall_forces[:, 1].sum() == pytest.approx(weight.sum(), rel=0.01)
    np.testing.assert_allclose(snapshot.masses * scene.gravity, weight, rtol=1e-15)
    balance = force_balance(snapshot)
    assert balance.checked and balance.largest < 1e-12 and balance.n_flagged == 0
    assert balance.gravity == pytest.approx([0.0, -scene.gravity], abs=1e-9)


@pytest.mark.engine("yade")
def test_chains_appear(tiny_run):
    for _, snapshot in list(read_run(tiny_run))[::5]:
        assert find_force_chains(snapshot).stats["n_chains"] > 0


@pytest.mark.engine("yade")
def test_forces_csv_is_the_bed_on_each_wall(tiny_run):
    """A row every log_every steps and at each depth; the punch row is minus its contacts of the snapshot."""
    scene = read_scene(tiny_run / "scene.toml")
    header = (tiny_run / FORCES_FILE).read_text().splitlines()[0].split(",")
    assert header[3:] == [f"{w}_force_{a}" for w in ("punch", "bottom", "sides") for a in "xy"]
    rows = np.loadtxt(tiny_run / FORCES_FILE, delimiter=",", skiprows=1)
    state = RunState.load(tiny_run)
    since = rows[:, 0].astype(int) - state.punch_step0
    targets = depth_steps(scene)
    assert set(since) == set(range(0, targets[-1] + 1, scene.punch.log_every)) | set(targets)
    for (depth, snapshot), target in zip(read_run(tiny_run), targets):
        row = rows[since == target][0]
        for k, wall in enumerate((-3, -1, -2)):
            on_wall = -snapshot.wall_forces[snapshot.wall_ids == wall].sum(axis=0)
            np.testing.assert_allclose(row[3 + 2 * k:5 + 2 * k], on_wall, rtol=1e-12, atol=1e-12)
    assert rows[-1, 4] > 0  # the bed pushes the punch up


@pytest.mark.engine("yade")
def test_pipeline_analyses_tracks_and_reports_a_yade_run(tiny_run, tmp_path):
    """`forcechains run --engine yade` on a finished run: simulate is skipped, the rest reads it as any run."""
    folder = tmp_path / "run"
    shutil.copytree(tiny_run, folder)
    with open(tmp_path / "pipeline.log", "w") as log:
        outcome = run_pipeline(folder, TINY, engine="yade", track=True, report=True, log=log)
    assert outcome.status == DONE, outcome.message
    assert (folder / "analysis" / "summary.csv").exists() and (folder / "tracks" / "events.csv").exists()
    assert (folder / "report" / "report.md").exists()


# -- kill, resume, errors --------------------------------------------------------------------------------------


def _yade_child(driver: subprocess.Popen, deadline: float) -> int:
    """The pid of the YADE process the driver started (Linux /proc: the driver's one child)."""
    children = Path(f"/proc/{driver.pid}/task/{driver.pid}/children")
    while time.monotonic() < deadline and driver.poll() is None:
        pids = children.read_text().split()
        if pids:
            return int(pids[0])
        time.sleep(0.05)
    raise AssertionError("the driver started no YADE process")


@pytest.mark.engine("yade")
def test_resume_after_kill_completes_the_same_run(tiny_run, tmp_path):
    """SIGKILL to YADE's process group in the indent: one error line with the --resume command; the resumed run
    has every snapshot depth, and (restarts are reloaded as they are written) is the uninterrupted run bit for bit."""
    folder = tmp_path / "run"
    driver = subprocess.Popen([sys.executable, "-m", "forcechains", "simulate", "--engine", "yade", str(TINY), "--out",
                               str(folder)], cwd=ROOT, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    yade = _yade_child(driver, deadline)
    while len(list(folder.glob("snapshots/*.npz"))) < 3 and time.monotonic() < deadline and driver.poll() is None:
        time.sleep(0.05)
    os.killpg(yade, signal.SIGKILL)  # YADE runs in a session of its own
    _, stderr = driver.communicate(timeout=60)
    scene = read_scene(TINY)
    killed_with = len(list(folder.glob("snapshots/*.npz")))
    assert driver.returncode == 1 and 3 <= killed_with < len(scene.punch.depths), "the kill came too late"
    errors = [line for line in stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "YADE was killed by SIGKILL in phase indent" in errors[0]
    assert f"forcechains simulate --resume {folder}" in errors[0]
    assert ENGINE.simulate(scene, folder, resume=True, options=Options(progress=False)).phase == "done"
    resumed, straight = dict(read_run(folder)), dict(read_run(tiny_run))
    assert list(resumed) == list(straight)
    last = scene.punch.depths[-1]
    np.testing.assert_array_equal(resumed[last].positions, straight[last].positions)
    assert (folder / FORCES_FILE).read_text() == (tiny_run / FORCES_FILE).read_text()


@pytest.mark.engine("yade")
@pytest.mark.parametrize("broken, said", [
    ("new_simulation()\nO.engines = O.engines + [PyRunner(command='no_such_function()', iterPeriod=1)]\nrun(3)\n",
     "NameError: name 'no_such_function' is not defined"),
    ("def broken(:\n", "SyntaxError: invalid syntax"),
])
def test_error_inside_yade_is_one_message(tmp_path, monkeypatch, broken, said):
    monkeypatch.setattr(commands, "input_script", lambda scene, law, modules=None: commands.program(scene, law)
                        + "\n" + broken)
    with pytest.raises(SimulationError) as error:
        ENGINE.simulate(read_scene(TINY), tmp_path / "run", options=Options(progress=False))
    message = str(error.value)
    assert "\n" not in message and said in message and "in phase settle_fill" in message
    assert RunState.load(tmp_path / "run").phase == "settle_fill"


@pytest.mark.engine("yade")
def test_more_ranks_are_refused(tmp_path):
    with pytest.raises(InputError, match="one thread"):
        ENGINE.simulate(read_scene(TINY), tmp_path / "run", options=Options(progress=False, ranks=2))
