"""`forcechains track` on a real tiny-scene run (`forcechains run`: simulate, analyze, track, report) and on copies of it.

Every chain of every snapshot is in exactly one tracks.csv row, the event
contributions add up to the change in the chain count, the chains under the
punch are those the majority rule picks, the files and the report section
exist; bad input (ids that do not match, one snapshot, no analysis, a missing
snapshot) ends with one line; a folder analysed with --region tracks too.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.region import under_punch_box
from analysis.runs.folder import (
    ANALYSIS_DIR,
    TRACK_FIGURES,
    TRACK_TABLES,
    TRACKING_FILE,
    TRACKS_DIR,
    UNDER_PUNCH_DIR,
    read_run,
    read_run_analyses,
    read_run_scene,
    snapshot_path,
    write_analysis,
    write_snapshot,
)
from tests.support import INPUTS

pytestmark = pytest.mark.engine("lammps")

CONTRIBUTIONS = ("from_ends", "from_begins", "from_splits", "from_merges", "from_rearranges")


def forcechains(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """The tiny scene through `forcechains run` (which tracks after analysing, before the report)."""
    folder = tmp_path_factory.mktemp("track") / "run"
    done = forcechains("run", str(INPUTS / "punch-tiny.toml"), "--out", str(folder))
    assert done.returncode == 0, done.stderr[-2000:]
    return folder


@pytest.fixture
def copy_of(tiny_run, tmp_path):
    """A copy of the run's scene, snapshots (NPZ) and analysis, to break."""

    def copy(without_analysis: bool = False) -> Path:
        folder = tmp_path / "copy"
        (folder / "snapshots").mkdir(parents=True)
        shutil.copy(tiny_run / "scene.toml", folder)
        for file in (tiny_run / "snapshots").glob("*.npz"):
            shutil.copy(file, folder / "snapshots")
        if not without_analysis:
            shutil.copytree(tiny_run / ANALYSIS_DIR, folder / ANALYSIS_DIR)
        return folder

    return copy


def rows_of(path: Path) -> list[dict]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def test_tracks_and_figures_exist(tiny_run):
    for part in (tiny_run / TRACKS_DIR, tiny_run / TRACKS_DIR / UNDER_PUNCH_DIR):
        for name in TRACK_TABLES:
            assert rows_of(part / name), f"{part / name} has no rows"
        for name in TRACK_FIGURES:
            assert (part / name).stat().st_size > 10_000, part / name
    settings = json.loads((tiny_run / TRACKS_DIR / TRACKING_FILE).read_text())
    assert settings["min_overlap"] == 0.5 and settings["window"]["default"] and settings["window"]["follow_punch"]
    assert len(settings["depths"]) == 11 and settings["analysis_region"] is None


def test_every_chain_of_every_snapshot_is_in_exactly_one_row(tiny_run):
    rows = rows_of(tiny_run / TRACKS_DIR / "tracks.csv")
    documents = read_run_analyses(tiny_run)
    assert len(rows) == sum(len(document["chains"]) for document in documents)
    for step, document in enumerate(documents):
        here = [row for row in rows if int(row["step"]) == step]
        assert all(float(row["label"]) == document["depth"] for row in here)
        assert sorted(int(row["chain"]) for row in here) == list(range(len(document["chains"])))
        for row in here:
            assert int(row["length"]) == len(document["chains"][int(row["chain"])])
    tracks = {}
    for row in rows:  # a track holds one chain per snapshot, over consecutive snapshots, its age counting them
        tracks.setdefault(row["track"], []).append((int(row["step"]), int(row["age"])))
    for members in tracks.values():
        steps = [step for step, _ in members]
        assert steps == list(range(steps[0], steps[0] + len(steps)))
        assert [age for _, age in members] == list(range(members[0][1], members[0][1] + len(members)))


def test_event_counts_add_up_to_the_change_in_chain_count(tiny_run):
    documents = read_run_analyses(tiny_run)
    counts = [len(document["chains"]) for document in documents]
    events = rows_of(tiny_run / TRACKS_DIR / "events.csv")
    assert len(events) == len(documents) - 1
    for k, event in enumerate(events):
        assert (int(event["n_chains_from"]), int(event["n_chains_to"])) == (counts[k], counts[k + 1])
        assert sum(int(event[name]) for name in CONTRIBUTIONS) == int(event["change"]) == counts[k + 1] - counts[k]
    under = rows_of(tiny_run / TRACKS_DIR / UNDER_PUNCH_DIR / "events.csv")
    for event in under:
        assert sum(int(event[name]) for name in CONTRIBUTIONS) == int(event["change"])
        assert int(event["ends_leaving"]) <= int(event["ends"]) and int(event["begins_entering"]) <= int(event["begins"])


