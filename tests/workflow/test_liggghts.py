"""The LIGGGHTS route: input generation, real (small) LIGGGHTS runs, run folders, resume, MPI."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.runs.folder import read_run, read_run_scene
from workflow.liggghts import commands as liggghts_commands
from workflow.liggghts import data as liggghts_data
from analysis.runs.folder import FORCES_FILE, snapshot_stem
from workflow.contact import gamma_n_for, matched_model, reference_mass
from workflow.engine import Options, SimulationError, depth_steps
from workflow.liggghts.run import simulate
from workflow.scene_file import parse_scene
from workflow.restitution import clipped_restitution
from workflow.runstate import RunState
from workflow.liggghts.stl import box_triangles

from tests.support import INPUTS, ROOT
from tests.support.workflow import read_matched_scene, scene_data, variant

MATCHED = {"contact": {"model": "matched", "tangential_damping": 0.0}, "rolling": {"friction": 0.1}}


def matched_variant(path: Path, drop: tuple[str, ...] = (), **tables) -> Path:
    """A tiny scene on the matched model, with tables dropped or changed as `workflow_fixtures.variant`."""
    merged = {table: dict(values) for table, values in MATCHED.items()}
    for table, values in tables.items():
        merged.setdefault(table, {}).update(values)
    if "rolling" in drop:
        merged.pop("rolling")
    return variant(path, drop=tuple({"rolling", *drop}), **merged)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """The tiny scene run once by LIGGGHTS, with snapshots."""
    folder = tmp_path_factory.mktemp("liggghts-tiny")
    scene, matched = read_matched_scene(matched_variant(folder / "scene.toml"))
    simulate(scene, folder / "run", options=Options(progress=False))
    return folder / "run"


# -- scene and input, no engine -----------------------------------------------------------------


def test_lammps_route_scene_is_refused_with_the_fix():
    with pytest.raises(InputError, match='model = "matched"'):
        read_matched_scene(INPUTS / "punch-tiny.toml")


@pytest.mark.parametrize(
    "table, key, value",
    [("contact", "tangential_damping", 1.0), ("rolling", "stiffness", 5.65), ("rolling", "damping", 0.1)],
)
def test_matched_scene_refuses_keys_it_cannot_honour(table, key, value):
    data = scene_data()
    data["contact"]["model"] = "matched"
    data["contact"].pop("tangential_damping")
    data["rolling"] = {"friction": 0.1, key: value} if table == "rolling" else {"friction": 0.1}
    if table == "contact":
        data["contact"][key] = value
    with pytest.raises(InputError, match=key):
        matched_model(parse_scene(data))


def test_matched_rolling_spring_is_kt_for_lammps(tmp_path):
    scene, matched = read_matched_scene(matched_variant(tmp_path / "s.toml"))
    assert scene.rolling.k_roll(scene.particles) == pytest.approx(matched.kt, rel=1e-12)
    assert scene.contact.tangential_damping == 0.0


def test_gamma_n_gives_mean_disks_the_restitution(tmp_path):
    scene, matched = read_matched_scene(matched_variant(tmp_path / "s.toml"))
    zeta = matched.gamma_n * math.sqrt(reference_mass(scene.particles)) / (2 * math.sqrt(matched.kn))
    coefficient = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert clipped_restitution(coefficient) == pytest.approx(scene.contact.restitution, rel=1e-9)
    assert gamma_n_for(scene) == matched.gamma_n


def commands(script: str) -> str:
    """The script without its comments."""
    return "\n".join(line.split("#", 1)[0] for line in script.splitlines())


def test_input_has_only_the_ingredients_the_scene_switches_on(tmp_path):
    bare, matched = read_matched_scene(
        matched_variant(tmp_path / "bare.toml", drop=("rolling", "gravity", "punch"), walls={"sides": False})
    )
    script = commands(liggghts_commands.input_script(bare, matched))
    for absent in ("rolling_friction", "coefficientRollingFriction", "gravity", "xplane", "punch", "mesh"):
        assert absent not in script
    assert "boundary p f p" in script and "yplane" in script
    full, matched = read_matched_scene(matched_variant(tmp_path / "full.toml"))
    script = commands(liggghts_commands.input_script(full, matched))
    for present in ("rolling_friction epsd2", "fix gravity", "fix left", "fix right", "fix bottom", "mesh/surface/stress"):
        assert present in script
    assert script.count(".atoms.dump id type") == len(full.punch.depths)


def test_punch_stl_is_a_closed_outward_box():
    lower, upper = np.array([0.0, 1.0, -0.05]), np.array([2.0, 3.0, 0.05])
    triangles = box_triangles(lower, upper)
    edges: dict[tuple, int] = {}
    for triangle in triangles:
        for a, b in ((0, 1), (1, 2), (2, 0)):
            key = tuple(sorted((tuple(triangle[a]), tuple(triangle[b]))))
            edges[key] = edges.get(key, 0) + 1
        normal = np.cross(triangle[1] - triangle[0], triangle[2] - triangle[0])
        assert np.dot(normal, triangle.mean(axis=0) - 0.5 * (lower + upper)) > 0
    assert len(triangles) == 12 and set(edges.values()) == {2}


# -- real LIGGGHTS runs ------------------------------------------------------------------------


@pytest.mark.engine("liggghts")
def test_run_folder_reads_like_a_lammps_run(tiny_run):
    scene, _ = read_matched_scene(tiny_run / "scene.toml")
    depths = [depth for depth, _ in read_run(tiny_run)]
    assert depths == list(scene.punch.depths)
    assert read_run_scene(tiny_run)["contact"]["model"] == "matched"
    state = RunState.load(tiny_run)
    assert state.phase == "done"
    for depth, target in zip(scene.punch.depths, depth_steps(scene)):
        with np.load(tiny_run / f"{snapshot_stem(depth)}.npz") as data:
            assert int(data["step"]) == state.punch_step0 + target
    ids = {int(w) for _, snapshot in read_run(tiny_run) for w in snapshot.wall_ids}
    assert ids == {-1, -2, -3}
    # phase ends, wall times and atom-steps, as a LAMMPS run keeps them (the factor study reads them)
    assert list(state.phase_ends) == ["settle_fill", "settle_level", "indent"]
    assert state.phase_ends["settle_level"]["step"] == state.punch_step0
    assert state.phase_ends["indent"]["step"] == state.step
    assert all(state.wall_seconds[phase] > 0 for phase in state.phase_ends)
    assert state.atom_steps > 0 and state.run_seconds > 0


@pytest.mark.engine("liggghts")
def test_settled_bed_is_carried_by_the_walls(tiny_run):
    scene, _ = read_matched_scene(tiny_run / "scene.toml")
    _, snapshot = next(read_run(tiny_run))
    p = scene.particles
    weight = p.density * p.thickness * math.pi * snapshot.radii**2 * scene.gravity
    assert snapshot.wall_forces[:, 1].sum() == pytest.approx(weight.sum(), rel=0.01)
    net = np.zeros_like(snapshot.positions)
    np.add.at(net, snapshot.pairs[:, 0], snapshot.forces)
    np.add.at(net, snapshot.pairs[:, 1], -snapshot.forces)
    np.add.at(net, snapshot.wall_particles, snapshot.wall_forces)
    net[:, 1] -= weight
    assert np.abs(net).sum() < 0.05 * weight.sum()


@pytest.mark.engine("liggghts")
def test_punch_reaction_is_minus_its_contact_forces(tiny_run):
    """forces.csv (the mesh's own force) against the punch contacts of each snapshot."""
    scene, _ = read_matched_scene(tiny_run / "scene.toml")
    rows = np.loadtxt(tiny_run / FORCES_FILE, delimiter=",", skiprows=1)
    state = RunState.load(tiny_run)
    for (depth, snapshot), target in list(zip(read_run(tiny_run), depth_steps(scene)))[2:]:
        row = rows[rows[:, 0] == state.punch_step0 + target][0]
        on_punch = -snapshot.wall_forces[snapshot.wall_ids == liggghts_data.PUNCH_ID].sum(axis=0)
        assert row[4] > 0
        assert row[3:5] == pytest.approx(on_punch, rel=0.05, abs=0.02 * row[4])


@pytest.mark.engine("liggghts")
def test_log_reports_throughput(tiny_run):
    text = (tiny_run / "simulate.log").read_text()
    assert "atom-steps/s" in text and "snapshot at depth 0.1000" in text


@pytest.mark.engine("liggghts")
def test_dropped_disk_rebounds_with_the_model_restitution(tmp_path):
    """One disk of mean radius on the bottom wall: m* = m, so zeta is sqrt(2) that of two mean disks.

    At a small time step the rebound is the continuous one of `workflow.restitution`
    (at the scene's, a contact lasts a few steps and rebounds 25% less).
    """
    scene, matched = read_matched_scene(
        matched_variant(
            tmp_path / "s.toml", drop=("rolling", "gravity", "punch"), walls={"sides": False}, numerics={"timestep": 2e-7}
        )
    )
    r = scene.particles.radius_mean
    liggghts_data.write_data_file(tmp_path / liggghts_data.DATA_FILE, scene, np.array([[0.05, 1.01 * r]]), np.array([r]))
    lines = [*liggghts_commands.fresh(scene, matched), "velocity all set 0.0 -0.1 0.0", "run 4000", *liggghts_commands.dumps(scene, "drop")]
    (tmp_path / "in.liggghts").write_text("\n".join(lines) + "\n")
    subprocess.run(["liggghts", "-in", "in.liggghts", "-screen", "screen.log", "-log", "log.liggghts"], cwd=tmp_path, check=True)
    atoms = np.loadtxt(tmp_path / "drop.atoms.dump", skiprows=9, ndmin=2)
    zeta = matched.gamma_n * math.sqrt(2 * reference_mass(scene.particles)) / (2 * math.sqrt(matched.kn))
    expected = clipped_restitution(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)))
    assert atoms[0, 7] / 0.1 == pytest.approx(expected, rel=0.01)


