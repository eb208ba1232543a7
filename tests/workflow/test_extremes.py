"""Stability at the extremes, simulation side: guards, given packings, small real LAMMPS runs.

The guard tests read scenes only. The runs start from ``[fill] positions``
packings written into the test's folder: a few to a few tens of disks, a
second or less each on one core. Disks of radius 2^-9 m (close to Table
I's mean 1.91e-3 m) keep mirror images exact in floating point.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from analysis import find_force_chains
from analysis.errors import InputError
from analysis.reference import reference_force_chains
from analysis.runs.folder import read_run
from forcechains import cli
from workflow.lammps import commands as lammps_commands
from workflow.liggghts import commands as liggghts_commands
from workflow.liggghts import data as liggghts_data
from workflow.fill import overlap_energy, pair_overlaps
from workflow.contact import law_of, matched_model
from workflow.engines import engine_named
from workflow.restitution import damping_ratio, lammps_coefficient
from analysis.runs.folder import POSITIONS_FILE, snapshot_stem
from workflow.scene_file import read_scene
from workflow.stability import MAX_OVERLAP, check_stability

from tests.support.workflow import hexagonal_bed, packing_scene, positions_variant, random_bed, variant, write_positions

LAMMPS = engine_named("lammps")


R = 2.0**-9
"""m: radius of the equal disks (dyadic: x and width - x are both exact)."""
BASES = {"lammps": "punch-tiny", "matched": "punch-default-matched"}
SLIDING = 1e-9
"""Relative slack of the Coulomb cap: LAMMPS rescales the tangential force to mu |F_n| in floating point."""


def merged(defaults: dict[str, dict], tables: dict[str, dict]) -> dict[str, dict]:
    """`defaults` updated table by table with `tables`."""
    out = {table: dict(values) for table, values in defaults.items()}
    for table, values in tables.items():
        out.setdefault(table, {}).update(values)
    return out


def bed_scene(folder: Path, drop: tuple[str, ...] = (), **tables) -> Path:
    """About 55 disks of Table I's radii that fall into a bed 2 cm high, punched at 0.1 m/s to 10%."""
    centres, radii, width = random_bed(8, 7)
    defaults = {
        "box": {"width": width, "bed_height": 0.02, "fill_height": 0.045},
        "punch": {"velocity": 0.1, "depths": [0.0, 0.05, 0.1], "height": 0.005},
        "settle": {"chunk": 1000},
    }
    return packing_scene(folder, centres, radii, drop=drop, **merged(defaults, tables))


def run(scene_file: Path) -> Path:
    """Simulate the scene into ``run/`` beside it (one process, no progress bars); return the run folder."""
    from workflow.engine import Options
    from workflow.lammps.run import simulate

    folder = scene_file.parent / "run"
    simulate(read_scene(scene_file), folder, options=Options(progress=False))
    return folder


