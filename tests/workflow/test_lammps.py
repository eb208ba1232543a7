"""Real (small) LAMMPS runs of the punch workflow: physics checks, snapshots, MPI, resume."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from analysis.runs.folder import read_run, read_run_scene
from workflow.lammps import commands as lammps_commands
from workflow.lammps.extract import box_of, local_atoms, local_pairs, local_walls, merge
from analysis.runs.folder import FORCES_FILE, snapshot_stem
from workflow.engine import Options
from workflow.lammps.driver import FINAL_DUMP
from workflow.lammps.run import ENGINE, simulate
from workflow.scene_file import read_scene

from tests.support import INPUTS, VENV_BIN
from tests.support.workflow import lammps_session, variant

pytestmark = pytest.mark.engine("lammps")

TINY = INPUTS / "punch-tiny.toml"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """The tiny scene run once on this process, with snapshots."""
    folder = tmp_path_factory.mktemp("tiny") / "run"
    simulate(read_scene(TINY), folder, options=Options(progress=False))
    return folder


def masses(scene, radii: np.ndarray) -> np.ndarray:
    p = scene.particles
    return p.density * p.thickness * math.pi * radii**2


def net_forces(snapshot, weight: np.ndarray) -> np.ndarray:
    """Sum of the contact forces (third law for the second disk), wall forces and weight per disk."""
    net = np.zeros_like(snapshot.positions)
    np.add.at(net, snapshot.pairs[:, 0], snapshot.forces)
    np.add.at(net, snapshot.pairs[:, 1], -snapshot.forces)
    np.add.at(net, snapshot.wall_particles, snapshot.wall_forces)
    net[:, 1] -= weight
    return net


def read_dump(path: Path) -> np.ndarray:
    return np.loadtxt(path, skiprows=9)


@contextlib.contextmanager
def settled_bed(scene, run_folder, log_folder, monkeypatch):
    """A LAMMPS instance holding the bed of `run_folder` at the end of settling (its restart file), closed after."""
    lmp = lammps_session(log_folder)
    monkeypatch.chdir(run_folder)
    try:
        for command in lammps_commands.restarted(scene, ENGINE.law(scene), "restart/settle_level.restart"):
            lmp.command(command)
        yield lmp
    finally:
        lmp.close()


def test_run_folder_has_every_depth_in_order(tiny_run):
    scene = read_scene(TINY)
    depths = [depth for depth, _ in read_run(tiny_run)]
    assert depths == list(scene.punch.depths)
    assert read_run_scene(tiny_run)["scene"]["name"] == "punch-tiny"
    for depth, snapshot in read_run(tiny_run):
        assert len(np.unique(np.sort(snapshot.pairs, axis=1), axis=0)) == len(snapshot.pairs)  # each pair once
        assert set(np.unique(snapshot.wall_ids)) <= {-1, -2, -3}
        assert (snapshot.wall_ids == -3).any() == (depth > 0)
        stem = tiny_run / snapshot_stem(depth)
        atoms = read_dump(Path(f"{stem}.atoms.dump"))
        assert np.array_equal(atoms[:, 0].astype(int), snapshot.ids)
        contacts = read_dump(Path(f"{stem}.contacts.dump")).reshape(-1, 6)
        assert len(contacts) == len(snapshot.pairs)
    assert (tiny_run / "in.lammps").read_text() == ENGINE.input_script(scene)


@pytest.mark.parametrize("name", ["punch-tiny", "punch-default-matched", "punch-tiny-three", "poured"])
def test_law_variables_give_lammps_the_doubles_of_the_law(name, tmp_path):
    """in.lammps' variables hand LAMMPS the law's numbers: each ``${x}`` parses back to the law's double, and
    ``${model} ${mu}`` of each surface is the granular model with every number written out (`granular_model`)."""
    poured = {"fill": {"friction": 0.0}, "walls": {"side_friction": 0.2}}  # every surface, in a file without comments
    scene = read_scene(variant(tmp_path / "s.toml", **poured) if name == "poured" else INPUTS / f"{name}.toml")
    law = ENGINE.law(scene)
    numbers = {}
    lammps_commands.model_arguments(law, lambda variable, value: str(numbers.setdefault(variable, value)))
    surfaces = lammps_commands.frictions(scene, law)
    lmp = lammps_session(tmp_path)
    try:
        for line in lammps_commands.law_variables(scene, law):
            lmp.command(line)
        for variable, value in (numbers | surfaces).items():
            lmp.command(f"variable {variable}_read equal ${{{variable}}}")
            assert lmp.extract_variable(f"{variable}_read") == value  # the same double, bit for bit
        for friction, value in surfaces.items():
            lmp.command(f'variable surface string "{lammps_commands.on(friction)}"')
            assert lmp.extract_variable("surface") == lammps_commands.granular_model(law, value)
    finally:
        lmp.close()
    assert len(numbers) >= 3 and "mu" in surfaces


def test_settled_bed_is_carried_by_the_walls(tiny_run, tmp_path, monkeypatch):
    """Bottom and side walls carry the bed's weight: within 1% on average, 5% at the depth-0 snapshot.

    At the paper's 1e-9 J per disk the low-friction bed still creeps, and
    its wall load fluctuates by a few per cent from one instant to the next.
    """
    scene = read_scene(TINY)
    _, bed = next(read_run(tiny_run))
    weight = (masses(scene, bed.radii) * scene.gravity).sum()
    assert bed.wall_forces[:, 1].sum() == pytest.approx(weight, rel=0.05)
    assert bed.wall_forces[bed.wall_ids == -2, 1].sum() != 0.0  # side walls carry part by friction
    with settled_bed(scene, tiny_run, tmp_path, monkeypatch) as lmp:
        lmp.command("run 0 pre yes post no")
        loads = []
        for _ in range(400):  # the bed breathes with a period of a few hundred steps
            lmp.command("run 37 pre no post no")
            loads.append(sum(np.array(lmp.numpy.extract_compute(f"{w}_force", 0, 1))[1] for w in ("bottom", "sides")))
    assert np.mean(loads) == pytest.approx(weight, rel=0.01)


@pytest.mark.parametrize("index", [0, 5, 10])
def test_contact_forces_add_up_to_lammps_forces(tiny_run, index):
    """Per disk: pair contacts (third law), wall contacts and weight = LAMMPS' total force."""
    scene = read_scene(TINY)
    depth, snapshot = list(read_run(tiny_run))[index]
    weight = masses(scene, snapshot.radii) * scene.gravity
    lammps_force = read_dump(Path(f"{tiny_run / snapshot_stem(depth)}.atoms.dump"))[:, 9:11]
    error = np.linalg.norm(net_forces(snapshot, weight) - lammps_force, axis=1)
    assert error.max() < 1e-4 * weight.max() + 1e-5 * np.abs(lammps_force).max()


