"""LAMMPS dump readers: a real LAMMPS run, column mappings, periodic geometry, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis import InputError, find_force_chains
from analysis.io.lammps import iter_lammps_frames, parse_columns, read_lammps
from tests.support.workflow import lammps_session

PAIR_COLUMNS = "id1=c_pl[1],id2=c_pl[2],fx=c_pf[1]+c_pf[3],fy=c_pf[2]+c_pf[4]"
WALL_COLUMNS = "id1=id,touching=f_bottom[1],fx=f_bottom[2],fy=f_bottom[3],cx=f_bottom[5],cy=f_bottom[6],wall=-1"

SCRIPT = """
units si
dimension 2
atom_style sphere
boundary p f p
comm_modify vel yes
region box block 0 0.02985 0 0.03 -0.002 0.002
create_box 1 box
lattice sq 0.00199
region fill block 0 0.02985 0.0012 0.02 -0.002 0.002 units box
create_atoms 1 region fill
displace_atoms all move 0 -0.00101 0 units box
set type 1 diameter 0.002
set type 1 density 2500
displace_atoms all random 0.00001 0.00001 0 4321 units box
pair_style granular
pair_coeff * * hooke 200 0.5 tangential linear_history 1000 0.5 0.5
fix integrate all nve/sphere disc
fix gravity all gravity 9.81 vector 0 -1 0
fix bottom all wall/gran granular hooke 200 0.5 tangential linear_history 1000 0.5 0.5 yplane 0 NULL contacts
fix planar all enforce2d
timestep 1e-5
compute pl all property/local patom1 patom2 cutoff radius
compute pf all pair/local fx fy p1 p2 cutoff radius
dump multi all custom 50 {folder}/multi.atoms.dump id x y radius vx vy
dump_modify multi sort id
dump multi_contacts all local 50 {folder}/multi.contacts.dump c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]
run 200
write_dump all custom {folder}/atoms.dump radius y id x vx vy
write_dump all custom {folder}/scaled.dump id xs ys diameter
write_dump all custom {folder}/walls.dump id f_bottom[1] f_bottom[2] f_bottom[3] f_bottom[5] f_bottom[6]
write_dump all local {folder}/contacts.dump c_pl[1] c_pl[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4]
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Dumps of a small real 2D LAMMPS run and LAMMPS' own arrays of the final state."""
    folder = tmp_path_factory.mktemp("lammps")
    lmp = lammps_session(folder)
    from lammps import LMP_STYLE_ATOM, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY
    try:
        lmp.commands_string(SCRIPT.format(folder=folder))
        n = lmp.extract_setting("nlocal")
        truth = {
            "ids": np.array(lmp.numpy.extract_atom("id")[:n], dtype=np.int64),
            "x": np.array(lmp.numpy.extract_atom("x")[:n, :2]),
            "radius": np.array(lmp.numpy.extract_atom("radius")[:n]),
            "pair_ids": np.array(lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY), dtype=np.int64),
            "pair_forces": np.array(lmp.numpy.extract_compute("pf", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)),
            "walls": np.array(lmp.numpy.extract_fix("bottom", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n]),
        }
    finally:
        lmp.close()
    return folder, truth


@pytest.mark.engine("lammps")
def test_real_lammps_dump_matches_lammps_arrays(run):
    folder, truth = run
    snapshot = read_lammps(folder / "atoms.dump", folder / "contacts.dump", PAIR_COLUMNS, folder / "walls.dump", WALL_COLUMNS)
    assert snapshot.dimension == 2
    order = np.argsort(truth["ids"])
    index = {i: k for k, i in enumerate(snapshot.ids)}
    rows = [index[i] for i in truth["ids"][order]]
    np.testing.assert_allclose(snapshot.positions[rows], truth["x"][order], rtol=0, atol=1e-7)  # dump writes %g
    np.testing.assert_allclose(snapshot.radii[rows], truth["radius"][order], rtol=1e-5)
    np.testing.assert_array_equal(snapshot.box, [[0, 0.02985], [0, 0.03]])
    np.testing.assert_array_equal(snapshot.periodic, [True, False])

    assert snapshot.pairs.shape[0] == truth["pair_ids"].shape[0] > 50
    np.testing.assert_array_equal(snapshot.ids[snapshot.pairs], truth["pair_ids"])
    forces = truth["pair_forces"]
    np.testing.assert_allclose(snapshot.forces, forces[:, 0:2] + forces[:, 2:4], rtol=1e-5, atol=1e-6 * np.abs(forces).max())

    touching = truth["walls"][:, 0] > 0
    assert snapshot.wall_particles.size == touching.sum() > 5
    np.testing.assert_array_equal(np.sort(snapshot.ids[snapshot.wall_particles]), np.sort(truth["ids"][touching]))
    assert set(snapshot.wall_ids) == {-1}
    np.testing.assert_allclose(snapshot.wall_points[:, 1], 0.0, atol=1e-12)
    assert find_force_chains(snapshot).stats["n_particles"] == snapshot.n_particles


