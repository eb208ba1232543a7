"""Dumps of LAMMPS inputs written as a user writes them (`tests/user_inputs/`), read with what the README shows.

Each trap of issue 19 on real files of the LAMMPS wheel, against LAMMPS'
own arrays of the same step (`user_lammps.UserRun`):

* ``compute pair/local`` at its default cutoff lists neighbours that do not
  touch: they are dropped, and the chains are those of the touching rows;
* several wall fixes, in one per-atom dump or in several files: every wall
  contact is read, as the CSV route with every wall gives them;
* a wall dump defined later in the input: frames matched by timestep;
* the empty first frame of a ``fix pour`` run; a 2D run's constant z;
* a periodic bed through the CSV route, with and without ``--box``;
* the force balance: a corner particle whose second wall contact ``fix
  wall/gran/region ... contacts`` cannot hold, a wall fix left out, a
  complete static bed;
* the MDAnalysis route and the OVITO dump.
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from tests.support import VENV_BIN
from tests.support.user_lammps import UserRun, pair_rows, pair_touching, run_periodic3d, run_pour2d, run_regionbox

from analysis import InputError, Snapshot, find_force_chains
from analysis.balance import force_balance
from analysis.io.csvfile import read_csv
from analysis.io.lammps import iter_lammps_frames, read_lammps

pytestmark = [pytest.mark.engine("lammps"),
              pytest.mark.filterwarnings("ignore:Guessed all Masses:UserWarning", "ignore:Reader has no dt:UserWarning")]


@pytest.fixture(scope="module")
def pour(tmp_path_factory) -> UserRun:
    return run_pour2d(tmp_path_factory.mktemp("pour2d"))


@pytest.fixture(scope="module")
def regionbox(tmp_path_factory) -> UserRun:
    return run_regionbox(tmp_path_factory.mktemp("regionbox"))


@pytest.fixture(scope="module")
def periodic(tmp_path_factory) -> UserRun:
    return run_periodic3d(tmp_path_factory.mktemp("periodic3d"))


def forcechains(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(VENV_BIN / "forcechains"), *args], capture_output=True, text=True)


def truth(run: UserRun, walls: tuple = None) -> Snapshot:
    """The final step as LAMMPS holds it: touching pairs only, the given wall fixes' contacts (default: all)."""
    d = run.dimension
    i1, i2 = pair_rows(run)
    touching = pair_touching(run)
    wall_rows, wall_ids, wall_forces, wall_points = [], [], [], []
    for wall in run.walls if walls is None else walls:
        rows = np.flatnonzero(wall.contacts[:, 0] != 0)
        wall_rows.append(rows)
        wall_ids.append(np.full(rows.size, wall.wall))
        wall_forces.append(wall.contacts[rows, 1 : 1 + d])
        wall_points.append(wall.contacts[rows, 4 : 4 + d])
    return Snapshot(
        ids=run.ids, positions=run.x[:, :d], radii=run.radius, pairs=np.stack([i1, i2], axis=1)[touching],
        forces=run.pair_force[touching, :d], wall_particles=np.concatenate(wall_rows), wall_ids=np.concatenate(wall_ids),
        wall_forces=np.concatenate(wall_forces), wall_points=np.concatenate(wall_points),
        box=run.box[:d], periodic=np.array(run.periodic[:d]), total_forces=run.f[:, :d], masses=run.mass,
    ).validate()


def by_id(snapshot: Snapshot, values: np.ndarray) -> np.ndarray:
    return values[np.argsort(snapshot.ids)]


def assert_same_analysis(read: Snapshot, reference: Snapshot) -> None:
    """The same stresses (to round-off of the dump's %.16g) and the same chains."""
    ours, theirs = find_force_chains(read), find_force_chains(reference)
    scale = np.abs(theirs.sigma3).max()
    np.testing.assert_allclose(by_id(read, ours.sigma3), by_id(reference, theirs.sigma3), rtol=0, atol=1e-12 * scale)
    assert [c.tolist() for c in ours.chains] == [c.tolist() for c in theirs.chains]
    assert ours.stats["n_contacts"] == theirs.stats["n_contacts"]
    assert ours.stats["n_wall_contacts"] == theirs.stats["n_wall_contacts"]


def final(run: UserRun, **options) -> Snapshot:
    """The final step of `run`'s atoms and pairs dumps with every wall fix, as the README tells a user."""
    walls = [run.dumps[wall.dump] for wall in run.walls]
    return read_lammps(run.dumps["atoms"], run.dumps["pairs"], run.pair_mapping, walls=walls,
                       wall_columns=[wall.mapping for wall in run.walls], timestep=run.step, **options)


