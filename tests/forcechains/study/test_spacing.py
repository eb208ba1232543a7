"""The snapshot-spacing study (forcechains.study.spacing): its depths and scenes, and one tiny run of it."""

from __future__ import annotations

import csv

import pytest

from analysis import InputError
from tests.support import INPUTS
from forcechains.study.scenes import read_scene_data
from forcechains.study.spacing.plan import COARSE, FINE, SpacingOptions, plan, seed_runs

DEFAULT = read_scene_data(INPUTS / "punch-default.toml")


def test_the_fine_snapshots_are_every_tenth_percent_between_4_and_6_on_top_of_every_percent():
    options = SpacingOptions()
    depths = options.fine_depths()
    assert len(depths) == 29 and len({f"{d:.4f}" for d in depths}) == 29  # distinct snapshot names
    assert depths[:6] == [0.0, 0.01, 0.02, 0.03, 0.04, 0.041] and depths[-5:] == [0.06, 0.07, 0.08, 0.09, 0.1]
    assert options.window_depths(0.005) == [0.04, 0.045, 0.05, 0.055, 0.06]
    assert options.window_depths(0.003) is None  # does not divide 2%
    assert options.whole_depths(0.02) == [0.0, 0.02, 0.04, 0.06, 0.08, 0.1] and options.whole_depths(0.005) is None


def test_each_seed_is_a_bed_and_two_branches_of_it():
    base, coarse, fine = seed_runs(DEFAULT, 2, SpacingOptions())
    assert (base.branch, coarse.branch, fine.branch) == (None, "settle_level", "settle_level")
    assert (base.folder, coarse.folder, fine.folder) == ("seed-2/base", f"seed-2/{COARSE}", f"seed-2/{FINE}")
    assert coarse.parent == fine.parent == base.folder
    assert base.data["punch"]["depths"] == [0.0] and base.data["scene"]["seed"] == 2
    assert len(coarse.data["punch"]["depths"]) == 11 and len(fine.data["punch"]["depths"]) == 29
    assert {key: value for key, value in fine.data.items() if key != "punch"} == {
        key: value for key, value in coarse.data.items() if key != "punch"}


def test_the_plan_runs_the_seeds_in_turn():
    """Every seed's runs, the seed's base first; a seed's runs rank before the next seed's."""
    study = plan(DEFAULT, SpacingOptions(seeds=2))
    assert study.seeds == (1, 2)
    assert [(run.folder, run.rank) for run in study.runs()] == [
        ("seed-1/base", 0), ("seed-1/coarse", 0), ("seed-1/fine", 0),
        ("seed-2/base", 1), ("seed-2/coarse", 1), ("seed-2/fine", 1)]


def test_snapshots_closer_than_the_names_allow_are_refused_before_any_run():
    with pytest.raises(InputError, match="differ by at least 1e-4"):
        seed_runs(DEFAULT, 1, SpacingOptions(fine_step=0.00002, fine_from=0.04, fine_to=0.0401))
    with pytest.raises(InputError, match="not a multiple"):
        seed_runs(DEFAULT, 1, SpacingOptions(fine_step=0.003))


@pytest.mark.engine("lammps")
def test_a_tiny_study_runs_measures_and_writes_its_files(tmp_path, capsys):
    from forcechains import cli

    out = tmp_path / "out"
    status = cli.main(["study", str(INPUTS / "punch-tiny.toml"), "--plan", "spacing", "--seeds", "1",
                       "--final-depth", "0.02", "--fine", "0.01,0.02,0.005", "--spacings", "0.005,0.01",
                       "--work", str(tmp_path / "work"), "--out", str(out)])
    assert status == 0, capsys.readouterr().err
    with open(out / "matching.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    spans = {(row["run"], row["range"], float(row["spacing"])) for row in rows}
    assert {(FINE, "1-2%", 0.005), (FINE, "1-2%", 0.01), (COARSE, "1-2%", 0.01), (FINE, "0-2%", 0.01)} <= spans
    with open(out / "setups.csv", newline="") as stream:
        setups = list(csv.DictReader(stream))
    at_1 = [row for row in setups if float(row["depth"]) == 0.01]
    assert at_1 and all(row["coarse"] == row["fine"] and float(row["jaccard_in_chains"]) == 1.0 for row in at_1)
    text = (out / "spacing.md").read_text()
    assert "One seed: no seed spread" in text and (out / "matching.png").stat().st_size > 10_000
    assert (tmp_path / "work" / "seed-1" / FINE / "tracks" / "events.csv").exists()


def test_the_runner_keeps_a_seeds_files_beside_its_runs(tmp_path, monkeypatch):
    """A nested run folder (seed-1/base) gets its scene in seed-1/scenes/, its log and outcome beside it."""
    from forcechains.pipeline import Outcome
    from forcechains.study import runner

    started = []
    monkeypatch.setattr(runner, "run_pipeline", lambda folder, scene, **_: started.append((folder, scene)) or Outcome("done"))
    base = plan(DEFAULT, SpacingOptions(seeds=1)).runs()[0]
    assert runner.run_all([base], tmp_path, progress=False) == {"seed-1/base": Outcome("done")}
    scene = tmp_path / "seed-1" / "scenes" / "base.toml"
    assert started == [(tmp_path / "seed-1" / "base", scene)]
    assert scene.read_text().startswith("# study run base\n")
    assert (tmp_path / "seed-1" / "base.log").exists() and runner.read_outcome(tmp_path, base) == Outcome("done")


def test_a_run_that_did_not_finish_stops_the_measurement_with_its_seed_and_name(tmp_path):
    from forcechains.pipeline import Outcome
    from forcechains.study.spacing.measure import measure

    study = plan(DEFAULT, SpacingOptions(seeds=1))
    outcomes = {run.folder: Outcome("failed", "base did not finish: lost atoms") for run in study.runs()}
    outcomes["seed-1/base"] = Outcome("refused", "lost atoms")
    with pytest.raises(InputError, match=r"^seed 1 base: refused: lost atoms; seed 1 coarse: failed: base did not"):
        measure(study, tmp_path, outcomes)