@pytest.mark.engine("lammps")
def test_scaled_positions_and_diameter(run):
    folder, _ = run
    plain, scaled = read_lammps(folder / "atoms.dump"), read_lammps(folder / "scaled.dump")
    order_plain, order_scaled = np.argsort(plain.ids), np.argsort(scaled.ids)
    np.testing.assert_allclose(scaled.positions[order_scaled], plain.positions[order_plain], rtol=1e-4, atol=1e-8)
    np.testing.assert_allclose(scaled.radii[order_scaled], plain.radii[order_plain])


@pytest.mark.engine("lammps")
def test_multi_frame_dumps_iterate_lazily_with_timesteps(run):
    folder, _ = run
    frames = iter_lammps_frames(folder / "multi.atoms.dump", folder / "multi.contacts.dump", PAIR_COLUMNS)
    assert [frame.timestep for frame in frames] == [0, 50, 100, 150, 200]
    last = read_lammps(folder / "multi.atoms.dump", folder / "multi.contacts.dump", PAIR_COLUMNS, timestep=200)
    final = read_lammps(folder / "atoms.dump", folder / "contacts.dump", PAIR_COLUMNS)
    assert last.pairs.shape == final.pairs.shape
    with pytest.raises(InputError, match="no frame at timestep 75"):
        read_lammps(folder / "multi.atoms.dump", timestep=75)


@pytest.mark.engine("lammps")
def test_frames_are_matched_by_timestep_not_by_position(run):
    folder, _ = run
    # contacts.dump holds step 200 alone: the first particle frame every file has is step 200, and the reading says
    # which frames it skipped
    snapshot = read_lammps(folder / "multi.atoms.dump", folder / "contacts.dump", PAIR_COLUMNS)
    assert snapshot.provenance.timestep == 200
    assert any("skipped 4 frames that" in note and "contacts.dump" in note and "0, 50, 100, 150" in note
               for note in snapshot.provenance.notes)
    final = read_lammps(folder / "atoms.dump", folder / "contacts.dump", PAIR_COLUMNS)
    np.testing.assert_array_equal(np.sort(snapshot.ids[snapshot.pairs], axis=1), np.sort(final.ids[final.pairs], axis=1))
    with pytest.raises(InputError, match=r"contacts.dump: no frame at timestep 100 \(it has timestep 200\)"):
        read_lammps(folder / "multi.atoms.dump", folder / "contacts.dump", PAIR_COLUMNS, timestep=100)
    frames = iter_lammps_frames(folder / "multi.atoms.dump", folder / "contacts.dump", PAIR_COLUMNS)
    assert [frame.timestep for frame in frames] == [200]


# ---------------------------------------------------------------- hand-written dumps


def write_dump(path: Path, kind: str, columns: list[str], rows: np.ndarray, box, flags="pp pp pp", timestep=0) -> Path:
    """A one-frame LAMMPS text dump, values written exactly (``%.17g``), LAMMPS' trailing space included."""
    box = np.asarray(box, dtype=float).reshape(-1, 2)
    box = np.vstack([box, [[-0.5, 0.5]] * (3 - box.shape[0])])
    lines = [f"ITEM: TIMESTEP\n{timestep}\n", f"ITEM: NUMBER OF {kind}\n{len(rows)}\n", f"ITEM: BOX BOUNDS {flags}\n"]
    lines += [f"{lo:.17g} {hi:.17g}\n" for lo, hi in box]
    lines.append(f"ITEM: {kind} {' '.join(columns)} \n")
    lines += ["".join(f"{v:.17g} " for v in row) + "\n" for row in np.asarray(rows, dtype=float)]
    path.write_text("".join(lines))
    return path


def column_lattice(nx=6, ny=8, spacing=2.0**-9):
    """A periodic square lattice with compressed vertical columns: positions, pairs, forces on the first, box."""
    col, row = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    positions = np.stack([col.ravel(), row.ravel()], axis=1) * spacing + spacing / 2
    index = lambda c, r: (c % nx) * ny + (r % ny)  # noqa: E731
    pairs, forces = [], []
    for c in range(nx):
        for r in range(ny):
            strong = 8.0 if c % 3 == 0 else 1.0
            pairs += [(index(c, r), index(c, r + 1)), (index(c, r), index(c + 1, r))]
            forces += [(0.0, -strong), (-0.5, 0.0)]  # on the first, away from the second: compression
    box = np.array([[0.0, nx * spacing], [0.0, ny * spacing]])
    return positions, np.array(pairs), np.array(forces), box