def test_punch_reaction_is_minus_its_contact_forces(tiny_run):
    rows = np.genfromtxt(tiny_run / FORCES_FILE, delimiter=",", names=True)
    by_step = {int(row["step"]): row for row in rows}
    for depth, snapshot in read_run(tiny_run):
        step = int(np.load(tiny_run / f"{snapshot_stem(depth)}.npz")["step"])
        if depth == 0:
            continue
        punch = snapshot.wall_forces[snapshot.wall_ids == -3].sum(axis=0)
        row = by_step[step]
        # forces.csv: the last normal step (half-step velocities); the snapshot: a set-up at this
        # step's velocities with the punch moving. They differ at O(dt); a snapshot that saw the
        # punch at rest would miss its dashpot, gamma v_punch, about 0.2-0.4 N per punch contact.
        contacts = np.count_nonzero(snapshot.wall_ids == -3)
        assert abs(row["punch_force_y"] + punch[1]) <= 0.02 * abs(row["punch_force_y"]) + 0.01 * contacts
        # tangentially, each evaluation is within the Coulomb cap of its normal force
        cap = read_scene(tiny_run / "scene.toml").contact.wall_friction * max(abs(row["punch_force_y"]), abs(punch[1]))
        assert abs(row["punch_force_x"] + punch[0]) <= 2 * cap + 0.01 * contacts
        assert row["punch_force_y"] >= 0  # the bed pushes the punch up (or, clipped, not at all)
    assert rows["punch_force_y"][-1] > 0
    assert rows["depth"][-1] == pytest.approx(0.1, abs=1e-4)


