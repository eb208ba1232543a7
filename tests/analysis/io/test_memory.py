"""What reading a dump costs in memory: the final arrays and one piece of text, no parse buffer kept.

The dumps are LIGGGHTS-format files of a synthetic packing
(`devtools.dumps.liggghts_dumps`). A read is checked in a fresh
process (peak resident size, pyarrow's peak) and in this one (what NumPy
allocates, what pyarrow keeps), and reading in many small pieces gives the
same snapshot as in one, multi-frame files and row-count errors included.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from tests.support import ROOT

import analysis.io.text.blocks as blocks
from analysis import InputError, Snapshot
from analysis.io.liggghts import iter_liggghts_frames, read_liggghts
from devtools.dumps import liggghts_dumps

N_PARTICLES = 50_000

PROBE = r"""
import json, sys
import numpy as np, pyarrow as pa
import analysis.io.text.blocks as blocks
from analysis.io.liggghts import read_liggghts
from devtools.procfs import reset_peak, status
blocks.CHUNK_BYTES = int(sys.argv[5])
read_liggghts(sys.argv[3], sys.argv[4])  # warm: imports, allocators
baseline = status('VmRSS:')
reset_peak()
snapshot = read_liggghts(sys.argv[1], sys.argv[2])
print(json.dumps({"peak": status('VmHWM:') - baseline, "arrow": pa.default_memory_pool().max_memory(),
                  "nbytes": sum(v.nbytes for v in vars(snapshot).values() if isinstance(v, np.ndarray))}))
"""


@pytest.fixture(scope="module")
def dumps(tmp_path_factory) -> tuple[Path, Path]:
    """Per-atom and pair dumps of 50,000 particles (about 100,000 contacts), 16 MB of text."""
    return liggghts_dumps(N_PARTICLES, tmp_path_factory.mktemp("dumps"))


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> tuple[Path, Path]:
    return liggghts_dumps(1_000, tmp_path_factory.mktemp("small"))


def nbytes(snapshot: Snapshot) -> int:
    return sum(value.nbytes for value in vars(snapshot).values() if isinstance(value, np.ndarray))


def assert_same(read: Snapshot, expected: Snapshot) -> None:
    """The same data (`provenance` names the file and the timestep read, which differ)."""
    for name, value in vars(expected).items():
        if name == "provenance":
            continue
        np.testing.assert_array_equal(getattr(read, name), value, err_msg=name)
        if isinstance(value, np.ndarray):
            assert getattr(read, name).dtype == value.dtype, name


@pytest.mark.skipif(not Path("/proc/self/clear_refs").exists(), reason="needs Linux' /proc/self/clear_refs")
def test_the_resident_peak_of_a_read_is_a_small_multiple_of_the_snapshot(dumps, small):
    text = sum(path.stat().st_size for path in dumps)
    done = subprocess.run([sys.executable, "-c", PROBE, *map(str, dumps), *map(str, small), str(1 << 20)],
                          cwd=ROOT, capture_output=True, text=True, check=True)
    measured = json.loads(done.stdout)
    assert text > 2 * measured["nbytes"]
    assert measured["peak"] < 3 * measured["nbytes"] + 4e6, measured  # the whole text would not fit
    assert measured["arrow"] < 4 * (1 << 20), measured  # pyarrow holds one piece of 1 MiB at a time


def test_a_read_keeps_no_parse_buffer_and_copies_little(dumps):
    read_liggghts(*dumps)
    pool = pa.default_memory_pool()
    before = pool.bytes_allocated()
    tracemalloc.start()
    try:
        snapshot = read_liggghts(*dumps)
        current, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert pool.bytes_allocated() <= before  # the arrays are NumPy's own, not views of pyarrow tables
    assert current < 1.1 * nbytes(snapshot)
    assert peak < 2.5 * nbytes(snapshot), (peak, nbytes(snapshot))  # the validation's temporaries
    assert snapshot.ids.dtype == np.int64
    assert snapshot.positions.flags.c_contiguous and snapshot.forces.flags.c_contiguous


def test_many_small_pieces_read_as_one(dumps, small, monkeypatch):
    whole, one = read_liggghts(*dumps), read_liggghts(*small)
    monkeypatch.setattr(blocks, "CHUNK_BYTES", 1 << 16)
    assert_same(read_liggghts(*dumps), whole)
    monkeypatch.setattr(blocks, "CHUNK_BYTES", 100)  # shorter than a line: each piece runs to the line's end
    assert_same(read_liggghts(*small), one)


def test_pieces_stop_at_the_end_of_each_frame(small, tmp_path, monkeypatch):
    atoms, pairs = small
    single = read_liggghts(atoms, pairs)
    frames = {}
    for name, path in (("atoms", atoms), ("pairs", pairs)):
        text = path.read_text()
        frames[name] = tmp_path / path.name
        frames[name].write_text(text + text.replace("ITEM: TIMESTEP\n0\n", "ITEM: TIMESTEP\n10\n", 1))
    monkeypatch.setattr(blocks, "CHUNK_BYTES", 4096)
    read = list(iter_liggghts_frames(frames["atoms"], frames["pairs"]))
    assert [frame.timestep for frame in read] == [0, 10]
    for frame in read:
        assert_same(frame.snapshot, single)
    assert_same(read_liggghts(frames["atoms"], frames["pairs"], timestep=10), single)


@pytest.mark.parametrize("change", ["fewer", "more"])
def test_a_wrong_row_count_is_named_whatever_the_pieces(small, tmp_path, monkeypatch, change):
    atoms, pairs = small
    lines = atoms.read_text().splitlines(keepends=True)
    count = int(lines[3])
    lines[3] = f"{count + 1 if change == 'fewer' else count - 1}\n"
    broken = tmp_path / "atoms.liggghts"
    broken.write_text("".join(lines))
    monkeypatch.setattr(blocks, "CHUNK_BYTES", 4096)
    announced = int(lines[3])
    with pytest.raises(InputError, match=rf"line 4: NUMBER OF ATOMS says {announced} but {count} rows follow"):
        read_liggghts(broken, pairs)


def test_ids_written_as_floats_read_as_integer_literals(small, tmp_path):
    """Ids like ``7.0`` take the float64 route (checked, converted): the same snapshot; ``2.5`` the same error."""
    atoms, pairs = small
    expected = read_liggghts(atoms, pairs)
    lines = pairs.read_text().splitlines(keepends=True)
    rows = [line.split(" ") for line in lines[9:]]
    floats = tmp_path / "pairs.txt"
    floats.write_text("".join(lines[:9]) + "".join(" ".join(r[:6] + [f"{float(r[6])!r}"] + r[7:]) for r in rows))
    assert_same(read_liggghts(atoms, floats), expected)
    text = atoms.read_text().splitlines(keepends=True)
    text[9] = "2.5" + text[9][text[9].index(" "):]
    fractional = tmp_path / "atoms.liggghts"
    fractional.write_text("".join(text))
    with pytest.raises(InputError, match=rf"^{fractional}, line 10: id must be an integer, got .*2\.5"):
        read_liggghts(fractional, pairs)