def pair_parts(folder: Path, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """Normal and tangential parts of every pair force of a snapshot, from LAMMPS' own contact dump."""
    rows = np.loadtxt(f"{folder / snapshot_stem(depth)}.contacts.dump", skiprows=9, ndmin=2).reshape(-1, 6)
    return rows[:, 2:4], rows[:, 4:6]


def wall_parts(snapshot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wall ids, normal and tangential force magnitudes (|f.n|, |f x n|) of every wall contact.

    n runs from the contact point to the disk centre; for the plane walls it
    is exactly an axis, so the tangential part is then exactly fx (bottom) or
    fy (sides).
    """
    ids, forces = snapshot.wall_ids, snapshot.wall_forces
    normal = snapshot.positions[snapshot.wall_particles] - snapshot.wall_points
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    fn = np.abs(np.sum(forces * normal, axis=1))
    ft = np.abs(forces[:, 0] * normal[:, 1] - forces[:, 1] * normal[:, 0])
    ft[ids == -1] = np.abs(forces[ids == -1, 0])
    ft[ids == -2] = np.abs(forces[ids == -2, 1])
    return ids, fn, ft


def overlap_fractions(snapshot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pair overlaps over the smaller radius; wall ids and wall overlaps over the radius."""
    p, r = snapshot.positions, snapshot.radii
    i, j = snapshot.pairs.T
    pair = (r[i] + r[j] - np.linalg.norm(p[i] - p[j], axis=1)) / np.minimum(r[i], r[j])
    k = snapshot.wall_particles
    wall = (r[k] - np.linalg.norm(snapshot.wall_points - p[k], axis=1)) / r[k]
    return pair, snapshot.wall_ids, wall


# -- guards, no engine ----------------------------------------------------------------------------


@pytest.mark.parametrize("model", ["lammps", "matched"])
def test_time_step_at_and_beyond_the_bound_is_refused(tmp_path, model):
    """dt/t_c equal to max_dt_ratio is refused, as is anything beyond; the next float below passes.

    The bound is set to the scene's own worst ratio, written with repr so
    that it reads back as the same float: "at the bound" is exact.
    """
    worst = check_stability(read_scene(variant(tmp_path / "s.toml", base=BASES[model]))).worst
    for name, bound in (("at", worst), ("beyond", worst * (1 - 1e-6))):
        scene = read_scene(variant(tmp_path / f"{name}.toml", base=BASES[model], numerics={"max_dt_ratio": bound}))
        refused = rf"is {worst:.3f} of the shortest collision time, at or above the safe bound"
        with pytest.raises(InputError, match=refused):
            check_stability(scene)
        with pytest.raises(InputError, match="lower \\[numerics\\] timestep.*--max-dt-ratio"):
            check_stability(read_scene(variant(tmp_path / "s.toml", base=BASES[model])), max_ratio=bound)
    below = variant(tmp_path / "below.toml", base=BASES[model], numerics={"max_dt_ratio": math.nextafter(worst, 1.0)})
    assert check_stability(read_scene(below)).worst == worst


@pytest.mark.parametrize("engine", ["lammps", "liggghts"])
def test_cli_refuses_a_time_step_at_the_bound_in_one_line(tmp_path, capsys, engine):
    """``forcechains simulate --dry-run`` exits 2 with one line at the bound, and prints the input just below it."""
    base = BASES["lammps" if engine == "lammps" else "matched"]
    worst = check_stability(read_scene(variant(tmp_path / "s.toml", base=base))).worst
    scene = variant(tmp_path / "at.toml", base=base)
    assert cli.main(["simulate", "--engine", engine, "--dry-run", "--max-dt-ratio", repr(worst), str(scene)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "at or above the safe bound" in err[0] and f"{worst:.3f}" in err[0]
    below = repr(math.nextafter(worst, 1.0))
    assert cli.main(["simulate", "--engine", engine, "--dry-run", "--max-dt-ratio", below, str(scene)]) == 0


@pytest.mark.parametrize("model", ["lammps", "matched"])
def test_punch_faster_than_the_bed_can_respond_is_refused(tmp_path, capsys, model):
    """v t_c / pi on the smallest disk (the peak overlap of a disk struck at v) must stay below 10% of r_min.

    The limit speed is v_max = 0.1 r_min pi / t_c(wall); 1e-6 on either
    side of it separates refused from accepted. The dry run shows the ratio.
    """
    scene = read_scene(variant(tmp_path / "s.toml", base=BASES[model]))
    report = check_stability(scene)
    limit = scene.punch.velocity * MAX_OVERLAP / report.punch
    fast = variant(tmp_path / "fast.toml", base=BASES[model], punch={"velocity": limit * (1 + 1e-6)})
    refused = r"presses the smallest disk in by 0\.1 of its radius.*lower \[punch\] velocity"
    with pytest.raises(InputError, match=refused):
        check_stability(read_scene(fast))
    slow = variant(tmp_path / "slow.toml", base=BASES[model], punch={"velocity": limit * (1 - 1e-6)})
    assert check_stability(read_scene(slow)).punch == pytest.approx(MAX_OVERLAP, rel=2e-6)
    assert cli.main(["simulate", "--dry-run", str(fast)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert cli.main(["simulate", "--dry-run", str(slow)]) == 0
    assert "# punch overlap, smallest disk:   v t_c/pi = 0.1 r_min" in capsys.readouterr().out


def test_tangential_dashpot_is_reported_and_refused_past_its_explicit_limit(tmp_path):
    """eta_t dt / m_t = 3 x 2 zeta omega_0 dt for two smallest disks: 1.79 at Table I, refused at 2.

    Computed here from the dashpot LAMMPS builds (eta_n = 2 zeta sqrt(m* kn))
    and the disks' tangential mass m* / 3; a tangential_damping raising it to
    2 is refused with what to change (unless --max-dt-ratio overrides the
    time-step bounds), the matched model (no tangential dashpot) has none.
    """
    scene = read_scene(variant(tmp_path / "s.toml"))
    c, p = scene.contact, scene.particles
    reduced = 0.5 * p.mass_min
    eta_n = 2 * damping_ratio(lammps_coefficient(c.restitution)) * math.sqrt(reduced * c.kn)
    expected = c.tangential_damping * eta_n * scene.numerics.timestep / (reduced / 3)
    assert check_stability(scene).tangential == pytest.approx(expected, rel=1e-12)
    assert 1.7 < expected < 2
    limit = 2.0 / expected * c.tangential_damping
    for factor, refused in ((1 - 1e-6, False), (1.0, True), (1.2, True)):
        damped = read_scene(variant(tmp_path / "t.toml", contact={"tangential_damping": limit * factor}))
        if refused:
            with pytest.raises(InputError, match=r"tangential dashpot .* >= 2 .*tangential_damping.*--max-dt-ratio"):
                check_stability(damped)
            assert check_stability(damped, max_ratio=0.5).tangential >= 2  # the time-step override lifts it
        else:
            assert check_stability(damped).tangential < 2
    assert check_stability(read_scene(variant(tmp_path / "m.toml", base=BASES["matched"]))).tangential is None


# -- given packings, no engine --------------------------------------------------------------------


def test_positions_give_the_count_and_radius_range(tmp_path):
    """With [fill] positions the disks are the file's: count and radius range come from it, or must agree."""
    centres, radii, width = random_bed(4, 3)
    box = {"width": width, "bed_height": 0.02, "fill_height": 0.045}
    scene = read_scene(packing_scene(tmp_path, centres, radii, box=box))
    assert scene.particles.count == 12 and scene.particles.radius_max == radii.max()
    assert scene.particles.radius_min == radii.min()
    assert np.array_equal(scene.fill.positions.centres, centres)
    assert scene.fill.positions.path == tmp_path / "packing.csv"
    agreeing = {"count": 12, "radius_min": float(radii.min()), "radius_max": float(radii.max())}
    assert read_scene(packing_scene(tmp_path, centres, radii, box=box, particles=agreeing)).particles == scene.particles
    with pytest.raises(InputError, match=r"\[particles\] count = 13 disagrees with \[fill\] positions"):
        read_scene(packing_scene(tmp_path, centres, radii, box=box, particles={"count": 13}))
    with pytest.raises(InputError, match=r"\[fill\] spacing shapes the grid fill"):
        read_scene(packing_scene(tmp_path, centres, radii, box=box, fill={"spacing": 1.2}))


def test_punch_over_no_disk_is_refused(tmp_path):
    """A punch whose face catches no disk of the packing is refused before running.

    The punch starts on the highest disk under its face; with none there it
    would start at y = 0 and press nothing, and the run would end with
    empty snapshots. A disk is under the face when its centre is within half
    the face width plus its radius of the box centre (here 8.5 mm away for a
    reach of 6.6 mm).
    """
    box = {"width": 0.025, "bed_height": 0.02, "fill_height": 0.045}
    lonely = packing_scene(tmp_path, np.array([[0.004, 0.01]]), np.array([0.0015]), box=box)
    with pytest.raises(InputError, match=r"\[punch\] face .* is over no disk of \[fill\] positions"):
        read_scene(lonely)
    assert read_scene(packing_scene(tmp_path, np.array([[0.006, 0.01]]), np.array([0.0015]), box=box)).punch


@pytest.mark.parametrize(
    "text, message",
    [
        ("x,y,r\n0.01,0.01,0.002\n", "line 1: the header must name the columns x, y, radius \\(missing radius\\)"),
        ("x,y,radius\n0.01,abc,0.002\n", "line 2: y = 'abc' is not a number"),
        ("x,y,radius\n0.01,0.01,0.002\nnan,0.01,0.002\n", "line 3: x = nan is not finite"),
        ("x,y,radius\n0.01,0.01,0.0\n", "line 2: radius = 0.0 must be > 0"),
        ("x,y,radius\n0.01,0.01\n", "line 2: 2 values, fewer than the 3 columns"),
        ("x,y,radius\n0.002,0.01,0.002\n", "line 2: .* reaches the side x = 0"),
        ("x,y,radius\n0.0999,0.01,0.002\n", "line 2: .* reaches the side x = \\[box\\] width"),
        ("x,y,radius\n0.05,0.0015,0.002\n", "line 2: .* reaches the bottom y = 0"),
        ("x,y,radius\n0.05,0.139,0.002\n", "line 2: .* reaches the top y = \\[box\\] fill_height"),
        ("x,y,radius\n", "no disks"),
    ],
)
def test_bad_positions_are_refused_naming_file_and_line(tmp_path, text, message):
    """Each defect of a positions file ends with one InputError naming the file and the line."""
    (tmp_path / "bad.csv").write_text(text)
    scene = positions_variant(tmp_path / "s.toml", "bad.csv", drop=("punch",))
    with pytest.raises(InputError, match=f"bad.csv: {message}"):
        read_scene(scene)


def test_missing_positions_file_is_named(tmp_path):
    """A positions path that does not exist is refused with the scene and the resolved path."""
    with pytest.raises(InputError, match=r"s.toml: \[fill\] positions .*nowhere.csv: cannot read"):
        read_scene(positions_variant(tmp_path / "s.toml", "nowhere.csv"))


def test_overlaps_deeper_than_a_tenth_of_the_smaller_radius_are_refused(tmp_path):
    """Two disks may start overlapping by up to 10% of the smaller radius; 10.1% is refused, naming both lines.

    The rows are the file's lines (header = line 1), so the message points
    at the pair to separate.
    """
    small, large = 1.5e-3, 2.0e-3
    for fraction, accepted in ((0.099, True), (0.101, False)):
        centres = [[0.02, 0.01], [0.05, 0.01], [0.05 + small + large - fraction * small, 0.01]]
        write_positions(tmp_path / "p.csv", np.array(centres), np.array([large, small, large]))
        scene = positions_variant(tmp_path / "s.toml", "p.csv", drop=("punch",))
        if accepted:
            assert read_scene(scene).particles.count == 3
        else:
            with pytest.raises(InputError, match=r"p.csv: lines 3 and 4: the disks overlap by 0.0001515 m, 10.1% of"):
                read_scene(scene)


def test_initial_overlap_energy_is_half_kn_delta_squared(tmp_path):
    """overlap_energy sums kn delta^2 / 2 over the overlapping pairs (exact for two pairs, 0 for the grid)."""
    delta = 5e-5
    centres = np.array([[0.02, 0.01], [0.02 + 2 * R - delta, 0.01], [0.02 + 4 * R - 3 * delta, 0.01], [0.08, 0.01]])
    write_positions(tmp_path / "p.csv", centres, np.full(4, R))
    scene = read_scene(positions_variant(tmp_path / "s.toml", "p.csv", drop=("punch",)))
    pairs, overlap = pair_overlaps(scene.fill.positions.centres, scene.fill.positions.radii)
    assert pairs.tolist() == [[0, 1], [1, 2]] and overlap == pytest.approx([delta, 2 * delta], rel=1e-9)
    assert overlap_energy(scene, law_of(scene)) == pytest.approx(0.5 * scene.contact.kn * 5 * delta**2, rel=1e-9)
    grid = read_scene(variant(tmp_path / "grid.toml"))
    assert overlap_energy(grid, law_of(grid)) == 0.0


def test_run_folder_holds_the_positions_and_resumes_from_them(tmp_path):
    """Both engines' run folders copy the positions beside their scene copy, which reads back the same disks.

    ``fill.data`` holds exactly the file's disks (full precision), so a
    run and its resume start from the same packing.
    """
    from workflow.lammps.run import prepare_folder
    from workflow.liggghts.run import prepare_folder as prepare_liggghts_folder

    centres, radii, width = random_bed(4, 3)
    box = {"width": width, "bed_height": 0.02, "fill_height": 0.045}
    (tmp_path / "in").mkdir()
    scene = read_scene(packing_scene(tmp_path / "in", centres, radii, box=box))
    narrow = {"width": 0.01}
    matched_file = packing_scene(
        tmp_path / "in", centres, radii, base="punch-default-matched", name="m", box=box, punch=narrow
    )
    matched = read_scene(matched_file)
    prepare_folder(scene, tmp_path / "lammps")
    prepare_liggghts_folder(matched, matched_model(matched), tmp_path / "liggghts")
    for folder, data_columns in ((tmp_path / "lammps", (4, 5)), (tmp_path / "liggghts", (4, 5))):
        copy = read_scene(folder / "scene.toml")
        assert copy.fill.positions.path == folder / POSITIONS_FILE
        assert (folder / POSITIONS_FILE).read_bytes() == scene.fill.positions.path.read_bytes()
        assert np.array_equal(copy.fill.positions.centres, centres) and np.array_equal(copy.fill.positions.radii, radii)
        atoms = np.loadtxt(folder / lammps_commands.DATA_FILE, skiprows=11)
        assert np.array_equal(atoms[:, list(data_columns)], centres) and np.array_equal(atoms[:, 2], 2 * radii)
    assert 'positions = "positions.csv"' in (tmp_path / "lammps" / "scene.toml").read_text()


def test_side_friction_reaches_the_side_walls_only(tmp_path):
    """[walls] side_friction is the side walls' friction in both engines' inputs; by default it is wall_friction.

    LAMMPS: ``fix sides`` gets it (``${mu_side}``), ``fix bottom`` and the
    punch keep wall_friction (``${mu_wall}``). LIGGGHTS: the side walls become atom type 3, whose
    friction matrix entries with the disks are side_friction; without it the
    input keeps two types.
    """
    scene = read_scene(variant(tmp_path / "s.toml", walls={"side_friction": 0.0}))
    text = LAMMPS.input_script(scene)
    assert re.search(r"^variable mu_side +string 0\.0 ", text, re.M) and re.search(r"^variable mu_wall +string 0\.1 ", text, re.M)
    assert "fix sides all wall/gran granular ${model} ${mu_side} xplane" in text
    assert "fix bottom all wall/gran granular ${model} ${mu_wall} yplane" in text
    assert "fix punch all wall/gran/region granular ${model} ${mu_wall} region" in text

    def commands_of(scene_file):  # the script's commands, without its comments (the numbers' sources differ)
        lines = (line.split("#")[0].rstrip() for line in LAMMPS.input_script(read_scene(scene_file)).splitlines())
        return [line for line in lines if line]

    default = commands_of(variant(tmp_path / "d.toml"))
    assert default == commands_of(variant(tmp_path / "d.toml", walls={"side_friction": 0.1}))
    with pytest.raises(InputError, match=r"\[walls\] side_friction needs sides = true"):
        read_scene(variant(tmp_path / "p.toml", walls={"sides": False, "side_friction": 0.0}))

    matched = read_scene(variant(tmp_path / "m.toml", base="punch-default-matched", walls={"side_friction": 0.0}))
    text = liggghts_commands.input_script(matched, matched_model(matched))
    assert "peratomtypepair 3 0.1 0.1 0.0 0.1 0.1 0.0 0.0 0.0 0.0" in text  # coefficientFriction, disk-wall-side
    assert "primitive type 3 xplane" in text and "primitive type 2 yplane" in text
    liggghts_data.write_data_file(tmp_path / "fill.data", matched)
    assert "3 atom types" in (tmp_path / "fill.data").read_text()
    plain = read_scene(variant(tmp_path / "n.toml", base="punch-default-matched"))
    assert "peratomtypepair 2 " in liggghts_commands.input_script(plain, matched_model(plain)) and liggghts_data.atom_types(plain) == 2


# -- real LAMMPS runs ----------------------------------------------------------------------------


@pytest.mark.engine("lammps")
def test_forced_past_the_guard_the_blow_up_is_reported(tmp_path, capsys):
    """dt/t_c = 1.3, forced with --max-dt-ratio: the run stops with exit 1 and an error, never silently.

    Verlet diverges above omega dt = 2 (dt/t_c = 0.64): the line must name
    the step and the dt/t_c numbers of the guard's report, and the run
    folder must not claim more than it did (no snapshot, phase not done).
    """
    scene_file = bed_scene(tmp_path, drop=("rolling",), particles={"thickness": 0.0005})
    report = check_stability(read_scene(scene_file), max_ratio=10.0)
    assert report.worst > 1.0
    folder = tmp_path / "run"
    assert cli.main(["simulate", str(scene_file), "--out", str(folder), "--max-dt-ratio", "10"]) == 1
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("forcechains simulate: error:")]
    assert len(errors) == 1
    assert re.search(r"(Lost atoms|energy budget|diverged)", errors[0]) and re.search(r"step \d+", errors[0])
    assert f"dt/t_c, two smallest disks:      {report.pair:.3f}" in errors[0]
    assert json.loads((folder / "state.json").read_text())["phase"] != "done"
    assert not list(folder.glob("snapshots/*.npz"))


@pytest.mark.engine("lammps")
def test_static_overlaps_are_the_weight_over_kn_for_soft_table_one_and_stiff_springs(tmp_path):
    """A column of three equal disks at rest: the overlap under disk k is (weight above it) / kn.

    Springs kn, kt and the rolling stiffness are scaled by 1/1000, 1 and
    1000, dt by sqrt(1000), 1 and 1/sqrt(1000) (dt/t_c stays 0.18): the
    overlaps in units of m g / kn are 3 (wall), 2 and 1 in all three, as
    linear springs in static equilibrium must give. Settling runs until the
    mean kinetic energy is below 5e-7 (m g)^2 / kn, which bounds the
    residual oscillation to 1e-3 m g / kn: hence the 2e-3 tolerance. The
    column stays exactly vertical (no horizontal force ever arises).
    """
    columns = []
    for factor in (1e-3, 1.0, 1e3):
        folder = tmp_path / f"k{factor:g}"
        folder.mkdir()
        centres = np.array([[4 * R, R + 0.01 * R + k * 2.01 * R] for k in range(3)])
        kn = 5.25e5 * factor
        weight = 6854.0 * 0.0254 * math.pi * R**2 * 9.81
        scene_file = packing_scene(
            folder,
            centres,
            np.full(3, R),
            drop=("punch",),
            box={"width": 8 * R, "bed_height": 0.02, "fill_height": 0.03},
            contact={"kn": kn, "kt": kn},
            rolling={"stiffness": 5.65 * factor},
            settle={"mean_ke": 5e-7 * weight**2 / kn, "chunk": 200, "max_time": 1.0 / math.sqrt(factor)},
            numerics={"timestep": 1.843e-5 / math.sqrt(factor)},
        )
        atoms = np.loadtxt(run(scene_file) / "final.atoms.dump", skiprows=9)
        x, y = atoms[np.argsort(atoms[:, 0]), 2], atoms[np.argsort(atoms[:, 0]), 3]
        assert np.all(x == 4 * R)
        overlaps = np.array([R - y[0], 2 * R - (y[1] - y[0]), 2 * R - (y[2] - y[1])]) / (weight / kn)
        assert overlaps == pytest.approx([3.0, 2.0, 1.0], rel=2e-3)
        columns.append(overlaps)
    assert np.allclose(columns[0], columns[1], rtol=2e-3) and np.allclose(columns[2], columns[1], rtol=2e-3)


@pytest.mark.engine("lammps")
def test_frictionless_contacts_carry_no_tangential_force(tmp_path):
    """Friction 0 on pairs and walls: every tangential force is exactly 0, in the bed and under the punch.

    Pairs: LAMMPS' tangential part (``compute pair/local`` p1 p2) is 0.0
    exactly (the Coulomb cap 0 x F_n). Bottom and side walls are axis
    planes, so their tangential force is fx or fy, exactly 0. The punch's
    normal at a corner is computed here from the contact point, so there
    the tangential part is checked to 1e-12 of the force (round-off of that
    normal).
    """
    folder = run(bed_scene(tmp_path, contact={"friction": 0.0, "wall_friction": 0.0}))
    punch_contacts = 0
    for depth, snapshot in read_run(folder):
        normal, tangential = pair_parts(folder, depth)
        assert len(normal) > 0 and np.all(tangential == 0.0)
        ids, _, ft = wall_parts(snapshot)
        assert np.all(ft[ids != -3] == 0.0)
        assert np.all(ft[ids == -3] <= 1e-12 * np.linalg.norm(snapshot.wall_forces[ids == -3], axis=1))
        punch_contacts += np.count_nonzero(ids == -3)
    assert punch_contacts > 0


@pytest.mark.engine("lammps")
def test_friction_one_caps_tangential_forces_and_some_contacts_slide(tmp_path):
    """Friction 1: |f_t| <= mu |f_n| at every pair and wall contact (to 1e-9), with sliding contacts under the punch.

    Run at half Table I's dt: at the full dt the tangential dashpot (as
    strong as the normal one, acting on rotation too) is at 1.79 of the
    explicit-integration limit 2 for one contact of the two smallest disks,
    a disk with two contacts exceeds it, and with mu = 1 the Coulomb cap no
    longer bounds the oscillation: this bed then loses atoms while settling.
    """
    tables = {"contact": {"friction": 1.0, "wall_friction": 1.0}, "numerics": {"timestep": 1.843e-5 / 2}}
    scene_file = bed_scene(tmp_path, **tables)
    folder = run(scene_file)
    sliding = 0
    for depth, snapshot in read_run(folder):
        normal, tangential = pair_parts(folder, depth)
        fn, ft = np.linalg.norm(normal, axis=1), np.linalg.norm(tangential, axis=1)
        assert np.all(ft <= fn * (1 + SLIDING))
        _, wall_fn, wall_ft = wall_parts(snapshot)
        assert np.all(wall_ft <= wall_fn * (1 + SLIDING) + 1e-12 * np.linalg.norm(snapshot.wall_forces, axis=1))
        sliding += np.count_nonzero((ft >= fn * (1 - SLIDING)) & (fn > 0))
        sliding += np.count_nonzero((wall_ft >= wall_fn * (1 - SLIDING)) & (wall_fn > 0))
    assert sliding > 0


@pytest.mark.engine("lammps")
def test_frictionless_side_walls_leave_the_bottom_its_friction(tmp_path):
    """[walls] side_friction = 0: side-wall tangential forces (fy on an x plane) are exactly 0; the bottom's are not."""
    folder = run(bed_scene(tmp_path, walls={"side_friction": 0.0}))
    assert "xplane" in (folder / "in.lammps").read_text()
    side, bottom = [], []
    for _, snapshot in read_run(folder):
        side.append(snapshot.wall_forces[snapshot.wall_ids == -2, 1])
        bottom.append(snapshot.wall_forces[snapshot.wall_ids == -1, 0])
    side, bottom = np.concatenate(side), np.concatenate(bottom)
    assert side.size > 0 and np.all(side == 0.0)
    assert np.any(bottom != 0.0)


def mirror_index(centres: np.ndarray, width: float) -> np.ndarray:
    """Index of each disk's mirror image about x = width / 2 (exact in the dyadic hexagonal bed)."""
    where = {(float(x), float(y)): k for k, (x, y) in enumerate(centres)}
    return np.array([where[(width - float(x), float(y))] for x, y in centres])


def assert_same_chains(snapshot) -> None:
    """The fast finder and the independent reference give the same chains, in the same order."""
    fast, ref = find_force_chains(snapshot), reference_force_chains(snapshot)
    assert [list(map(int, c)) for c in fast.chains] == [list(map(int, c)) for c in ref.chains]
    assert np.array_equal(fast.high_stress, ref.high_stress) and np.array_equal(fast.chain_id, ref.chain_id)


@pytest.mark.engine("lammps")
@pytest.mark.parametrize("friction", [0.0, 0.1])
def test_hexagonal_packing_runs_and_both_finders_agree(tmp_path, friction):
    """45 equal disks in hexagonal rows, squeezed by 2^-13 r, jammed between the side walls and punched to 2%.

    The run completes, and `find_force_chains` and `analysis.reference`
    give identical chains on every snapshot (a lattice: near-tied stresses
    and aligned directions). Frictionless and without rolling resistance the
    state must stay mirror-symmetric: forces and sigma3 of mirror disks
    agree to 1e-9 of the largest (measured 1e-13, LAMMPS' summation order)
    at every depth. With friction 0.1 it need not: which contacts stick
    and which slip depends on that round-off, and the settled forces differ
    by several per cent from their mirror images; the positions still agree
    to 1e-4 r (measured 1e-6 r) before the punch, which is asserted.
    """
    centres, radii, width = hexagonal_bed(8, 6, R, 2.0**-24, squeeze=2.0**-14)
    top = float(centres[:, 1].max()) + R
    tables = {
        "box": {"width": width, "bed_height": 1.01 * top, "fill_height": 2 * top},
        "contact": {"friction": friction, "wall_friction": friction},
        "punch": {"velocity": 0.1, "depths": [0.0, 0.01, 0.02], "height": 0.005, "width": 4 * R},
    }
    folder = run(packing_scene(tmp_path, centres, radii, drop=("rolling",) if friction == 0 else (), **tables))
    mirror = mirror_index(centres, width)
    snapshots = list(read_run(folder))
    assert [d for d, _ in snapshots] == [0.0, 0.01, 0.02]
    for depth, snapshot in snapshots:
        assert snapshot.n_particles == len(radii)
        assert_same_chains(snapshot)
        if friction == 0:
            assert_mirror_symmetric(snapshot, mirror)
        elif depth == 0:
            mirrored = snapshot.positions[mirror] * [-1, 1] + [width, 0]
            assert np.abs(mirrored - snapshot.positions).max() < 1e-4 * R


def assert_mirror_symmetric(snapshot, mirror: np.ndarray) -> None:
    """Contact forces of mirror disks are mirror images (fx -> -fx) to 1e-9 of the largest; so are their sigma3."""
    flip = np.array([-1.0, 1.0])
    pairs = {(int(a), int(b)): f for (a, b), f in zip(snapshot.pairs, snapshot.forces)}
    pairs |= {(b, a): -f for (a, b), f in list(pairs.items())}
    walls: dict[tuple[int, int], np.ndarray] = {}
    for k, wall, force in zip(snapshot.wall_particles, snapshot.wall_ids, snapshot.wall_forces):
        walls[(int(k), int(wall))] = walls.get((int(k), int(wall)), 0.0) + force
    scale = max(np.abs(snapshot.forces).max(), np.abs(snapshot.wall_forces).max())
    zero = np.zeros(2)
    for contacts, key in ((pairs, lambda a, b: (mirror[a], mirror[b])), (walls, lambda k, w: (mirror[k], w))):
        for (a, b), force in contacts.items():
            assert np.abs(contacts.get(key(a, b), zero) * flip - force).max() <= 1e-9 * scale
    sigma3 = find_force_chains(snapshot).sigma3
    assert np.abs(sigma3[mirror] - sigma3).max() <= 1e-9 * np.abs(sigma3).max()


@pytest.mark.engine("lammps")
def test_three_disks_under_a_punch_run_to_the_end(tmp_path):
    """Three disks on the floor, all under the punch: the run ends (phase done), each disk pinned by a spring pair.

    A disk squeezed between the punch (speed v) and the floor sinks at v / 2:
    each of its two contacts closes at v / 2, so the punch carries kn x
    travel / 2 plus the dashpot's eta v / 2, eta = 2 zeta sqrt(m kn) (the
    weight goes to the floor). The 1% tolerance covers the disk's residual
    oscillation about that steady squeeze (measured 0.3%).
    """
    width = 16 * R
    centres = np.array([[width / 2 + k * 3 * R, R + 0.01 * R] for k in (-1, 0, 1)])
    tables = {
        "box": {"width": width, "bed_height": 8 * R, "fill_height": 16 * R},
        "punch": {"velocity": 0.1, "depths": [0.0, 0.01, 0.02], "height": 0.005, "width": 8 * R},
    }
    scene_file = packing_scene(tmp_path, centres, np.full(3, R), **tables)
    folder = run(scene_file)
    state = json.loads((folder / "state.json").read_text())
    assert state["phase"] == "done" and state["particles"] == 3
    scene = read_scene(scene_file)
    mass = scene.particles.density * scene.particles.thickness * math.pi * R**2
    eta = 2 * damping_ratio(lammps_coefficient(scene.contact.restitution)) * math.sqrt(mass * scene.contact.kn)
    for depth, snapshot in read_run(folder):
        punch = snapshot.wall_ids == -3
        if depth == 0:
            continue
        assert sorted(snapshot.wall_particles[punch]) == [0, 1, 2]
        expected = scene.contact.kn * depth * scene.box.bed_height / 2 + eta * scene.punch.velocity / 2
        assert -snapshot.wall_forces[punch, 1] == pytest.approx(np.full(3, expected), rel=0.01)


@pytest.mark.engine("lammps")
def test_small_initial_overlaps_are_released_within_the_energy_budget(tmp_path):
    """A hexagonal bed starting with 4% overlaps everywhere runs to the end; the guard counts their energy.

    The budget is twice the initial energy: gravity plus kn delta^2 / 2 per
    overlapping pair, computed here from the lattice (delta = 0.04 r on
    each of its neighbour pairs). The released elastic energy is far above
    the gravitational one: the kinetic energy the guard sees in the first
    chunks (20 steps apart) exceeds twice the potential energy, which a
    budget without the overlaps would have refused.
    """
    centres, radii, width = hexagonal_bed(6, 4, R, 2.0**-20, squeeze=0.02)
    tables = {"box": {"width": width, "bed_height": 0.02, "fill_height": 0.5}, "settle": {"chunk": 20}}
    scene_file = packing_scene(tmp_path, centres, radii, drop=("punch",), **tables)  # no punch work in the budget
    scene = read_scene(scene_file)
    distance = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    neighbours = np.count_nonzero(np.triu(distance < 2 * R, k=1))
    elastic = 0.5 * scene.contact.kn * (2 * R * 0.02) ** 2 * neighbours
    mass = scene.particles.density * scene.particles.thickness * math.pi * R**2
    potential = mass * scene.gravity * centres[:, 1].sum()
    assert elastic > 10 * potential
    folder = run(scene_file)
    state = json.loads((folder / "state.json").read_text())
    assert state["phase"] == "done"
    assert state["energy_budget"] == pytest.approx(2 * (potential + elastic), rel=1e-9)
    kinetic = settle_kinetic_energies(folder / "log.lammps")
    assert kinetic.max() > 2 * potential and kinetic.max() < 2 * (potential + elastic)


def settle_kinetic_energies(log: Path) -> np.ndarray:
    """c_ke + c_rot of every thermo row of a LAMMPS log under the first thermo header (the settling phases)."""
    lines = log.read_text().splitlines()
    header = next(line.split() for line in lines if line.split()[:1] == ["Step"])
    rows, inside = [], False
    for line in lines:
        words = line.split()
        if words == header:
            inside = True
        elif inside:
            try:
                rows.append([float(word) for word in words])
            except ValueError:
                inside = False
            if rows and len(rows[-1]) != len(header):
                rows.pop()
                inside = False
    data = np.array(rows)
    return data[:, header.index("c_ke")] + data[:, header.index("c_rot")]


@pytest.mark.engine("lammps")
def test_punch_just_below_the_speed_bound_keeps_its_contacts_within_a_tenth(tmp_path):
    """At 0.99 of the speed bound (2.7 m/s) the run completes; the punch never presses a disk in by 10% of r.

    The guard bounds the strike on the smallest disk, v t_c / pi < 0.1
    r_min: every punch contact stays below 10% of its disk's radius at
    every depth. Inside the bed the strike becomes a compression front,
    whose overlap per contact is about v / omega too, and doubles where it
    reflects from the floor: pair and wall overlaps stay below 10% until
    the front comes back (depth 2%, 8 steps) and below 20% at 10% depth
    (measured 6% and 14%).
    """
    scene_file = bed_scene(tmp_path)
    report = check_stability(read_scene(scene_file))
    limit = 0.1 * MAX_OVERLAP / report.punch  # bed_scene's punch moves at 0.1 m/s
    scene_file = bed_scene(tmp_path, punch={"velocity": 0.99 * limit, "depths": [0.0, 0.01, 0.02, 0.05, 0.1]})
    assert check_stability(read_scene(scene_file)).punch == pytest.approx(0.99 * MAX_OVERLAP)
    folder = run(scene_file)
    assert json.loads((folder / "state.json").read_text())["phase"] == "done"
    for depth, snapshot in read_run(folder):
        pair, ids, wall = overlap_fractions(snapshot)
        assert np.all(wall[ids == -3] < MAX_OVERLAP)
        bound = MAX_OVERLAP if depth <= 0.02 else 2 * MAX_OVERLAP
        assert np.all(pair < bound) and np.all(wall < bound)


@pytest.mark.engine("liggghts")
def test_liggghts_starts_from_positions_with_frictionless_side_walls(tmp_path):
    """LIGGGHTS runs a positions scene (its data file holds the file's disks) with side_friction 0.

    The side walls are atom type 3 with friction 0: their tangential
    forces (fy on an x plane) are exactly 0 in every snapshot, the
    bottom's are not.
    """
    from workflow.engine import Options
    from workflow.liggghts.run import simulate

    centres, radii, width = random_bed(8, 7)
    tables = {
        "box": {"width": width, "bed_height": 0.02, "fill_height": 0.045},
        "punch": {"velocity": 0.1, "depths": [0.0, 0.05, 0.1], "height": 0.005, "width": 0.01016},
        "settle": {"chunk": 1000},
        "walls": {"side_friction": 0.0},
    }
    scene = read_scene(packing_scene(tmp_path, centres, radii, base="punch-default-matched", **tables))
    folder = tmp_path / "run"
    assert simulate(scene, folder, options=Options(progress=False)).phase == "done"
    assert "3 atom types" in (folder / liggghts_data.DATA_FILE).read_text()
    assert np.array_equal(read_scene(folder / "scene.toml").fill.positions.centres, centres)
    side, bottom = [], []
    for _, snapshot in read_run(folder):
        side.append(snapshot.wall_forces[snapshot.wall_ids == -2, 1])
        bottom.append(snapshot.wall_forces[snapshot.wall_ids == -1, 0])
    side, bottom = np.concatenate(side), np.concatenate(bottom)
    assert side.size > 0 and np.all(side == 0.0) and np.any(bottom != 0.0)