# ------------------------------------------------------------------------------------------ non-touching rows


def test_zero_force_rows_at_the_default_cutoff_are_not_contacts(pour):
    assert pour.facts["zero_force_rows"] == pour.facts["pair_rows"] - pour.facts["touching_rows"] > 100
    read = final(pour)
    assert read.provenance.dropped_zero_force == {"pairs": pour.facts["zero_force_rows"]}
    assert any(f"{pour.facts['zero_force_rows']:,} rows with zero force dropped" in n for n in read.provenance.notes)
    assert read.pairs.shape[0] == pour.facts["touching_rows"]
    assert_same_analysis(read, truth(pour))  # the chains of the touching rows alone
    kept = final(pour, keep_zero_force=True)
    assert find_force_chains(kept).stats["n_contacts"] == pour.facts["pair_rows"]


def test_the_cli_says_how_many_rows_it_dropped_and_why(pour, tmp_path):
    done = forcechains("analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]),
                       "--contacts", str(pour.dumps["pairs"]), "--columns", pour.pair_mapping,
                       "--walls", str(pour.dumps["atoms"]), *[a for w in pour.walls for a in ("--wall-columns", w.mapping)],
                       "--timestep", str(pour.step), "--json", str(tmp_path / "out.json"))
    assert done.returncode == 0, done.stderr
    n = pour.facts["zero_force_rows"]
    assert f"{n:,} rows with zero force dropped: neighbours within the cutoff that do not touch" in done.stdout
    document = json.loads((tmp_path / "out.json").read_text())
    assert document["reading"]["dropped_zero_force"] == {"pairs": n}
    assert document["reading"]["timestep"] == pour.step and document["reading"]["plane"] == "xy"
    assert document["stats"]["n_contacts"] == pour.facts["touching_rows"]


# ------------------------------------------------------------------------------------------ several walls


def test_two_wall_fixes_in_one_per_atom_dump(pour):
    touching_x = pour.walls[0].contacts[:, 0] != 0
    assert touching_x.any(), "the pour should leave disks on the side walls"
    read = final(pour)
    assert sorted(set(read.wall_ids.tolist())) == [-2, -1]
    assert_same_analysis(read, truth(pour))
    only_floor = read_lammps(pour.dumps["atoms"], pour.dumps["pairs"], pour.pair_mapping, walls=pour.dumps["atoms"],
                             wall_columns=pour.walls[1].mapping, timestep=pour.step)
    assert set(only_floor.wall_ids.tolist()) == {-2}


def test_three_wall_fixes_in_two_files_one_defined_later(regionbox):
    assert regionbox.timesteps["walls2"][0] == 2000 and regionbox.timesteps["atoms"][0] == 0
    read = final(regionbox)
    assert sorted(set(read.wall_ids.tolist())) == [-3, -2, -1]
    assert_same_analysis(read, truth(regionbox))
    as_pairs = read_lammps(regionbox.dumps["atoms"], regionbox.dumps["pairs"], regionbox.pair_mapping,
                           walls=[(regionbox.dumps[w.dump], w.mapping) for w in regionbox.walls], timestep=regionbox.step)
    assert_same_analysis(as_pairs, truth(regionbox))