@pytest.mark.engine("liggghts")
def test_liggghts_error_becomes_one_clear_message(tmp_path, monkeypatch):
    scene, matched = read_matched_scene(matched_variant(tmp_path / "s.toml"))
    monkeypatch.setattr(liggghts_commands, "input_script", lambda scene, matched, done: "units si\nfrobnicate all\n")
    with pytest.raises(SimulationError, match=r"Unknown command: frobnicate all.*screen\.log"):
        simulate(scene, tmp_path / "run", options=Options(progress=False))


@pytest.mark.engine("liggghts")
def test_snapshots_do_not_change_the_physics(tiny_run, tmp_path):
    scene, matched = read_matched_scene(tiny_run / "scene.toml")
    simulate(scene, tmp_path / "run", options=Options(progress=False, snapshots=False))
    assert not list((tmp_path / "run").glob("snapshots/*"))
    with_snapshots = np.loadtxt(tiny_run / liggghts_data.FINAL_DUMP, skiprows=9)
    without = np.loadtxt(tmp_path / "run" / liggghts_data.FINAL_DUMP, skiprows=9)
    np.testing.assert_array_equal(with_snapshots, without)


@pytest.mark.engine("liggghts")
def test_existing_run_folder_is_not_overwritten(tiny_run):
    scene, matched = read_matched_scene(tiny_run / "scene.toml")
    with pytest.raises(InputError, match="already holds a run"):
        simulate(scene, tiny_run, options=Options(progress=False))