def test_snapshots_do_not_change_the_physics(tiny_run, tmp_path):
    simulate(read_scene(TINY), tmp_path / "bare", options=Options(snapshots=False, progress=False))
    assert not list((tmp_path / "bare").glob("snapshots/*"))
    with_snapshots = read_dump(tiny_run / FINAL_DUMP)
    without = read_dump(tmp_path / "bare" / FINAL_DUMP)
    assert np.array_equal(with_snapshots, without)


def test_stress_atom_equals_contact_sums(tiny_run, tmp_path, monkeypatch):
    """compute stress/atom (pair part: half of r_ij x f_ij to each disk) = the snapshot's sums."""
    scene = read_scene(TINY)
    with settled_bed(scene, tiny_run, tmp_path, monkeypatch) as lmp:
        lmp.command("compute pair_stress all stress/atom NULL pair")
        lmp.command("compute stress_sum all reduce sum c_pair_stress[1]")
        lmp.command("thermo_style custom step c_stress_sum")  # output makes LAMMPS tally the virial
        lmp.command("run 300 pre yes post no")
        lmp.command("run 0 pre yes post no")  # contacts and virial of the same (setup) evaluation
        from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

        part = local_atoms(lmp)
        part.update(local_pairs(lmp) | local_walls(lmp, lammps_commands.fixed_walls(scene)))
        snapshot = merge([part], *box_of(lmp))
        stress = np.array(lmp.numpy.extract_compute("pair_stress", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[: len(stress)]))
        stress = stress[order]
    branch = snapshot.positions[snapshot.pairs[:, 0]] - snapshot.positions[snapshot.pairs[:, 1]]
    half = 0.5 * branch[:, :, None] * snapshot.forces[:, None, :]
    mine = np.zeros((snapshot.n_particles, 2, 2))
    np.add.at(mine, snapshot.pairs[:, 0], half)
    np.add.at(mine, snapshot.pairs[:, 1], half)
    lammps_xx_yy_xy = -stress[:, [0, 1, 3]]  # minus the virial (pressure x volume); xy = dx f_y, not symmetrised
    mine_xx_yy_xy = np.column_stack([mine[:, 0, 0], mine[:, 1, 1], mine[:, 0, 1]])
    scale = np.abs(mine_xx_yy_xy).max()
    assert np.abs(lammps_xx_yy_xy - mine_xx_yy_xy).max() < 1e-9 * scale
    assert np.allclose(lammps_xx_yy_xy.sum(axis=0), mine_xx_yy_xy.sum(axis=0), rtol=1e-10, atol=1e-12 * scale)