def test_the_cli_takes_one_wall_file_for_every_mapping(pour, tmp_path):
    common = ["analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]), "--contacts",
              str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--timestep", str(pour.step)]
    both = forcechains(*common, "--walls", str(pour.dumps["atoms"]), "--wall-columns", pour.walls[0].mapping,
                       "--wall-columns", pour.walls[1].mapping, "--json", str(tmp_path / "both.json"))
    one = forcechains(*common, "--walls", str(pour.dumps["atoms"]), "--wall-columns", pour.walls[1].mapping,
                      "--json", str(tmp_path / "one.json"))
    assert both.returncode == one.returncode == 0, both.stderr + one.stderr
    walls = [json.loads((tmp_path / f"{name}.json").read_text())["stats"]["n_wall_contacts"] for name in ("both", "one")]
    expected = [int(sum((w.contacts[:, 0] != 0).sum() for w in pour.walls)), int((pour.walls[1].contacts[:, 0] != 0).sum())]
    assert walls == expected and walls[0] > walls[1]


def test_mismatched_numbers_of_wall_files_and_mappings_are_refused(regionbox):
    with pytest.raises(InputError, match="2 wall files and 3 wall column mappings"):
        read_lammps(regionbox.dumps["atoms"], walls=[regionbox.dumps["walls1"], regionbox.dumps["walls2"]],
                    wall_columns=[w.mapping for w in regionbox.walls])


# ------------------------------------------------------------------------------------------ frames by timestep


def test_a_late_wall_dump_is_read_at_the_timestep_asked_for(regionbox, tmp_path):
    assert final(regionbox).provenance.timestep == regionbox.step
    walls = [regionbox.dumps[w.dump] for w in regionbox.walls]
    mappings = [w.mapping for w in regionbox.walls]
    at_5000 = read_lammps(regionbox.dumps["atoms"], regionbox.dumps["pairs"], regionbox.pair_mapping, walls=walls,
                          wall_columns=mappings, timestep=5000)
    assert at_5000.provenance.timestep == 5000 and -3 in at_5000.wall_ids
    first = read_lammps(regionbox.dumps["atoms"], regionbox.dumps["pairs"], regionbox.pair_mapping, walls=walls,
                        wall_columns=mappings)  # the first frame every file has: step 2000
    assert first.provenance.timestep == 2000
    assert any("skipped 2 frames that" in note and "walls2" in note for note in first.provenance.notes)
    with pytest.raises(InputError, match=r"regionbox.walls2.dump: no frame at timestep 1000 \(it has timesteps 2000, "):
        read_lammps(regionbox.dumps["atoms"], walls=walls, wall_columns=mappings, timestep=1000)
    frames = iter_lammps_frames(regionbox.dumps["atoms"], regionbox.dumps["pairs"], regionbox.pair_mapping,
                                walls=walls, wall_columns=mappings)
    assert [frame.timestep for frame in frames] == list(regionbox.timesteps["walls2"])
    out = tmp_path / "frames"
    done = forcechains("analyze", "--format", "lammps", "--particles", str(regionbox.dumps["atoms"]), "--contacts",
                       str(regionbox.dumps["pairs"]), "--columns", regionbox.pair_mapping,
                       *[a for w, m in zip(walls, mappings) for a in ("--walls", str(w), "--wall-columns", m)],
                       "--out-dir", str(out))
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.glob("step-*.json")) == sorted(f"step-{s}.json" for s in regionbox.timesteps["walls2"])
    assert "skipped 2 frames that" in done.stdout