def simulate_in_subprocess(scene_file: Path, folder: Path, **popen) -> subprocess.Popen:
    """`simulate` of `scene_file` into `folder` with LIGGGHTS, in a Python subprocess (to be killed or signalled)."""
    code = (
        "from pathlib import Path; from workflow.scene_file import read_scene; "
        "from workflow.engine import Options; from workflow.liggghts.run import simulate; "
        f"simulate(read_scene({str(scene_file)!r}), Path({str(folder)!r}), options=Options(progress=False))"
    )
    return subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, **popen)


@pytest.mark.engine("liggghts")
def test_resume_after_kill_completes_the_same_snapshots(tiny_run, tmp_path):
    scene_file = tiny_run / "scene.toml"
    folder = tmp_path / "run"
    run = simulate_in_subprocess(scene_file, folder, start_new_session=True)
    deadline = time.monotonic() + 120
    while len(list(folder.glob("snapshots/*.npz"))) < 3 and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    killed_with = sorted(p.name for p in folder.glob("snapshots/*.npz"))
    scene, matched = read_matched_scene(scene_file)
    assert 3 <= len(killed_with) < len(scene.punch.depths), "the kill came too late"
    mtimes = {name: (folder / "snapshots" / name).stat().st_mtime_ns for name in killed_with}
    simulate(scene, folder, resume=True, options=Options(progress=False))
    assert all((folder / "snapshots" / name).stat().st_mtime_ns == mtimes[name] for name in killed_with)
    resumed, straight = dict(read_run(folder)), dict(read_run(tiny_run))
    assert list(resumed) == list(straight)
    last = scene.punch.depths[-1]
    np.testing.assert_array_equal(resumed[last].positions, straight[last].positions)