def test_dropped_disk_rebounds_with_the_restitution(tmp_path, monkeypatch):
    """With a fine time step; at Table I's (7 steps per wall collision) Verlet gives 0.28 for 0.316."""
    scene_file = variant(
        tmp_path / "drop.toml",
        drop=("punch", "rolling"),
        particles={"count": 1, "radius_min": 2.0e-3, "radius_max": 2.0e-3},
        box={"width": 0.02, "bed_height": 0.01, "fill_height": 0.02},
        fill={"jitter": 0.0, "spacing": 4.0},
        numerics={"timestep": 1.843e-6},
    )
    scene = read_scene(scene_file)
    monkeypatch.chdir(tmp_path)
    lammps_commands.write_data_file(tmp_path / lammps_commands.DATA_FILE, scene)
    lmp = lammps_session(tmp_path)
    try:
        for command in lammps_commands.fresh(scene, ENGINE.law(scene)):
            lmp.command(command)
        lmp.command("run 0 pre yes post no")
        from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

        touching_before, v_in, v_out, previous = False, None, None, 0.0
        for _ in range(100000):
            lmp.command("run 1 pre no post no")
            touching = lmp.numpy.extract_fix("bottom", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[0, 0] > 0
            vy = float(lmp.numpy.extract_atom("v")[0, 1])
            if touching and not touching_before and v_in is None:
                v_in = previous
            if touching_before and not touching and v_in is not None:
                v_out = vy
                break
            touching_before, previous = touching, vy
    finally:
        lmp.close()
    assert v_in is not None and v_out is not None
    assert -v_out / v_in == pytest.approx(scene.contact.restitution, rel=0.02)


def forcechains(*args: str, ranks: int = 1, **kwargs) -> subprocess.Popen:
    command = [str(VENV_BIN / "forcechains"), *args]
    if ranks > 1:
        command = [str(VENV_BIN / "mpiexec"), "-n", str(ranks), *command]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


BARE_RUN = """
import sys
from pathlib import Path
from workflow.engine import Options
from workflow.lammps.run import ENGINE, simulate
from workflow.scene_file import read_scene
simulate(read_scene(sys.argv[1]), Path(sys.argv[2]), options=Options(snapshots=False, progress=False))
"""


def test_two_ranks_complete_with_valid_snapshots_that_change_nothing(tmp_path):
    run = forcechains("simulate", str(TINY), "--out", str(tmp_path / "run"), ranks=2)
    _, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    bare = [str(VENV_BIN / "python"), "-c", BARE_RUN, str(TINY), str(tmp_path / "bare")]
    bare = subprocess.run([str(VENV_BIN / "mpiexec"), "-n", "2", *bare], capture_output=True, text=True, timeout=300)
    assert bare.returncode == 0, bare.stderr
    assert np.array_equal(read_dump(tmp_path / "run" / FINAL_DUMP), read_dump(tmp_path / "bare" / FINAL_DUMP))
    scene = read_scene(TINY)
    snapshots = list(read_run(tmp_path / "run"))
    assert [d for d, _ in snapshots] == list(scene.punch.depths)
    _, bed = snapshots[0]
    weight = masses(scene, bed.radii) * scene.gravity
    assert bed.wall_forces[:, 1].sum() == pytest.approx(weight.sum(), rel=0.05)
    depth, last = snapshots[-1]
    lammps_force = read_dump(Path(f"{tmp_path / 'run' / snapshot_stem(depth)}.atoms.dump"))[:, 9:11]
    weight = masses(scene, last.radii) * scene.gravity
    error = np.abs(net_forces(last, weight) - lammps_force).max()
    assert error < 1e-4 * weight.max() + 1e-5 * np.abs(lammps_force).max()


def test_neighbour_and_balance_settings_run_on_two_ranks(tmp_path):
    """[numerics] neigh_every, neigh_delay, binsize and balance reach LAMMPS as written, and a bed split
    across its height (processors 1 * 1, the split `fix balance` has to move as the fill settles) completes
    with the bed carried by the walls."""
    numerics = {"neigh_every": 5, "neigh_delay": 10, "binsize": 0.004, "balance": 500, "processors": "1 * 1"}
    scene_file = variant(tmp_path / "s.toml", numerics=numerics)
    run = forcechains("simulate", str(scene_file), "--out", str(tmp_path / "run"), ranks=2)
    _, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    script = (tmp_path / "run" / "in.lammps").read_text()
    assert "neigh_modify delay 10 every 5 check yes binsize 0.004" in script
    assert "fix balance all balance 500 1.05 shift y 10 1.05" in script
    scene = read_scene(scene_file)
    snapshots = list(read_run(tmp_path / "run"))
    assert [d for d, _ in snapshots] == list(scene.punch.depths)
    _, bed = snapshots[0]
    assert bed.wall_forces[:, 1].sum() == pytest.approx((masses(scene, bed.radii) * scene.gravity).sum(), rel=0.05)


def test_resume_after_kill_completes_the_same_depths(tmp_path):
    scene_file = variant(tmp_path / "tiny.toml", numerics={"restart_every": 0.5})
    folder = tmp_path / "run"
    run = forcechains("simulate", str(scene_file), "--out", str(folder), start_new_session=True)
    deadline = time.monotonic() + 200
    while time.monotonic() < deadline:
        state = json.loads((folder / "state.json").read_text()) if (folder / "state.json").exists() else {}
        if state.get("phase") == "indent" and "periodic" in (state.get("restart") or ""):
            if len(list(folder.glob("snapshots/*.npz"))) >= 2:
                break
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGKILL)
    run.communicate()
    before = json.loads((folder / "state.json").read_text())["wall_seconds"]
    assert before.get("indent", 0.0) > 0, "the wall time of the killed phase is kept up to its last restart"
    killed_with = sorted(p.name for p in folder.glob("snapshots/*.npz"))
    assert 2 <= len(killed_with) < len(read_scene(scene_file).punch.depths), "the kill came too late"
    mtimes = {name: (folder / "snapshots" / name).stat().st_mtime_ns for name in killed_with}
    resumed = forcechains("simulate", "--resume", str(folder))
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert [d for d, _ in read_run(folder)] == list(read_scene(scene_file).punch.depths)
    assert all((folder / "snapshots" / name).stat().st_mtime_ns == mtimes[name] for name in killed_with)
    steps = np.genfromtxt(folder / FORCES_FILE, delimiter=",", names=True)["step"]
    assert (np.diff(steps) > 0).all()
    after = json.loads((folder / "state.json").read_text())["wall_seconds"]
    assert after["indent"] > before["indent"] and after["settle_fill"] == before["settle_fill"]


