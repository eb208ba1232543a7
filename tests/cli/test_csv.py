"""The CSV interchange route and `forcechains analyze`: good files, and one clear error per bad one."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import InputError, find_force_chains, read_csv

PARTICLES = "id,x,y,radius,type\n1,0,0,1,a\n2,0,1.98,1,a\n3,0,3.96,1,a\n4,0,5.94,1,b\n5,20,0,1,b\n6,24,0,1,b\n7,28,0,1,b\n"
CONTACTS = "i,j,fx,fy\n1,2,0,-5\n2,3,0,-5\n3,4,0,-5\n"


def write(tmp_path: Path, particles: str = PARTICLES, contacts: str = CONTACTS) -> tuple[Path, Path]:
    p, c = tmp_path / "particles.csv", tmp_path / "contacts.csv"
    p.write_text(particles)
    c.write_text(contacts)
    return p, c


def forcechains(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *args], capture_output=True, text=True)


def test_read_csv_and_cli_json(tmp_path):
    p, c = write(tmp_path)
    snap = read_csv(p, c)
    assert snap.dimension == 2 and snap.n_particles == 7 and snap.pairs.tolist() == [[0, 1], [1, 2], [2, 3]]
    out = tmp_path / "out" / "result.json"
    done = forcechains("analyze", "--particles", str(p), "--contacts", str(c), "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert "chains 1" in done.stdout
    document = json.loads(out.read_text())
    assert set(document) == {"alpha", "stats", "chains", "particles"}
    assert document["chains"] == [[1, 2, 3, 4]]
    assert set(document["particles"]) == {"id", "sigma3", "high_stress", "chain"}
    assert document["particles"]["chain"] == [0, 0, 0, 0, -1, -1, -1]
    expected = find_force_chains(snap).stats
    assert document["stats"] == json.loads(json.dumps(expected))
    for key in ("n_particles", "n_high_stress", "n_in_chains", "n_chains", "mean_length"):
        assert key in document["stats"]


def test_walls_and_contact_points_and_3d(tmp_path):
    particles = "id,x,y,z,radius\n1,0,0,0,1\n2,0,0,2,1\n3,0,0,4,1\n4,9,9,9,1\n5,19,9,9,1\n"
    contacts = ("i,j,fx,fy,fz,cx,cy,cz\n1,2,0,0,-2,0,0,1\n2,3,0,0,-2,0,0,3\n"
                "1,-1,0,0,2,0,0,-1\n3,-3,0,0,-2,0,0,5\n")
    snap = read_csv(*write(tmp_path, particles, contacts))
    assert snap.dimension == 3 and snap.wall_ids.tolist() == [-1, -3]
    assert [c.tolist() for c in find_force_chains(snap).chains] == [[1, 2, 3]]


def test_padded_values_and_blank_lines_are_read(tmp_path):
    padded = PARTICLES.replace(",", ", ").replace("\n5,", "\n\n5,")
    snap = read_csv(*write(tmp_path, padded, CONTACTS.replace(",", " ,")))
    assert snap.n_particles == 7 and snap.pairs.shape == (3, 2)
    assert snap.positions[1].tolist() == [0.0, 1.98]


def test_zero_contacts_is_valid(tmp_path):
    snap = read_csv(*write(tmp_path, contacts="i,j,fx,fy\n"))
    assert snap.pairs.shape == (0, 2)
    assert find_force_chains(snap).stats["n_chains"] == 0


BAD = {
    "missing column": (PARTICLES.replace("radius", "rad"), CONTACTS, "particles.csv: missing column(s) radius"),
    "nan value": (PARTICLES.replace("2,0,1.98", "2,nan,1.98"), CONTACTS, "particles.csv, line 3: position is not finite"),
    "infinite force": (PARTICLES, CONTACTS.replace("2,3,0,-5", "2,3,inf,-5"), "contacts.csv, line 3: force is not finite"),
    "duplicate id": (PARTICLES.replace("6,24", "5,24"), CONTACTS, "particles.csv, line 7: duplicate particle id 5 (first at"),
    "unknown id": (PARTICLES, CONTACTS + "4,99,0,1\n", "contacts.csv, line 5: particle id 99 is not in the particle file"),
    "self contact": (PARTICLES, CONTACTS + "4,4,0,1\n", "contacts.csv, line 5: self-contact of particle id 4"),
    "wall without point": (PARTICLES, CONTACTS + "4,-3,0,1\n", "contacts.csv, line 5: wall contact (j = -3) needs a contact point"),
    "zero radius": (PARTICLES.replace("3,0,3.96,1", "3,0,3.96,0"), CONTACTS, "particles.csv, line 4: radius must be > 0"),
    "negative radius": (PARTICLES.replace("3,0,3.96,1", "3,0,3.96,-1"), CONTACTS, "particles.csv, line 4: radius must be > 0"),
    "empty particles": ("", CONTACTS, "particles.csv: empty file"),
    "empty contacts": (PARTICLES, "", "contacts.csv: empty file"),
    "header only particles": ("id,x,y,radius\n", CONTACTS, "particles.csv: no particles"),
    "text in a number": (PARTICLES, CONTACTS.replace("3,4,0,-5", "3,4,zero,-5"), "contacts.csv, line 4: could not convert string 'zero'"),
    "short row": (PARTICLES, CONTACTS + "4,5\n", "contacts.csv, line 5: 2 values but the header names 4 columns"),
    "long row": (PARTICLES.replace("3,0,3.96,1,a", "3,0,3.96,1,a,7"), CONTACTS,
                 "particles.csv, line 4: 6 values but the header names 5 columns"),
    "empty value": (PARTICLES.replace("2,0,1.98", "2,,1.98"), CONTACTS, "particles.csv, line 3: could not convert string ''"),
    "fractional id": (PARTICLES.replace("4,0,5.94", "4.5,0,5.94"), CONTACTS, "particles.csv, line 5: id must be an integer"),
    "contact twice": (PARTICLES, CONTACTS + "2,1,0,5\n", "contacts.csv, line 5: particles 1 and 2 are in contact twice"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_gives_one_clear_message(tmp_path, case):
    particles, contacts, message = BAD[case]
    p, c = write(tmp_path, particles, contacts)
    with pytest.raises(InputError) as error:
        read_csv(p, c)
    assert message in str(error.value)
    done = forcechains("analyze", "--particles", str(p), "--contacts", str(c))
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_missing_file_and_bad_alpha(tmp_path):
    p, c = write(tmp_path)
    done = forcechains("analyze", "--particles", str(tmp_path / "nope.csv"), "--contacts", str(c))
    assert done.returncode == 2 and "nope.csv: cannot read" in done.stderr
    done = forcechains("analyze", "--particles", str(p), "--contacts", str(c), "--alpha", "120")
    assert done.returncode == 2 and "alpha" in done.stderr and "Traceback" not in done.stderr


def test_every_subcommand_has_help():
    for args in (["--help"], ["analyze", "--help"]):
        done = forcechains(*args)
        assert done.returncode == 0 and "usage:" in done.stdout