@pytest.mark.engine("liggghts")
def test_two_ranks_complete_with_valid_snapshots(tmp_path):
    path = matched_variant(tmp_path / "s.toml", punch={"depths": [0.0, 0.01, 0.02]})
    scene, matched = read_matched_scene(path)
    simulate(scene, tmp_path / "run", options=Options(progress=False, ranks=2))
    snapshots = list(read_run(tmp_path / "run"))
    assert [d for d, _ in snapshots] == [0.0, 0.01, 0.02]
    assert all(len(s.pairs) > s.n_particles for _, s in snapshots)


@pytest.mark.engine("liggghts")
def test_liggghts_that_exits_early_with_status_0_is_an_error(tmp_path, monkeypatch):
    scene, matched = read_matched_scene(matched_variant(tmp_path / "s.toml"))
    monkeypatch.setattr(liggghts_commands, "input_script", lambda scene, matched, done: "units si\n")
    with pytest.raises(SimulationError, match=r"stopped in phase settle_fill after step 0 with status 0 before the end"
                       r".*forcechains simulate --resume .*run continues from the start"):
        simulate(scene, tmp_path / "run", options=Options(progress=False))
    assert RunState.load(tmp_path / "run").phase == "settle_fill"


def _liggghts_in(folder: Path) -> int | None:
    """The pid of a LIGGGHTS process working in `folder` (Linux /proc), or None."""
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and (entry / "comm").read_text().strip() == "liggghts" \
                    and (entry / "cwd").resolve() == folder.resolve():
                return int(entry.name)
        except OSError:
            continue
    return None


def sigterm_after_first_snapshot(scene_file: Path, folder: Path) -> str:
    """Run `scene_file` into `folder`, send LIGGGHTS SIGTERM once it is in a run after the first snapshot; the stderr."""
    run = simulate_in_subprocess(scene_file, folder, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and run.poll() is None and not list(folder.glob("snapshots/*.npz")):
        time.sleep(0.05)
    screen = folder / "screen.log"  # wait for a thermo row after the snapshot's commands: a run under way
    start = screen.stat().st_size if screen.exists() else 0
    while time.monotonic() < deadline and run.poll() is None and not re.search(
            r"^\s*\d+\s+\d+", screen.read_text()[start:] if screen.exists() else "", re.MULTILINE):
        time.sleep(0.02)
    pid = _liggghts_in(folder)
    assert pid is not None, "LIGGGHTS ended before the first snapshot"
    os.kill(pid, signal.SIGTERM)
    _, stderr = run.communicate(timeout=120)
    assert run.returncode != 0
    return stderr


@pytest.mark.engine("liggghts")
def test_sigterm_to_liggghts_is_reported_and_the_run_resumes(tiny_run, tmp_path):
    """LIGGGHTS traps SIGTERM, writes its own restart and exits 0: the driver must call that a stop, not the end.

    LIGGGHTS writes the forced restart at its next neighbour decision inside a run (its ``output.cpp``,
    ``restart_requested``): a signal that lands between two runs (the commands after a snapshot, the end of
    a run) quits without one. Each attempt must be reported as a stop; up to three attempts must show the file.
    """
    scene_file = tiny_run / "scene.toml"
    for attempt in range(3):
        folder = tmp_path / f"run-{attempt}"
        stderr = sigterm_after_first_snapshot(scene_file, folder)
        assert "with status 0 before the end of the run (was it sent SIGTERM?)" in stderr
        if list(folder.glob("restart_forced_liggghts_*.data")):
            break
    else:
        pytest.fail("LIGGGHTS no longer writes its forced restart (three SIGTERMs inside a run)")
    scene, _ = read_matched_scene(scene_file)
    assert simulate(scene, folder, resume=True, options=Options(progress=False)).phase == "done"
    assert list(dict(read_run(folder))) == list(dict(read_run(tiny_run)))
