"""The streamed analysis JSON (`write_analysis` of a `ForceChains`): the bytes of ``json.dumps(result.to_json())``.

On the nine shared LIGGGHTS snapshots, on hypothesis packings (no chains, no
contacts included), and on results with any floats (NaN, infinities, -0.0,
subnormals) and any chain layout, with pieces small enough that every
boundary is crossed; labels go first as ``{**labels, **document}`` puts
them; `read_analysis` reads it back; the write is atomic and does not build
the document.
"""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analysis.finder
from analysis import find_force_chains
from analysis.finder import ForceChains
from analysis.io.liggghts import read_liggghts
from analysis.runs.folder import read_analysis, write_analysis
from analysis.testing import random_packing
from tests.support import SHARED_DATA, SHARED_STEPS

PIECES = (1, 2, 7, analysis.finder.JSON_ITEMS)
"""Items per piece to stream with: every boundary, and the default."""


def streamed(result: ForceChains, path, labels=None) -> str:
    write_analysis(path, result, labels)
    return path.read_text()


def assert_streams_as_dumps(result: ForceChains, tmp_path, monkeypatch, labels=None) -> None:
    expected = json.dumps({**labels, **result.to_json()} if labels else result.to_json())
    for items in PIECES:
        monkeypatch.setattr(analysis.finder, "JSON_ITEMS", items)
        assert streamed(result, tmp_path / "streamed.json", labels) == expected, items


@pytest.mark.data
@pytest.mark.parametrize("step", SHARED_STEPS)
def test_the_shared_snapshots_stream_to_the_bytes_of_json_dumps(step, tmp_path, monkeypatch):
    snapshot = read_liggghts(SHARED_DATA / f"compress{step}.liggghts", SHARED_DATA / f"pair{step}.txt")
    for options in ({}, {"branching": "all", "mean_filter": False}):
        result = find_force_chains(snapshot, alpha=45.0, **options)
        assert_streams_as_dumps(result, tmp_path, monkeypatch)
    assert_streams_as_dumps(result, tmp_path, monkeypatch, {"step": step, "depth": 0.25})
    write_analysis(tmp_path / "dict.json", result.to_json())
    assert (tmp_path / "dict.json").read_text() == json.dumps(result.to_json())


packings = st.builds(
    lambda seed, nx, ny, d, walls, tree: random_packing(np.random.default_rng(seed), nx, ny, d, walls, tree=tree),
    seed=st.integers(0, 2**32 - 1), nx=st.integers(1, 6), ny=st.integers(1, 6), d=st.sampled_from([2, 3]),
    walls=st.booleans(), tree=st.booleans(),
)


@settings(max_examples=60, deadline=None)
@given(snapshot=packings, alpha=st.sampled_from([0.0, 30.0, 45.0, 90.0]), min_length=st.sampled_from([2, 3, 50]))
def test_hypothesis_packings_stream_to_the_bytes_of_json_dumps(snapshot, alpha, min_length, tmp_path_factory):
    result = find_force_chains(snapshot, alpha=alpha, min_length=min_length)
    path = tmp_path_factory.mktemp("json") / "streamed.json"
    assert streamed(result, path) == json.dumps(result.to_json())
    assert streamed(result, path, {"depth": 0.5, "alpha": None}) == json.dumps({"depth": 0.5, "alpha": None,
                                                                                 **result.to_json()})


@st.composite
def results(draw) -> ForceChains:
    """A `ForceChains` with arbitrary floats, flags, chain lengths (empty too) and statistics with None."""
    n = draw(st.integers(0, 40))
    floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64)
    lengths = draw(st.lists(st.integers(1, 6), max_size=8))
    ids = np.array(draw(st.lists(st.integers(-2**62, 2**62), min_size=n, max_size=n)), dtype=np.int64)
    members = np.array(draw(st.lists(st.integers(-2**62, 2**62), min_size=sum(lengths), max_size=sum(lengths))),
                       dtype=np.int64)
    return ForceChains(
        alpha=draw(floats), branching="paper", ids=ids, sigma=np.zeros((n, 2, 2)), sigma1=np.zeros(n),
        sigma3=np.array(draw(st.lists(floats, min_size=n, max_size=n)), dtype=np.float64),
        direction=np.zeros((n, 2)), direction_defined=np.ones(n, bool),
        high_stress=np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)), dtype=bool),
        chain_id=np.array(draw(st.lists(st.integers(-1, 8), min_size=n, max_size=n)), dtype=np.int64),
        chain_members=members, chain_offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        n_links=draw(st.integers(0, 100)),
        stats={"n_chains": len(lengths), "mean_length": draw(st.one_of(st.none(), floats)),
               "length_histogram": {str(k): lengths.count(k) for k in sorted(set(lengths))}, "name": "é\"\\"},
    )


@settings(max_examples=200, deadline=None)
@given(result=results(), items=st.sampled_from(PIECES))
def test_any_result_streams_to_the_bytes_of_json_dumps(result, items, tmp_path_factory):
    path = tmp_path_factory.mktemp("json") / "streamed.json"
    original = analysis.finder.JSON_ITEMS
    try:
        analysis.finder.JSON_ITEMS = items
        assert streamed(result, path) == json.dumps(result.to_json())
        assert "".join(result.iter_json({"label": [1.5, None]})) == json.dumps({"label": [1.5, None],
                                                                                **result.to_json()})
    finally:
        analysis.finder.JSON_ITEMS = original


def test_read_analysis_reads_the_streamed_file(tmp_path):
    result = find_force_chains(random_packing(np.random.default_rng(3), 8, 8))
    write_analysis(tmp_path / "a.json", result, {"depth": 0.03})
    document = read_analysis(tmp_path / "a.json")
    assert document == json.loads(json.dumps({"depth": 0.03, **result.to_json()}))
    assert list(document) == ["depth", "alpha", "stats", "chains", "particles"]


class Broken:
    """A result whose stream fails half-way."""

    def iter_json(self, labels=None):
        yield "{"
        raise RuntimeError("disk full")


def test_a_failing_stream_leaves_the_previous_file_and_no_temporary(tmp_path):
    result = find_force_chains(random_packing(np.random.default_rng(4), 8, 8))
    path = tmp_path / "a.json"
    write_analysis(path, result)
    before = path.read_bytes()
    with pytest.raises(RuntimeError, match="disk full"):
        write_analysis(path, Broken())
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_streaming_does_not_build_the_document(tmp_path):
    from analysis.testing import synthetic_packing

    result = find_force_chains(synthetic_packing(200_000))
    tracemalloc.start()
    try:
        write_analysis(tmp_path / "a.json", result)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    size = (tmp_path / "a.json").stat().st_size
    assert size > 6_000_000
    assert peak < 0.5 * size, (peak, size)  # json.dumps(result.to_json()) alone holds the whole text