def test_an_empty_first_frame_is_skipped(pour, tmp_path):
    assert pour.timesteps["atoms"][0] == 0
    read = read_lammps(pour.dumps["atoms"], pour.dumps["pairs"], pour.pair_mapping)
    assert read.provenance.timestep == pour.timesteps["atoms"][1]
    assert any("skipped 1 frame with no atoms (timestep 0)" in note for note in read.provenance.notes)
    with pytest.raises(InputError, match="the frame at timestep 0 has no atoms"):
        read_lammps(pour.dumps["atoms"], timestep=0)
    done = forcechains("analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]), "--contacts",
                       str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--out-dir", str(tmp_path / "all"))
    assert done.returncode == 0, done.stderr
    assert len(list((tmp_path / "all").glob("step-*.json"))) == len(pour.timesteps["atoms"]) - 1
    assert "skipped 1 frame with no atoms" in done.stdout


# ------------------------------------------------------------------------------------------ 2D runs


def test_a_constant_z_dump_is_a_2d_run(pour):
    read = final(pour)
    assert read.dimension == 2 and read.provenance.plane == "xy"
    assert any("z is 0 m for every particle: a 2D run" in note for note in read.provenance.notes)
    with pytest.raises(InputError, match=r"gives no fz .* --plane xy"):  # --plane none: 3D, which needs fz
        final(pour, plane=None)


def test_a_3d_dump_without_fz_names_the_plane_option(periodic):
    with pytest.raises(InputError, match=r"gives no fz .* --plane xy"):
        read_lammps(periodic.dumps["atoms"], periodic.dumps["pairs"], periodic.pair_mapping.rsplit(",fz=", 1)[0],
                    timestep=periodic.step)


# ------------------------------------------------------------------------------------------ periodic CSV


def test_a_periodic_csv_needs_its_box(periodic, tmp_path):
    assert periodic.facts["n_periodic_pairs"] > 10
    particles, contacts = periodic.csv_files["particles"], periodic.csv_files["contacts"]
    with pytest.raises(InputError, match=r"contacts.csv, line \d+: particles \d+ and \d+ do not touch: .* --box and --periodic"):
        read_csv(particles, contacts)
    read = read_csv(particles, contacts, box=periodic.box, periodic=periodic.periodic)
    dump = final(periodic)
    assert dump.dimension == 3 and dump.periodic.tolist() == [True, True, False]
    ours, theirs = find_force_chains(read), find_force_chains(dump)
    np.testing.assert_allclose(by_id(read, ours.sigma3), by_id(dump, theirs.sigma3), rtol=1e-9,
                               atol=1e-12 * np.abs(theirs.sigma3).max())
    box = ",".join(repr(float(v)) for v in periodic.box.ravel())
    refused = forcechains("analyze", "--particles", str(particles), "--contacts", str(contacts))
    assert refused.returncode == 2 and "do not touch" in refused.stderr and refused.stderr.count("\n") == 1
    done = forcechains("analyze", "--particles", str(particles), "--contacts", str(contacts), "--box", box,
                       "--periodic", "x,y", "--json", str(tmp_path / "p.json"))
    assert done.returncode == 0, done.stderr
    document = json.loads((tmp_path / "p.json").read_text())
    np.testing.assert_allclose(by_id(read, np.array(document["particles"]["sigma3"])), by_id(read, ours.sigma3), rtol=1e-15)


# ------------------------------------------------------------------------------------------ force balance


def test_force_balance_names_the_corner_particles(regionbox):
    balance = force_balance(final(regionbox))
    assert balance.checked and balance.gravity_source == "fitted"
    np.testing.assert_allclose(balance.gravity, [0.0, -9.81], atol=1e-5)
    assert sorted(balance.flagged_ids.tolist()) == sorted(regionbox.facts["corner_ids"].tolist()) == [22, 27]
    assert balance.p95 < 1e-5  # the complete particles: pair/local's end-of-step damping, about 1e-7


def test_force_balance_names_the_particles_of_a_wall_fix_left_out(pour):
    complete = force_balance(final(pour))
    assert complete.n_flagged == 0 and complete.largest < 1e-3
    side = pour.walls[0]
    left_out = read_lammps(pour.dumps["atoms"], pour.dumps["pairs"], pour.pair_mapping, walls=pour.dumps["atoms"],
                           wall_columns=pour.walls[1].mapping, timestep=pour.step)
    balance = force_balance(left_out, gravity=[0.0, -9.81])
    on_side = set(pour.ids[side.contacts[:, 0] != 0].tolist())
    assert balance.n_flagged == len(on_side) and set(balance.flagged_ids.tolist()) <= on_side


def test_force_balance_of_a_complete_static_bed_and_without_total_forces(pour, tmp_path):
    balance = force_balance(final(pour))
    assert balance.median < 1e-6 and balance.n_flagged == 0
    done = forcechains("analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]), "--contacts",
                       str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--walls", str(pour.dumps["atoms"]),
                       "--wall-columns", pour.walls[0].mapping, "--wall-columns", pour.walls[1].mapping,
                       "--timestep", str(pour.step), "--gravity", "0,-9.81", "--json", str(tmp_path / "b.json"))
    assert done.returncode == 0, done.stderr
    block = json.loads((tmp_path / "b.json").read_text())["force_balance"]
    assert block["checked"] and block["n_flagged"] == 0 and block["gravity_source"] == "given"
    assert "force balance (gravity as given (0, -9.81 m/s^2))" in done.stdout and "none above 0.01" in done.stdout
    skipped = forcechains("analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]), "--contacts",
                          str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--no-force-check")
    assert skipped.returncode == 0 and "force balance" not in skipped.stdout
    atoms = tmp_path / "no-forces.dump"  # the same frame without the fx fy fz columns
    lines = pour.dumps["atoms"].read_text().splitlines(keepends=True)
    columns = lines[8].split()[2:]
    keep = [k for k, name in enumerate(columns) if name not in ("fx", "fy", "fz")]
    out = []
    for line in lines:
        fields = line.split()
        if line.startswith("ITEM: ATOMS"):
            out.append("ITEM: ATOMS " + " ".join(columns[k] for k in keep) + "\n")
        elif len(fields) == len(columns) and not line.startswith("ITEM"):
            out.append(" ".join(fields[k] for k in keep) + "\n")
        else:
            out.append(line)
    atoms.write_text("".join(out))
    without = forcechains("analyze", "--format", "lammps", "--particles", str(atoms), "--contacts",
                          str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--timestep", str(pour.step))
    assert without.returncode == 0, without.stderr
    assert "force balance: could not run: no total force per particle" in without.stdout


# ------------------------------------------------------------------------------------------ MDAnalysis, OVITO


def test_mdanalysis_route_and_a_changing_atom_count(pour, regionbox):
    pytest.importorskip("MDAnalysis", reason="MDAnalysis is not installed")
    from analysis.io.mdanalysis import read_mdanalysis

    with pytest.raises(InputError, match=r"the number of atoms changes between frames \(0 at timestep 0, \d+ at "
                                         r"timestep 1000\).*--format lammps"):
        read_mdanalysis(pour.dumps["atoms"], pour.dumps["pairs"], pour.pair_mapping)
    walls = [(regionbox.dumps[w.dump], w.mapping) for w in regionbox.walls]
    theirs = read_mdanalysis(regionbox.dumps["atoms"], regionbox.dumps["pairs"], regionbox.pair_mapping, walls=walls,
                             timestep=regionbox.step)
    ours = final(regionbox)
    assert theirs.dimension == 2 and theirs.provenance.timestep == regionbox.step
    assert [c.tolist() for c in find_force_chains(theirs).chains] == [c.tolist() for c in find_force_chains(ours).chains]
    done = forcechains("analyze", "--format", "mdanalysis", "--particles", str(pour.dumps["atoms"]), "--contacts",
                       str(pour.dumps["pairs"]), "--columns", pour.pair_mapping)
    assert done.returncode == 2 and "the number of atoms changes" in done.stderr and done.stderr.count("\n") == 1


def test_the_ovito_dump_has_the_analysed_step_and_the_files_boundary(pour, tmp_path):
    out = tmp_path / "chains.dump"
    done = forcechains("analyze", "--format", "lammps", "--particles", str(pour.dumps["atoms"]), "--contacts",
                       str(pour.dumps["pairs"]), "--columns", pour.pair_mapping, "--timestep", "5000",
                       "--dump", str(out))
    assert done.returncode == 0, done.stderr
    lines = out.read_text().splitlines()
    assert lines[1] == "5000"
    assert lines[4] == "ITEM: BOX BOUNDS ff ff pp"  # the pour's 2D box: boundary f f p



# ------------------------------------------------------------------------------------------ the README's example


README_SCENE = """units si
dimension 2
atom_style sphere
boundary f f p
comm_modify vel yes
region box block 0 0.4 0 0.8 -0.5 0.5 units box
create_box 1 box
pair_style granular
pair_coeff * * hooke 2000 3.0 tangential linear_history 1000 0.5 0.3 damping velocity
neighbor 0.004 bin
timestep 2.0e-4
fix grav all gravity 9.81 vector 0 -1 0
fix integ all nve/sphere disc
region hopper block 0.02 0.38 0.2 0.78 -0.5 0.5 units box
fix ins all pour 300 1 4711 region hopper diam poly 3 0.016 0.3 0.020 0.4 0.024 0.3 dens 2500 2500 vol 0.4 100
fix 2d all enforce2d
{readme}
run 10000
"""
"""A user's 2D pour, around the lines the README tells a user to add."""


def test_the_readmes_worked_example_runs_as_written(tmp_path):
    """The README's LAMMPS lines in a user's input, then the README's command, word for word."""
    readme = (VENV_BIN.parents[1] / "README.md").read_text()
    section = readme[readme.index("**Your own LAMMPS input.**"):]
    blocks = section.split("```")
    lammps_lines, command = blocks[1].strip(), blocks[3].removeprefix("sh").strip()
    (tmp_path / "in.pour").write_text(README_SCENE.format(readme=lammps_lines))
    run = ("import forcechains; lmp = forcechains.lammps(cmdargs=['-log', 'none', '-screen', 'none', '-nocite']); "
           "lmp.file('in.pour'); lmp.close()")
    simulated = subprocess.run([str(VENV_BIN / "python"), "-c", run], cwd=tmp_path, capture_output=True, text=True)
    assert simulated.returncode == 0, simulated.stderr
    done = subprocess.run(["bash", "-c", command], cwd=tmp_path, capture_output=True, text=True,
                          env={"PATH": f"{VENV_BIN}:/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    document = json.loads((tmp_path / "step-10000.json").read_text())
    assert document["reading"]["timestep"] == 10000 and document["reading"]["plane"] == "xy"
    assert document["reading"]["dropped_zero_force"]["pairs"] > 0
    assert document["force_balance"]["n_flagged"] == 0 and document["force_balance"]["p95"] < 1e-4
    assert document["stats"]["n_wall_contacts"] > 0 and document["stats"]["n_chains"] > 0
