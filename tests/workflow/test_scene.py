"""Scene files, the generated LAMMPS input, the fill and the time-step guard (no LAMMPS run)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.errors import InputError
from forcechains import cli
from workflow.lammps import commands as lammps_commands
from workflow.fill import fill_positions
from workflow.restitution import clipped_restitution, lammps_coefficient
from workflow.scene_file import parse_scene, read_scene
from workflow.contact import HookeRestitution, Matched
from workflow.engines import engine_named
from workflow.stability import check_stability, collision_time, stability

from tests.support import INPUTS
from tests.support.workflow import scene_data, variant


@pytest.mark.parametrize("name", ["punch-paper", "punch-default", "punch-tiny", "punch-default-matched"])
def test_inputs_read_and_pass_the_guard(name):
    scene = read_scene(INPUTS / f"{name}.toml")
    report = check_stability(scene)
    assert 0.15 < report.pair < 0.2
    assert report.rolling is not None and report.rolling < 2.0
    assert scene.punch is not None and scene.punch.depths[-1] == pytest.approx(0.1)


def test_paper_scene_is_table_one():
    scene = read_scene(INPUTS / "punch-paper.toml")
    assert (scene.box.width, scene.box.bed_height) == (1.016, 0.508)
    assert (scene.particles.radius_min, scene.particles.radius_max) == (1.27e-3, 2.54e-3)
    assert scene.particles.density == 6854.0 and scene.particles.thickness == 0.0254
    assert scene.contact.kn == scene.contact.kt == 5.25e5
    assert scene.contact.restitution == pytest.approx(math.sqrt(0.1))
    assert scene.rolling.stiffness == pytest.approx(50 * 4.4482216152605 * 0.0254, rel=1e-3)
    assert scene.numerics.timestep == 1.843e-5
    assert (scene.punch.width, scene.punch.velocity) == (0.1016, 0.0127)


def test_collision_time_of_undamped_and_damped_springs():
    def law(kn: float, coefficient: float) -> HookeRestitution:
        return HookeRestitution(kn, kn, coefficient, 0.0, 0.1, 0.1, 0.1, None, None, 0.0, None)

    assert collision_time(law(1.0, 1.0), 1.0) == pytest.approx(math.pi)
    e = 0.5
    zeta = -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    assert collision_time(law(8.0, e), 2.0) == pytest.approx(math.pi / (2.0 * math.sqrt(1 - zeta**2)))
    overdamped = Matched(kn=1.0, kt=1.0, gamma_n=10.0, friction=0.1, wall_friction=0.1, rolling_friction=None,
                         side_friction=0.1)
    assert collision_time(overdamped, 1.0) is None


def test_clipped_dashpot_coefficient_for_the_paper_restitution():
    coefficient = lammps_coefficient(math.sqrt(0.1))
    assert coefficient == pytest.approx(0.1879, abs=1e-4)
    assert clipped_restitution(coefficient) == pytest.approx(math.sqrt(0.1), rel=1e-12)
    assert clipped_restitution(1.0) == 1.0 and lammps_coefficient(1.0) == 1.0


@settings(max_examples=50, deadline=None)
@given(restitution=st.floats(0.21, 0.999))
def test_clipping_always_livens_the_rebound(restitution):
    coefficient = lammps_coefficient(restitution)
    assert coefficient < restitution
    assert clipped_restitution(coefficient) == pytest.approx(restitution, rel=1e-9)


def test_thin_disks_are_refused_with_the_numbers(tmp_path):
    scene = read_scene(variant(tmp_path / "s.toml", drop=("rolling",), particles={"thickness": 0.001}))
    assert stability(scene).pair > 0.2
    with pytest.raises(InputError, match=r"dt/t_c|collision time.*--max-dt-ratio"):
        check_stability(scene)
    assert check_stability(scene, max_ratio=2.0).pair > 0.2


def test_stiff_rolling_spring_is_refused(tmp_path):
    scene = read_scene(variant(tmp_path / "s.toml", rolling={"stiffness": 222.0}))
    with pytest.raises(InputError, match="omega dt"):
        check_stability(scene)


@pytest.mark.parametrize(
    "tables, message",
    [
        ({"contact": {"kn": -1.0}}, "kn must be finite and > 0"),
        ({"contact": {"kn": "stiff"}}, "kn must be a number"),
        ({"contact": {"colour": 1}}, "unknown key"),
        ({"punch": {"depths": [0.0, 0.02, 0.01]}}, "depths must increase"),
        ({"walls": {"bottom": 1}}, "true or false"),
        ({"particles": {"count": 100000}}, "fill_height"),
        ({"particles": {"radius_max": 1e-3}}, "radius_max must be >= radius_min"),
        ({"contact": {"restitution": 0.01}}, "the least a clipped dashpot reaches"),
        ({"walls": {"bottom": False}}, "needs \\[walls\\] bottom"),
        ({"punch": {"height": 0.001}}, "height must exceed its final depth"),
        ({"punch": {"depths": [0.0, 0.00001, 0.1]}}, "differ by at least"),
    ],
)
def test_bad_scenes_are_refused(tmp_path, tables, message):
    with pytest.raises(InputError, match=message):
        read_scene(variant(tmp_path / "s.toml", **tables))


def test_missing_key_and_table_are_named():
    data = scene_data()
    del data["contact"]["friction"]
    with pytest.raises(InputError, match=r"\[contact\] is missing 'friction'"):
        parse_scene(data)
    data = scene_data()
    data["magnets"] = {}
    with pytest.raises(InputError, match="unknown table"):
        parse_scene(data)


def test_input_emits_only_what_the_scene_switches_on(tmp_path):
    full = engine_named("lammps").input_script(read_scene(INPUTS / "punch-tiny.toml"))
    assert "rolling sds" in full and "fix gravity" in full and "region punch" in full
    assert "boundary f f p" in full and "fix sides" in full and "density/disc" in full
    assert "fix integrate all nve/sphere disc" in full and "thermo_modify lost error" in full
    bare = engine_named("lammps").input_script(read_scene(variant(tmp_path / "s.toml", drop=("rolling", "punch"),
                                                                  walls={"sides": False})))
    assert "rolling sds" not in bare and "region punch" not in bare and "fix sides" not in bare
    assert "boundary p f p" in bare


def test_numerics_defaults_write_the_engines_own_neighbour_settings(tmp_path):
    """By default LAMMPS and LIGGGHTS check the list every step, on their own bins, with no fix balance;
    LIGGGHTS refuses ``balance`` and YADE every neighbour setting but the skin, each in one line."""
    lammps = engine_named("lammps").input_script(read_scene(INPUTS / "punch-tiny.toml"))
    assert "neigh_modify delay 0 every 1 check yes\n" in lammps and "fix balance" not in lammps
    liggghts = engine_named("liggghts").input_script(read_scene(INPUTS / "punch-default-matched.toml"))
    assert "neigh_modify delay 0 every 1 check yes\n" in liggghts
    changed = variant(tmp_path / "m.toml", "punch-default-matched", numerics={"neigh_every": 10, "binsize": 0.003})
    assert "neigh_modify delay 0 every 10 check yes binsize 0.003\n" in engine_named("liggghts").input_script(
        read_scene(changed))
    with pytest.raises(InputError, match=r"\[numerics\] balance run in LAMMPS only"):
        engine_named("liggghts").law(read_scene(variant(tmp_path / "b.toml", "punch-default-matched",
                                                        numerics={"balance": 100})))
    with pytest.raises(InputError, match=r"YADE does not run \[numerics\] neigh_every"):
        engine_named("yade").law(read_scene(variant(tmp_path / "y.toml", "punch-tiny-three",
                                                    numerics={"neigh_every": 5})))
    with pytest.raises(InputError, match="neigh_delay must be >= 0"):
        read_scene(variant(tmp_path / "d.toml", numerics={"neigh_delay": -1}))


def test_rolling_stiffness_maps_to_k_roll():
    scene = read_scene(INPUTS / "punch-tiny.toml")
    reff = 0.5 * scene.particles.radius_mean
    assert scene.rolling.k_roll(scene.particles) * reff**2 == pytest.approx(scene.rolling.stiffness)


def test_depth_steps_are_exact_steps_of_each_depth():
    scene = read_scene(INPUTS / "punch-tiny.toml")
    steps = lammps_commands.depth_steps(scene)
    travel = np.array(steps) * scene.punch.velocity * scene.numerics.timestep / scene.box.bed_height
    assert steps[0] == 0
    error = np.abs(travel - np.array(scene.punch.depths)) * scene.box.bed_height
    assert error.max() <= 0.5 * scene.punch.velocity * scene.numerics.timestep * (1 + 1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), jitter=st.floats(0.0, 1.0), spacing=st.floats(1.01, 2.0))
def test_fill_has_no_contacts_and_stays_inside(tmp_path_factory, seed, jitter, spacing):
    data = scene_data()
    data["scene"]["seed"] = seed
    data["fill"] = {"jitter": jitter, "spacing": spacing}
    data["box"]["fill_height"] = 1.0
    scene = parse_scene(data)
    centres, radii = fill_positions(scene)
    assert len(radii) == scene.particles.count
    distance = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    np.fill_diagonal(distance, np.inf)
    assert (distance >= radii[:, None] + radii[None]).all()
    assert (centres[:, 0] >= radii).all() and (centres[:, 0] <= scene.box.width - radii).all()
    assert (centres[:, 1] >= radii).all() and (centres[:, 1] <= scene.box.fill_height - radii).all()


def test_dry_run_prints_the_input_and_the_guard(capsys):
    assert cli.main(["simulate", "--dry-run", str(INPUTS / "punch-tiny.toml")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# forcechains scene 'punch-tiny'")
    assert "pair_style granular" in out and "# dt/t_c, two smallest disks" in out


def test_cli_refuses_unsafe_time_step(tmp_path, capsys):
    scene = variant(tmp_path / "s.toml", drop=("rolling",), particles={"thickness": 0.001})
    assert cli.main(["simulate", "--dry-run", str(scene)]) == 2
    assert "--max-dt-ratio" in capsys.readouterr().err
    assert cli.main(["simulate", "--dry-run", "--max-dt-ratio", "5", str(scene)]) == 0


def test_read_run_refuses_a_folder_without_snapshots(tmp_path):
    from analysis.runs.folder import read_run, read_run_scene

    with pytest.raises(InputError, match="no snapshots"):
        list(read_run(tmp_path))
    with pytest.raises(InputError, match="scene.toml: missing"):
        read_run_scene(tmp_path)


def test_read_run_orders_snapshots_by_depth(tmp_path):
    from analysis.runs.folder import read_run
    from analysis.snapshot import Snapshot
    from analysis.runs.folder import snapshot_path, write_snapshot

    (tmp_path / "snapshots").mkdir()
    for depth in (0.1, 0.0, 0.05):
        snapshot = Snapshot(
            ids=[1, 2],
            positions=[[0.0, 0.0], [0.002, 0.0]],
            radii=[0.001, 0.0011],
            pairs=[[0, 1]],
            forces=[[-1.0, 0.0]],
            wall_particles=[0],
            wall_ids=[-1],
            wall_forces=[[0.0, 2.0]],
            wall_points=[[0.0, -0.001]],
        )
        write_snapshot(snapshot_path(tmp_path, depth), snapshot, depth, step=int(depth * 1000), time=depth)
    assert not list(tmp_path.glob("snapshots/*.tmp"))
    runs = list(read_run(tmp_path))
    assert [d for d, _ in runs] == [0.0, 0.05, 0.1]
    assert runs[0][1].wall_ids.tolist() == [-1] and runs[0][1].forces.tolist() == [[-1.0, 0.0]]