def test_chains_under_the_punch_are_those_mostly_in_the_moving_window(tiny_run):
    scene = read_run_scene(tiny_run)
    (x0, y0), (x1, y1) = under_punch_box(scene)
    documents = read_run_analyses(tiny_run)
    rows = rows_of(tiny_run / TRACKS_DIR / UNDER_PUNCH_DIR / "tracks.csv")
    for step, ((depth, snapshot), document) in enumerate(zip(read_run(tiny_run), documents)):
        drop = depth * scene["box"]["bed_height"]
        where = {int(i): p for i, p in zip(snapshot.ids, snapshot.positions)}
        lengths = []
        for chain in document["chains"]:  # plain loops: the rule, written out
            inside = sum(x0 <= where[i][0] <= x1 and y0 - drop <= where[i][1] <= y1 - drop for i in chain)
            if 2 * inside > len(chain):
                lengths.append(len(chain))
        assert [int(row["length"]) for row in rows if int(row["step"]) == step] == lengths


def test_report_has_the_chains_through_time_section(tiny_run):
    text = (tiny_run / "report" / "report.md").read_text()
    section = text.split("## Chains through time")[1].split("## Figures")[0]
    assert "### Change in the number of chains, whole bed" in section and "under the punch" in section
    assert "**The paper's conjecture**" in section and "(One run: no seed spread" in section
    events = rows_of(tiny_run / TRACKS_DIR / "events.csv")
    total = sum(int(event["from_ends"]) for event in events)
    assert f"| whole bed | {total:+d} |" in section
    html = (tiny_run / "report" / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 9 + 4


def test_ids_that_do_not_match_name_both_depths_and_the_ids(copy_of):
    folder = copy_of()
    depth = 0.03
    _, snapshot = next((d, s) for d, s in read_run(folder) if d == depth)
    ids = snapshot.ids.copy()
    ids[0] = ids.max() + 1000
    write_snapshot(snapshot_path(folder, depth), dataclasses.replace(snapshot, ids=ids), depth, 0, 0.0)
    file = folder / ANALYSIS_DIR / f"depth-{depth:.4f}.json"
    document = json.loads(file.read_text())
    document["particles"]["id"][0] = int(ids[0])
    write_analysis(file, document)
    done = forcechains("track", str(folder))
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "step 3 (label 0.03)" in done.stderr and "step 0 (label 0.0)" in done.stderr
    assert str(ids[0]) in done.stderr and str(snapshot.ids[0]) in done.stderr
    assert not (folder / TRACKS_DIR).exists()


def test_a_snapshot_whose_ids_differ_from_its_analysis_is_named(copy_of):
    folder = copy_of()
    file = folder / ANALYSIS_DIR / "depth-0.0100.json"
    document = json.loads(file.read_text())
    document["particles"]["id"][0] += 100_000
    write_analysis(file, document)
    done = forcechains("track", str(folder))
    assert done.returncode == 2 and "depth-0.0100.npz: its particle ids are not those of" in done.stderr


def test_a_single_snapshot_is_a_clear_message_and_no_tracks(copy_of):
    folder = copy_of()
    for file in [*(folder / "snapshots").glob("*.npz"), *(folder / ANALYSIS_DIR).glob("depth-*.json")]:
        if "depth-0.0000" not in file.name:
            file.unlink()
    done = forcechains("track", str(folder))
    assert done.returncode == 2 and "tracking needs at least two snapshots, got 1" in done.stderr
    assert "Traceback" not in done.stderr and not (folder / TRACKS_DIR).exists()


def test_a_run_without_analysis_names_the_command(copy_of):
    folder = copy_of(without_analysis=True)
    done = forcechains("track", str(folder))
    assert done.returncode == 2 and f"run `forcechains analyze {folder}` first" in done.stderr


def test_a_missing_snapshot_and_an_untracked_age_depth_are_named(copy_of):
    folder = copy_of()
    done = forcechains("track", str(folder), "--age-depth", "0.055")
    assert done.returncode == 2 and "no tracked depth 5.5%" in done.stderr
    snapshot_path(folder, 0.05).unlink()
    done = forcechains("track", str(folder))
    assert done.returncode == 2 and "depth-0.0500.npz: missing" in done.stderr


def test_a_folder_analysed_with_a_region_is_tracked_and_says_so(copy_of):
    folder = copy_of()
    shutil.rmtree(folder / ANALYSIS_DIR)
    assert forcechains("analyze", str(folder), "--region", "0.02,0.08,0.0,0.06", "--follow-punch").returncode == 0
    done = forcechains("track", str(folder), "--region", "0.03,0.07,0.01,0.06")
    assert done.returncode == 0, done.stderr
    settings = json.loads((folder / TRACKS_DIR / TRACKING_FILE).read_text())
    assert settings["analysis_region"] == {"lower": [0.02, 0.0], "upper": [0.08, 0.06], "follow_punch": True}
    assert settings["window"] == {**settings["window"], "lower": [0.03, 0.01], "default": False, "follow_punch": False}
    rows = rows_of(folder / TRACKS_DIR / "tracks.csv")
    assert len(rows) == sum(len(document["chains"]) for document in read_run_analyses(folder))
    assert forcechains("report", str(folder)).returncode == 0
    assert "chains are those of a region analysis" in (folder / "report" / "report.md").read_text()
