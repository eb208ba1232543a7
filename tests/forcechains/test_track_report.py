"""The window under the punch (analysis.region, analysis.runs.tracks) and the report's "Chains through time" (no engine)."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from analysis.region import chains_mostly_inside, under_punch_box
from analysis.runs.tracks import pooled_matching_rate, steps_in_window, track_steps
from analysis.tracking import ChainStep
from analysis.testing import random_packing
from tests.support.builders import write_run_folder
from tests.support.builders import SCENE

BED = 20.0
WINDOW = ((0.0, 10.0), (10.0, 20.0))


def forcechains(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "forcechains", *args], capture_output=True, text=True)


def step(label, chains, y):
    """Particles 1..9 at x = 1, 2, ... and heights `y` (one each, or one for all), with the given chains."""
    ids = np.arange(1, 10)
    positions = np.stack([ids.astype(float), np.broadcast_to(np.asarray(y, dtype=float), ids.shape)], axis=1)
    return ChainStep(label, ids, [np.array(chain) for chain in chains], positions=positions)


@pytest.mark.parametrize("inside, expected", [
    ([1, 1, 0], True),          # 2 of 3
    ([1, 1, 0, 0], False),      # 2 of 4: half is not most
    ([1, 1, 1, 0, 0], True),    # 3 of 5
    ([0, 0, 0], False),
])
def test_a_chain_is_inside_when_most_of_its_particles_are(inside, expected):
    ids = np.array([40, 10, 30, 20, 50])  # any order
    chain = ids[: len(inside)][::-1].copy()
    mask = np.isin(ids, chain[::-1][np.array(inside, dtype=bool)])
    assert chains_mostly_inside([chain], ids, mask).tolist() == [expected]
    assert chains_mostly_inside([], ids, mask).shape == (0,)


def test_the_default_window_is_the_reports():
    from forcechains.report import _window_under_punch

    scene = {"box": {"width": 20.0, "bed_height": 20.0}, "punch": {"width": 4.0}}
    (x0, y0), (x1, y1) = under_punch_box(scene)
    assert (x0, x1, y0, y1) == (4.0, 16.0, 8.0, 21.0)
    window = _window_under_punch(scene)
    assert (window.x0, window.x1, window.y0, window.y1) == (x0, x1, y0, y1)


def test_a_window_that_follows_the_punch_leaves_a_still_chain_behind():
    steps = [step(depth, [[1, 2, 3]], 15.0) for depth in (0.0, 0.1, 0.3)]  # the window drops 0, 2 and 6 m
    kept = steps_in_window(steps, WINDOW, BED, True)[1]
    assert [k.tolist() for k in kept] == [[0], [0], []]
    fixed = steps_in_window(steps, WINDOW, BED, False)[1]
    assert [k.tolist() for k in fixed] == [[0], [0], [0]]


def test_ends_and_begins_under_the_punch_tell_breakdown_from_crossing_the_edge():
    # chain A (1-3) moves out of the window and goes on; chain B (4-6) ends in the bed; chain C (7-9) moves in
    y_before = [15, 15, 15, 15, 15, 15, 5, 5, 5]
    y_after = [5, 5, 5, 15, 15, 15, 15, 15, 15]
    steps = [step(0.0, [[1, 2, 3], [4, 5, 6], [7, 8, 9]], y_before), step(0.01, [[1, 2, 3], [7, 8, 9]], y_after)]
    tracks = track_steps(None, steps, WINDOW, BED, follow_punch=False)
    assert tracks.whole.events["ends"].tolist() == [1] and tracks.whole.events["persists"].tolist() == [2]
    assert tracks.under.events["ends"].tolist() == [2] and tracks.under.events["begins"].tolist() == [1]
    assert {key: value.tolist() for key, value in tracks.crossings().items()} == {"ends_leaving": [1],
                                                                                 "begins_entering": [1]}
    assert [k.tolist() for k in tracks.under_chains] == [[0, 1], [1]]
    assert pooled_matching_rate(tracks.whole.events) == pytest.approx(2 / 3)
    assert pooled_matching_rate(tracks.under.events) == 0.0


def test_no_chains_has_no_matching_rate():
    assert pooled_matching_rate({"n_chains_from": np.array([0, 0]), "matching_rate": np.array([np.nan, np.nan])}) is None


def build_tracked_run(folder, seed=0):
    snapshots = {depth: random_packing(np.random.default_rng(seed + k), 10, 10) for k, depth in enumerate((0.0, 0.01, 0.02))}
    run = write_run_folder(folder, snapshots, SCENE)
    for command in ("analyze", "track"):
        done = forcechains(command, str(run))
        assert done.returncode == 0, done.stderr
    return run


def test_report_section_holds_the_numbers_of_events_csv(tmp_path):
    run = build_tracked_run(tmp_path / "run")
    done = forcechains("report", str(run))
    assert done.returncode == 0, done.stderr
    text = (run / "report" / "report.md").read_text()
    section = text.split("## Chains through time")[1].split("## Figures")[0]
    with open(run / "tracks" / "events.csv", newline="") as stream:
        events = list(csv.DictReader(stream))
    for event in events:
        depths = f"{100 * float(event['label_from']):g}-{100 * float(event['label_to']):g}"
        row = next(line for line in section.splitlines() if line.startswith(f"| {depths} |"))
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert cells[1] == f"{event['n_chains_from']} -> {event['n_chains_to']}"
        assert cells[2:8] == [f"{int(event[key]):+d}" for key in ("from_ends", "from_splits", "from_begins",
                                                                   "from_merges", "from_rearranges", "change")]
    change = sum(int(event["change"]) for event in events)
    assert f"| {change:+d} |" in next(line for line in section.splitlines() if line.startswith("| whole bed | "))
    assert "(One run: no seed spread to judge the change by.)" in section
    for name in ("tracks-age-map", "tracks-events", "tracks-under-punch-age-map", "tracks-under-punch-events"):
        assert f"![{name}]({name}.png)" in section and (run / "report" / f"{name}.png").exists()


def test_report_of_seeds_averages_the_tracks_and_names_the_untracked(tmp_path):
    runs = [build_tracked_run(tmp_path / f"seed{k}", seed=10 * k) for k in range(3)]
    untracked = tmp_path / "untracked"
    write_run_folder(untracked, {0.0: random_packing(np.random.default_rng(5), 10, 10),
                                 0.01: random_packing(np.random.default_rng(6), 10, 10)}, SCENE)
    forcechains("analyze", str(untracked))
    done = forcechains("report", *map(str, runs), str(untracked), "--out", str(tmp_path / "seeds"))
    assert done.returncode == 0, done.stderr
    section = (tmp_path / "seeds" / "report.md").read_text().split("## Chains through time")[1]
    assert "Tracks of 3 run folders" in section and f"no tracks in `{untracked}`" in section
    assert " +- " in next(line for line in section.splitlines() if line.startswith("| 0-1 |"))
    assert "One run" not in section


def test_report_without_tracks_has_no_section(tmp_path):
    run = write_run_folder(tmp_path / "run", {0.0: random_packing(np.random.default_rng(1), 10, 10)}, SCENE)
    forcechains("analyze", str(run))
    assert forcechains("report", str(run)).returncode == 0
    assert "Chains through time" not in (run / "report" / "report.md").read_text()


def sums(change, ends, splits, begins, merges, rearranges=0.0):
    return {"change": change, "from_ends": ends, "from_splits": splits, "from_begins": begins, "from_merges": merges,
            "from_rearranges": rearranges, "breakdown": ends + splits, "formation": begins + merges,
            "ends_share": 0.2, "begins_share": 0.2}


@pytest.mark.parametrize("runs, says", [
    ([sums(-10, -30, 2, 20, -2)], "existing chains breaking down faster than new ones form, as the paper suggests"),
    ([sums(-10, -5, 5, 0, -10)], "not carried by chains breaking down"),
    ([sums(0, -30, 5, 30, -5)], "no fall to explain"),
    ([sums(-2, -30, 4, 26, -2), sums(1, -28, 3, 28, -2), sums(0, -29, 4, 26, -1)], "does not change beyond the seed spread"),
    ([sums(-10, -30, 2, 20, -2), sums(-12, -31, 1, 20, -2), sums(-11, -30, 2, 19, -2)], "as the paper suggests"),
])
def test_the_answer_reads_the_sums(runs, says):
    from forcechains.report_tracks import _answer

    text = _answer("whole bed", runs)
    assert text.startswith("In the whole bed, the number of chains") and says in text
    assert ("One run" in text) == (len(runs) == 1)
