"""`forcechains simulate --seeds K`: K packings of one scene, each a run folder."""

import subprocess
import sys

import pytest

from tests.support import ROOT

from analysis import InputError, read_run
from workflow.scene_file import read_scene
from workflow.scene_file import seed_variant

TINY = ROOT / "inputs" / "punch-tiny.toml"


def test_seed_variant_changes_only_the_seed(tmp_path):
    variant = seed_variant(TINY, 7, tmp_path / "seed-7.toml")
    assert read_scene(variant).seed == 7
    original, changed = TINY.read_text().splitlines(), variant.read_text().splitlines()
    assert [a for a, b in zip(original, changed) if a != b] == [next(x for x in original if x.startswith("seed"))]
    no_seed = tmp_path / "noseed.toml"
    no_seed.write_text("\n".join(line for line in original if not line.startswith("seed")))
    with pytest.raises(InputError):
        seed_variant(no_seed, 1, tmp_path / "x.toml")


@pytest.mark.engine("lammps")
def test_two_seeds_give_two_different_valid_runs(tmp_path):
    out = tmp_path / "seeds"
    done = subprocess.run([sys.executable, "-m", "forcechains", "simulate", str(TINY), "--out", str(out), "--seeds", "2"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    runs = [dict(read_run(out / f"seed-{seed}")) for seed in (1, 2)]
    assert all(len(run) == 11 for run in runs)
    first, second = runs[0][0.0], runs[1][0.0]
    assert first.n_particles != second.n_particles or (first.positions != second.positions).any()
    again = subprocess.run([sys.executable, "-m", "forcechains", "simulate", "--resume", str(out)],
                           capture_output=True, text=True)
    assert again.returncode == 0 and again.stderr.count(": simulated, ") == 2  # both seeds, each done