def test_existing_run_folder_is_not_overwritten(tiny_run):
    from forcechains import cli

    assert cli.main(["simulate", str(TINY), "--out", str(tiny_run)]) == 2


def test_unstable_time_step_stops_with_a_clear_message(tmp_path):
    """Forced past the guard (dt/t_c ~ 1), the run stops on the energy budget or lost atoms."""
    from workflow.engine import SimulationError

    scene = read_scene(variant(tmp_path / "s.toml", drop=("rolling",), particles={"thickness": 0.0005}))
    with pytest.raises(SimulationError, match=r"(energy budget|Lost atoms).*step \d+|step \d+.*(Lost atoms|energy)"):
        simulate(scene, tmp_path / "run", options=Options(max_dt_ratio=10.0, progress=False))


@pytest.mark.slow
def test_default_scene_completes_on_two_ranks(tmp_path):
    """`make run`'s scene: a few thousand disks, every depth, walls carrying the settled bed (minutes)."""
    scene_file = INPUTS / "punch-default.toml"
    run = forcechains("simulate", str(scene_file), "--out", str(tmp_path / "run"), ranks=2)
    _, err = run.communicate(timeout=900)
    assert run.returncode == 0, err
    scene = read_scene(scene_file)
    snapshots = list(read_run(tmp_path / "run"))
    assert [d for d, _ in snapshots] == list(scene.punch.depths)
    _, bed = snapshots[0]
    assert 3000 < bed.n_particles < 5000
    weight = (masses(scene, bed.radii) * scene.gravity).sum()
    assert bed.wall_forces[:, 1].sum() == pytest.approx(weight, rel=0.05)


def test_branch_from_the_end_of_settling_reproduces_the_indentation(tiny_run, tmp_path):
    """A run resumed from the restart that ends settle_level (a study branch) redoes every depth, 0 included.

    Same scene, same restart: the branch must give the base run's snapshots
    bit for bit (one rank, walls: the restart reorders nothing), which
    checks both the branch (`forcechains.study.runner.branch`) and that a resume
    at that point does not take depth 0 for done.
    """
    from forcechains.study.runner import branch

    folder = tmp_path / "branch"
    branch(tiny_run, "settle_level", tomllib.loads((tiny_run / "scene.toml").read_text()), folder)
    simulate(read_scene(folder / "scene.toml"), folder, resume=True, options=Options(progress=False))
    base, branched = list(read_run(tiny_run)), list(read_run(folder))
    assert [d for d, _ in branched] == [d for d, _ in base]
    for (_, a), (_, b) in zip(base, branched):
        np.testing.assert_array_equal(a.positions, b.positions)
        np.testing.assert_array_equal(a.forces, b.forces)
        np.testing.assert_array_equal(a.wall_forces, b.wall_forces)