def lattice_dumps(folder: Path, shift) -> tuple[Path, Path]:
    positions, pairs, forces, box = column_lattice()
    lengths = box[:, 1] - box[:, 0]
    positions = np.mod(positions + np.asarray(shift) * lengths, lengths)
    ids = np.arange(1, positions.shape[0] + 1)
    atoms = write_dump(folder / "atoms.dump", "ATOMS", ["id", "x", "y", "radius"],
                       np.column_stack([ids, positions, np.full(ids.size, 2.0**-10 * 1.0625)]), box, "pp pp pp")
    contacts = write_dump(folder / "contacts.dump", "ENTRIES", ["i", "j", "f1", "f2"],
                          np.column_stack([ids[pairs], forces]), box, "pp pp pp")
    return atoms, contacts


@pytest.mark.parametrize("shift", [(0.5, 0.0), (0.0, 0.5), (0.5, 0.375), (0.9375, 0.8125)])
def test_periodic_lattice_shifted_across_the_boundary_gives_the_same_chains(tmp_path, shift):
    results = []
    for name, offset in (("plain", (0.0, 0.0)), ("shifted", shift)):
        folder = tmp_path / name
        folder.mkdir()
        snapshot = read_lammps(*lattice_dumps(folder, offset), "id1=i,id2=j,fx=f1,fy=f2")
        results.append(find_force_chains(snapshot))
    plain, shifted = results
    assert [c.tolist() for c in shifted.chains] == [c.tolist() for c in plain.chains]
    assert len(plain.chains) == 2 and all(len(c) == 8 for c in plain.chains)  # columns 0 and 3, all around
    np.testing.assert_array_equal(shifted.high_stress, plain.high_stress)


def test_unwrapped_positions_are_wrapped_into_the_periodic_box(tmp_path):
    positions, _, _, box = column_lattice()
    lengths = box[:, 1] - box[:, 0]
    unwrapped = positions + np.array([2.0, -1.0]) * lengths
    ids = np.arange(1, positions.shape[0] + 1)
    path = write_dump(tmp_path / "u.dump", "ATOMS", ["id", "xu", "yu", "radius"],
                      np.column_stack([ids, unwrapped, np.full(ids.size, 1e-3)]), box)
    np.testing.assert_allclose(read_lammps(path).positions, positions, atol=1e-15)


def test_optional_header_items_and_dump_modify_label(small):
    atoms, contacts, atom_lines, contact_lines = small
    atoms.write_text("ITEM: UNITS\nsi\nITEM: TIME\n0.25\n" + "".join(atom_lines))
    contacts.write_text("".join(contact_lines).replace("ENTRIES", "BONDS"))
    assert _read(atoms, contacts).pairs.shape == (96, 2)
    contacts.write_text("".join(contact_lines).replace("ITEM: ENTRIES", "ITEM: BONDS"))
    with pytest.raises(InputError, match=rf"^{contacts}, line 3: 'ITEM: NUMBER OF ENTRIES' but the rows are 'ITEM: BONDS'$"):
        _read(atoms, contacts)


def test_column_mapping_from_toml_string_and_constants(tmp_path):
    toml = tmp_path / "columns.toml"
    toml.write_text('id1 = "c_a[1]"\nid2 = "c_a[2]"\nfx = ["c_f[1]", "c_f[3]"]\nfy = "c_f[2]+c_f[4]"\n')
    from_toml = parse_columns(toml)
    from_string = parse_columns("id1=c_a[1], id2=c_a[2], fx=c_f[1]+c_f[3], fy=c_f[2]+c_f[4]")
    assert from_toml == from_string
    assert parse_columns("wall=-3").fields["wall"].offset == -3.0
    with pytest.raises(InputError, match="unknown field 'force'"):
        parse_columns("force=c_f[1]")
    with pytest.raises(InputError, match="expected field=column"):
        parse_columns("id1")


# ---------------------------------------------------------------- bad input: one clear message each


@pytest.fixture
def small(tmp_path):
    """Particle and contact dumps of the lattice, and their text."""
    atoms, contacts = lattice_dumps(tmp_path, (0.0, 0.0))
    return atoms, contacts, atoms.read_text().splitlines(keepends=True), contacts.read_text().splitlines(keepends=True)


def _read(atoms, contacts):
    return read_lammps(atoms, contacts, "id1=i,id2=j,fx=f1,fy=f2")


@pytest.mark.parametrize("kept, message", [
    (lambda lines: "".join(lines[:20]), r"line 4: NUMBER OF ATOMS says 48 but 11 rows follow \(truncated file\?\)"),
    (lambda lines: "".join(lines[:20]) + lines[20][:12], r"line 21: 2 values but ITEM: ATOMS names 4 columns"),
    (lambda lines: "".join(lines[:6]), r"line 5: the file ends inside ITEM: BOX BOUNDS pp pp pp"),
], ids=["after a row", "inside a row", "inside the header"])
def test_truncated_particle_file(small, kept, message):
    atoms, contacts, atom_lines, _ = small
    atoms.write_text(kept(atom_lines))
    with pytest.raises(InputError, match=rf"^{atoms}, {message}$"):
        _read(atoms, contacts)


def test_missing_column(small):
    atoms, contacts, atom_lines, _ = small
    atoms.write_text("".join(atom_lines[:8]) + "ITEM: ATOMS id x y \n" + "".join(" ".join(line.split()[:3]) + "\n" for line in atom_lines[9:]))
    with pytest.raises(InputError, match=rf"^{atoms}: missing column\(s\) radius \(header has: id,x,y\)$"):
        _read(atoms, contacts)


def test_header_that_does_not_match_the_rows(small):
    atoms, contacts, atom_lines, _ = small
    atoms.write_text("".join(atom_lines[:8]) + "ITEM: ATOMS id x y radius type \n" + "".join(atom_lines[9:]))
    with pytest.raises(InputError, match=rf"^{atoms}, line 10: 4 values but ITEM: ATOMS names 5 columns$"):
        _read(atoms, contacts)


def test_contact_id_not_in_the_particle_file(small):
    atoms, contacts, _, contact_lines = small
    fields = contact_lines[13].split()
    contact_lines[13] = " ".join(["4711", *fields[1:]]) + " \n"
    contacts.write_text("".join(contact_lines))
    with pytest.raises(InputError, match=rf"^{contacts}, line 14: particle id 4711 is not in the particle file$"):
        _read(atoms, contacts)


def test_ids_rounded_by_percent_g_are_refused(tmp_path):
    positions, pairs, forces, box = column_lattice()
    ids = 1234567 + 1001 * np.arange(positions.shape[0])
    atoms = write_dump(tmp_path / "atoms.dump", "ATOMS", ["id", "x", "y", "radius"],
                       np.column_stack([ids, positions, np.full(ids.size, 2.0**-10 * 1.0625)]), box)
    contacts = tmp_path / "contacts.dump"
    header = write_dump(contacts, "ENTRIES", ["i", "j", "f1", "f2"], np.zeros((0, 4)), box).read_text()
    contacts.write_text(header.replace("ENTRIES\n0", f"ENTRIES\n{len(pairs)}")
                        + "".join(f"{a:g} {b:g} {fx:g} {fy:g} \n" for (a, b), (fx, fy) in zip(ids[pairs], forces)))
    with pytest.raises(InputError, match=rf"^{contacts}, line 10: particle id 1234570: the first 96 ids .* written with %g"):
        _read(atoms, contacts)


def test_text_in_a_number(small):
    atoms, contacts, atom_lines, _ = small
    atom_lines[11] = atom_lines[11].replace(atom_lines[11].split()[1], "abc", 1)
    atoms.write_text("".join(atom_lines))
    with pytest.raises(InputError, match=rf"^{atoms}, line 12: .*abc"):
        _read(atoms, contacts)


def test_mapping_from_a_toml_file(small, tmp_path):
    atoms, contacts, _, _ = small
    toml = tmp_path / "contacts.toml"
    toml.write_text('id1 = "i"\nid2 = "j"\nfx = "f1"\nfy = ["f2"]\n')
    np.testing.assert_array_equal(read_lammps(atoms, contacts, toml).forces, _read(atoms, contacts).forces)


def test_mapping_without_a_needed_field(small):
    atoms, contacts, _, _ = small
    with pytest.raises(InputError, match=r"the column mapping gives no fy \(ITEM: ENTRIES has: i j f1 f2\)"):
        read_lammps(atoms, contacts, "id1=i,id2=j,fx=f1")


def test_triclinic_box_and_empty_file(tmp_path, small):
    atoms, _, atom_lines, _ = small
    atoms.write_text("".join(atom_lines[:4]) + "ITEM: BOX BOUNDS xy xz yz pp pp pp\n" + "".join(atom_lines[5:]))
    with pytest.raises(InputError, match=rf"^{atoms}, line 5: triclinic boxes are not supported"):
        read_lammps(atoms)
    empty = tmp_path / "empty.dump"
    empty.write_text("")
    with pytest.raises(InputError, match="empty file"):
        read_lammps(empty)
